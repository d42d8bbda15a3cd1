//! The `twin` commands, one file per group; `main.rs` parses the command line and
//! dispatches here. What several commands share is below: the six-number flags, the
//! model, the pipeline's stages 1–3 with the refusal of an unsafe plan, and figures
//! drawn into a run's folder.

pub mod compare;
pub mod iterate;
pub mod kinematics;
pub mod pipeline;
pub mod regress;
pub mod rehearse;
pub mod scenario;
pub mod sweep;
pub mod tune;

use std::path::Path;

use anyhow::{Context, Result, bail};

use twin::model::RigModel;
use twin::output::plots::Figure;
use twin::output::run_dir::RunDir;
use twin::pipeline::profile::{self, Trajectory};
use twin::pipeline::setpoints::{self, Plan};
use twin::scenario::Scenario;
use twin::study::cost::Cost;
use twin::study::cost::short;

/// Parses "a,b,c,d,e,f" into six finite numbers; `flag` and `names` word the errors.
pub fn parse_six(flag: &str, names: &str, text: &str) -> Result<[f64; 6]> {
    let items: Vec<&str> = text.split(',').map(str::trim).collect();
    if items.len() != 6 {
        bail!(
            "{flag} \"{text}\": expected 6 comma-separated numbers ({names}), got {}",
            items.len()
        );
    }
    let mut out = [0.0; 6];
    for (k, item) in items.iter().enumerate() {
        out[k] = match item.parse::<f64>() {
            Ok(v) if v.is_finite() => v,
            _ => bail!(
                "{flag} \"{text}\": item {} \"{item}\" is not a finite number",
                k + 1
            ),
        };
    }
    Ok(out)
}

/// A scenario file and the overlays laid over it (`--overlay`, such as the
/// `fitted.toml` `twin compare` writes).
#[derive(Clone, Copy)]
pub struct ScenarioFile<'a> {
    /// The scenario.
    pub path: &'a Path,
    /// Its overlays, in order.
    pub overlays: &'a [std::path::PathBuf],
}

impl ScenarioFile<'_> {
    /// The scenario with its overlays.
    pub fn load(&self) -> Result<Scenario> {
        Ok(Scenario::load_with(self.path, self.overlays)?)
    }
}

pub fn load_model(path: &Path) -> Result<RigModel> {
    Ok(RigModel::load(path)?)
}

/// Stages 1–3 of the pipeline for a scenario file.
pub fn plan_scenario(model: &RigModel, path: &Path) -> Result<(Scenario, Trajectory, Plan)> {
    let scenario = Scenario::load(path)?;
    let cost = twin::study::cost::estimate(
        model,
        &scenario,
        scenario.profile.duration_s,
        twin::study::Options {
            budget: false,
            frames_per_s: 0.0,
            convergence: false,
        },
    );
    cost.check(&format!(
        "{}: profile.duration_s = {} at profile.sample_interval_ms = {}",
        path.display(),
        short(scenario.profile.duration_s),
        short(scenario.profile.sample_interval_s * 1e3)
    ))
    .map_err(anyhow::Error::msg)?;
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
        .with_context(|| path.display().to_string())?;
    let plan = setpoints::plan(
        model,
        &trajectory,
        scenario.controller.planning_interval_s(),
    );
    Ok((scenario, trajectory, plan))
}

/// Refuses a plan that breaks a limit or makes parts clash: it must never reach the
/// actuators, simulated or real.
pub fn refuse_unsafe(path: &Path, what: &str, plan: &Plan) -> Result<()> {
    if let Some(first) = plan.violations.first() {
        bail!(
            "{}: refused to {what}: {} limit violation(s), the first: {first} (see `twin check`)",
            path.display(),
            plan.violations.len()
        );
    }
    if let Some(first) = plan.clashes.first() {
        bail!(
            "{}: refused to {what}: {} interference(s), the first: {first} (see `twin check`)",
            path.display(),
            plan.clashes.len()
        );
    }
    Ok(())
}

/// Draws `figures` into the run's folder and lists them; says so on `out`.
pub fn write_figures(
    run: &mut RunDir,
    figures: &[Figure],
    mut out: impl std::io::Write,
) -> Result<()> {
    let written = twin::output::plots::render_all(figures, run.path())?;
    for path in &written {
        if let Some(name) = path.file_name() {
            run.add(name.to_string_lossy());
        }
    }
    writeln!(
        out,
        "{} figures in {}",
        written.len(),
        run.target().display()
    )?;
    Ok(())
}

/// A long run's progress bar (physics steps against the estimate), drawn on standard
/// error while the run lasts; nothing is drawn when standard error is not a terminal.
pub struct Progress {
    stop: std::sync::Arc<std::sync::atomic::AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    /// For a long run, says the estimate `cost` (`what` names the keys that set the
    /// run's size) and starts the bar.
    pub fn start(cost: &Cost, what: &str) -> Option<Self> {
        if !cost.is_long() {
            return None;
        }
        eprintln!("{what}: estimated {cost}");
        let bar = indicatif::ProgressBar::new(cost.physics_steps).with_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% physics steps, {elapsed} of about {duration}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let base = twin::physics::steps_taken();
        let thread = {
            let stop = stop.clone();
            std::thread::spawn(move || {
                while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                    bar.set_position(twin::physics::steps_taken() - base);
                    std::thread::sleep(std::time::Duration::from_millis(200));
                }
                bar.finish_and_clear();
            })
        };
        Some(Self {
            stop,
            thread: Some(thread),
        })
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
