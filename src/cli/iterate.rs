//! `twin iterate`: drive iteration offline, on a plant the model does not know.

use std::path::Path;

use anyhow::{Context, Result};
use serde_json::{Value, json};

use super::ScenarioFile;
use twin::iterate::{self, IterationRow, Simulated};
use twin::model::RigModel;
use twin::output::run_dir::RunDir;
use twin::scenario::Scenario;

const AXES: [&str; 6] = ["ax", "ay", "az", "wx", "wy", "wz"];

pub fn iterate_cmd(
    model: &RigModel,
    file: ScenarioFile,
    plant_path: &Path,
    iterations: usize,
    out: &Path,
) -> Result<()> {
    let scenario = file.load()?;
    let plant = Scenario::load_with(file.path, &[plant_path.to_path_buf()])?;
    let mut run = RunDir::begin(out)?;
    let wall = std::time::Instant::now();
    let s = iterate::simulate(model, &scenario, &plant, iterations).with_context(|| {
        format!(
            "{}: iterating on {}",
            file.path.display(),
            plant_path.display()
        )
    })?;
    let law = scenario.iteration;
    println!(
        "drive iteration of {} on the plant {} (learning gain {}, band {}–{} Hz; {} runs, {:.1} s):",
        file.path.display(),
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
    let mut table = Vec::new();
    s.table
        .write_csv(&mut table, &[])
        .context("cannot write the table")?;
    run.write("table.csv", &String::from_utf8_lossy(&table))?;
    let dir = run.finish(report(&scenario, plant_path, &s))?;
    println!("wrote {}", dir.display());
    Ok(())
}

fn print_rows(rows: &[IterationRow]) {
    println!(
        "{:<10} {:>40}   {:>40}   {:>40}",
        "", "error vs expected (m/s², rad/s)", "the rig's motion", "the sensor's own"
    );
    print!("{:<10}", "iteration");
    for _ in 0..3 {
        for axis in AXES {
            print!(" {axis:>6}");
        }
        print!("  ");
    }
    println!();
    for r in rows {
        print!("{:<10}", r.iteration);
        for values in [&r.error_rms, &r.motion_error_rms, &r.sensor_own_rms] {
            for v in values {
                print!(" {v:>6.4}");
            }
            print!("  ");
        }
        println!();
    }
}

fn by_axis(values: &[f64; 6]) -> Value {
    Value::Object(
        AXES.iter()
            .zip(values)
            .map(|(a, v)| (a.to_string(), json!(v)))
            .collect(),
    )
}

fn report(scenario: &Scenario, plant: &Path, s: &Simulated) -> Value {
    json!({
        "scenario": scenario.name,
        "plant": plant.display().to_string(),
        "iteration": {
            "learning_gain": scenario.iteration.learning_gain,
            "band_hz": scenario.iteration.band_hz,
        },
        "margins": s.margins.iter().map(|b| json!({
            "from_hz": b.from_hz, "to_hz": b.to_hz, "margin": b.margin,
        })).collect::<Vec<_>>(),
        "iterations": s.rows.iter().map(|r| json!({
            "iteration": r.iteration,
            "error_rms": by_axis(&r.error_rms),
            "whole_record_error_rms": by_axis(&r.whole_record_error_rms),
            "motion_error_rms": by_axis(&r.motion_error_rms),
            "sensor_own_rms": by_axis(&r.sensor_own_rms),
        })).collect::<Vec<_>>(),
        "below_the_sensor_at": s.below_the_sensor_at,
        "table": "table.csv",
    })
}
