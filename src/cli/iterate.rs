//! `twin iterate`: drive iteration, from a hardware run's record or offline on a plant.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::{Value, json};

use super::ScenarioFile;
use twin::iterate::{self, Band, IterationRow, Simulated, drive};
use twin::model::RigModel;
use twin::output::report::per_axis;
use twin::output::run_dir::RunDir;
use twin::pipeline::profile;
use twin::record::{self, CaptureToml};
use twin::scenario::Scenario;
use twin::study::AXES;

/// `twin iterate`'s arguments.
#[derive(clap::Args)]
pub struct IterateArgs {
    /// Scenario file (TOML) with a [sensor] table: the model of the rig.
    pub scenario: PathBuf,
    /// The hardware run's record (CSV, LabVIEW .lvm, NI .tdms), as `twin compare`
    /// reads it.
    #[arg(long, value_name = "RECORD", conflicts_with_all = ["simulate", "plant"], required_unless_present = "simulate")]
    pub record: Option<PathBuf>,
    /// The record's channel map (default: the scenario's [capture]).
    #[arg(long, value_name = "MAP.toml", requires = "record")]
    pub map: Option<PathBuf>,
    /// The drive the recorded run's table was planned from (the drive.csv of the
    /// iteration before; default: the scenario's own command).
    #[arg(long, value_name = "DRIVE.csv", requires = "record")]
    pub drive: Option<PathBuf>,
    /// Iterations to run offline after the scenario's own table.
    #[arg(long, value_name = "N", requires = "plant")]
    pub simulate: Option<usize>,
    /// The rig the offline iteration is tried on: a TOML laid over the scenario.
    #[arg(long, value_name = "PLANT.toml", requires = "simulate")]
    pub plant: Option<PathBuf>,
    /// Iterate a rehearsal's cue instead of the scenario's profile: this flight (an
    /// OpenRocket or RocketPy export) cued onto the rig as `twin rehearse` cues it, the
    /// scenario being its base.
    #[arg(long, value_name = "FLIGHT")]
    pub flight: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Also draw the error against iteration (iteration_error.png; offline).
    #[arg(long)]
    pub plots: bool,
    /// Lay this TOML over the model (repeatable), such as the fitted.toml `twin
    /// compare` writes.
    #[arg(long, value_name = "FILE.toml")]
    pub overlay: Vec<PathBuf>,
}

/// `twin iterate`: from a record, or offline.
pub fn iterate_cmd(model: &RigModel, a: IterateArgs) -> Result<()> {
    let file = ScenarioFile {
        path: &a.scenario,
        overlays: &a.overlay,
    };
    let flight = match &a.flight {
        Some(path) => Some(twin::flight::Flight::load(path, Default::default())?),
        None => None,
    };
    let cued = |s: Scenario| -> Result<Scenario> {
        match &flight {
            Some(f) => Ok(twin::rehearse::cued_scenario(model, f, &s)
                .map_err(anyhow::Error::msg)
                .with_context(|| format!("cueing {}", f.source))?
                .0),
            None => Ok(s),
        }
    };
    match (&a.record, a.simulate, &a.plant) {
        (Some(record), _, _) => from_record_cmd(
            model,
            cued(file.load()?)?,
            file.path,
            record,
            a.map.as_deref(),
            a.drive.as_deref(),
            &a.out,
        ),
        (None, Some(n), Some(plant)) => {
            let model_scenario = cued(file.load()?)?;
            let plant_scenario =
                cued(Scenario::load_with(file.path, std::slice::from_ref(plant))?)?;
            simulate_cmd(
                model,
                &model_scenario,
                &plant_scenario,
                file.path,
                plant,
                n,
                &a.out,
                a.plots,
            )
        }
        _ => {
            anyhow::bail!("iterate: give --record RECORD, or --simulate N with --plant PLANT.toml")
        }
    }
}

/// `--simulate N --plant PLANT.toml`.
#[allow(clippy::too_many_arguments)]
fn simulate_cmd(
    model: &RigModel,
    scenario: &Scenario,
    plant: &Scenario,
    scenario_path: &Path,
    plant_path: &Path,
    iterations: usize,
    out: &Path,
    plots: bool,
) -> Result<()> {
    let mut run = RunDir::begin(out)?;
    let wall = std::time::Instant::now();
    let s = iterate::simulate(model, scenario, plant, iterations).with_context(|| {
        format!(
            "{}: iterating on {}",
            scenario_path.display(),
            plant_path.display()
        )
    })?;
    let law = scenario.iteration;
    println!(
        "drive iteration of {} on the plant {} (learning gain {}, band {}–{} Hz; {} runs, {:.1} s):",
        scenario_path.display(),
        plant_path.display(),
        law.learning_gain,
        law.band_hz[0],
        law.band_hz[1],
        s.rows.len(),
        wall.elapsed().as_secs_f64()
    );
    print_rows(&s.rows);
    match s.below_the_sensor_at {
        Some(k) => println!(
            "the rig's motion adds less than the sensor's own error on every axis from iteration {k}"
        ),
        None => {
            println!("the rig's motion still adds more than the sensor's own error on some axis")
        }
    }
    write_table(&mut run, &s.table, &s.drive)?;
    if plots {
        let figures = twin::output::plots::iteration_figures(&scenario.name, &s);
        super::write_figures(&mut run, &figures, std::io::stdout())?;
    }
    let dir = run.finish(simulated_report(scenario, plant_path, &s))?;
    println!("wrote {}", dir.display());
    Ok(())
}

/// `--record RECORD [--map MAP] [--drive DRIVE.csv]`.
fn from_record_cmd(
    model: &RigModel,
    scenario: Scenario,
    scenario_path: &Path,
    record_path: &Path,
    map: Option<&Path>,
    drive_path: Option<&Path>,
    out: &Path,
) -> Result<()> {
    let capture = match map {
        Some(m) => CaptureToml::load(m).map_err(anyhow::Error::msg)?,
        None => scenario.capture.clone().unwrap_or_default(),
    };
    let channels = record::load(record_path, &capture)?;
    let reference = profile::integrate(&scenario.profile, &model.geometry.home)
        .with_context(|| scenario_path.display().to_string())?;
    let played = match drive_path {
        Some(p) => drive::read(p, &reference).map_err(anyhow::Error::msg)?,
        None => reference.clone(),
    };
    let mut run = RunDir::begin(out)?;
    let context = || {
        format!(
            "{} against {}",
            record_path.display(),
            scenario_path.display()
        )
    };
    let r = iterate::from_record(model, &scenario, &played, &channels).with_context(context)?;
    println!(
        "{}: the command's start at {:.4} s of the record; learning gain {}, band {}–{} Hz",
        record_path.display(),
        r.command_start_in_record_s,
        scenario.iteration.learning_gain,
        scenario.iteration.band_hz[0],
        scenario.iteration.band_hz[1]
    );
    print!("{:<34}", "");
    for axis in AXES {
        print!(" {axis:>7}");
    }
    println!();
    for (label, v) in [
        ("error vs expected, this run", &r.error_rms),
        (
            "predicted for the next table",
            &r.learned.predicted_error_rms,
        ),
    ] {
        print!("{label:<34}");
        for x in v {
            print!(" {x:>7.4}");
        }
        println!();
    }
    for j in &r.learned.joints {
        let (name, scale, unit) = joint_units(j.joint);
        println!(
            "{name:<15} encoder vs set-point: mean {:>8.4} {unit}, RMS about it {:>7.4} {unit}, predicted {:.4} {unit}",
            j.error_mean * scale,
            j.error_rms * scale,
            j.predicted_error_rms * scale
        );
    }
    write_table(&mut run, &r.learned.table, &r.learned.drive)?;
    let report = json!({
        "command": "iterate",
        "scenario": scenario.name,
        "record": record_path.display().to_string(),
        "drive": drive_path.map(|p| p.display().to_string()),
        "command_start_in_record_s": r.command_start_in_record_s,
        "iteration": law_json(&scenario),
        "margins": margins_json(&r.margins),
        "error_rms": per_axis(&r.error_rms),
        "whole_record_error_rms": per_axis(&r.whole_record_error_rms),
        "predicted_error_rms": per_axis(&r.learned.predicted_error_rms),
        "joints": r.learned.joints.iter().map(|j| {
            let (name, scale, unit) = joint_units(j.joint);
            (name.to_string(), json!({
                "units": unit,
                "error_mean": j.error_mean * scale,
                "error_rms": j.error_rms * scale,
                "predicted_error_rms": j.predicted_error_rms * scale,
            }))
        }).collect::<serde_json::Map<_, _>>(),
        "cut_s": r.learned.cut_s,
        "table": "table.csv",
        "next_drive": "drive.csv",
    });
    let dir = run.finish(report)?;
    println!(
        "wrote {}: load table.csv into the card, run the test again, and give this folder's drive.csv to the next `twin iterate --drive`",
        dir.display()
    );
    Ok(())
}

/// A joint's name, and its SI value's scale to the units it is shown in (as the card
/// logs it: mm for the legs, degrees for the active joints).
fn joint_units(joint: usize) -> (&'static str, f64, &'static str) {
    let name = twin::record::JOINTS[joint];
    if joint < 3 {
        (name, 1e3, "mm")
    } else {
        (name, 180.0 / std::f64::consts::PI, "deg")
    }
}

fn write_table(
    run: &mut RunDir,
    table: &twin::pipeline::setpoints::SetpointTable,
    next: &twin::pipeline::profile::Trajectory,
) -> Result<()> {
    let mut text = Vec::new();
    table
        .write_csv(&mut text, &[])
        .context("cannot write the table")?;
    run.write("table.csv", &String::from_utf8_lossy(&text))?;
    run.write("drive.csv", &drive::to_csv(next))?;
    Ok(())
}

fn print_rows(rows: &[IterationRow]) {
    println!(
        "{:<10} {:>48}   {:>48}   {:>48}",
        "", "error vs expected (m/s², rad/s)", "the rig's motion", "the sensor's own"
    );
    print!("{:<10}", "iteration");
    for _ in 0..3 {
        for axis in AXES {
            print!(" {axis:>7}");
        }
        print!("  ");
    }
    println!();
    for r in rows {
        print!("{:<10}", r.iteration);
        for values in [&r.error_rms, &r.motion_error_rms, &r.sensor_own_rms] {
            for v in values {
                print!(" {v:>7.4}");
            }
            print!("  ");
        }
        println!();
    }
}

fn law_json(scenario: &Scenario) -> Value {
    json!({
        "learning_gain": scenario.iteration.learning_gain,
        "band_hz": scenario.iteration.band_hz,
    })
}

fn margins_json(bands: &[Band]) -> Value {
    bands
        .iter()
        .map(|b| json!({"from_hz": b.from_hz, "to_hz": b.to_hz, "margin": b.margin}))
        .collect()
}

fn simulated_report(scenario: &Scenario, plant: &Path, s: &Simulated) -> Value {
    json!({
        "command": "iterate",
        "scenario": scenario.name,
        "plant": plant.display().to_string(),
        "iteration": law_json(scenario),
        "margins": margins_json(&s.margins),
        "iterations": s.rows.iter().map(|r| json!({
            "iteration": r.iteration,
            "error_rms": per_axis(&r.error_rms),
            "whole_record_error_rms": per_axis(&r.whole_record_error_rms),
            "motion_error_rms": per_axis(&r.motion_error_rms),
            "sensor_own_rms": per_axis(&r.sensor_own_rms),
            "predicted_error_rms": r.predicted_error_rms.as_ref().map(per_axis),
        })).collect::<Vec<_>>(),
        "below_the_sensor_at": s.below_the_sensor_at,
        "table": "table.csv",
        "next_drive": "drive.csv",
    })
}
