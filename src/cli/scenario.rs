//! `twin scenario`: the sensor test rehearsed, its files, figures, recording and the
//! printed comparison and error budget.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

use super::write_figures;
use twin::model::RigModel;
use twin::output::report;
use twin::output::run_dir::RunDir;
use twin::study;
use twin::study::cost::short;

pub fn scenario_cmd(
    model: &RigModel,
    file: super::ScenarioFile,
    out: Option<PathBuf>,
    plots: bool,
    rrd: Option<PathBuf>,
    spawn: bool,
    convergence: bool,
) -> Result<bool> {
    let path = file.path;
    let scenario = file.load()?;
    let dir = out.unwrap_or_else(|| scenario.output_dir.clone());
    let rrd = rrd.or_else(|| spawn.then(|| dir.join("recording.rrd")));
    let Some(spec) = &scenario.sensor else {
        bail!("{}: {}", path.display(), study::StudyError::NoSensor);
    };
    study::check_mounting(model, spec).with_context(|| path.display().to_string())?;
    let options = study::Options {
        frames_per_s: if rrd.is_some() {
            twin::output::recording::FRAMES_PER_S
        } else {
            0.0
        },
        convergence,
        ..Default::default()
    };
    let cost = study::cost::estimate(model, &scenario, scenario.profile.duration_s, options);
    let size = format!(
        "{}: profile.duration_s = {} at simulation.dt_ms = {}",
        path.display(),
        short(scenario.profile.duration_s),
        short(scenario.simulation.dt_s * 1e3)
    );
    cost.check(&size).map_err(anyhow::Error::msg)?;
    let mut run = RunDir::begin(&dir)?;
    let progress = super::Progress::start(&cost, &size);
    let study =
        study::run(model, &scenario, 10.0, options).with_context(|| path.display().to_string())?;
    drop(progress);
    run.write("imu.csv", &report::imu_csv(&study))?;
    run.write("expected.csv", &report::expected_csv(&study))?;
    if plots {
        let figures = twin::output::plots::study_figures(model, &scenario, &study);
        write_figures(&mut run, &figures, std::io::stdout())?;
    }
    if let Some(file) = &rrd {
        let started = std::time::Instant::now();
        let staged = run.locate(file);
        twin::output::recording::write(&staged, model, &scenario, &study)?;
        println!(
            "recording {} ({:.1} MB, {:.2} s)",
            file.display(),
            std::fs::metadata(&staged).map_or(0.0, |m| m.len() as f64 / 1e6),
            started.elapsed().as_secs_f64()
        );
    }
    let dir = run.finish(report::json(&study, &scenario))?;
    println!(
        "scenario `{}` (seed {}): {} DAQ samples in {}",
        scenario.name,
        scenario.seed,
        study.rows.len(),
        dir.display()
    );
    println!(
        "{:<5} {:>14} {:>14} {:>12} {:>10} {:>12}  dominant source",
        "axis", "rms vs thesis", "rms vs physics", "correlation", "amplitude", "lag (deg)"
    );
    for (c, (name, a)) in study::AXES.iter().zip(&study.axes).enumerate() {
        println!(
            "{name:<5} {:>14.4e} {:>14.4e} {:>12.4} {:>10.4} {:>12.3}  {}",
            a.rms_error_vs_thesis,
            a.rms_error_vs_physics,
            a.correlation_vs_thesis,
            a.amplitude_ratio,
            a.phase_lag_deg,
            study.budget.as_ref().map_or("", |b| b.dominant(c).key()),
        );
    }
    if let Some(budget) = &study.budget {
        print_budget(budget, study.budget_vs_expected.as_ref());
    }
    if let Some(numerical) = &study.numerical_rms {
        print!(
            "\nnumerical error (RMS change of the noiseless record at 1/{} of the step):",
            study::CONVERGENCE_REFINEMENT
        );
        for (name, v) in study::AXES.iter().zip(numerical) {
            print!(" {name} {v:.3e}");
        }
        println!(" (m/s², rad/s)");
        let above = scenario
            .sensor
            .as_ref()
            .map_or(Vec::new(), |spec| study.numerical_above_noise(spec));
        if !above.is_empty() {
            let axes: Vec<&str> = above.iter().map(|&c| study::AXES[c]).collect();
            println!(
                "warning: on {} the engine's own error is more than {} of the sensor's noise per sample; a fit of this record would take it for the rig's parameters: shorten [simulation] dt_ms",
                axes.join(", "),
                study::NUMERICAL_SHARE_OF_NOISE
            );
        }
    }
    println!(
        "\nloop-closure gap {:.2e} m, plate tracking {:.3} mm RMS; {} runs in {:.2} s wall ({} physics steps of the full run in {:.2} s)",
        study.loop_closure_max_m,
        study.plate_tracking_rms_m * 1e3,
        study.runs,
        study.wall_s,
        study.physics_steps,
        study.physics_wall_s,
    );
    if spawn && let Some(file) = &rrd {
        open_viewer(file)?;
    }
    Ok(true)
}

/// Opens `file` in the rerun viewer, detached; says how to install it when it is missing.
pub fn open_viewer(file: &Path) -> Result<()> {
    match std::process::Command::new("rerun")
        .arg(file)
        .env("RERUN_ANALYTICS", "0")
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
    {
        Ok(_) => {
            println!("opened {} in the rerun viewer", file.display());
            Ok(())
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => bail!(
            "--spawn: no rerun viewer on PATH; install it with `pip install rerun-sdk==0.36.3`, then open the recording with `rerun {}` (it is written)",
            file.display()
        ),
        Err(e) => bail!(
            "--spawn: cannot start the rerun viewer: {e} (the recording {} is written)",
            file.display()
        ),
    }
}

fn print_budget(budget: &study::Budget, against_expected: Option<&study::Budget>) {
    print_budget_table(
        "error budget against eqs. 6.1/6.2 (RMS change of the record with the source removed; m/s², rad/s):",
        budget,
    );
    if let Some(e) = against_expected {
        print_budget_table(
            "against the corrected expectation (`twin expected`; the record's change less the expectation's):",
            e,
        );
    }
    println!();
    for c in 0..6 {
        println!("{}", budget.conclusion(c));
    }
}

fn print_budget_table(title: &str, budget: &study::Budget) {
    println!("\n{title}");
    print!("{:<20}", "source");
    for name in study::AXES {
        print!(" {name:>11}");
    }
    println!();
    let line = |label: &str, values: &[f64; 6]| {
        print!("{label:<20}");
        for v in values {
            print!(" {v:>11.4e}");
        }
        println!();
    };
    for (source, c) in study::Source::ALL.iter().zip(&budget.contributions) {
        line(source.key(), c);
    }
    line("total error", &budget.total);
    line("sum of sources", &budget.explained);
    line("remainder", &budget.remainder);
    line("all removed", &budget.all_removed);
    line("sensor's own", &budget.sensor_own);
}
