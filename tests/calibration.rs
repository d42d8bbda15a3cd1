//! `twin calibrate` (module `twin::model::calibrate`): the least-squares fit of R − r and h
//! to reference IK cases. It recovers a known geometry from values printed at the
//! thesis's precision, rejects exactly the values no geometry can match, and recovers
//! from the thesis's Fig. 2.5(b), (c) cases the geometry that models/sp100d.urdf holds.

mod common;

use twin::model::calibrate::{self, Quantity, joint_change};
use twin::regress::THESIS_IK_CASES;

/// models/sp100d.urdf writes the geometry to the micrometre.
const URDF_PRECISION_M: f64 = 1e-6;

/// Writes the cases the way the thesis prints them (two decimals) for a rig with the
/// given R − r and h, so that calibrating to them must find that rig again.
fn synthetic_cases(radial_offset_m: f64, home_height_m: f64, corrupt_d2_of_case_b: bool) -> String {
    let model = common::sp100d();
    let truth = model
        .geometry
        .with_radial_offset_and_height(radial_offset_m, home_height_m)
        .unwrap();
    let mut text = String::new();
    for (name, pose_mm_deg) in [
        ("A", [100.0, 0.0, 0.0, 0.0, 0.0, 0.0]),
        ("B", [0.0, 100.0, 0.0, 0.0, 0.0, 0.0]),
        ("C", [0.0, 0.0, 0.0, 5.0, 0.0, 0.0]),
    ] {
        let m = pose_mm_deg;
        let change = joint_change(
            &truth,
            &twin::model::kinematics::Pose::change_from_mm_deg(m),
        );
        let mut d: Vec<String> = (1..=3)
            .map(|leg| format!("\"{:+.2}\"", Quantity::LegLengthChange(leg).of(&change)))
            .collect();
        let t: Vec<String> = (1..=3)
            .map(|leg| format!("\"{:+.2}\"", Quantity::ThetaChange(leg).of(&change)))
            .collect();
        if corrupt_d2_of_case_b && name == "B" {
            d[1] = "\"+99.00\"".into();
        }
        text += &format!(
            "[[case]]\nname = \"{name}\"\nfigure = \"synthetic\"\npose_change_mm_deg = {m:?}\nleg_length_change_mm = [{}]\ntheta_change_deg = [{}]\n\n",
            d.join(", "),
            t.join(", ")
        );
    }
    text
}

#[test]
fn recovers_a_known_geometry_from_rounded_values() {
    let cases =
        calibrate::parse_cases(&synthetic_cases(0.12, 0.5, false), "synthetic.toml").unwrap();
    let model = common::sp100d();
    let fit = calibrate::calibrate(&model.geometry, &cases).unwrap();
    // Two-decimal values pin the geometry to well under a millimetre.
    assert!(
        (fit.radial_offset_m - 0.12).abs() < 2e-4,
        "R − r = {}",
        fit.radial_offset_m
    );
    assert!(
        (fit.home_height_m - 0.5).abs() < 2e-4,
        "h = {}",
        fit.home_height_m
    );
    assert!(
        fit.residuals
            .iter()
            .all(|r| !r.rejected && r.normalized.abs() <= 1.0)
    );
}

#[test]
fn rejects_exactly_the_corrupted_value() {
    let cases =
        calibrate::parse_cases(&synthetic_cases(0.12, 0.5, true), "synthetic.toml").unwrap();
    let fit = calibrate::calibrate(&common::sp100d().geometry, &cases).unwrap();
    let rejected: Vec<(String, String)> = fit
        .residuals
        .iter()
        .filter(|r| r.rejected)
        .map(|r| (r.case.clone(), r.quantity.symbol()))
        .collect();
    assert_eq!(rejected, [("B".to_string(), "d2".to_string())]);
    assert!((fit.radial_offset_m - 0.12).abs() < 2e-4 && (fit.home_height_m - 0.5).abs() < 2e-4);
}

#[test]
fn thesis_cases_give_the_model_geometry() {
    let cases = calibrate::parse_cases(THESIS_IK_CASES, "ik_cases.toml").unwrap();
    let model = common::sp100d();
    // Start far from the answer: the fit must not depend on the model it starts from.
    let start = model
        .geometry
        .with_radial_offset_and_height(0.05, 0.4)
        .unwrap();
    let fit = calibrate::calibrate(&start, &cases).unwrap();
    assert!((fit.radial_offset_m - model.geometry.radial_offset_m()).abs() <= URDF_PRECISION_M);
    assert!((fit.home_height_m - model.geometry.home_height_m()).abs() <= URDF_PRECISION_M);
    assert_eq!(fit.residuals.iter().filter(|r| r.rejected).count(), 4);
}

#[test]
fn bad_case_files_are_refused_with_file_case_and_key() {
    let err = calibrate::parse_cases(
        &THESIS_IK_CASES.replace("\"-11.16\"", "\"-11,16\""),
        "c.toml",
    )
    .unwrap_err();
    assert_eq!(
        err.to_string(),
        "c.toml: case `Case 1`: leg_length_change_mm[1] = \"-11,16\" is not a decimal number; expected a string such as \"20.95\" written as published"
    );
    let err = calibrate::parse_cases(
        &THESIS_IK_CASES.replace("theta_change_deg", "theta_deg"),
        "c.toml",
    )
    .unwrap_err();
    assert!(
        err.to_string().starts_with("c.toml: ") && err.to_string().contains("theta_deg"),
        "{err}"
    );
    let err = calibrate::read_cases(std::path::Path::new("missing.toml")).unwrap_err();
    assert!(
        err.to_string().starts_with("missing.toml: cannot read"),
        "{err}"
    );
}
