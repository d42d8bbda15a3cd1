//! RocketPy's files as RocketPy writes them (issue #27), from the corpus in
//! `tests/fixtures/flights/rocketpy/`: RocketPy 1.13.0 and 1.10.0 themselves, flying
//! their documented Calisto rocket (M1670, canted fins, two parachutes, an accelerometer
//! and a gyroscope on it), written by `make_rocketpy.py` and `make_short.py` there (its
//! README gives the versions and the facts). Each file rehearses, or its refusal names
//! the line and what to export instead. The reference a reading is held to is another
//! file RocketPy wrote of the same flight, never the reader itself.

mod common;

use nalgebra::Vector3;
use twin::flight::{Flight, Format, RocketAxis};
use twin::units::STANDARD_GRAVITY;

fn fixture(name: &str) -> String {
    common::repo_path(&format!("tests/fixtures/flights/rocketpy/{name}"))
}

fn load(name: &str) -> Result<Flight, String> {
    Flight::load(fixture(name), RocketAxis::default()).map_err(|e| e.to_string())
}

/// RocketPy's exports print six decimals: the accelerations to 5e-7 m/s², and each of
/// the quaternion's four components to 5e-7, which turn the boost's 110 m/s² by up to
/// 110 × 4 × 5e-7 = 2.2e-4 m/s²; two exports of one flight agree to that bound (m/s²,
/// rad/s).
const SIX_DECIMALS: f64 = 2.5e-4;

/// How far RocketPy's accelerometer's gravity strays from the pad's along the first
/// 5 s of the flight (its own gravity model, m/s²).
const GRAVITY_MODEL: f64 = 0.02;

/// The pad's specific force, 1 g, within this (m/s²): twin adds the standard g to
/// RocketPy's kinematic acceleration (zero on the rail).
const PAD_G: f64 = 1e-6;
/// The rail's 85° (RocketPy's `inclination`): on the pad the 1 g leans 5° off the
/// rocket's axis, within this (°).
const RAIL_TILT_DEG: f64 = 1e-3;

/// On the rail at rest, every RocketPy flight export reads 1 g, 5° off twin's x (the
/// rocket's axis toward the nose): RocketPy's 85° rail, whatever the body's turn about
/// its axis (45° from the rail buttons).
fn assert_on_the_pad(f: &Flight) {
    let pad = f.specific_force_m_s2[0];
    let tilt = pad.angle(&Vector3::x()).to_degrees();
    assert!(
        (pad.norm() - STANDARD_GRAVITY).abs() < PAD_G && (tilt - 5.0).abs() < RAIL_TILT_DEG,
        "{}: pad reads {pad:?}, {tilt}° off the rocket's axis",
        f.source
    );
}

#[test]
fn rocketpy_1_13_export_of_the_imu_variables_reads() {
    let f = load("rocketpy_1130_imu_dt001.csv").unwrap();
    assert_eq!(f.format, Format::RocketPy);
    assert_on_the_pad(&f);
    assert_eq!(f.repeated_times.rows_merged, 0);
    // The boost: about 100 m/s² of thrust along the rocket at 1 s (RocketPy's own
    // body-frame acceleration there is 100.27 m/s², gravity adds 9.76 cos 5°).
    let (force, _) = f.at(1.0);
    assert!((force.x - 110.0).abs() < 1.0, "{force:?}");
}

#[test]
fn rocketpy_1_10_header_with_comma_space_between_names_reads_the_same_flight() {
    // 1.10 writes `# Time (s), Ax (m/s²), …`; 1.13 `# Time (s),Ax (m/s²),…`.
    let new = load("rocketpy_1130_imu_dt001.csv").unwrap();
    let old = load("rocketpy_1100_imu_dt001.csv").unwrap();
    assert_on_the_pad(&old);
    // The two versions fly the same model (they agree to about 1e-4 relative).
    let (a, _) = new.at(1.0);
    let (b, _) = old.at(1.0);
    assert!((a - b).norm() < 0.05, "{a:?} against {b:?}");
}

/// RocketPy at the solver's own steps with `time_overshoot=False` repeats time stamps:
/// steps as short as 7e-15 s printed with six decimals. The rows under one stamp are
/// merged, the last kept, and counted; the counts are those of the files (234 rows
/// under 17 stamps from 1.13, 280 under 19 from 1.10, counted independently by the
/// corpus script's analysis).
#[test]
fn repeated_time_stamps_of_the_solver_steps_are_merged_and_counted() {
    for (name, rows, stamps) in [
        ("rocketpy_1130_imu_solver_repeats.csv", 234, 17),
        ("rocketpy_1100_imu_solver_repeats.csv", 280, 19),
    ] {
        let f = load(name).unwrap();
        assert_eq!(f.repeated_times.rows_merged, rows, "{name}");
        assert_eq!(f.repeated_times.stamps, stamps, "{name}");
        assert!(f.time_s.windows(2).all(|w| w[1] > w[0]), "{name}");
        assert_on_the_pad(&f);
    }
    // The last row under a stamp is kept: at 0.323810 s 1.13 writes 26 rows whose Az
    // spreads over 2.3e-5 m/s²; the reading there is the last row's.
    let text = std::fs::read_to_string(fixture("rocketpy_1130_imu_solver_repeats.csv")).unwrap();
    let last: Vec<f64> = text
        .lines()
        .rfind(|l| l.starts_with("0.323810,"))
        .unwrap()
        .split(',')
        .map(|c| c.parse().unwrap())
        .collect();
    let f = load("rocketpy_1130_imu_solver_repeats.csv").unwrap();
    let k = f.time_s.iter().position(|&t| t == 0.32381).unwrap();
    let (a, e) = (
        Vector3::new(last[1], last[2], last[3] + STANDARD_GRAVITY),
        nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            last[4], last[5], last[6], last[7],
        )),
    );
    let body = e.inverse() * a;
    assert!((f.specific_force_m_s2[k] - Vector3::new(body.z, body.x, body.y)).norm() < 1e-12);
}

/// The body-frame export (`Ax Body Frame` …, RocketPy's kinematic acceleration in body
/// axes, no gravity) with the attitude beside it reads as the same specific force as
/// the inertial export of the same flight: two files RocketPy wrote, two ways.
#[test]
fn the_body_frame_export_with_the_attitude_reads_as_the_inertial_one() {
    let body = load("rocketpy_1130_body_imu_dt001.csv").unwrap();
    let inertial = load("rocketpy_1130_imu_solver_repeats.csv").unwrap();
    assert_on_the_pad(&body);
    let mut worst = 0.0f64;
    for (k, &t) in body.time_s.iter().enumerate() {
        let (f, w) = inertial.at(t);
        // The solver-step file is the same flight, read between its steps.
        if inertial.time_s.iter().any(|&s| (s - t).abs() < 1e-9) {
            worst = worst
                .max((body.specific_force_m_s2[k] - f).amax())
                .max((body.rate_rad_s[k] - w).amax());
        }
    }
    assert!(worst < SIX_DECIMALS, "largest difference {worst}");
}

#[test]
fn the_body_frame_export_without_the_attitude_is_refused_saying_what_to_add() {
    let e = load("rocketpy_1130_body_noattitude_dt001.csv").unwrap_err();
    assert!(
        e.contains("rocketpy_1130_body_noattitude_dt001.csv:1:"),
        "{e}"
    );
    assert!(e.contains("needs the attitude to add gravity"), "{e}");
    assert!(e.contains("\"e0\", \"e1\", \"e2\", \"e3\""), "{e}");
}

#[test]
fn the_default_export_is_refused_naming_the_1_13_exporter_and_its_variable_names() {
    // Its header (`X, Y, Z, E0…E3, W1…W3`) has no accelerations.
    let e = load("rocketpy_1130_nosensors_default.csv").unwrap_err();
    assert!(e.contains("without the accelerations"), "{e}");
    assert!(
        e.contains("rocketpy.simulation.FlightDataExporter(flight).export_data(path, \"ax\", \"ay\", \"az\", \"e0\", \"e1\", \"e2\", \"e3\", \"w1\", \"w2\", \"w3\")"),
        "{e}"
    );
}

/// RocketPy 1.13.0's sensor files, renamed to a plain CSV as a user would: its
/// accelerometer with gravity adds gravity instead of subtracting it, so its pad reads
/// −1 g along the rocket (z). Declared `z`, the pad check says to declare `-z`;
/// declared `-z`, the boost is seen to push along +z, against it: refused, not played
/// mirrored.
#[test]
fn rocketpy_1_13_accelerometer_with_its_gravity_sign_is_refused_not_played_mirrored() {
    let read = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(fixture(name))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
            .collect()
    };
    let (accel, gyro) = (
        read("rocketpy_1130_accel.csv"),
        read("rocketpy_1130_gyro.csv"),
    );
    assert_eq!(accel.len(), gyro.len());
    let mut plain =
        String::from("time (s),fx (m/s²),fy (m/s²),fz (m/s²),wx (rad/s),wy (rad/s),wz (rad/s)\n");
    for (a, w) in accel.iter().zip(&gyro) {
        assert_eq!(a[0], w[0]);
        plain += &format!(
            "{},{},{},{},{},{},{}\n",
            a[0], a[1], a[2], a[3], w[1], w[2], w[3]
        );
    }
    let parse = |axis: &str| {
        Flight::parse(&plain, "accel_gyro.csv", axis.parse().unwrap())
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let e = parse("z").unwrap_err();
    assert!(
        e.contains("declare the rocket's axis with --rocket-axis -z"),
        "{e}"
    );
    let e = parse("-z").unwrap_err();
    assert!(
        e.contains("pushes against the axis declared along the rocket (-z)"),
        "{e}"
    );
    assert!(e.contains("mean") && e.contains("along +z"), "{e}");
    assert!(e.starts_with("accel_gyro.csv:"), "{e}");
}

#[test]
fn values_no_rocket_can_have_are_refused_naming_the_line() {
    let header = "time (s),fx (g),fy (g),fz (g),wx (°/s),wy (°/s),wz (°/s)\n";
    let pad: String = (0..10)
        .map(|k| format!("{},1.0,0,0,0,0,0\n", k as f64 * 0.01))
        .collect();
    for (bad, expected) in [
        ("0.1,1500,0,0,0,0,0\n", "1500 g is beyond 1000 g"),
        ("0.1,1,0,0,200000,0,0\n", "200000 °/s is beyond 100 000 °/s"),
        ("0.1,inf,0,0,0,0,0\n", "is not finite"),
    ] {
        let text = format!("{header}{pad}{bad}");
        let e = Flight::parse(&text, "bad.csv", RocketAxis::default())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("bad.csv:12:"), "{e}");
        assert!(e.contains(expected), "{e}");
    }
}

/// OpenRocket writes its time with five significant digits: after the main parachute
/// opens its steps shrink to about 5 ms and two rows can share a stamp (the PSAS
/// Launch 10 export repeats 182.51 s at its lines 955–956). Such a row is merged; only a
/// time that goes back is refused.
#[test]
fn openrocket_rows_that_share_a_time_are_merged_and_a_time_going_back_is_refused() {
    let text = std::fs::read_to_string(common::repo_path(
        "tests/fixtures/flights/openrocket_1305_full.csv",
    ))
    .unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let data = |l: &str| !l.starts_with('#') && !l.trim().is_empty();
    let k = (1..lines.len())
        .rev()
        .find(|&k| data(lines[k]) && data(lines[k - 1]))
        .expect("two data rows in a row");
    let repeated = [&lines[..=k], &lines[k..]].concat().join("\n");
    let f = Flight::parse(&repeated, "or.csv", RocketAxis::default()).unwrap();
    assert_eq!(f.repeated_times.rows_merged, 1);
    assert_eq!(f.repeated_times.first_line, Some(k + 1));
    let mut back: Vec<&str> = lines.clone();
    back.swap(k, k - 1);
    let e = Flight::parse(&back.join("\n"), "or.csv", RocketAxis::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("expected times that do not go back"), "{e}");
}

#[test]
fn twin_rehearse_says_on_standard_error_how_many_rows_it_merged() {
    let dir = std::env::temp_dir().join(format!("twin-rocketpy-{}", std::process::id()));
    let out = common::twin(&[
        "rehearse",
        &fixture("rocketpy_1130_imu_solver_repeats.csv"),
        "--out",
        dir.join("r").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        stderr.contains("234 rows repeated the time stamp of the row after them (17 stamps, the first at line 177); the last row under each stamp is kept"),
        "{stderr}"
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("r/report.json")).unwrap()).unwrap();
    assert_eq!(report["flight"]["repeated_times"]["rows_merged"], 234);
    std::fs::remove_dir_all(&dir).ok();
}

/// RocketPy's sensors' own files, CSV or JSON, read as one flight (`twin rehearse
/// ACCEL --gyro GYRO --rocket-axis z`). RocketPy 1.13.0's accelerometer adds gravity
/// instead of subtracting it, so its files are refused at the pad (declared z) or at the
/// boost (declared -z), the same way from CSV and from JSON.
#[test]
fn rocketpy_sensor_files_read_as_a_flight_and_1_13_0s_gravity_sign_is_refused() {
    for (accel, gyro) in [
        ("rocketpy_1130_accel.csv", "rocketpy_1130_gyro.csv"),
        ("rocketpy_1130_accel.json", "rocketpy_1130_gyro.json"),
    ] {
        let load = |axis: &str| {
            Flight::load_sensors(fixture(accel), fixture(gyro), axis.parse().unwrap())
                .map(|_| ())
                .unwrap_err()
                .to_string()
        };
        let e = load("z");
        assert!(e.contains("--rocket-axis -z"), "{accel}: {e}");
        let e = load("-z");
        assert!(e.contains("along +z"), "{accel}: {e}");
        assert!(
            e.contains("pushes against the axis declared"),
            "{accel}: {e}"
        );
    }
}

/// What a correct accelerometer on the same flight reads, f = a_B + q⁻¹ g ẑ from
/// RocketPy's body-frame export, written as RocketPy's sensor CSV, with RocketPy's own
/// gyroscope file beside it: read as a flight it is the body-frame export's flight (the
/// rates from two files RocketPy wrote agree through the gyroscope's resampling and
/// the axes' mapping). And RocketPy 1.13.0's accelerometer differs from it by twice the
/// local gravity (9.7957 m/s² at 1400 m) in every sample.
#[test]
fn a_sensor_pair_reads_as_the_flight_rocketpy_exported() {
    let rows = |name: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(fixture(name))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with(['#', 't']))
            .map(|l| l.split(',').map(|c| c.trim().parse().unwrap()).collect())
            .collect()
    };
    let body = rows("rocketpy_1130_body_imu_dt001.csv");
    let buggy = rows("rocketpy_1130_accel.csv");
    let mut accel = String::from("t,ax,ay,az\n");
    let mut worst_bug = 0.0f64;
    for (r, b) in body.iter().zip(&buggy) {
        assert!((r[0] - b[0]).abs() < 1e-9, "{} against {}", r[0], b[0]);
        let q = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            r[4], r[5], r[6], r[7],
        ));
        let up = q.inverse() * Vector3::new(0.0, 0.0, 1.0);
        let f = Vector3::new(r[1], r[2], r[3]) + up * STANDARD_GRAVITY;
        accel += &format!("{},{},{},{}\n", r[0], f.x, f.y, f.z);
        // RocketPy 1.13.0: a_B − q⁻¹ g_local ẑ.
        let local = 9.79565;
        let wrong = Vector3::new(b[1], b[2], b[3]);
        let expected_wrong = Vector3::new(r[1], r[2], r[3]) - up * local;
        worst_bug = worst_bug.max((wrong - expected_wrong).amax());
    }
    // Measured 0.0095 m/s² at most (0.01 % of the boost): RocketPy's sensor takes its
    // gravity from its own model along the flight, not the pad's constant used here.
    assert!(
        worst_bug < GRAVITY_MODEL,
        "RocketPy 1.13.0's accelerometer off a_B − g by {worst_bug}"
    );
    let path = std::env::temp_dir().join(format!("twin-accel-{}.csv", std::process::id()));
    std::fs::write(&path, accel).unwrap();
    let pair = Flight::load_sensors(
        &path,
        fixture("rocketpy_1130_gyro.csv"),
        "z".parse().unwrap(),
    );
    std::fs::remove_file(&path).ok();
    let pair = pair.unwrap();
    assert_eq!(pair.format, Format::Sensors);
    let export = load("rocketpy_1130_body_imu_dt001.csv").unwrap();
    assert_on_the_pad(&pair);
    let mut worst = 0.0f64;
    for k in 0..pair.time_s.len() {
        let (f, w) = export.at(pair.time_s[k]);
        worst = worst
            .max((pair.specific_force_m_s2[k] - f).amax())
            .max((pair.rate_rad_s[k] - w).amax());
    }
    assert!(worst < SIX_DECIMALS, "largest difference {worst}");
}
