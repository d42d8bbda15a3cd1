//! Shared by the integration tests: where the models are.
#![allow(dead_code)]

use twin::model::RigModel;

/// Path of a file in the repository.
pub fn repo_path(relative: &str) -> String {
    format!("{}/{relative}", env!("CARGO_MANIFEST_DIR"))
}

/// The SP-100D model.
pub fn sp100d() -> RigModel {
    RigModel::load(repo_path("models/sp100d.urdf")).expect("models/sp100d.urdf loads")
}

/// The chapter-3 simulation model.
pub fn thesis_ch3() -> RigModel {
    RigModel::load(repo_path("models/thesis_ch3.urdf")).expect("models/thesis_ch3.urdf loads")
}

/// Runs the `twin` binary in the repository root.
pub fn twin(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the twin binary runs")
}

/// A failure: non-zero exit, nothing on stdout, one line on stderr; the line.
pub fn one_line_error(out: &std::process::Output) -> String {
    assert!(!out.status.success());
    assert!(
        out.stdout.is_empty(),
        "stdout: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

/// The numbers of README.md's table row whose first cell is `label`, each with half a
/// unit of its last digit: the precision the README states it to.
pub fn readme_row(label: &str) -> Vec<(f64, f64)> {
    let readme = std::fs::read_to_string(repo_path("README.md")).expect("README.md reads");
    let line = readme
        .lines()
        .find(|l| l.starts_with(&format!("| {label} |")))
        .unwrap_or_else(|| panic!("README.md has no table row `| {label} |`"));
    line.split('|')
        .skip(2)
        .flat_map(|cell| cell.split_whitespace())
        .filter_map(|word| {
            let value: f64 = word.parse().ok()?;
            let decimals = word.split_once('.').map_or(0, |(_, d)| d.len());
            Some((value, 0.5 * 10f64.powi(-(decimals as i32))))
        })
        .collect()
}

/// Asserts that `measured` are the numbers README.md states in the row `label`, each to
/// the precision it is stated to.
pub fn assert_as_the_readme_states(label: &str, measured: &[f64]) {
    let stated = readme_row(label);
    assert_eq!(
        stated.len(),
        measured.len(),
        "README row `{label}`: {stated:?} against {measured:?}"
    );
    let wrong: Vec<String> = stated
        .iter()
        .zip(measured)
        .enumerate()
        .filter(|(_, ((value, half_unit), m))| (*m - value).abs() > half_unit * (1.0 + 1e-9))
        .map(|(k, ((value, _), m))| {
            format!("number {}: it states {value}, the twin measures {m}", k + 1)
        })
        .collect();
    assert!(
        wrong.is_empty(),
        "README row `{label}`: {}",
        wrong.join("; ")
    );
}
