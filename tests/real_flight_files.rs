//! Flight files as their programs write them (issue #15), from the corpus in
//! `tests/fixtures/flights/` (written by its `make_fixtures.py` from OpenRocket's own
//! export code, see its README): OpenRocket 13.05's full export with its `NaN` columns
//! and events, the separators and comment characters its export dialog offers, a BOM
//! and CRLF, Windows-1252, and a flight computer's IMU log with z along the rocket.

mod common;

use nalgebra::{Rotation3, Vector3};
use twin::flight::cueing::{self, Params};
use twin::flight::{Flight, Format, RocketAxis};
use twin::units::STANDARD_GRAVITY;

fn fixture(name: &str) -> String {
    common::repo_path(&format!("tests/fixtures/flights/{name}"))
}

fn load(name: &str, axis: &str) -> Result<Flight, String> {
    Flight::load(fixture(name), axis.parse::<RocketAxis>().unwrap()).map_err(|e| e.to_string())
}

/// How close two readings of the same flight written by one version with different
/// separators must be: the files carry the same digits.
const SAME_FLIGHT: f64 = 1e-9;
/// 13.05 and 15.03 write five significant digits (13.05 its rates in r/s), 23.09 three
/// decimals: at 150 m/s² that rounds the accelerations by up to 0.008 m/s², and the
/// zenith angle's 0.0005° turns 150 m/s² by 0.0013 m/s²; the same flight to this
/// (m/s², rad/s).
const ACROSS_VERSIONS: f64 = 1e-2;

fn max_difference(a: &Flight, b: &Flight) -> f64 {
    assert_eq!(a.time_s.len(), b.time_s.len());
    (0..a.time_s.len())
        .map(|k| {
            let f = (a.specific_force_m_s2[k] - b.specific_force_m_s2[k]).amax();
            let w = (a.rate_rad_s[k] - b.rate_rad_s[k]).amax();
            if f.is_nan() && w.is_nan() {
                0.0
            } else {
                f.max(w)
            }
        })
        .fold(0.0, f64::max)
}

/// OpenRocket 13.05's export of all 54 variables: NaN in CP location and stability
/// before the rod is cleared (columns a rehearsal does not read) and in the attitude and
/// rates once a recovery device is out. It reads; the events come in time order; the
/// gaps are found where OpenRocket leaves them.
#[test]
fn an_openrocket_13_05_full_flight_export_reads_with_its_nan_columns_and_events() {
    let f = load("openrocket_1305_full.csv", "x").unwrap();
    assert_eq!(f.format, Format::OpenRocket);
    let names: Vec<&str> = f.events.iter().map(|(n, _)| n.as_str()).collect();
    for event in [
        "LAUNCH",
        "LIFTOFF",
        "LAUNCHROD",
        "BURNOUT",
        "APOGEE",
        "RECOVERY_DEVICE_DEPLOYMENT",
        "GROUND_HIT",
    ] {
        assert!(names.contains(&event), "{names:?}");
    }
    let deployment = f
        .events
        .iter()
        .find(|(n, _)| n == "RECOVERY_DEVICE_DEPLOYMENT")
        .unwrap()
        .1;
    let roll = f.gaps.iter().find(|g| g.column == "Roll rate").unwrap();
    assert!(roll.rate && roll.from_s >= deployment, "{roll:?}");
    // Boost: the rates and the attitude are there.
    assert!(
        f.gaps.iter().all(|g| g.from_s >= deployment),
        "{:?}",
        f.gaps
    );
}

/// Playing the boost works; a window under the parachute is refused naming the column,
/// the span and the event, and how to choose another window.
#[test]
fn a_window_where_openrocket_wrote_nan_is_refused_naming_the_column_and_the_span() {
    let model = common::sp100d();
    let f = load("openrocket_1305_full.csv", "x").unwrap();
    let mut params = Params::preset("classical").unwrap();
    params.window_s = Some([0.5, 3.0]);
    cueing::cue(&model, &f, &params, 1e-3, 0.01, &Rotation3::identity()).unwrap();
    params.window_s = Some([10.0, 20.0]);
    let err = cueing::cue(&model, &f, &params, 1e-3, 0.01, &Rotation3::identity())
        .map(|_| ())
        .unwrap_err();
    assert!(
        err.contains("openrocket_1305_full.csv:")
            && err.contains("has no value (NaN) from 13.7")
            && err.contains("after RECOVERY_DEVICE_DEPLOYMENT at 13.734 s")
            && err.contains("inside the window played (10 s to 20 s)")
            && err.contains("cueing.window_s"),
        "{err}"
    );
}

/// Missing rates alone (a file whose attitude is known) may be played as zero when the
/// user chooses so (`cueing.missing_rates = "zero"`); by default they are refused.
#[test]
fn missing_rates_are_refused_unless_the_user_chooses_to_play_them_as_zero() {
    let mut text = String::from(
        "time (s),fx (m/s²),fy (m/s²),fz (m/s²),wx (°/s),wy (°/s),wz (°/s)\n0,9.81,0,0,0,0,0\n",
    );
    for k in 1..=40 {
        let rate = if k > 20 {
            "NaN".to_string()
        } else {
            "10".to_string()
        };
        text += &format!("{},12,0,0,{rate},0,0\n", k as f64 * 0.1);
    }
    let f = Flight::parse(&text, "log.csv", RocketAxis::default()).unwrap();
    let model = common::sp100d();
    let mut params = Params::preset("classical").unwrap();
    params.window_s = Some([1.0, 3.5]);
    let err = cueing::cue(&model, &f, &params, 1e-3, 0.01, &Rotation3::identity())
        .map(|_| ())
        .unwrap_err();
    assert!(
        err.starts_with("log.csv:23: column `wx` has no value (NaN) from 2.1 s to 4 s")
            && err.contains("cueing.missing_rates = \"zero\""),
        "{err}"
    );
    params.zero_missing_rates = true;
    let cue = cueing::cue(&model, &f, &params, 1e-3, 0.01, &Rotation3::identity()).unwrap();
    let trajectory =
        twin::pipeline::profile::integrate(&cue.profile, &model.geometry.home).unwrap();
    assert!(
        trajectory
            .samples
            .iter()
            .all(|s| s.velocity.iter().all(|x| x.is_finite()))
    );
}

/// The separators and comment characters OpenRocket's export dialog offers (`;` with
/// `%`, CRLF and a BOM; tab; space, with its ambiguous header split by `Name (unit)`)
/// read as the same flight, and as the 13.05 export of it.
#[test]
fn every_separator_and_comment_character_openrocket_offers_reads_the_same_flight() {
    let semicolon = load("openrocket_semicolon_percent.csv", "x").unwrap();
    let tab = load("openrocket_tab.csv", "x").unwrap();
    let space = load("openrocket_space.csv", "x").unwrap();
    // The files imitate 23.09 (`;`, space) and 15.03 (tab), which order simultaneous
    // events and round their times differently: the same events.
    let names = |f: &Flight| {
        let mut n: Vec<String> = f.events.iter().map(|e| e.0.clone()).collect();
        n.sort();
        n
    };
    assert_eq!(names(&semicolon), names(&tab));
    assert_eq!(names(&semicolon), names(&space));
    assert!(max_difference(&semicolon, &space) <= SAME_FLIGHT);
    let full = load("openrocket_1305_full.csv", "x").unwrap();
    for other in [&tab, &semicolon] {
        let d = max_difference(&full, other);
        assert!(d <= ACROSS_VERSIONS, "{d}");
    }
}

/// OpenRocket up to 15.03 wrote the platform's code page: on Windows `°` and `²` are
/// single Windows-1252 bytes. Such a file reads as its UTF-8 twin.
#[test]
fn a_windows_1252_export_reads_as_its_utf8_twin() {
    let utf8 = std::fs::read_to_string(fixture("openrocket_tab.csv")).unwrap();
    let (bytes, _, lossy) = encoding_rs::WINDOWS_1252.encode(&utf8);
    assert!(!lossy && std::str::from_utf8(&bytes).is_err());
    let path = std::env::temp_dir().join(format!("twin-1252-{}.csv", std::process::id()));
    std::fs::write(&path, &bytes).unwrap();
    let cp1252 = Flight::load(&path, RocketAxis::default()).unwrap();
    let tab = load("openrocket_tab.csv", "x").unwrap();
    assert!(max_difference(&cp1252, &tab) <= SAME_FLIGHT);
}

/// A flight computer's log with z along the rocket: read as twin's x it is refused,
/// saying where the pad's 1 g is and what to declare; declared, it reads as the same
/// log written with x along the rocket.
#[test]
fn a_flight_computer_log_declares_its_rocket_axis_and_its_pad_reading_proves_it() {
    let err = load("flight_computer_imu.csv", "x").unwrap_err();
    assert!(
        err.contains(
            "flight_computer_imu.csv:2: the pad reading (the first 51 rows, 0.50 s at rest) is 1.001 g on +z"
        ) && err.contains("declare the rocket's axis with --rocket-axis z"),
        "{err}"
    );
    let err = load("flight_computer_imu.csv", "-z").unwrap_err();
    assert!(err.contains("--rocket-axis z"), "{err}");
    let z = load("flight_computer_imu.csv", "z").unwrap();
    let x = load("flight_computer_imu_x.csv", "x").unwrap();
    assert!(max_difference(&z, &x) <= SAME_FLIGHT);
    let g = STANDARD_GRAVITY;
    assert!((z.specific_force_m_s2[0] - Vector3::new(g, 0.0, 0.0)).norm() < 0.05 * g);
}

/// A plain flight that does not begin at rest is refused: its axis cannot be checked.
#[test]
fn a_plain_flight_that_does_not_begin_on_the_pad_is_refused() {
    let text =
        "time (s),fx (g),fy (g),fz (g),wx (°/s),wy (°/s),wz (°/s)\n0,8,0,0,0,0,0\n1,8,0,0,0,0,0\n";
    let err = Flight::parse(text, "boost.csv", RocketAxis::default())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("boost.csv:2: the first row reads |f| = 8.000 g, not the 1 g of a rocket at rest on the pad"),
        "{err}"
    );
}

/// The CLI end to end on the 13.05 full export and on the flight-computer log.
#[test]
fn twin_rehearse_plays_the_real_format_files() {
    for (file, axis) in [
        ("openrocket_1305_full.csv", "x"),
        ("flight_computer_imu.csv", "z"),
    ] {
        let dir = std::env::temp_dir().join(format!("twin-real-{file}-{}", std::process::id()));
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
            .args([
                "rehearse",
                &fixture(file),
                "--rocket-axis",
                axis,
                "--out",
                dir.to_str().unwrap(),
            ])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(dir.join("report.json").exists());
    }
}
