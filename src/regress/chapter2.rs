//! Chapter 2's regressions (Fig. 2.5): the twelve published IK numbers of Cases 1 and 2
//! against the calibrated geometry, with the documented deviations, and Case 3's
//! periodic heave.

use std::f64::consts::PI;

use nalgebra::Vector6;

use super::rows::{Row, Verdict};
use crate::model::RigModel;
use crate::model::calibrate::{self, Calibration, CalibrationError};
use crate::model::kinematics;

/// The thesis's Fig. 2.5(b), 2.5(c) IK cases as published (`assets/thesis/ik_cases.toml`).
pub const THESIS_IK_CASES: &str = include_str!("../../assets/thesis/ik_cases.toml");

/// Published values that contradict the others, with the reason: (case, quantity, reason).
pub const DOCUMENTED_DEVIATIONS: &[(&str, &str, &str)] = &[
    (
        "Case 1",
        "θ1",
        "tan θ1(Case 1)/tan θ2(Case 2) = sin 60° for any height; 10.66° with 12.25° gives 0.8672, not 0.8660",
    ),
    (
        "Case 1",
        "θ3",
        "mirror of θ1: tan θ3(Case 1)/tan θ2(Case 2) = sin 60° for any height; 10.66° with 12.25° gives 0.8672",
    ),
    (
        "Case 2",
        "d1",
        "published as extended; B1 is on the +Y side (+120°), so +Py brings T1 toward it: leg 1 shortens by 8.2 mm",
    ),
    (
        "Case 2",
        "θ3",
        "legs 1 and 3 mirror in the XZ plane, so a Py move turns θ3 = θ1 (signed); eq. 2.7's unsigned acos lost the sign",
    ),
];

/// Reproduces the chapter-2 inverse-kinematics figures with `model`.
pub fn chapter2(model: &RigModel) -> Result<Vec<Row>, CalibrationError> {
    let cases = calibrate::parse_cases(THESIS_IK_CASES, "assets/thesis/ik_cases.toml")
        .expect("the embedded thesis cases are valid (tested)");
    let calibration = calibrate::calibrate(&model.geometry, &cases)?;
    let mut rows = ik_case_rows(model, &cases, &calibration);
    rows.push(geometry_row(model, &calibration));
    rows.extend(case3_rows(model));
    Ok(rows)
}

pub(super) fn ik_case_rows(
    model: &RigModel,
    cases: &[calibrate::Case],
    calibration: &Calibration,
) -> Vec<Row> {
    let mut rows = Vec::new();
    let mut residuals = calibration.residuals.iter();
    for case in cases {
        let change = calibrate::joint_change(&model.geometry, &case.pose_change);
        for (quantity, published) in &case.values {
            let rejected = residuals.next().is_some_and(|r| r.rejected);
            let twin = quantity.of(&change);
            let deviation = twin - published.value;
            let documented = DOCUMENTED_DEVIATIONS
                .iter()
                .find(|(c, q, _)| *c == case.name && *q == quantity.symbol())
                .map(|(_, _, reason)| *reason);
            let (verdict, reason) = if deviation.abs() <= published.half_unit {
                (Verdict::Pass, String::new())
            } else {
                match (documented, rejected) {
                    (Some(reason), true) => (Verdict::DocumentedDeviation, reason.to_string()),
                    (Some(_), false) => (
                        Verdict::Fail,
                        "documented as a deviation, but the calibration finds it consistent".into(),
                    ),
                    (None, _) => (
                        Verdict::Fail,
                        format!("beyond the thesis's rounding ±{}", published.half_unit),
                    ),
                }
            };
            let decimals = published.text.split_once('.').map_or(0, |(_, f)| f.len()) + 1;
            rows.push(Row {
                figure: case.figure.clone(),
                quantity: format!("{} {} ({})", case.name, quantity.symbol(), quantity.unit()),
                thesis: published.text.clone(),
                twin: format!("{twin:+.decimals$}"),
                deviation: format!("{deviation:+.decimals$}"),
                verdict,
                reason,
            });
        }
    }
    rows
}

/// The model's R − r and h must be the ones calibration recovers from the cases.
pub(super) fn geometry_row(model: &RigModel, calibration: &Calibration) -> Row {
    /// The URDF writes lengths to the micrometre.
    const URDF_PRECISION_M: f64 = 1e-6;
    let g = &model.geometry;
    let (da, dh) = (
        g.radial_offset_m() - calibration.radial_offset_m,
        g.home_height_m() - calibration.home_height_m,
    );
    let pass = da.abs() <= URDF_PRECISION_M && dh.abs() <= URDF_PRECISION_M;
    Row {
        figure: "Fig. 2.5(b,c)".into(),
        quantity: "model geometry R − r, h (mm) = calibrated".into(),
        thesis: format!(
            "{:.3}, {:.3}",
            calibration.radial_offset_m * 1e3,
            calibration.home_height_m * 1e3
        ),
        twin: format!(
            "{:.3}, {:.3}",
            g.radial_offset_m() * 1e3,
            g.home_height_m() * 1e3
        ),
        deviation: format!("{:+.4}, {:+.4}", da * 1e3, dh * 1e3),
        verdict: if pass { Verdict::Pass } else { Verdict::Fail },
        reason: if pass {
            String::new()
        } else {
            "the model's geometry is not the calibrated one".into()
        },
    }
}

/// Case 3, Fig. 2.5(d–i): Pz = 100 sin(10t) mm about home. The three legs change
/// equally and periodically; the three θ stay at zero.
pub fn case3_samples(model: &RigModel, samples: usize) -> Vec<(f64, kinematics::JointState)> {
    let period_s = 2.0 * PI / 10.0;
    (0..samples)
        .map(|k| {
            let t = 2.0 * period_s * k as f64 / (samples - 1) as f64;
            let dz = 0.1 * (10.0 * t).sin();
            (
                t,
                calibrate::joint_change(
                    &model.geometry,
                    &Vector6::new(0.0, 0.0, dz, 0.0, 0.0, 0.0),
                ),
            )
        })
        .collect()
}

/// Equal to this (m or rad) means equal: the spread of a symmetric computation.
pub(super) const SYMMETRY_M_RAD: f64 = 1e-12;

pub(super) fn case3_rows(model: &RigModel) -> Vec<Row> {
    let samples = case3_samples(model, 257);
    let spread = samples
        .iter()
        .map(|(_, c)| {
            let d = c.leg_length_m;
            d.iter().fold(f64::MIN, |a, &b| a.max(b)) - d.iter().fold(f64::MAX, |a, &b| a.min(b))
        })
        .fold(0.0, f64::max);
    let half = (samples.len() - 1) / 2;
    let periodic = (0..half)
        .map(|k| (samples[k].1.leg_length_m[0] - samples[k + half].1.leg_length_m[0]).abs())
        .fold(0.0, f64::max);
    let (min, max) = samples
        .iter()
        .fold((f64::MAX, f64::MIN), |(lo, hi), (_, c)| {
            (lo.min(c.leg_length_m[0]), hi.max(c.leg_length_m[0]))
        });
    let theta = samples
        .iter()
        .flat_map(|(_, c)| c.theta_rad)
        .fold(0.0, |a: f64, b| a.max(b.abs()));
    let verdict = |ok: bool| if ok { Verdict::Pass } else { Verdict::Fail };
    vec![
        Row {
            figure: "Fig. 2.5(d–f)".into(),
            quantity: "Case 3 d1, d2, d3 (mm)".into(),
            thesis: "equal, periodic".into(),
            twin: format!("{:+.2} … {:+.2}", min * 1e3, max * 1e3),
            deviation: format!(
                "spread {:.1e}, period mismatch {:.1e}",
                spread * 1e3,
                periodic * 1e3
            ),
            verdict: verdict(
                spread <= SYMMETRY_M_RAD && periodic <= SYMMETRY_M_RAD && max > 0.0 && min < 0.0,
            ),
            reason: String::new(),
        },
        Row {
            figure: "Fig. 2.5(g–i)".into(),
            quantity: "Case 3 θ1, θ2, θ3 (deg)".into(),
            thesis: "unchanged".into(),
            twin: format!("|θ| ≤ {:.1e}", theta.to_degrees()),
            deviation: format!("{:.1e}", theta.to_degrees()),
            verdict: verdict(theta <= SYMMETRY_M_RAD),
            reason: String::new(),
        },
    ]
}
