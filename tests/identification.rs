//! What a hardware record teaches the twin (issue #13, steps 3–6): records synthesised
//! by the twin of a rig whose parameters the fit is not told (the sensor moved 3 mm and
//! turned 2° about z, scale factors 1 % off, other biases, the card at 10.09 ms, the
//! servos 20 % softer, the DAQ at 500 Hz started 0.3 s early; `truth.json` beside
//! them), written by `tests/fixtures/records/make_records.py` (npTDMS and NI's LVM
//! layout), fitted from the scenario's assumptions.
//!
//! The bounds the fit's σ are held to: the Cramér–Rao bound the issue worked out for a
//! mixed six-axis record at the AR10's noise (a reference outside this code), and the
//! twin's own bound at the rig's true parameters with the preset's stated noise.

mod common;

use std::path::Path;

use twin::identify::compare;
use twin::identify::{self, COUNT, Identification, PARAMETERS, Problem};
use twin::model::RigModel;
use twin::record::{self, CaptureToml};
use twin::scenario::Scenario;

fn fixture(name: &str) -> String {
    common::repo_path(&format!("tests/fixtures/records/{name}"))
}

/// The rig's true parameters (display units, [`PARAMETERS`] order).
fn truth(file: &str) -> [f64; COUNT] {
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture(file)).unwrap()).unwrap();
    std::array::from_fn(|i| t["parameters"][PARAMETERS[i].key].as_f64().unwrap())
}

/// Aligns and identifies `record` as a run of `scenario`.
fn identified(record_file: &str, scenario: &str) -> (Identification, Scenario) {
    let model = common::sp100d();
    let s = Scenario::load(common::repo_path(scenario)).unwrap();
    let channels = record::load(Path::new(&fixture(record_file)), &CaptureToml::default()).unwrap();
    let c = compare::compare(&model, &s, &channels, 10.0).unwrap();
    let data = compare::record_data(&channels, &s).unwrap();
    let problem = Problem::new(&model, &s, s.profile.duration_s * 1.02 + 0.1).unwrap();
    (
        identify::identify(&problem, &data, &c.search.best()).unwrap(),
        s,
    )
}

/// A fitted value is the truth within this many σ.
const WITHIN_SIGMAS: f64 = 3.0;
/// The fit's σ is within this factor of the bound.
const OF_THE_BOUND: f64 = 1.5;
/// The residual after the fit is the sensor's noise within this factor.
const NOISE_FLOOR: f64 = 1.1;
/// How far a residual's lag-one correlation may lie from the sensor's pole: 3 × its
/// spread over N samples, (1 − ρ²)/√N ≈ 0.024 at N = 945.
const RHO_SPREAD: f64 = 0.07;

/// The σ a record can be held to: the fit's with the model's error (`sigma_total`), and
/// on a bias the bias walk's stationary spread, whose start the rig's record carries as
/// part of its bias (the preset's `bias_instability`: 0.2 mg, 0.01 °/s).
fn sigma_with_walk(ident: &Identification, i: usize) -> f64 {
    let walk = match i {
        identify::ACCEL_BIAS..identify::GYRO_BIAS => 0.2,
        identify::GYRO_BIAS..identify::ACCEL_SCALE => 0.01,
        _ => 0.0,
    };
    ident.estimates[i].sigma_total.hypot(walk)
}

fn position_share(direction: &identify::Unidentified) -> (f64, [f64; 3]) {
    let mut p = [0.0; 3];
    for (key, w) in &direction.along {
        for (k, axis) in ["x", "y", "z"].iter().enumerate() {
            if *key == format!("sensor_position_{axis}_mm") {
                p[k] = *w;
            }
        }
    }
    (p.iter().map(|x| x * x).sum(), p)
}

#[test]
fn a_mixed_six_axis_record_determines_what_it_can_and_says_what_it_cannot() {
    let truth = truth("truth.json");
    let (ident, _) = identified("mixed6_500hz.csv", "scenarios/mixed6.toml");
    for (i, e) in ident.estimates.iter().enumerate() {
        if e.identifiable {
            let off = (e.fitted - truth[i]).abs();
            assert!(
                off <= WITHIN_SIGMAS * sigma_with_walk(&ident, i),
                "{}: fitted {} truth {} σ {}",
                e.key,
                e.fitted,
                truth[i],
                e.sigma
            );
        } else {
            assert_eq!(e.fitted, e.assumed, "{}: not identifiable, kept", e.key);
        }
    }
    // The σ against the issue's Cramér–Rao bound of a mixed6 record (21 parameters).
    // Its card interval, "about 0.0007 ms", the twin puts at 0.0010 ms: its own bound
    // with the physics' derivative taken over ±0.025 ms (±5 tolerances; over ±0.005 ms
    // the physics' round-off between runs inflates the derivative and gave 0.00075, as
    // the issue's figure may; over ±0.01 and ±0.05 ms, 0.00096 and 0.00100). The twin's
    // own bound is asserted below; the disagreement is reported in the README.
    // The record's start, "about 0.07 ms" in the issue, the twin puts at 0.12 ms since
    // its sensor starts from rest, as it sat through the settle: the first sample no
    // longer jumps to the moving plate's reading, and the record's start is only as
    // sharp as the AR10's 50 Hz pole lets it be (it was 0.08 ms when it jumped). That
    // too is asserted against the twin's own bound below.
    for (key, bound) in [
        ("gyro_bias_x_deg_s", 0.03),
        ("gyro_bias_y_deg_s", 0.03),
        ("gyro_bias_z_deg_s", 0.03),
    ] {
        let e = ident.estimates.iter().find(|e| e.key == key).unwrap();
        let ratio = e.sigma / bound;
        assert!(
            (1.0 / OF_THE_BOUND..=OF_THE_BOUND).contains(&ratio),
            "{key}: σ {} against the issue's bound {bound}",
            e.sigma
        );
    }
    // The servo gain "to 1–2 %".
    let servo = &ident.estimates[identify::SERVO_GAIN];
    assert!((0.01 / OF_THE_BOUND..=0.02 * OF_THE_BOUND).contains(&servo.sigma));
    // The σ against the twin's own bound at the rig's truth with the stated noise.
    let model = common::sp100d();
    let rig = Scenario::load(fixture("mixed6_rig.toml")).unwrap();
    let rig_problem = Problem::new(&model, &rig, 2.1).unwrap();
    let (bound, _) = identify::bound(&rig_problem, 500.0, 1.89).unwrap();
    for (i, e) in ident
        .estimates
        .iter()
        .enumerate()
        .filter(|(_, e)| e.applies)
    {
        let ratio = e.sigma / bound[i];
        assert!(
            (1.0 / OF_THE_BOUND..=OF_THE_BOUND).contains(&ratio),
            "{}: σ {} against the bound {}",
            e.key,
            e.sigma,
            bound[i]
        );
    }
    // The degenerate pairs the issue names: tilt and accelerometer bias, z scale and z bias.
    let flagged = |a: &str, b: &str| {
        ident
            .degenerate
            .iter()
            .any(|d| (d.pair.0 == a && d.pair.1 == b) || (d.pair.0 == b && d.pair.1 == a))
    };
    assert!(
        flagged("sensor_rotation_y_deg", "accel_bias_x_mg"),
        "{:?}",
        ident.degenerate
    );
    assert!(
        flagged("accel_bias_z_mg", "accel_scale_z_percent"),
        "{:?}",
        ident.degenerate
    );
    // And the third the README names: tilt about x and y bias.
    assert!(
        flagged("sensor_rotation_x_deg", "accel_bias_y_mg"),
        "{:?}",
        ident.degenerate
    );
    // "Not identifiable: six directions".
    assert_eq!(ident.unidentified.len(), 6, "{:?}", ident.unidentified);
    // The sensor's position along the axis the plate turns about, close to
    // (1, 1, 1)/√3, is not identifiable: a held direction mostly (more than half) of
    // position, whose position part is within 25° of that axis.
    let along_axis = ident.unidentified.iter().find(|u| {
        let (share, p) = position_share(u);
        let cos = (p[0] + p[1] + p[2]).abs() / (3.0 * share).sqrt();
        share > 0.5 && cos > 25f64.to_radians().cos()
    });
    assert!(along_axis.is_some(), "{:?}", ident.unidentified);
    // The residual is the record's noise.
    let spec = Scenario::load(common::repo_path("scenarios/mixed6.toml"))
        .unwrap()
        .sensor
        .unwrap();
    let stated = identify::predicted_noise(&spec, 500.0, 1e-3);
    for (c, (after, noise)) in ident.rms_after.iter().zip(&stated).enumerate() {
        assert!(
            *after <= NOISE_FLOOR * noise.sigma,
            "{c}: {after} against {}",
            noise.sigma
        );
    }
    // Its correlation of neighbouring samples is the sensor's 50 Hz pole at 500 Hz,
    // 0.52–0.53 as the README states, to the spread a residual of 945 samples allows. (χ²/dof
    // against the residual's own noise is 1 by construction and asserts nothing; χ²
    // against noise measured apart from the fit, at rest, is held on the independent
    // record in tests/hardware_record.rs.)
    for (c, (measured, predicted)) in ident.noise.iter().zip(&stated).enumerate() {
        assert!(
            (0.515..0.535).contains(&predicted.rho),
            "{c}: ρ {}",
            predicted.rho
        );
        assert!(
            (measured.rho - predicted.rho).abs() <= RHO_SPREAD,
            "{c}: ρ {} measured, {} predicted",
            measured.rho,
            predicted.rho
        );
    }
}

/// The same record as LabVIEW and NI's TDMS hold it fits to the same parameters, to a
/// hundredth of their σ (the formats print the volts to 1 µV).
#[test]
fn every_format_of_the_record_teaches_the_same() {
    let (csv, _) = identified("mixed6_500hz.csv", "scenarios/mixed6.toml");
    for name in ["mixed6_500hz.lvm", "mixed6_500hz.tdms"] {
        let (other, _) = identified(name, "scenarios/mixed6.toml");
        for (a, b) in csv.estimates.iter().zip(&other.estimates) {
            assert!(
                (a.fitted - b.fitted).abs() <= 0.01 * a.sigma.max(1e-12),
                "{name} {}: {} against {}",
                a.key,
                b.fitted,
                a.fitted
            );
        }
    }
}

/// The identification test `twin design-test` wrote for the mixed test's rig
/// (`scenarios/identify_mixed6.toml`): its record determines every parameter within
/// the issue's tolerances.
#[test]
fn the_designed_test_determines_every_parameter_within_its_tolerance() {
    let truth = truth("identify_truth.json");
    let (ident, _) = identified("identify_500hz.csv", "scenarios/identify_mixed6.toml");
    assert!(ident.unidentified.is_empty(), "{:?}", ident.unidentified);
    // Every parameter that acts on the rig: sp100d.urdf declares no friction.
    for (i, e) in ident
        .estimates
        .iter()
        .enumerate()
        .filter(|(_, e)| e.applies)
    {
        let off = (e.fitted - truth[i]).abs();
        assert!(e.identifiable, "{}", e.key);
        // Every parameter within its tolerance, the ones a designed test need not
        // determine (the servo gain, 1 %; the DAQ's start, 0.05 ms) too.
        {
            assert!(
                off <= e.tolerance,
                "{}: {} off, tolerance {}",
                e.key,
                off,
                e.tolerance
            );
        }
        assert!(
            off <= WITHIN_SIGMAS * sigma_with_walk(&ident, i),
            "{}: fitted {} truth {} σ {}",
            e.key,
            e.fitted,
            truth[i],
            e.sigma
        );
    }
}

#[test]
fn design_test_says_before_the_run_that_its_record_will_do() {
    let model = common::sp100d();
    let out =
        std::env::temp_dir().join(format!("twin-design-{}/identify.toml", std::process::id()));
    let d = twin::identify::design::design(
        &model,
        Path::new(&common::repo_path("scenarios/mixed6.toml")),
        &out,
    )
    .unwrap();
    assert!(d.meets_tolerances);
    for (p, s) in PARAMETERS.iter().zip(&d.sigma) {
        if p.required {
            assert!(3.0 * s <= p.tolerance_si * p.per_si, "{}: {s}", p.key);
        }
    }
    // The README's 1σ figures, written from the bound at the digits the README prints.
    let one_sigma = |first: usize, count: usize, decimals: usize, unit: &str| {
        let s = &d.sigma[first..first + count];
        let (lo, hi) = (
            s.iter().copied().fold(f64::INFINITY, f64::min),
            s.iter().copied().fold(0.0, f64::max),
        );
        let (lo, hi) = (format!("{lo:.decimals$}"), format!("{hi:.decimals$}"));
        if lo == hi {
            format!("{lo}{unit}")
        } else {
            format!("{lo}–{hi}{unit}")
        }
    };
    let figures = format!(
        "(1σ: position {}, rotation {}, interval {}, scale {}, bias {} and {};",
        one_sigma(identify::POSITION, 3, 2, " mm"),
        one_sigma(identify::ROTATION, 3, 3, "°"),
        one_sigma(identify::INTERVAL, 1, 5, " ms"),
        one_sigma(identify::ACCEL_SCALE, 6, 2, " %"),
        one_sigma(identify::ACCEL_BIAS, 3, 2, " mg"),
        one_sigma(identify::GYRO_BIAS, 3, 3, " °/s"),
    );
    let readme = std::fs::read_to_string(common::repo_path("README.md")).unwrap();
    assert!(
        readme.contains(&format!("every 3σ within tolerance {figures}")),
        "README's `twin design-test` row should state {figures}"
    );
    // Six distinct frequencies, and what it wrote is the committed scenario's test.
    let mut w = d.omega_rad_s.to_vec();
    w.sort_by(f64::total_cmp);
    w.dedup();
    assert_eq!(w.len(), 6);
    let committed = Scenario::load(common::repo_path("scenarios/identify_mixed6.toml")).unwrap();
    assert_eq!(committed.profile.duration_s, d.scenario.profile.duration_s);
}

/// A test without rotation cannot tell where the sensor sits: the lever arm is reported
/// not identifiable and kept as assumed, not invented.
#[test]
fn a_pure_translation_leaves_the_lever_arm_unidentified() {
    let (ident, s) = identified(
        "translation_500hz.csv",
        "tests/fixtures/records/translation.toml",
    );
    let assumed = s.sensor.unwrap().plate_from_sensor.translation.vector * 1e3;
    for k in 0..3 {
        let e = &ident.estimates[identify::POSITION + k];
        assert!(!e.identifiable, "{}", e.key);
        assert_eq!(e.fitted, assumed[k], "{}", e.key);
    }
    // The card's clock and the gyro biases it still determines.
    let truth = truth("translation_truth.json");
    for i in [
        identify::INTERVAL,
        identify::GYRO_BIAS,
        identify::GYRO_BIAS + 1,
    ] {
        let e = &ident.estimates[i];
        assert!(
            e.identifiable
                && (e.fitted - truth[i]).abs() <= WITHIN_SIGMAS * sigma_with_walk(&ident, i),
            "{e:?}"
        );
    }
}

/// `twin compare` writes what the record taught as an overlay, `twin scenario` reads it
/// over the scenario, and the fitted twin's record follows the rig's more closely.
#[test]
fn the_fitted_overlay_is_the_next_prediction() {
    let dir = std::env::temp_dir().join(format!("twin-learn-{}", std::process::id()));
    let out = common::twin(&[
        "compare",
        &fixture("mixed6_500hz.tdms"),
        "--scenario",
        "scenarios/mixed6.toml",
        "--out",
        dir.to_str().unwrap(),
        "--rrd",
        dir.join("compare.rrd").to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in [
        "fitted.toml",
        "identify.toml",
        "compare.json",
        "aligned.csv",
        "compare.rrd",
    ] {
        assert!(dir.join(file).exists(), "{file}");
    }
    // README: "On the mixed fixture: 0.675 MB (within 1 kB from run to run …)".
    let rrd_mb = std::fs::metadata(dir.join("compare.rrd")).unwrap().len() as f64 * 1e-6;
    let readme = std::fs::read_to_string(common::repo_path("README.md")).unwrap();
    assert!(readme.contains("On the mixed fixture: 0.675 MB (within 1 kB"));
    assert!((rrd_mb - 0.675).abs() <= 0.001, "{rrd_mb} MB");
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("compare.json")).unwrap()).unwrap();
    let interval = numbers["identification"]["parameters"]["actual_interval_ms"]["fitted"]
        .as_f64()
        .unwrap();
    assert!(
        numbers["explanation"]["ax"]["sentence"]
            .as_str()
            .unwrap()
            .starts_with("ax: ")
    );
    assert!(numbers["advice"]["meets_tolerances"].as_bool().unwrap());
    let fitted = Scenario::load_with(
        common::repo_path("scenarios/mixed6.toml"),
        &[dir.join("fitted.toml")],
    )
    .unwrap();
    assert!((fitted.controller.actual_interval_s * 1e3 - interval).abs() < 1e-6);
    let rig = Scenario::load(fixture("mixed6_rig.toml")).unwrap();
    let assumed = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let gap =
        |s: &Scenario| (s.controller.actual_interval_s - rig.controller.actual_interval_s).abs();
    assert!(gap(&fitted) < 0.05 * gap(&assumed));
    let kp = |s: &Scenario| s.simulation.gains.prismatic_kp_n_m;
    assert!(
        (kp(&fitted) / kp(&rig) - 1.0).abs() < 0.04,
        "{}",
        kp(&fitted)
    );
    // `twin scenario --overlay` runs on it.
    let run = dir.join("next");
    let out = common::twin(&[
        "scenario",
        "scenarios/mixed6.toml",
        "--overlay",
        dir.join("fitted.toml").to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // And `twin rehearse --overlay` plays a flight on the rig as the record taught it.
    let flight = dir.join("flight");
    let out = common::twin(&[
        "rehearse",
        "assets/flights/sample_openrocket.csv",
        "--overlay",
        dir.join("fitted.toml").to_str().unwrap(),
        "--out",
        flight.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(flight.join("report.json").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_bad_overlay_is_refused_naming_it() {
    let dir = std::env::temp_dir().join(format!("twin-overlay-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (text, says) in [
        (
            "[controller]\nactual_interval_msx = 10.0\n",
            "actual_interval_msx",
        ),
        ("name = \"other\"\n", "no schema or name in an overlay"),
        (
            "[sensor]\nposition_mm = [1.0, 2.0]\n",
            "sensor.position_mm: invalid length 2",
        ),
        (
            "[controller]\nactual_interval_ms = -1.0\n",
            "actual_interval_ms",
        ),
    ] {
        let overlay = dir.join("fitted.toml");
        std::fs::write(&overlay, text).unwrap();
        let err = Scenario::load_with(common::repo_path("scenarios/mixed6.toml"), &[overlay])
            .unwrap_err()
            .to_string();
        assert!(err.contains("fitted.toml"), "{err}");
        assert!(err.contains(says), "{err}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A record the twin did not write (issue #25): MuJoCo's rig with secret parameters,
/// the AR10's chain in numpy, 16-bit codes, 1 kHz, the DAQ started 0.73 s before the
/// move (`tests/reference/mujoco/make_foreign.py`). The twin's own engine error biases
/// the clock, the start and the servo gain there by several σ (at the default step,
/// measured: interval z = +3.3, start z = −5.3, servo z = −4.1; before the card's
/// corners were integrated +4.3, −6.9, −4.0; on the record without noise the fit lands
/// on the truth at a quarter step). The fit must say so: every identifiable parameter is
/// the truth within [`WITHIN_SIGMAS`] or named in `model_error`.
/// The fit of a record of the independent MuJoCo rig (`tests/reference/mujoco/`,
/// `make_foreign.py`): the identification and the truth of its rig.
fn foreign_fit(record: &str, truth: &str) -> (Identification, serde_json::Value) {
    let model = common::sp100d();
    let (ident, truth, _) = foreign_fit_from(
        &model,
        record,
        truth,
        "scenarios/mixed6.toml",
        &[],
        None,
        None,
    );
    (ident, truth)
}

/// [`foreign_fit`] of `model` on the scenario `base` with `overlays` (in
/// `tests/reference/mujoco`), started from `start` (default: where the search puts it);
/// also the comparison.
fn foreign_fit_from(
    model: &RigModel,
    record: &str,
    truth: &str,
    base: &str,
    overlays: &[&str],
    start: Option<&dyn Fn(&compare::Comparison) -> identify::search::Minimum>,
    map: Option<&str>,
) -> (Identification, serde_json::Value, compare::Comparison) {
    let dir = Path::new(&common::repo_path("tests/reference/mujoco")).to_path_buf();
    let overlays: Vec<std::path::PathBuf> = overlays.iter().map(|o| dir.join(o)).collect();
    let s = Scenario::load_with(common::repo_path(base), &overlays).unwrap();
    let capture = map.map_or_else(CaptureToml::default, |m| {
        CaptureToml::load(&dir.join(m)).unwrap()
    });
    let channels = record::load(&dir.join(record), &capture).unwrap();
    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join(truth)).unwrap()).unwrap();
    let c = compare::compare(model, &s, &channels, 10.0).unwrap();
    let data = compare::record_data(&channels, &s).unwrap();
    let problem = Problem::new(model, &s, s.profile.duration_s * 1.02 + 0.1)
        .unwrap()
        .reading_encoders(data.encoders.iter().map(|e| e.joint).collect());
    let from = start.map_or_else(|| c.search.best(), |f| f(&c));
    (identify::identify(&problem, &data, &from).unwrap(), t, c)
}

/// Each identifiable parameter of `ident` against the rig's `truth`: the report, those
/// beyond [`WITHIN_SIGMAS`] of the σ with the model's error ([`sigma_with_walk`]) that
/// `model_error` does not name, and those beyond it named or not.
fn right_or_named(
    ident: &Identification,
    truth: &serde_json::Value,
) -> (String, Vec<&'static str>, Vec<&'static str>) {
    let mut report = String::new();
    let (mut failures, mut beyond) = (Vec::new(), Vec::new());
    for (i, e) in ident.estimates.iter().enumerate() {
        if !e.identifiable {
            continue;
        }
        let z =
            (e.fitted - truth["parameters"][e.key].as_f64().unwrap()) / sigma_with_walk(ident, i);
        let named = !e.model_error().is_empty();
        report += &format!(
            "{:<28} {:>11.5} σ {:<9.3e} z {z:+6.2} engine {:+.2}σ transients {:+.2}σ{}\n",
            e.key,
            e.fitted,
            e.sigma,
            e.engine_shift / e.sigma,
            e.transient_shift / e.sigma,
            if named { " named" } else { "" }
        );
        if z.abs() > WITHIN_SIGMAS {
            beyond.push(e.key);
            if !named {
                failures.push(e.key);
            }
        }
    }
    report += &format!(
        "χ²/dof {:.5} (at rest {:.5}), RMS after {:.4e}\n",
        ident.chi2_per_dof,
        ident.chi2_per_dof_at_rest.unwrap_or(f64::NAN),
        ident.rms_after.iter().map(|r| r * r).sum::<f64>().sqrt()
    );
    (report, failures, beyond)
}

/// How near the truth's clock the search before the fit must start it on the linear
/// card's record (measured 2026-12-22: 10.0886 ms against 10.09, the grid's step 0.011
/// ms; from the assumed 10.12 ms the fit had ended at 10.1171).
const SEARCH_FINDS_MS: f64 = 0.005;

/// A linear card's record of the independent rig (`make_foreign.py --case linear`,
/// `foreign_linear.csv`: the velocity feed-forward jumps at every card point, and the
/// cost ripples at the point rate in the clock and the start). Issue #25, item 4: from
/// the assumed clock (10.12 ms; the rig's is 10.09) the alignment lands 2.7 ms early
/// and Levenberg–Marquardt settles in a wrong ripple, the interval at z ≈ +34, the
/// start z ≈ −100, the servo gain ×0.48 (this test plays that start too, and holds it
/// there, so that the search is what it shows to matter). The search over the clock
/// and the start before the fit (`identify::search`) starts it within SEARCH_FINDS_MS
/// of the truth's clock, and every identifiable parameter then is within WITHIN_SIGMAS
/// of the truth, named in `model_error` or not. The C² spline's record (`--case c2`,
/// `foreign_c2.csv`) and the stiff rig's at 500 Hz (`--case stiff500`: servos × 1.1,
/// the Catmull–Rom card) are fitted from the search too, and so is the 12 s designed
/// test's (`--case designed`, from `scenarios/identify_mixed6.toml`). Measured
/// 2026-12-25, the largest |z| of each: 2.95 (the linear card's interval; its start
/// +2.79), 1.40, 1.19 and 0.78. Before the steps about the card's corners were halved
/// (`physics::refine`) the linear card's interval was at z −9.7 and its start +28.5,
/// only named by their transients; before the search, the stiff rig's servo gain had
/// ended at z = +8.1 (2026-12-18). The mixed test's own record is
/// [`on_a_record_the_twin_did_not_write_every_parameter_is_right_or_named`]'s.
#[test]
fn on_the_independent_rigs_other_cards_and_servos_the_search_finds_the_clock() {
    let truth_ms = 10.09;
    let mixed = "scenarios/mixed6.toml";
    for (record, truth, base, overlay) in [
        (
            "foreign_linear.csv",
            "foreign_linear_truth.json",
            mixed,
            "linear_card.toml",
        ),
        (
            "foreign_c2.csv",
            "foreign_c2_truth.json",
            mixed,
            "c2_card.toml",
        ),
        (
            "foreign_stiff500.csv",
            "foreign_stiff500_truth.json",
            mixed,
            "",
        ),
        (
            "foreign_designed.csv",
            "foreign_designed_truth.json",
            "scenarios/identify_mixed6.toml",
            "",
        ),
    ] {
        let overlays: Vec<&str> = [overlay].into_iter().filter(|o| !o.is_empty()).collect();
        let (ident, truth, c) = foreign_fit_from(
            &common::sp100d(),
            record,
            truth,
            base,
            &overlays,
            None,
            None,
        );
        let (report, _, beyond) = right_or_named(&ident, &truth);
        eprintln!("{record}: {}\n{report}", c.search.sentence());
        assert!(beyond.is_empty(), "{record}: {beyond:?}\n{report}");
        if overlay == "linear_card.toml" {
            let found_ms = c.search.best().interval_s * 1e3;
            assert!(
                (found_ms - truth_ms).abs() <= SEARCH_FINDS_MS,
                "{}",
                c.search.sentence()
            );
        }
    }
    // Without the search: the wrong ripple, confidently.
    let assumed = |c: &compare::Comparison| identify::search::Minimum {
        interval_s: 10.12e-3,
        offset_s: c.offset_s,
        chi2: f64::NAN,
    };
    let (stuck, _, _) = foreign_fit_from(
        &common::sp100d(),
        "foreign_linear.csv",
        "foreign_linear_truth.json",
        mixed,
        &["linear_card.toml"],
        Some(&assumed),
        None,
    );
    let interval = &stuck.estimates[identify::INTERVAL];
    let z = (interval.fitted - truth_ms) / interval.sigma;
    assert!(
        z > 10.0,
        "from the assumed clock: {} ms, z = {z:+.1}",
        interval.fitted
    );
}

/// The noise seeds of the independent rig's record (`make_foreign.py --seed N`; 25 is
/// `foreign_mixed6_1khz.csv`).
const SEEDS: [u32; 6] = [25, 26, 27, 28, 29, 30];
/// How far the mean variance ratio over the 20 identifiable parameters of six seeds (5
/// degrees of freedom each; a spread of √(2/100) ≈ 0.14 if they were independent, more
/// as they are correlated) may lie from 1 when the σ are honest (measured 2026-12-22: 1.12).
const HONEST_VARIANCE: f64 = 0.5;
/// The RMS of z over the seeds and parameters when the σ are honest (the issue's 1.3;
/// measured 2026-12-22: 0.64, the largest |z| 2.3).
const HONEST_RMS_Z: f64 = 1.3;

#[test]
fn on_records_the_twin_did_not_write_the_sigmas_are_honest() {
    // σ honesty on the independent rig with six noise seeds (issues #25, #26). The same
    // rig and the same held directions in each record, so what the held directions
    // move the fit by is common to them and cancels in the spread: each parameter's
    // spread over the seeds, against its σ given the held directions, is what the
    // noise alone moves it by; the mean of the variance ratios must be 1 within
    // HONEST_VARIANCE. And the fits are the truth as unit normals are: the RMS of z
    // at most HONEST_RMS_Z, no |z| beyond WITHIN_SIGMAS.
    let fits: Vec<(Identification, serde_json::Value)> = SEEDS
        .iter()
        .map(|&seed| {
            let stem = if seed == 25 {
                "foreign_mixed6_1khz".to_string()
            } else {
                format!("foreign_mixed6_1khz_seed{seed}")
            };
            let truth = if seed == 25 {
                "foreign_mixed6_truth.json".to_string()
            } else {
                format!("{stem}_truth.json")
            };
            foreign_fit(&format!("{stem}.csv"), &truth)
        })
        .collect();
    let n = fits.len() as f64;
    let mut report = String::new();
    let (mut ratios, mut z) = (Vec::new(), Vec::new());
    for (i, e) in fits[0].0.estimates.iter().enumerate() {
        if !fits.iter().all(|f| f.0.estimates[i].identifiable) {
            continue;
        }
        let values: Vec<f64> = fits.iter().map(|f| f.0.estimates[i].fitted).collect();
        let mean = values.iter().sum::<f64>() / n;
        let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let sigma = fits
            .iter()
            .map(|f| f.0.estimates[i].sigma_held.powi(2))
            .sum::<f64>()
            / n;
        ratios.push(variance / sigma);
        let zi: Vec<f64> = fits
            .iter()
            .map(|(f, t)| {
                (f.estimates[i].fitted - t["parameters"][e.key].as_f64().unwrap())
                    / f.estimates[i].sigma
            })
            .collect();
        report += &format!(
            "{:<28} spread {:.3e} σ held {:.3e} ratio² {:.2} z {:?}\n",
            e.key,
            variance.sqrt(),
            sigma.sqrt(),
            variance / sigma,
            zi.iter()
                .map(|v| (v * 10.0).round() / 10.0)
                .collect::<Vec<_>>()
        );
        z.extend(zi);
    }
    let mean = ratios.iter().sum::<f64>() / ratios.len() as f64;
    let rms = (z.iter().map(|v| v * v).sum::<f64>() / z.len() as f64).sqrt();
    eprintln!(
        "{report}mean variance ratio {mean:.2} over {} parameters; RMS z {rms:.2}",
        ratios.len()
    );
    assert!((mean - 1.0).abs() <= HONEST_VARIANCE, "{mean:.2}\n{report}");
    assert!(rms <= HONEST_RMS_Z, "RMS z {rms:.2}\n{report}");
    assert!(z.iter().all(|v| v.abs() <= WITHIN_SIGMAS), "{report}");
}

/// The rig with joint friction of the independent engine's records.
const FRICTION_URDF: &str = "tests/reference/mujoco/sp100d_friction.urdf";

/// The fit of `foreign_friction.csv` told the rig `model` (from the scenario's own
/// step, which `Problem` refines to `FRICTION_DT_S` where the model has Coulomb
/// friction), against its truth with the Coulomb friction scale `friction_scale` of
/// what the model declares: every identifiable parameter right or named, and the
/// clock, the DAQ's start and the friction scale (where it acts) identifiable and
/// within [`WITHIN_SIGMAS`] ([`found`]). The identification.
fn friction_fit(model: &RigModel, label: &str, friction_scale: f64) -> Identification {
    let (ident, mut truth, _) = foreign_fit_from(
        model,
        "foreign_friction.csv",
        "foreign_friction_truth.json",
        "scenarios/mixed6.toml",
        &[],
        None,
        None,
    );
    truth["parameters"]["joint_friction_scale"] = friction_scale.into();
    let clock_and_friction = [
        identify::INTERVAL,
        identify::TIME_OFFSET,
        identify::JOINT_FRICTION,
    ];
    found(label, &ident, &truth, &clock_and_friction);
    ident
}

/// Every identifiable parameter of `ident` right or named ([`right_or_named`]), and
/// each of `rig` that acts identifiable and the `truth` within [`WITHIN_SIGMAS`] of
/// its σ with the model's error (`sigma_total`).
fn found(label: &str, ident: &Identification, truth: &serde_json::Value, rig: &[usize]) {
    let (report, failures, _) = right_or_named(ident, truth);
    eprintln!("{label}:\n{report}");
    assert!(failures.is_empty(), "{label}: {failures:?}\n{report}");
    for e in rig
        .iter()
        .map(|&i| &ident.estimates[i])
        .filter(|e| e.applies)
    {
        let error = e.fitted - truth["parameters"][e.key].as_f64().unwrap();
        let z = error / e.sigma_total;
        eprintln!(
            "{label}: {} {:.6} σ {:.2e} model {:.2e}: z {:+.2} of σ, {z:+.2} with the model's error",
            e.key,
            e.fitted,
            e.sigma,
            e.sigma_model,
            error / e.sigma
        );
        assert!(
            e.identifiable && z.abs() <= WITHIN_SIGMAS,
            "{label}: {} fitted {} σ {} model {} z {z:+.2}\n{report}",
            e.key,
            e.fitted,
            e.sigma,
            e.sigma_model
        );
    }
}

/// A record of the independent rig with joint friction (`make_foreign.py --case
/// friction`: MuJoCo's frictionloss and damping on the actuated joints of
/// `sp100d_friction.urdf`, about 3 % of the peak efforts; the mixed test's other
/// secrets). Issue #25 item 5, measured 2026-12-25 (z of the σ with the model's error,
/// `sigma_total`):
/// - told the rig's friction (its URDF as the model), the fit (at `FRICTION_DT_S`)
///   finds the Coulomb friction (scale 0.975, σ 0.031, z −0.7) and the clock
///   (interval z −2.3, start z +1.0), every identifiable parameter right or named; the
///   damping is not fitted from the sensor alone;
/// - not told (`models/sp100d.urdf`), the friction scale does not act and is not
///   fitted, and the fit is right or named (interval z +0.9, start +0.1, the servo gain
///   −1.8 taking up the friction): friction this small does not move this test's
///   clock. The issue's stickier rig (13 ms stuck at the start) had moved it by 8σ.
#[test]
fn on_a_record_of_a_rig_with_friction_the_fit_finds_it_and_the_clock() {
    let told = RigModel::load(common::repo_path(FRICTION_URDF)).unwrap();
    friction_fit(&told, FRICTION_URDF, 1.0);
    let ident = friction_fit(&common::sp100d(), "models/sp100d.urdf", 1.0);
    let scale = &ident.estimates[identify::JOINT_FRICTION];
    assert!(!scale.applies && !scale.identifiable && scale.fitted == scale.assumed);
}

/// The card's encoder log beside the sensor's (`make_foreign.py --case friction
/// --encoders`, `foreign_friction_encoders.csv`: the same record as
/// `foreign_friction.csv`, with MuJoCo's actuated joints in whole counts of 0.5 µm and
/// 0.001°, `foreign_encoders_map.toml`), fitted told the rig's URDF with its Coulomb
/// friction times `friction_told` and its damping times `damping_told`: the fit must
/// find the rig's friction and damping (the scales 1/told) and its clock, start and
/// servo gain within [`WITHIN_SIGMAS`] of the σ with the model's error
/// (`sigma_total`), every other identifiable parameter right or named. The identification.
fn encoder_fit(label: &str, friction_told: f64, damping_told: f64) -> Identification {
    let urdf = std::fs::read_to_string(common::repo_path(FRICTION_URDF)).unwrap();
    let scaled = |text: String, key: &str, values: [f64; 2], by: f64| {
        values.iter().fold(text, |t, v| {
            t.replace(
                &format!(r#"{key}="{v}""#),
                &format!(r#"{key}="{}""#, v * by),
            )
        })
    };
    let told = scaled(urdf, "friction", [1.5, 0.15], friction_told);
    let told = scaled(told, "damping", [10.0, 3.0], damping_told);
    let model = RigModel::from_urdf_str(&told, label).unwrap();
    let (ident, mut truth, _) = foreign_fit_from(
        &model,
        "foreign_friction_encoders.csv",
        "foreign_friction_truth.json",
        "scenarios/mixed6.toml",
        &[],
        None,
        Some("foreign_encoders_map.toml"),
    );
    assert_eq!(
        ident.encoders.len(),
        6,
        "{label}: the six encoder logs fitted"
    );
    truth["parameters"]["joint_friction_scale"] = (1.0 / friction_told).into();
    truth["parameters"]["joint_damping_scale"] = (1.0 / damping_told).into();
    let rig = [
        identify::INTERVAL,
        identify::TIME_OFFSET,
        identify::SERVO_GAIN,
        identify::JOINT_FRICTION,
        identify::JOINT_DAMPING,
    ];
    found(label, &ident, &truth, &rig);
    ident
}

/// How many times smaller the friction's σ is with the encoder log than from the
/// sensor alone, at least (measured 2026-12-25: 0.031 against 8.2e-5, 370×).
const ENCODERS_NARROW_THE_FRICTION: f64 = 10.0;

/// Issue #25 item 5, the encoder log: on the record of the rig with friction, with the
/// card's encoders the fit determines the Coulomb friction and the viscous damping
/// and finds them, told the rig's URDF and told it wrong (half its Coulomb friction,
/// twice its damping), with the clock; the friction many times surer than from the
/// sensor alone, and the damping, which the sensor alone leaves to the servo gain
/// (not fitted there), fitted.
#[test]
fn with_the_encoder_log_the_fit_finds_the_friction_the_damping_and_the_clock() {
    let told = encoder_fit("the rig's URDF, with encoders", 1.0, 1.0);
    encoder_fit(
        "half the friction, twice the damping, with encoders",
        0.5,
        2.0,
    );
    let model = RigModel::load(common::repo_path(FRICTION_URDF)).unwrap();
    let alone = friction_fit(&model, "the rig's URDF, the sensor alone", 1.0);
    let damping = &alone.estimates[identify::JOINT_DAMPING];
    assert!(!damping.applies && damping.fitted == damping.assumed);
    let (with, without) = (
        told.estimates[identify::JOINT_FRICTION].sigma,
        alone.estimates[identify::JOINT_FRICTION].sigma,
    );
    assert!(
        with * ENCODERS_NARROW_THE_FRICTION <= without,
        "the friction's σ {with:.2e} with the encoders, {without:.2e} without"
    );
}

/// The card's encoder log of the frictionless rig (`make_foreign.py --encoders`,
/// `foreign_mixed6_1khz_encoders.csv`, the mixed test at 1 kHz, fitted at the default
/// 1 ms step, where the twin follows MuJoCo's encoders to 0.18–0.24 µm against their
/// counts' 0.14 µm rounding): the clock, the start and the servo gain within
/// [`WITHIN_SIGMAS`] of `sigma_total`, every other identifiable parameter right or
/// named, and the model's error showing in χ² against the noise at rest. Measured
/// 2026-12-25: the servo gain 0.8000297 ± 4.0e-6 (its model's error 2.0e-5: z +7.5 of
/// σ, +1.5 of `sigma_total`), the interval z −0.3, the start +0.9; χ²/dof at rest 1.28.
/// χ²/dof against the noise at rest above which the model's error shows: the encoders'
/// residual at 1 ms is 0.18–0.24 µm against their counts' 0.14 µm.
const MODEL_ERROR_SHOWS: f64 = 1.1;

#[test]
fn with_the_encoder_log_of_the_frictionless_rig_the_clock_and_the_servos_are_found() {
    let (ident, truth, _) = foreign_fit_from(
        &common::sp100d(),
        "foreign_mixed6_1khz_encoders.csv",
        "foreign_mixed6_truth.json",
        "scenarios/mixed6.toml",
        &[],
        None,
        Some("foreign_encoders_map.toml"),
    );
    assert_eq!(ident.encoders.len(), 6);
    let rig = [
        identify::INTERVAL,
        identify::TIME_OFFSET,
        identify::SERVO_GAIN,
    ];
    found("frictionless, with encoders", &ident, &truth, &rig);
    let at_rest = ident.chi2_per_dof_at_rest.unwrap();
    assert!(
        at_rest > MODEL_ERROR_SHOWS,
        "χ²/dof at rest {at_rest:.3}: the model's error unseen"
    );
}

/// The fit on the record of the rig with friction told half its Coulomb friction on
/// every actuated joint. Issue #25 item 5: the fit recovers the friction (the scale 2
/// of what it was told; measured 1.956, σ 0.050, z −0.8) and the clock within
/// [`WITHIN_SIGMAS`] (interval z −1.1, start −0.0). The sensor's record alone does not
/// determine the damping, and the fit takes it as the URDF declares it; with the
/// card's encoder log it does (`encoder_fit`, README, "Joint friction").
#[test]
fn told_half_the_friction_the_fit_finds_the_rigs_and_the_clock() {
    let urdf = std::fs::read_to_string(common::repo_path(FRICTION_URDF)).unwrap();
    let told = urdf
        .replace(r#"friction="1.5""#, r#"friction="0.75""#)
        .replace(r#"friction="0.15""#, r#"friction="0.075""#);
    assert_eq!(told.matches(r#"friction="0.75""#).count(), 3);
    assert_eq!(told.matches(r#"friction="0.075""#).count(), 3);
    let model = RigModel::from_urdf_str(&told, "sp100d_friction.urdf, friction ×0.5").unwrap();
    friction_fit(&model, "friction ×0.5", 2.0);
}

#[test]
fn on_a_record_the_twin_did_not_write_every_parameter_is_right_or_named() {
    let (ident, t) = foreign_fit("foreign_mixed6_1khz.csv", "foreign_mixed6_truth.json");
    let (report, failures, _) = right_or_named(&ident, &t);
    eprintln!("{report}");
    assert!(failures.is_empty(), "{failures:?}\n{report}");
    // The sensor's own parameters the record determines are right.
    for i in identify::GYRO_BIAS..identify::GYRO_BIAS + 3 {
        let e = &ident.estimates[i];
        let truth = t["parameters"][e.key].as_f64().unwrap();
        let z = (e.fitted - truth) / sigma_with_walk(&ident, i);
        assert!(z.abs() <= WITHIN_SIGMAS, "{}: z = {z:+.2}\n{report}", e.key);
    }
}

/// How far the fit's σ may lie above the record's Cramér–Rao bound (issue #25, item 3:
/// within 1.2×) and below it (a σ below the bound claims more than the record holds).
const ABOVE_THE_BOUND: f64 = 1.2;
const BELOW_THE_BOUND: f64 = 0.8;

/// The σ are as small as the record allows, and no smaller: on the independent rig's
/// record, each identifiable parameter's σ (every parameter fitted together) against
/// the record's Cramér–Rao bound as the reference computes it without the twin
/// (`make_bound.py`: MuJoCo's sensitivities at the truth, the record's exact noise, the
/// AR(1) through the pole plus the codes' quantisation; `foreign_mixed6_bound.json`).
/// Measured 2026-12-22: 0.91–1.02 (the interval 1.02, the start 1.00, the servo gain
/// 0.92, the gyro biases 0.91–0.98). Before the twin read a sample between its physics
/// steps on the pole's own curve (`imu::reading_within`) it drew a line between the
/// steps' ends, steeper than the reading where it rises from the card's start, and the
/// start's σ was 0.72 of the bound (the interval's 0.88): the record's one sample inside
/// the first step carried two fifths of the twin's information on the start.
#[test]
fn on_the_independent_record_the_sigmas_are_its_cramer_rao_bound() {
    let (ident, _) = foreign_fit("foreign_mixed6_1khz.csv", "foreign_mixed6_truth.json");
    let bound: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo_path(
            "tests/reference/mujoco/foreign_mixed6_bound.json",
        ))
        .unwrap(),
    )
    .unwrap();
    let mut report = String::new();
    let mut outside = Vec::new();
    for e in ident.estimates.iter().filter(|e| e.identifiable) {
        let b = bound["sigma"][e.key].as_f64().unwrap();
        let ratio = e.sigma / b;
        report += &format!(
            "{:<28} σ {:.3e} bound {b:.3e} ratio {ratio:.2}\n",
            e.key, e.sigma
        );
        if !(BELOW_THE_BOUND..=ABOVE_THE_BOUND).contains(&ratio) {
            outside.push(e.key);
        }
    }
    eprintln!("{report}");
    assert!(outside.is_empty(), "{outside:?}\n{report}");
}
