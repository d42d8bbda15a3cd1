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
    assert_eq!(report["iteration"]["learning_gain"], 0.5);
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    assert!(
        table.starts_with("time_s,leg1_prismatic_mm"),
        "{}",
        &table[..80]
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Within this factor of what the model predicted, the error of the next run on a rig
/// the model did not write (measured on the MuJoCo rig: 1.02–1.23 of the prediction;
/// the noise is drawn anew for the second run, as a rig's is).
const PREDICTION_HOLDS: f64 = 1.35;

fn report(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

/// `twin iterate scenarios/mixed6.toml --record RECORD --out DIR`, with `extra` options.
fn iterate_record(record: &str, extra: &[&str], dir: &std::path::Path) -> serde_json::Value {
    let mut args = vec![
        "iterate",
        "scenarios/mixed6.toml",
        "--record",
        record,
        "--out",
        dir.to_str().unwrap(),
    ];
    args.extend(extra);
    let out = common::twin(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    report(dir)
}

/// Each number of two CSV files alike to the digits `twin export` prints.
fn assert_same_numbers(a: &std::path::Path, b: &str) {
    let (a, b) = (
        std::fs::read_to_string(a).unwrap(),
        std::fs::read_to_string(common::repo_path(b)).unwrap(),
    );
    assert_eq!(a.lines().count(), b.lines().count(), "{b}");
    for (k, (x, y)) in a.lines().zip(b.lines()).enumerate().skip(1) {
        for (u, v) in x.split(',').zip(y.split(',')) {
            let (u, v): (f64, f64) = (u.parse().unwrap(), v.parse().unwrap());
            assert!(
                (u - v).abs() <= 2e-6,
                "{b}: line {}: {u} against {v}",
                k + 1
            );
        }
    }
}

/// The loop on the independent MuJoCo rig (tests/reference/mujoco: servos × 0.8, the
/// card at 10.09 ms, the sensor 3 mm off and turned 2°, its own biases and scales):
/// its record of the scenario's table in, the next table out; MuJoCo's record of that
/// table (`make_foreign.py --setpoints iterated_table.csv`) has less error on every axis,
/// as much less as the model predicted.
#[test]
fn on_the_independent_rig_the_next_table_lowers_the_error_as_predicted() {
    let base = std::env::temp_dir().join(format!("twin-iterate-mujoco-{}", std::process::id()));
    let first = base.join("first");
    let r1 = iterate_record(
        "tests/reference/mujoco/foreign_mixed6_1khz.csv",
        &[],
        &first,
    );
    // The committed table and drive are what the twin writes today (MuJoCo's record of
    // the table is only worth what the table is).
    assert_same_numbers(
        &first.join("table.csv"),
        "tests/reference/mujoco/iterated_table.csv",
    );
    assert_same_numbers(
        &first.join("drive.csv"),
        "tests/reference/mujoco/iterated_drive.csv",
    );
    let second = base.join("second");
    let r2 = iterate_record(
        "tests/reference/mujoco/foreign_mixed6_1khz_iterated.csv",
        &["--drive", "tests/reference/mujoco/iterated_drive.csv"],
        &second,
    );
    for axis in ["ax", "ay", "az", "wx", "wy", "wz"] {
        let before = r1["error_rms"][axis].as_f64().unwrap();
        let predicted = r1["predicted_error_rms"][axis].as_f64().unwrap();
        let after = r2["error_rms"][axis].as_f64().unwrap();
        assert!(
            after < before && after <= PREDICTION_HOLDS * predicted,
            "{axis}: {before} before, {after} after, {predicted} predicted"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn a_drive_file_that_is_not_the_scenarios_is_refused_naming_the_line() {
    let dir = std::env::temp_dir().join(format!("twin-iterate-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(common::repo_path(
        "tests/reference/mujoco/iterated_drive.csv",
    ))
    .unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[5] = "0.004000,0.1,0.2,460.4,0,0,zero";
    let bad = dir.join("drive.csv");
    std::fs::write(&bad, lines.join("\n")).unwrap();
    let out_dir = dir.join("out");
    let out = common::twin(&[
        "iterate",
        "scenarios/mixed6.toml",
        "--record",
        "tests/reference/mujoco/foreign_mixed6_1khz.csv",
        "--drive",
        bad.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        err.contains("drive.csv: line 6: `yaw_deg` = \"zero\""),
        "{err}"
    );
    assert!(!out_dir.exists());
    // Offline and from a record at once: refused by the command line.
    let out = common::twin(&[
        "iterate",
        "scenarios/mixed6.toml",
        "--record",
        "tests/reference/mujoco/foreign_mixed6_1khz.csv",
        "--simulate",
        "1",
        "--plant",
        "scenarios/plants/mixed6_unknown.toml",
        "--out",
        out_dir.to_str().unwrap(),
    ]);
    assert!(!out.status.success());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A rehearsal's cue iterated at the sensor (issue #29): the sample flight cued onto
/// the rig as `twin rehearse` cues it, on the same unknown plant. The cue drives leg 3
/// to its −125 mm limit near 3.4 s, where the learned change is cut; the rig's motion
/// still falls below the sensor's own on every axis within WITHIN_ITERATIONS and stays.
#[test]
fn a_rehearsals_cue_is_played_at_the_sensor_within_three_iterations() {
    let model = common::sp100d();
    let base_path = common::repo_path("scenarios/rehearse.toml");
    let flight = twin::flight::Flight::load(
        common::repo_path("assets/flights/sample_openrocket.csv"),
        Default::default(),
    )
    .unwrap();
    let cued = |s: Scenario| {
        twin::rehearse::cued_scenario(&model, &flight, &s)
            .unwrap()
            .0
    };
    let scenario = cued(Scenario::load(&base_path).unwrap());
    let plant = cued(
        Scenario::load_with(
            &base_path,
            &[PathBuf::from(common::repo_path(
                "scenarios/plants/mixed6_unknown.toml",
            ))],
        )
        .unwrap(),
    );
    let s = iterate::simulate(&model, &scenario, &plant, WITHIN_ITERATIONS).unwrap();
    assert!(!s.rows[0].below_the_sensor(), "{:?}", s.rows[0]);
    let at = s
        .below_the_sensor_at
        .expect("the cue's motion never fell below the sensor");
    assert!(at <= WITHIN_ITERATIONS, "{:?}", s.rows);
    for r in &s.rows[at..] {
        assert!(r.below_the_sensor(), "{r:?}");
    }
}

/// A MuJoCo record's error split as only a simulation can: the rig's motion's share
/// (its ideal reading, `make_foreign.py --ideal`: the sensor's pole alone at its place
/// and turn, against the expectation) and the sensor's own (the record against the
/// ideal), RMS per axis over the command's time without its first and last ENDS_S, the
/// DAQ's start taken from the rig's truth; the expectation `scenario`'s (its sensor's
/// mount).
fn mujoco_split(scenario: &Scenario, record: &str, ideal: &str) -> ([f64; 6], [f64; 6]) {
    let read = |file: &str| -> Vec<[f64; 7]> {
        std::fs::read_to_string(common::repo_path(file))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| {
                let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
                std::array::from_fn(|c| v[c])
            })
            .collect()
    };
    let (rec, ideal) = (read(record), read(ideal));
    let start = mujoco_truth("command_start_in_record_s");
    let home = common::sp100d().geometry.home;
    let expected = twin::study::expected_record(scenario, &home).unwrap();
    let spec = scenario.sensor.as_ref().unwrap();
    let per_unit = |c: usize| {
        if c < 3 {
            spec.accel.sensitivity_v
        } else {
            spec.gyro.sensitivity_v
        }
    };
    let end = scenario.profile.duration_s;
    let dt = expected[1].0 - expected[0].0;
    let (mut motion, mut own, mut n) = ([0.0; 6], [0.0; 6], 0.0);
    for (r, i) in rec.iter().zip(&ideal) {
        let t = r[0] - start;
        if t < iterate::ENDS_S || t > end - iterate::ENDS_S {
            continue;
        }
        let k = ((t / dt).floor() as usize).min(expected.len() - 2);
        let f = t / dt - k as f64;
        for c in 0..6 {
            let want = expected[k].2[c] * (1.0 - f) + expected[k + 1].2[c] * f;
            motion[c] += ((i[c + 1] - want) / per_unit(c)).powi(2);
            own[c] += ((r[c + 1] - i[c + 1]) / per_unit(c)).powi(2);
        }
        n += 1.0;
    }
    (motion.map(|m| (m / n).sqrt()), own.map(|o| (o / n).sqrt()))
}

/// A secret of the MuJoCo rig (foreign_mixed6_truth.json), in its display units.
fn mujoco_truth(key: &str) -> f64 {
    let truth: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo_path(
            "tests/reference/mujoco/foreign_mixed6_truth.json",
        ))
        .unwrap(),
    )
    .unwrap();
    truth["parameters"][key].as_f64().unwrap()
}

fn mixed6() -> Scenario {
    Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap()
}

/// On the MuJoCo rig: before, its motion's share is above its sensor's own on every
/// axis but az (whose own holds a 12 mg bias); after one iteration of the twin's table
/// it is below on every axis (measured 2026-12-22: ax 0.096 → 0.041 against 0.070 m/s²,
/// wz 0.022 → 0.0102 against 0.0104 rad/s; two more iterations by
/// `iterate_mujoco.sh` keep it below).
#[test]
fn on_the_independent_rig_one_iteration_brings_the_motion_below_the_sensor() {
    let (motion0, own0) = mujoco_split(
        &mixed6(),
        "tests/reference/mujoco/foreign_mixed6_1khz.csv",
        "tests/reference/mujoco/foreign_mixed6_1khz_ideal.csv",
    );
    let (motion1, own1) = mujoco_split(
        &mixed6(),
        "tests/reference/mujoco/foreign_mixed6_1khz_iterated.csv",
        "tests/reference/mujoco/foreign_mixed6_1khz_iterated_ideal.csv",
    );
    println!("before: motion {motion0:?}, own {own0:?}\nafter: motion {motion1:?}, own {own1:?}");
    for c in [0, 1, 3, 4, 5] {
        assert!(motion0[c] > own0[c], "axis {c}: {motion0:?} {own0:?}");
    }
    for c in 0..6 {
        assert!(motion1[c] < own1[c], "axis {c}: {motion1:?} {own1:?}");
    }
}

/// How much each encoder's error (about its mean, `report.json`'s `joints`) must fall in
/// one iteration learned from the encoder log, at the default learning gain 0.5, which
/// halves what is in Q's band (measured 2026-12-22: 1.79–1.90× on every joint).
const ENCODER_FALL: f64 = 1.7;

/// How far the encoders' error after may pass the model's prediction of it (measured
/// 2026-12-22: 1.02–1.04×).
const ENCODER_PREDICTION_HOLDS: f64 = 1.1;

/// With the card's encoder log (`--map foreign_encoders_map.toml`: make_foreign.py
/// --encoders, the MuJoCo rig's actuated joints in whole counts of 0.5 µm and 0.001°),
/// `twin iterate` learns the plate's motion from the joints it logs, against the
/// set-point trajectory the scenario wants: the committed table is what the twin writes
/// today, and MuJoCo's run of it brings every joint closer to the command by
/// ENCODER_FALL, as the model predicted, and the motion at the sensor's true
/// place and turn below the sensor's own on every axis, and below what the sensor's
/// channels alone reach on every axis (the sensor learned from bends the plate's motion
/// to what the sensor, mounted where the model does not know, reads).
#[test]
fn with_the_encoder_log_the_joints_follow_the_command_and_the_sensor_sees_it() {
    let base = std::env::temp_dir().join(format!("twin-iterate-encoders-{}", std::process::id()));
    let map = ["--map", "tests/reference/mujoco/foreign_encoders_map.toml"];
    let first = base.join("first");
    let r1 = iterate_record(
        "tests/reference/mujoco/foreign_mixed6_1khz_encoders.csv",
        &map,
        &first,
    );
    assert_same_numbers(
        &first.join("table.csv"),
        "tests/reference/mujoco/encoders_iterated_table.csv",
    );
    let second = base.join("second");
    let drive = [
        "--drive",
        "tests/reference/mujoco/encoders_iterated_drive.csv",
    ];
    let r2 = iterate_record(
        "tests/reference/mujoco/foreign_mixed6_1khz_encoders_iterated.csv",
        &[&map[..], &drive[..]].concat(),
        &second,
    );
    let rows: Vec<_> = twin::record::JOINTS
        .iter()
        .map(|&joint| {
            let at = |r: &serde_json::Value, key: &str| r["joints"][joint][key].as_f64().unwrap();
            let row = (
                joint,
                at(&r1, "error_rms"),
                at(&r2, "error_rms"),
                at(&r1, "predicted_error_rms"),
            );
            println!(
                "{joint}: {:.4} → {:.4} (predicted {:.4})",
                row.1, row.2, row.3
            );
            row
        })
        .collect();
    for (joint, before, after, predicted) in rows {
        assert!(
            after * ENCODER_FALL <= before && after <= ENCODER_PREDICTION_HOLDS * predicted,
            "{joint}: {before} before, {after} after, {predicted} predicted"
        );
    }
    let mut true_mount = mixed6();
    let sensor = true_mount.sensor.as_mut().unwrap();
    sensor.plate_from_sensor = nalgebra::Isometry3::new(
        nalgebra::Vector3::from_fn(|i, _| {
            mujoco_truth(&format!("sensor_position_{}_mm", ["x", "y", "z"][i])) * 1e-3
        }),
        nalgebra::Vector3::z() * mujoco_truth("sensor_rotation_z_deg").to_radians(),
    );
    let (motion, own) = mujoco_split(
        &true_mount,
        "tests/reference/mujoco/foreign_mixed6_1khz_encoders_iterated.csv",
        "tests/reference/mujoco/foreign_mixed6_1khz_encoders_iterated_ideal.csv",
    );
    let (sensor_only, _) = mujoco_split(
        &true_mount,
        "tests/reference/mujoco/foreign_mixed6_1khz_iterated.csv",
        "tests/reference/mujoco/foreign_mixed6_1khz_iterated_ideal.csv",
    );
    println!("encoders: motion {motion:?}, own {own:?}\nsensor alone: motion {sensor_only:?}");
    for c in 0..6 {
        assert!(
            motion[c] < own[c] && motion[c] < sensor_only[c],
            "axis {c}: {motion:?} {own:?} {sensor_only:?}"
        );
    }
    let _ = std::fs::remove_dir_all(&base);
}
