//! `twin tune`: the servos' feed-forward (and PD) gains for a scenario.

use std::path::Path;

use anyhow::{Result, anyhow};

use super::{plan_scenario, refuse_unsafe};
use twin::model::RigModel;
use twin::pipeline::card::ServoGains;

pub fn tune_cmd(model: &RigModel, path: &Path, pd: bool) -> Result<()> {
    let (scenario, trajectory, plan) = plan_scenario(model, path)?;
    refuse_unsafe(path, "tune", &plan)?;
    let wall = std::time::Instant::now();
    let t = twin::study::tune::tune(model, &scenario, trajectory, &plan, pd)
        .map_err(|e| anyhow!("{}: {e}", path.display()))?;
    println!(
        "tuned the servos of {} on its {} s profile ({} runs of the physics twin, {:.1} s):",
        path.display(),
        scenario.profile.duration_s,
        t.runs,
        wall.elapsed().as_secs_f64()
    );
    println!("{:<26} {:>14} {:>14}", "", "before", "after");
    for (key, before, after) in rows(&t.before, &t.after) {
        println!("{key:<26} {before:>14.5} {after:>14.5}");
    }
    println!(
        "{:<26} {:>14.3} {:>14.3}",
        "plate tracking RMS (µm)",
        t.before_rms_m * 1e6,
        t.after_rms_m * 1e6
    );
    println!("\nto use them, put into the scenario:\n[controller.servo]");
    for (key, _, after) in rows(&t.before, &t.after) {
        println!("{key} = {after}");
    }
    Ok(())
}

/// Each gain's scenario key, before and after.
fn rows(before: &ServoGains, after: &ServoGains) -> Vec<(&'static str, f64, f64)> {
    let pick = |g: &ServoGains| {
        [
            ("prismatic_kp_n_m", g.prismatic_kp_n_m),
            ("prismatic_kd_n_s_m", g.prismatic_kd_n_s_m),
            ("revolute_kp_nm_rad", g.revolute_kp_nm_rad),
            ("revolute_kd_nm_s_rad", g.revolute_kd_nm_s_rad),
            ("prismatic_ka_n_s2_m", g.prismatic_ka_n_s2_m),
            ("revolute_ka_nm_s2_rad", g.revolute_ka_nm_s2_rad),
        ]
    };
    pick(before)
        .into_iter()
        .zip(pick(after))
        .map(|((key, b), (_, a))| (key, b, a))
        .collect()
}
