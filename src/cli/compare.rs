//! `twin compare`: a hardware record against the twin.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::json;

use twin::model::RigModel;
use twin::output::run_dir::RunDir;
use twin::record::{self, AXES, CaptureToml};
use twin::scenario::Scenario;
use twin::study::compare::{self, AxisComparison};

pub fn compare_cmd(
    model: &RigModel,
    record_path: &Path,
    scenario_path: &Path,
    map: Option<PathBuf>,
    out: &Path,
    plots: bool,
) -> Result<()> {
    let scenario = Scenario::load(scenario_path)?;
    let capture = match &map {
        Some(file) => CaptureToml::load(file).map_err(anyhow::Error::msg)?,
        None => scenario.capture.clone().unwrap_or_default(),
    };
    let channels = record::load(record_path, &capture)?;
    let mut run = RunDir::begin(out)?;
    let c = compare::compare(model, &scenario, &channels, 10.0).with_context(|| {
        format!(
            "{} against {}",
            record_path.display(),
            scenario_path.display()
        )
    })?;
    run.write("aligned.csv", &aligned_csv(&c))?;
    if plots {
        let figures = twin::output::plots::compare_figures(&c, &scenario.name);
        super::write_figures(&mut run, &figures, std::io::stdout())?;
    }
    let per_axis = |v: &[AxisComparison]| {
        AXES.iter()
            .zip(v)
            .map(|(a, x)| (a.to_string(), serde_json::to_value(x).unwrap_or_default()))
            .collect::<serde_json::Map<_, _>>()
    };
    let report = json!({
        "twin_version": env!("CARGO_PKG_VERSION"),
        "record": {
            "file": channels.source,
            "format": format!("{:?}", channels.format),
            "channels": AXES.iter().zip(&channels.axes).map(|(a, (name, units, _))| (a.to_string(), json!({"channel": name, "units": format!("{units:?}")}))).collect::<serde_json::Map<_, _>>(),
            "sample_rate_hz": c.record_rate_hz,
            "samples": c.record_samples,
        },
        "scenario": scenario.name,
        "twin_rate_hz": c.twin_rate_hz,
        "alignment": {
            "offset_s": c.offset_s,
            "overlap_command_s": [c.overlap_s.0, c.overlap_s.1],
            "overlap_samples": c.overlap_samples,
            "rest_samples": c.rest_samples,
        },
        "vs_twin": per_axis(&c.vs_twin),
        "vs_thesis": per_axis(&c.vs_thesis),
    });
    run.write(
        "compare.json",
        &serde_json::to_string_pretty(&report).unwrap_or_default(),
    )?;
    let written = run.finish(json!({
        "command": "compare",
        "twin_version": env!("CARGO_PKG_VERSION"),
    }))?;
    println!(
        "{} ({:?}, {} samples at {:.1} Hz) against the twin's {} ({} Hz): the command starts at {:.4} s of the record; {} samples overlap it",
        channels.source,
        channels.format,
        c.record_samples,
        c.record_rate_hz,
        scenario.name,
        c.twin_rate_hz,
        c.offset_s,
        c.overlap_samples
    );
    println!(
        "{:<4} {:>12} {:>10} {:>10} {:>9}   {:>12} {:>10}",
        "axis", "RMS vs twin", "corr", "amp ratio", "lag deg", "RMS vs 6.x", "corr"
    );
    for (k, axis) in AXES.iter().enumerate() {
        let (t, h) = (&c.vs_twin[k], &c.vs_thesis[k]);
        println!(
            "{axis:<4} {:>12.4e} {:>10.4} {:>10.4} {:>9.3}   {:>12.4e} {:>10.4}",
            t.rms_error,
            t.correlation,
            t.amplitude_ratio,
            t.phase_lag_deg,
            h.rms_error,
            h.correlation
        );
    }
    println!("wrote {}", written.display());
    Ok(())
}

/// `aligned.csv`: per overlap sample the command time, the record, the twin and eq. 6.x.
fn aligned_csv(c: &compare::Comparison) -> String {
    let mut out = String::from("time_s");
    for prefix in ["record", "twin", "thesis"] {
        for (k, axis) in AXES.iter().enumerate() {
            out += &format!(",{prefix}_{axis}_{}", if k < 3 { "m_s2" } else { "rad_s" });
        }
    }
    out.push('\n');
    for (t, rec, twin, thesis) in &c.rows {
        out += &format!("{t:.6}");
        for v in rec.iter().chain(twin).chain(thesis) {
            out += &format!(",{v:.6e}");
        }
        out.push('\n');
    }
    out
}
