//! Thesis Fig. 2.5(b)–(i) (§2.6, DIGEST §4): the inverse kinematics of the SP-100D
//! for Px = +100 mm (Case 1), Py = +100 mm (Case 2) and Pz = 100 sin(10t) mm (Case 3),
//! each from home.
//!
//! Every published number is checked at the thesis's own rounding: half a unit of its
//! last printed digit. Four published numbers contradict the others under any
//! geometry of this rig; for those the test asserts the physically consistent value
//! and the reason, and `twin regress` reports them as documented deviations.

mod common;

use nalgebra::Vector6;
use twin::model::RigModel;
use twin::model::calibrate::joint_change;
use twin::model::kinematics::JointState;
use twin::regress::{self, Verdict};

/// Half a unit of the last printed digit of "20.95", "10.66", ...
const HALF_UNIT_2DP: f64 = 0.005;
/// ... of "6.198", "6.196".
const HALF_UNIT_3DP: f64 = 0.0005;
/// ... of "8.2".
const HALF_UNIT_1DP: f64 = 0.05;
/// Quantities equal by symmetry agree to rounding of the arithmetic.
const SYMMETRY: f64 = 1e-12;
/// Relations that hold for the exact geometry hold to this for the URDF's numbers,
/// which are written to 1e-9 (m, rad).
const MODEL_ROUNDING: f64 = 1e-8;

fn case(model: &RigModel, px_mm: f64, py_mm: f64) -> (Vec<f64>, Vec<f64>) {
    let change: JointState = joint_change(
        &model.geometry,
        &Vector6::new(px_mm * 1e-3, py_mm * 1e-3, 0.0, 0.0, 0.0, 0.0),
    );
    (
        change.leg_length_m.iter().map(|d| d * 1e3).collect(),
        change.theta_rad.iter().map(|t| t.to_degrees()).collect(),
    )
}

fn assert_within(what: &str, twin: f64, thesis: f64, half_unit: f64) {
    assert!(
        (twin - thesis).abs() <= half_unit,
        "{what}: twin {twin:.6}, thesis {thesis} ± {half_unit}"
    );
}

#[test]
fn fig_2_5b_case1_px_100mm() {
    let (d, theta) = case(&common::sp100d(), 100.0, 0.0);
    assert_within("d1", d[0], 20.95, HALF_UNIT_2DP);
    assert_within("d2", d[1], -11.16, HALF_UNIT_2DP);
    assert_within("d3", d[2], 20.95, HALF_UNIT_2DP);
    assert!(theta[1].abs() <= SYMMETRY, "θ2 unchanged: {}", theta[1]);
    // Published 10.66° and −10.66°: the consistent value is 10.65° (see the test below).
    assert_within("θ1", theta[0], 10.65, HALF_UNIT_2DP);
    // ...and to the digit the README gives it, ±10.653°.
    assert_within("θ1", theta[0], 10.653, HALF_UNIT_3DP);
    assert!(
        (theta[0] + theta[2]).abs() <= SYMMETRY,
        "θ3 = −θ1 by mirror symmetry"
    );
}

#[test]
fn fig_2_5c_case2_py_100mm() {
    let (d, theta) = case(&common::sp100d(), 0.0, 100.0);
    // Published "d1 extended 8.2 mm": B1 sits at +120° (+Y side), so +Py brings T1
    // toward B1 and leg 1 shortens; the magnitude is as published.
    assert_within("d1", d[0], -8.2, HALF_UNIT_1DP);
    assert_within("d2", d[1], 10.49, HALF_UNIT_2DP);
    assert_within("d3", d[2], 28.47, HALF_UNIT_2DP);
    assert_within("θ1", theta[0], 6.198, HALF_UNIT_3DP);
    assert_within("θ2", theta[1], -12.25, HALF_UNIT_2DP);
    // Published −6.196°: legs 1 and 3 mirror each other in the XZ plane, which a Py
    // move preserves, so the signed θ3 equals θ1.
    assert!(
        (theta[2] - theta[0]).abs() <= SYMMETRY,
        "θ3 = θ1: {} vs {}",
        theta[2],
        theta[0]
    );
}

/// Why Case 1's published θ1 = 10.66° is a deviation: a θ swing is the tangential
/// displacement over the height, so tan θ1(Case 1) / tan θ2(Case 2) = 100 mm · sin 60°
/// / 100 mm for any height and any radial offset. The published pair cannot satisfy
/// that within its rounding, while the twin does exactly.
#[test]
fn fig_2_5bc_theta_ratio_is_sin_60_for_any_geometry() {
    let tan_ratio = |t1: f64, t2: f64| t1.to_radians().tan() / t2.to_radians().tan();
    let sin60 = 60f64.to_radians().sin();
    for model in [common::sp100d(), common::thesis_ch3()] {
        let (_, theta1) = case(&model, 100.0, 0.0);
        let (_, theta2) = case(&model, 0.0, 100.0);
        let ratio = tan_ratio(theta1[0], -theta2[1]);
        assert!(
            (ratio - sin60).abs() <= MODEL_ROUNDING,
            "{}: {ratio} vs {sin60}",
            model.name
        );
    }
    // The published values, moved anywhere inside their rounding, stay off sin 60°.
    let closest = tan_ratio(10.66 - HALF_UNIT_2DP, 12.25 + HALF_UNIT_2DP);
    assert!(
        closest > sin60,
        "the thesis's 10.66° and 12.25° give at least {closest:.5} > {sin60:.5}"
    );
}

#[test]
fn fig_2_5d_i_case3_pz_sine() {
    let model = common::sp100d();
    let samples = regress::case3_samples(&model, 401);
    let period_s = 2.0 * std::f64::consts::PI / 10.0;
    let half = (samples.len() - 1) / 2;
    for (k, (t, c)) in samples.iter().enumerate() {
        let d = c.leg_length_m;
        assert!(
            (d[0] - d[1]).abs() <= SYMMETRY && (d[1] - d[2]).abs() <= SYMMETRY,
            "legs change equally at t = {t}"
        );
        assert!(
            c.theta_rad.iter().all(|th| th.abs() <= SYMMETRY),
            "θ stays 0 at t = {t}"
        );
        if k < half {
            let (t2, c2) = &samples[k + half];
            assert!((t2 - t - period_s).abs() < 1e-12);
            assert!(
                (c2.leg_length_m[0] - d[0]).abs() <= SYMMETRY,
                "periodic with 2π/10 s"
            );
        }
    }
    // Up 100 mm lengthens each leg by almost 100 mm (the legs lean 12.5°).
    let longest = samples
        .iter()
        .map(|(_, c)| c.leg_length_m[0])
        .fold(f64::MIN, f64::max);
    assert!(
        longest > 0.09 && longest < 0.1,
        "largest change {longest} m"
    );
}

#[test]
fn regress_table_has_no_failure_and_exactly_the_documented_deviations() {
    let rows = regress::chapter2(&common::sp100d()).unwrap();
    let deviations: Vec<&str> = rows
        .iter()
        .filter(|r| r.verdict == Verdict::DocumentedDeviation)
        .map(|r| r.quantity.as_str())
        .collect();
    assert_eq!(
        deviations,
        [
            "Case 1 θ1 (deg)",
            "Case 1 θ3 (deg)",
            "Case 2 d1 (mm)",
            "Case 2 θ3 (deg)"
        ]
    );
    assert!(rows.iter().all(|r| r.verdict != Verdict::Fail), "{rows:#?}");
    assert_eq!(
        rows.iter().filter(|r| r.verdict == Verdict::Pass).count(),
        8 + 1 + 2
    );
}
