//! `twin ik`, `twin fk` and `twin calibrate`: the kinematics of one pose or one set of
//! joints, and the geometry fit to reference IK cases.

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde_json::json;

use super::parse_six;
use twin::model::RigModel;
use twin::model::calibrate;
use twin::model::kinematics::{self, MAX_CONDITION_NUMBER, Pose};

pub fn ik(model: &RigModel, pose_text: &str, as_json: bool) -> Result<()> {
    let g = &model.geometry;
    let change = Pose::change_from_mm_deg(parse_six(
        "--pose",
        "PX,PY,PZ mm, ROLL,PITCH,YAW deg",
        pose_text,
    )?);
    let pose = g.home.offset_by(&change);
    let home = kinematics::inverse(g, &g.home);
    let q = kinematics::inverse(g, &pose);
    let condition_number = kinematics::condition_number(g, &kinematics::jacobian(g, &pose));
    if condition_number > MAX_CONDITION_NUMBER {
        bail!(
            "pose {pose_text} is singular: Jacobian condition number {condition_number:.3e} exceeds {MAX_CONDITION_NUMBER:.1e}"
        );
    }
    kinematics::check_limits(model, &q)
        .with_context(|| format!("pose {pose_text} is unreachable"))?;
    let length_change_mm: Vec<f64> = (0..3)
        .map(|i| (q.leg_length_m[i] - home.leg_length_m[i]) * 1e3)
        .collect();
    let theta_deg: Vec<f64> = q.theta_rad.iter().map(|t| t.to_degrees()).collect();
    let theta_change_deg: Vec<f64> = (0..3)
        .map(|i| (q.theta_rad[i] - home.theta_rad[i]).to_degrees())
        .collect();
    let passive_deg: Vec<f64> = q.passive_rad.iter().map(|t| t.to_degrees()).collect();
    if as_json {
        let out = json!({
            "pose_change_mm_deg": pose_text.split(',').map(|s| s.trim().parse::<f64>().unwrap_or(f64::NAN)).collect::<Vec<_>>(),
            "leg_length_m": q.leg_length_m,
            "leg_length_change_mm": length_change_mm,
            "theta_deg": theta_deg,
            "theta_change_deg": theta_change_deg,
            "passive_deg": passive_deg,
            "condition_number": condition_number,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!(
            "pose change from home: {pose_text} (mm, deg); Jacobian condition number {condition_number:.2}"
        );
        println!(
            "{:<5} {:>14} {:>14} {:>12} {:>14}",
            "leg", "length (m)", "Δlength (mm)", "θ (deg)", "passive (deg)"
        );
        for i in 0..3 {
            println!(
                "{:<5} {:>14.6} {:>+14.3} {:>+12.4} {:>+14.4}",
                i + 1,
                q.leg_length_m[i],
                length_change_mm[i],
                theta_deg[i],
                passive_deg[i]
            );
        }
    }
    Ok(())
}

pub fn fk(model: &RigModel, joints_text: &str, as_json: bool) -> Result<()> {
    let g = &model.geometry;
    let change = Pose::change_from_mm_deg(parse_six(
        "--joints",
        "DL1,DL2,DL3 mm, DTH1,DTH2,DTH3 deg",
        joints_text,
    )?);
    let target = kinematics::inverse(g, &g.home).q() + change;
    kinematics::check_actuated(model, &target)
        .with_context(|| format!("joints {joints_text} are unreachable"))?;
    let solution = kinematics::forward(g, &target, &g.home)
        .with_context(|| format!("joints {joints_text}"))?;
    let q = kinematics::inverse(g, &solution.pose);
    kinematics::check_limits(model, &q)
        .with_context(|| format!("joints {joints_text} are unreachable"))?;
    let x = solution.pose.to_vector() - g.home.to_vector();
    let pose = [
        x[0] * 1e3,
        x[1] * 1e3,
        x[2] * 1e3,
        x[3].to_degrees(),
        x[4].to_degrees(),
        x[5].to_degrees(),
    ];
    if as_json {
        let out = json!({ "pose": pose, "residual": solution.residual, "iterations": solution.iterations });
        println!("{}", serde_json::to_string_pretty(&out)?);
    } else {
        println!("pose change from home (PX, PY, PZ mm; ROLL, PITCH, YAW deg):");
        println!(
            "{:+.4}, {:+.4}, {:+.4}, {:+.5}, {:+.5}, {:+.5}",
            pose[0], pose[1], pose[2], pose[3], pose[4], pose[5]
        );
        println!(
            "joint residual {:.2e} after {} Newton iterations",
            solution.residual, solution.iterations
        );
    }
    Ok(())
}

pub fn calibrate_cmd(model: &RigModel, cases_path: &Path, as_json: bool) -> Result<()> {
    let cases = calibrate::read_cases(cases_path)?;
    let c = calibrate::calibrate(&model.geometry, &cases)
        .with_context(|| format!("calibrating to {}", cases_path.display()))?;
    if as_json {
        let residuals: Vec<_> = c
            .residuals
            .iter()
            .map(|r| {
                json!({
                    "case": r.case, "figure": r.figure, "quantity": r.quantity.symbol(), "unit": r.quantity.unit(),
                    "published": r.published.text, "fitted": r.fitted, "residual_half_units": r.normalized, "rejected": r.rejected,
                })
            })
            .collect();
        let out = json!({
            "base_radius_m": c.base_radius_m,
            "radial_offset_m": c.radial_offset_m,
            "top_radius_m": c.base_radius_m - c.radial_offset_m,
            "home_height_m": c.home_height_m,
            "residuals": residuals,
        });
        println!("{}", serde_json::to_string_pretty(&out)?);
        return Ok(());
    }
    println!(
        "calibrated to {} ({} cases)",
        cases_path.display(),
        cases.len()
    );
    println!("  base radius R (kept)    {:.6} m", c.base_radius_m);
    println!(
        "  radial offset R − r     {:.6} m  (top radius r = {:.6} m)",
        c.radial_offset_m,
        c.base_radius_m - c.radial_offset_m
    );
    println!("  home height h           {:.6} m", c.home_height_m);
    println!();
    println!(
        "{:<8} {:<12} {:<8} {:>10} {:>12} {:>12}",
        "case", "figure", "value", "published", "fitted", "half-units"
    );
    for r in &c.residuals {
        println!(
            "{:<8} {:<12} {:<8} {:>10} {:>12.4} {:>+12.2}  {}",
            r.case,
            r.figure,
            format!("{} ({})", r.quantity.symbol(), r.quantity.unit()),
            r.published.text,
            r.fitted,
            r.normalized,
            if r.rejected {
                "rejected: inconsistent with the others"
            } else {
                ""
            }
        );
    }
    Ok(())
}
