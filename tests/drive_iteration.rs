//! Drive iteration (`twin iterate`, issue #29): on a plant the model does not know, the
//! next drive learned from the run's error at the sensor (iterative learning control,
//! Bristow, Tharayil and Alleyne 2006) makes the rig's own share of the error smaller
//! than the sensor's; a learning gain the loop cannot follow is refused before any run.

mod common;

use std::path::PathBuf;

use twin::iterate::{self, IterateError};
use twin::scenario::Scenario;

/// Iterations within which the rig's motion must add less than the sensor's own error
/// (issue #29).
const WITHIN_ITERATIONS: usize = 3;

/// The plant: servos × 0.8, the card's clock at 10.09 ms, the sensor 20 mm off.
fn plant() -> Scenario {
    Scenario::load_with(
        common::repo_path("scenarios/mixed6.toml"),
        &[PathBuf::from(common::repo_path(
            "scenarios/plants/mixed6_unknown.toml",
        ))],
    )
    .unwrap()
}

#[test]
fn on_a_rig_the_model_does_not_know_the_motion_error_falls_below_the_sensors_own() {
    let model = common::sp100d();
    let scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let s = iterate::simulate(&model, &scenario, &plant(), WITHIN_ITERATIONS).unwrap();
    let first = &s.rows[0];
    // Before: the scenario's own table, the rig's motion above the sensor's own on
    // every axis (servo lag, the slower clock, the sensor moved).
    for c in 0..6 {
        assert!(
            first.motion_error_rms[c] > first.sensor_own_rms[c],
            "{first:?}"
        );
    }
    // After: below on every axis within WITHIN_ITERATIONS, and staying there; each
    // drive played was planned and checked against every limit (a refusal is an Err).
    let at = s
        .below_the_sensor_at
        .expect("the motion never fell below the sensor");
    assert!(at <= WITHIN_ITERATIONS, "{:?}", s.rows);
    for r in &s.rows[at..] {
        assert!(r.below_the_sensor(), "{r:?}");
    }
    // The loop is within its margin on this plant in every band.
    assert!(s.margins.iter().all(|b| b.margin < 1.0), "{:?}", s.margins);
}

#[test]
fn a_learning_gain_the_loop_cannot_follow_is_refused_naming_the_band() {
    let model = common::sp100d();
    let mut scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    scenario.iteration.learning_gain = 2.5;
    match iterate::simulate(&model, &scenario, &plant(), 1) {
        Err(IterateError::Diverges {
            from_hz, margin, ..
        }) => {
            assert!(margin > 1.0 && from_hz > 0.0, "{margin} {from_hz}");
        }
        other => panic!("expected a refusal, got {other:?}"),
    }
    // From the command line: one line naming the key, the band and the margin; no folder.
    let dir = std::env::temp_dir().join(format!("twin-iterate-refused-{}", std::process::id()));
    let overlay = dir.with_extension("toml");
    std::fs::write(&overlay, "[iteration]\nlearning_gain = 2.5\n").unwrap();
    let out = common::twin(&[
        "iterate",
        "scenarios/mixed6.toml",
        "--simulate",
        "1",
        "--plant",
        "scenarios/plants/mixed6_unknown.toml",
        "--overlay",
        overlay.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("iteration.learning_gain = 2.5") && err.contains("Hz (margin"),
        "{err}"
    );
    assert!(!dir.exists());
}

#[test]
fn a_band_outside_the_cards_reach_is_refused_naming_the_key() {
    let text = std::fs::read_to_string(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let bad = format!("{text}\n[iteration]\nband_hz = [20.0, 1.0]\n");
    let path = common::repo_path("scenarios/bad.toml");
    let err = Scenario::parse(&bad, &path).unwrap_err().to_string();
    assert!(
        err.contains(&path) && err.contains("iteration.band_hz"),
        "{err}"
    );
}

#[test]
fn iterate_writes_the_next_table_and_the_report() {
    let dir = std::env::temp_dir().join(format!("twin-iterate-{}", std::process::id()));
    let out = common::twin(&[
        "iterate",
        "scenarios/mixed6.toml",
        "--simulate",
        "1",
        "--plant",
        "scenarios/plants/mixed6_unknown.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["iterations"].as_array().unwrap().len(), 2);
    assert_eq!(report["iteration"]["learning_gain"], 1.0);
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    assert!(
        table.starts_with("time_s,leg1_prismatic_mm"),
        "{}",
        &table[..80]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
