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
