//! `twin check`, `twin export` and `twin sim`: the pipeline without physics, the
//! set-point table for the real card, and the physics twin's fidelity on a scenario.

use std::path::Path;

use anyhow::{Context, Result, bail};

use super::{plan_scenario, refuse_unsafe};
use twin::model::RigModel;
use twin::model::kinematics;
use twin::physics::{self, SimRig};
use twin::pipeline::profile;

pub fn check_cmd(model: &RigModel, path: &Path) -> Result<bool> {
    let (scenario, trajectory, plan) = plan_scenario(model, path)?;
    let n = trajectory.samples.len();
    println!(
        "scenario `{}`: {} s, {n} samples at {} ms, {} set-points at {} ms (card plays them at {} ms)",
        scenario.name,
        scenario.profile.duration_s,
        scenario.profile.sample_interval_s * 1e3,
        plan.setpoints.points.len(),
        plan.setpoints.interval_s * 1e3,
        scenario.controller.actual_interval_s * 1e3,
    );
    println!(
        "{:<18} {:>14} {:>14} {:>18}",
        "joint", "peak |Δq|", "peak speed", "peak acceleration"
    );
    for c in 0..6 {
        let (scale, unit) = if c < 3 {
            (1e3, "mm")
        } else {
            (1f64.to_degrees(), "deg")
        };
        let peak = plan
            .setpoints
            .points
            .iter()
            .fold(0.0f64, |m, row| m.max(row[c].abs()));
        println!(
            "{:<18} {:>11.3} {unit:<3}{:>10.3} {unit}/s {:>12.3} {unit}/s²",
            plan.setpoints.joints[c],
            peak * scale,
            plan.peak_velocity[c] * scale,
            plan.peak_acceleration[c] * scale,
        );
    }
    for d in profile::drift(&trajectory) {
        let (scale, unit) = if d.coordinate.starts_with('P') {
            (1e3, "mm")
        } else {
            (1f64.to_degrees(), "deg")
        };
        println!(
            "warning: {} drifts {:+.3} {unit} over the run (its mean rate is more than half its swing of ±{:.3} {unit}/s): the integrated profile runs away (give the matching initial velocity, or command a cosine)",
            d.coordinate,
            d.drift * scale,
            d.rate_swing * scale
        );
    }
    if plan.clashes.is_empty() {
        println!(
            "interference: none ({} mm clearance)",
            model.interference_clearance_m * 1e3
        );
    } else {
        println!("interference: {} clash(es)", plan.clashes.len());
        for c in &plan.clashes {
            println!("  {c}");
        }
    }
    if plan.violations.is_empty() {
        println!("limits: none broken");
    } else {
        println!("limits: {} broken", plan.violations.len());
        for v in &plan.violations {
            println!("  {v}");
        }
    }
    Ok(plan.violations.is_empty() && plan.clashes.is_empty())
}

pub fn export_cmd(model: &RigModel, path: &Path, out: &Path) -> Result<()> {
    let (scenario, trajectory, plan) = plan_scenario(model, path)?;
    refuse_unsafe(path, &format!("export {}", out.display()), &plan)?;
    let c = &scenario.controller;
    let card = scenario.card(model, &trajectory, &plan.setpoints);
    // Write beside the target and rename, so that a failure leaves no half-written table.
    let partial = twin::output::run_dir::Partial::new(out);
    let file = std::fs::File::create(partial.path())
        .with_context(|| format!("cannot create {}", partial.path().display()))?;
    plan.setpoints
        .write_csv(std::io::BufWriter::new(file), card.feedforward_points())
        .with_context(|| format!("cannot write {}", out.display()))?;
    partial
        .commit()
        .with_context(|| format!("cannot move the table to {}", out.display()))?;
    println!(
        "wrote {} set-points every {} ms of the profile{} to {}",
        plan.setpoints.points.len(),
        plan.setpoints.interval_s * 1e3,
        if c.model_feedforward {
            ", with the model feed-forward efforts"
        } else {
            ""
        },
        out.display()
    );
    if c.retime {
        println!(
            "re-timed for the card's measured {} ms: load it with the commanded contour interval, {} ms; the card, playing it at its real pace, follows the profile on time",
            c.actual_interval_s * 1e3,
            c.contour_interval_s * 1e3
        );
    }
    Ok(())
}

/// The physics run's estimate, refused if it would not fit, and its progress on a long
/// run, as `twin scenario` gives them.
fn physics_progress(
    model: &RigModel,
    scenario: &twin::scenario::Scenario,
    path: &Path,
    duration_s: f64,
) -> Result<Option<super::Progress>> {
    let cost = twin::study::cost::estimate(
        model,
        scenario,
        duration_s,
        twin::study::Options {
            budget: false,
            frames_per_s: 0.0,
            convergence: false,
        },
    );
    let size = format!(
        "{}: profile.duration_s = {} at simulation.dt_ms = {}",
        path.display(),
        twin::study::cost::short(scenario.profile.duration_s),
        twin::study::cost::short(scenario.simulation.dt_s * 1e3)
    );
    cost.check(&size).map_err(anyhow::Error::msg)?;
    Ok(super::Progress::start(&cost, &size))
}

pub fn sim_cmd(model: &RigModel, path: &Path) -> Result<bool> {
    let (scenario, trajectory, plan) = plan_scenario(model, path)?;
    refuse_unsafe(path, "simulate", &plan)?;
    let g = &model.geometry;
    let card = scenario.card(model, &trajectory, &plan.setpoints);
    let start = trajectory.samples[0].pose;
    let mut rig = SimRig::new(model, &start, scenario.simulation)
        .with_context(|| path.display().to_string())?;
    let progress = physics_progress(model, &scenario, path, card.duration_s())?;
    let wall = std::time::Instant::now();
    let run = physics::simulate(&mut rig, &card, card.duration_s());
    let elapsed = wall.elapsed();
    drop(progress);
    let home = kinematics::inverse(g, &g.home);
    let mut fk_worst = 0.0f64;
    let mut track_sq = 0.0;
    let mut track_max = 0.0f64;
    for s in &run.samples {
        let mut q = home.q();
        for c in 0..6 {
            q[c] = s.report.position[c] + if c < 3 { home.leg_length_m[c] } else { 0.0 };
        }
        if let Ok(fk) = kinematics::forward(g, &q, &s.plate) {
            fk_worst = fk_worst.max((fk.pose.position_m - s.plate.position_m).norm());
        }
        // The command at the time the card plays: sample k of the command is played at
        // k · actual interval, so compare with the played set-point's pose.
        let sp = s.setpoint;
        let mut q_sp = home.q();
        for c in 0..6 {
            q_sp[c] = sp[c] + if c < 3 { home.leg_length_m[c] } else { 0.0 };
        }
        if let Ok(fk) = kinematics::forward(g, &q_sp, &s.plate) {
            let e = (fk.pose.position_m - s.plate.position_m).norm();
            track_sq += e * e;
            track_max = track_max.max(e);
        }
    }
    let n = run.samples.len().max(1) as f64;
    println!(
        "scenario `{}` on the physics twin: {} steps of {} ms ({:.3} s simulated) in {:.2} s wall ({:.1} µs a step)",
        scenario.name,
        run.samples.len(),
        scenario.simulation.dt_s * 1e3,
        run.samples.len() as f64 * scenario.simulation.dt_s,
        elapsed.as_secs_f64(),
        elapsed.as_secs_f64() * 1e6 / n
    );
    println!(
        "  loop-closure gap, largest        {:.3e} m",
        run.max_closure_gap_m()
    );
    println!("  FK of encoders vs plate, largest {:.3e} m", fk_worst);
    println!(
        "  plate vs card set-point          {:.3} mm RMS, {:.3} mm largest",
        (track_sq / n).sqrt() * 1e3,
        track_max * 1e3
    );
    // At rest at the start pose: the settled efforts against virtual work, and the noise
    // floor of the plate-acceleration readout.
    let mut hold = SimRig::new(model, &start, scenario.simulation)
        .with_context(|| path.display().to_string())?;
    let setpoint = card.setpoint(0.0);
    let (mut last, mut noise_sq, mut noise_n) = (None, 0.0, 0usize);
    for k in 0..1000 {
        let r = hold.step(&setpoint, &[0.0; 6])?;
        if k >= 500 {
            noise_sq += r.plate.accel_at(&nalgebra::Vector3::zeros()).norm_squared();
            noise_n += 1;
        }
        last = Some(r);
    }
    if let Some(worst) = last.and_then(|r| {
        physics::static_error(
            model,
            &hold.plate_pose(),
            &r.effort,
            scenario.simulation.gravity_m_s2,
        )
    }) {
        println!(
            "  static efforts vs virtual work   {worst:.2e} of the largest (at rest at the start pose)"
        );
    }
    println!(
        "  plate-acceleration noise at rest {:.2e} m/s² RMS",
        (noise_sq / noise_n.max(1) as f64).sqrt()
    );
    let saturated = run.saturated_steps();
    for (c, count) in saturated.iter().enumerate() {
        if *count > 0 {
            println!(
                "  warning: {} saturated (effort or velocity) in {count} steps",
                plan.setpoints.joints[c]
            );
        }
    }
    if saturated.iter().all(|&c| c == 0) {
        println!("  saturation: none");
    }
    if let Some(e) = &run.error {
        bail!(
            "{}: the simulation stopped: {e} (kept {} steps)",
            path.display(),
            run.samples.len()
        );
    }
    Ok(true)
}

pub fn expected_cmd(model: &RigModel, path: &Path, out: &Path) -> Result<()> {
    let scenario = twin::scenario::Scenario::load(path)?;
    let rows = twin::study::expected_record(&scenario, &model.geometry.home)
        .with_context(|| path.display().to_string())?;
    twin::output::run_dir::write_atomically(out, &twin::output::report::expected_daq_csv(&rows))
        .with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "wrote {} samples of what the sensor should read (DAQ at {} Hz, the known bandwidth applied, physical units and volts) to {}",
        rows.len(),
        scenario
            .sensor
            .as_ref()
            .map_or(0.0, |s| s.daq.sample_rate_hz),
        out.display()
    );
    Ok(())
}
