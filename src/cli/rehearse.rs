//! `twin rehearse`: a rocket flight cued onto the rig and played on the physics twin.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use super::write_figures;
use twin::model::RigModel;
use twin::output::report;
use twin::output::run_dir::RunDir;
use twin::study;
use twin::study::cost::short;

/// The flight a rehearsal reads: one flight file, or a simulated accelerometer's file
/// with its gyroscope's, and the axis a plain or sensor file has along the rocket.
pub struct FlightFiles<'a> {
    pub flight: &'a Path,
    pub gyro: Option<&'a Path>,
    pub rocket_axis: twin::flight::RocketAxis,
}

pub fn rehearse_cmd(
    model: &RigModel,
    files: FlightFiles,
    dir: &Path,
    base_file: super::ScenarioFile,
    plots: bool,
    rrd: Option<PathBuf>,
) -> Result<bool> {
    use twin::flight::Flight;
    use twin::rehearse;
    let flight_path = files.flight;
    let flight = match files.gyro {
        Some(gyro) => Flight::load_sensors(flight_path, gyro, files.rocket_axis)?,
        None => Flight::load(flight_path, files.rocket_axis)?,
    };
    if flight.repeated_times.rows_merged > 0 {
        eprintln!("{}: {}", flight_path.display(), flight.repeated_times);
    }
    let base_path = base_file.path;
    let base = base_file.load()?;
    if let Some(spec) = &base.sensor {
        twin::study::check_mounting(model, spec)
            .with_context(|| base_path.display().to_string())?;
    }
    let params = &base.cueing;
    let window = twin::flight::cueing::window(&flight, params);
    let (start, end) = (window.start_s, window.end_s);
    let rig_s = (end - start) * params.time_scale;
    let cost = twin::study::cost::rehearsal(model, &base, rig_s);
    let named = if window.from_key {
        window.chosen.clone()
    } else {
        format!("the window [{start}, {end}] chosen from the flight")
    };
    let size = format!(
        "{}: {named} at cueing.time_scale = {}: {} s of rig time",
        base_path.display(),
        short(params.time_scale),
        short(rig_s)
    );
    cost.check(&size).map_err(anyhow::Error::msg)?;
    let mut run = RunDir::begin(dir)?;
    let progress = super::Progress::start(&cost, &size);
    let frames = if rrd.is_some() {
        twin::output::recording::FRAMES_PER_S
    } else {
        0.0
    };
    let r = rehearse::run(model, flight, &base, frames)
        .map_err(anyhow::Error::msg)
        .with_context(|| {
            format!(
                "rehearsing {} on {}",
                flight_path.display(),
                base_path.display()
            )
        })?;
    drop(progress);
    run.write("imu.csv", &report::imu_csv(&r.study))?;
    run.write("expected.csv", &report::expected_csv(&r.study))?;
    run.write("flight.csv", &report::flight_csv(&r))?;
    run.write("cue.csv", &report::cue_csv(&r))?;
    if plots {
        write_figures(
            &mut run,
            &twin::output::plots::rehearsal_figures(&r),
            std::io::stdout(),
        )?;
    }
    if let Some(file) = &rrd {
        let staged = run.locate(file);
        twin::output::recording::write_rehearsal(&staged, model, &r)?;
        println!("recording {}", file.display());
    }
    let dir = run.finish(report::rehearsal_json(&r, &base))?;
    let dir = dir.as_path();
    println!(
        "rehearsal of {} ({:?}, {} events) in {}: window {:.2} s of rig time, cue scaled by {:.3}",
        r.flight.source,
        r.flight.format,
        r.flight.events.len(),
        dir.display(),
        r.cue.profile.duration_s,
        r.cue.scale
    );
    println!(
        "{:<5} {:>12} {:>10} {:>10} {:>12} {:>12} {:>12}",
        "axis", "correlation", "rms ratio", "follows", "flight peak", "rig peak", "vs the cue"
    );
    let or_dash = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
    for (name, a) in study::AXES.iter().zip(&r.axes) {
        println!(
            "{name:<5} {:>12} {:>10} {:>9.0}% {:>12.3} {:>12.3} {:>12}",
            or_dash(a.correlation),
            or_dash(a.rms_ratio),
            100.0 * a.follow_fraction,
            a.flight_peak,
            a.rig_peak,
            or_dash(a.correlation_vs_cue)
        );
    }
    for b in &r.bounds {
        println!(
            "bound: {} from {:.2} s to {:.2} s ({:.0} % of the window)",
            b.limit,
            b.from_s,
            b.to_s,
            100.0 * b.fraction
        );
    }
    println!("\n{}", r.verdict);
    Ok(true)
}
