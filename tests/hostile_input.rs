//! Inputs that ran for minutes, aborted on an allocation or ran silently wrong
//! (issue #15), refused before anything runs with one line that names the file, the
//! key, the value and what was expected; resource bounds with the run's estimate.

mod common;

use common::{one_line_error, twin};

/// A shipped scenario with `replace` applied, written to the temporary folder with its
/// preset's path made absolute.
fn variant_of(file: &str, name: &str, replace: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(common::repo_path(file))
        .unwrap()
        .replace(
            "\"../assets/",
            &format!("\"{}/", common::repo_path("assets")),
        );
    for (from, to) in replace {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path =
        std::env::temp_dir().join(format!("twin-hostile-{name}-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn variant(name: &str, replace: &[(&str, &str)]) -> String {
    variant_of("scenarios/mixed6.toml", name, replace)
}

fn out_dir(name: &str) -> String {
    std::env::temp_dir()
        .join(format!("twin-hostile-{name}-{}", std::process::id()))
        .display()
        .to_string()
}

/// A run that would not fit in memory is refused at once with the estimate and the
/// keys that set it, before any folder is touched; `check` and `export` too.
#[test]
fn a_run_too_large_for_the_machine_is_refused_with_its_estimate() {
    let path = variant("huge", &[("duration_s = 1.89", "duration_s = 1e7")]);
    let out = out_dir("huge");
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains(
            "profile.duration_s = 10000000 at simulation.dt_ms = 1: the run would need about"
        ) && err.contains("physics steps in 3 motion(s), about")
            && err.contains("half of this machine's"),
        "{err}"
    );
    assert!(!std::path::Path::new(&out).exists());
    let path = variant("huge-dt", &[("duration_s = 1.89", "duration_s = 1e7")]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("profile.duration_s = 10000000 at profile.sample_interval_ms = 1: the run would need about"),
        "{err}"
    );
}

/// The estimate scales with what sets a run's size: a step a thousand times finer, or
/// a rehearsal played a million times slower.
#[test]
fn the_estimate_follows_the_step_and_the_time_scale() {
    let path = variant(
        "fine",
        &[("[sensor]", "[simulation]\ndt_ms = 0.000001\n\n[sensor]")],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("fine")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("at simulation.dt_ms = 0.000001: the run would need about"),
        "{err}"
    );
    let path = variant_of(
        "scenarios/rehearse.toml",
        "slow",
        &[("time_scale = 1.0", "time_scale = 1e6")],
    );
    let err = one_line_error(&twin(&[
        "rehearse",
        "assets/flights/sample_openrocket.csv",
        "--scenario",
        &path,
        "--out",
        &out_dir("slow"),
    ]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("the window [0, 3.5] chosen from the flight at cueing.time_scale = 1000000: 3500000 s of rig time: the run would need about"),
        "{err}"
    );
}

/// The estimate's physics steps are the ones the study takes, so that the progress bar
/// ends at 100 %; its wall time and memory were measured against runs with
/// `/usr/bin/time` (README, "Long runs"), not here: a timed test would measure the
/// machine.
#[test]
fn the_estimate_counts_every_physics_step_the_study_takes() {
    let model = common::sp100d();
    let scenario =
        twin::scenario::Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let options = twin::study::Options::default();
    let cost = twin::study::cost::estimate(&scenario, scenario.profile.duration_s, options);
    let before = twin::physics::steps_taken();
    let study = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let steps = twin::physics::steps_taken() - before;
    // Every physics step counted is one the estimate foresaw (the perfect-servo
    // variants take none).
    assert_eq!(steps, cost.physics_steps, "{cost}");
    assert_eq!(study.physics_steps as u64 * 3, cost.physics_steps);
}

/// A sensor metres off the plate (metres typed for millimetres) would put a lever arm
/// of metres into every reading: refused naming the key.
#[test]
fn a_sensor_off_the_plate_is_refused() {
    let path = variant(
        "far",
        &[(
            "position_mm = [80.0, 50.0, 30.0]",
            "position_mm = [8000.0, 50.0, 30.0]",
        )],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("far")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("sensor.position_mm = [8000, 50, 30]: 8000 mm from the plate's centre; expected a sensor on the plate, within 496 mm"),
        "{err}"
    );
}

/// A generated 100 000-term expression took gigabytes to compile: refused by length.
#[test]
fn an_expression_of_generated_size_is_refused() {
    let long = format!("\"{}\"", vec!["1"; 50_000].join("+"));
    let path = variant("long", &[("\"1000*cos(10*t)\"", &long)]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("profile.accel_mm_s2.x = \"1+1+1+1+1+1+1+1+1+1+1+1+…\" (99999 characters): expected an expression of at most 2000 characters"),
        "{err}"
    );
}

/// toml's own message draws a snippet over several lines; twin's is one line with the
/// line, the column and the line's text.
#[test]
fn a_toml_syntax_error_is_one_line_with_its_line_and_column() {
    let path = variant("syntax", &[("duration_s = 1.89", "duration_s = \"1.89")]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("syntax-")
            && err.contains(
                ".toml: line 11, column 19 (`duration_s = \"1.89`): invalid basic string"
            ),
        "{err}"
    );
}

/// A DAQ too slow to sample the test (fewer than ten samples over it) is refused naming
/// the key, instead of writing a record of nothing (issue #27's leftovers).
#[test]
fn a_daq_rate_that_gives_fewer_than_ten_samples_is_refused() {
    let path = variant(
        "slow-daq",
        &[(
            "rotation_deg = [0.0, 0.0, 0.0]",
            "rotation_deg = [0.0, 0.0, 0.0]\ndaq = { sample_rate_hz = 0.5 }",
        )],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("slow-daq")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("sensor.daq.sample_rate_hz = 0.5")
            && err.contains("at least 10 samples over the test (profile.duration_s = 1.89 s gives 0.945 at this rate)"),
        "{err}"
    );
}

/// `twin fk` of joints past their limit says which limit, not "singular".
#[test]
fn fk_of_joints_past_their_limit_names_the_limit() {
    let err = one_line_error(&twin(&["fk", "--joints", "0,0,0,360,0,0"]));
    assert!(err.contains("are unreachable"), "{err}");
    assert!(err.contains("leg1_active"), "{err}");
    assert!(!err.contains("singular"), "{err}");
}

/// `twin sim` of a long run says its estimate before it starts, as `twin scenario`
/// does (the run itself is not waited for: the first line is read, then it is stopped).
#[test]
fn twin_sim_gives_its_estimate_before_a_long_run() {
    use std::io::BufRead;
    let path = variant(
        "sim-fine",
        &[("[sensor]", "[simulation]\ndt_ms = 0.001\n\n[sensor]")],
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(["sim", &path])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    child.kill().ok();
    child.wait().ok();
    std::fs::remove_file(&path).ok();
    assert!(
        first.contains("profile.duration_s = 1.89 at simulation.dt_ms = 0.001: estimated"),
        "{first}"
    );
}
