//! The rerun recording of a study (`twin scenario --rrd FILE`): the rig in 3D from the
//! physics, the commanded plate beside it, the sensor's frame, the time series the
//! thesis's figures show, the error budget and the report, and a blueprint that opens
//! with all of it laid out.
//!
//! Entity paths, all on the `sim_time` timeline (seconds):
//! - `/rig/<link>`: each URDF link's simulated world pose, [`FRAMES_PER_S`] frames per
//!   second; its URDF visuals below it (`/rig/<link>/visual_<k>`); the sensor frame at
//!   `/rig/<plate link>/sensor`;
//! - `/rig/command/<plate link>`: the commanded plate pose, a translucent ghost;
//! - `/imu/<axis>/{thesis, recorded, physics}`: per sensor axis, eq. 6.2 or 6.1 from
//!   the command, the DAQ's record and the full physics of the command, in the thesis's
//!   units (mm/s², °/s), the static 1 g removed from the record and the physics;
//! - `/joints/<joint>/{setpoint, encoder}` (mm, °) and `/efforts/<joint>` (N, N·m);
//! - `/fidelity/closure_gap/<closure>` (µm);
//! - `/budget/<axis>/<source>`: each source's contribution, a level over the run;
//! - `/report`: the summary, the budget and the conclusions as markdown;
//!
//! A rehearsal's recording ([`write_rehearsal`]) has the rig, the joints and efforts,
//! and instead of the study's sensor and budget:
//! - `/rehearsal/<axis>/{flight, cue, recorded}`: the flight's signal at the sensor,
//!   the cue at the sensor (full physics of the cued profile) and the rig's record,
//!   each less the rig's reading at rest, in mm/s² or °/s;
//! - `/events`: the flight's events and each bound's stretches (where it starts
//!   holding the cue, a warning, and where it releases it) as text at their rig times;
//! - `/bounds/<name>`: each bound as a level, 1 while it holds the cue;
//! - `/verdict` and `/report`: what the rehearsal verifies and cannot, as markdown.
//!
//! Each opens with a blueprint of its own.
//!
//! Time series go in columns (`send_columns`), so that logging adds little to the run.
//!
//! The files: this one writes a recording; `log.rs` logs each part of it (the rig, the
//! sensor, the joints, the budget, a rehearsal); `blueprint.rs` lays out the viewer
//! (the blueprint of each recording).

mod blueprint;
mod log;

use blueprint::{blueprint, framed, grid, rehearsal_blueprint, series_view};
pub use log::FRAMES_PER_S;
use log::{LogResult, log_budget, log_common, log_rehearsal, log_sensor, send_series};

use std::path::Path;

use rerun::RecordingStream;
use rerun::blueprint::{Blueprint, ContainerLike, Vertical};

use crate::model::RigModel;
use crate::rehearse::Rehearsal;
use crate::scenario::Scenario;
use crate::study::{AXES, Source, Study};

/// The recording could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write the recording: {message}")]
pub struct RecordingError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

/// The report as markdown: the comparison, the budget and its conclusions.
fn report_markdown(scenario: &Scenario, study: &Study) -> String {
    let mut md = format!(
        "# {}\n\n{}\n\nseed {}, {} DAQ samples; loop closure ≤ {:.1e} m, plate tracking {:.3} mm RMS\n\n",
        scenario.name,
        scenario.description,
        scenario.seed,
        study.rows.len(),
        study.loop_closure_max_m,
        study.plate_tracking_rms_m * 1e3
    );
    md += "| axis | RMS error vs thesis | vs physics | correlation | amplitude | lag (°) |\n|---|---|---|---|---|---|\n";
    for (a, s) in AXES.iter().zip(&study.axes) {
        md += &format!(
            "| {a} | {:.4} | {:.4} | {:.4} | {:.4} | {:.2} |\n",
            s.rms_error_vs_thesis,
            s.rms_error_vs_physics,
            s.correlation_vs_thesis,
            s.amplitude_ratio,
            s.phase_lag_deg
        );
    }
    if let Some(b) = &study.budget {
        md += "\n## Error budget (RMS, m/s² or rad/s)\n\n| source |";
        for a in AXES {
            md += &format!(" {a} |");
        }
        md += "\n|---|---|---|---|---|---|---|\n";
        for (s, c) in Source::ALL.iter().zip(&b.contributions) {
            md += &format!("| {} |", s.key());
            for v in c {
                md += &format!(" {v:.4} |");
            }
            md.push('\n');
        }
        md += "\n";
        for c in 0..6 {
            md += &format!("- {}\n", b.conclusion(c));
        }
        md += &format!("\n{}\n", crate::study::COMBINATION);
    }
    md
}

/// Writes the recording of `study` (run with [`FRAMES_PER_S`] frames) to `path`,
/// through a temporary file that is renamed when the recording is complete.
pub fn write(
    path: &Path,
    model: &RigModel,
    scenario: &Scenario,
    study: &Study,
) -> Result<(), RecordingError> {
    save(path, scenario, blueprint(model), |rec| {
        log_common(rec, model, scenario, study)?;
        log_sensor(rec, study)?;
        log_budget(rec, study)?;
        rec.log_static(
            "/report",
            &rerun::TextDocument::from_markdown(report_markdown(scenario, study)),
        )?;
        Ok(())
    })
}

/// Writes the recording of a rehearsal (run with [`FRAMES_PER_S`] frames) to `path`:
/// the rig, the flight beside the cue and the record, the events and bounds, the verdict.
pub fn write_rehearsal(path: &Path, model: &RigModel, r: &Rehearsal) -> Result<(), RecordingError> {
    save(path, &r.scenario, rehearsal_blueprint(model), |rec| {
        log_common(rec, model, &r.scenario, &r.study)?;
        log_rehearsal(rec, r)?;
        rec.log_static(
            "/verdict",
            &rerun::TextDocument::from_markdown(r.verdict.clone()),
        )?;
        rec.log_static("/report", &rerun::TextDocument::from_markdown(r.markdown()))?;
        Ok(())
    })
}

/// Opens the recording of `scenario` with `blueprint` on a partial file, runs `log`,
/// and renames the file into place.
fn save(
    path: &Path,
    scenario: &Scenario,
    blueprint: Blueprint,
    log: impl FnOnce(&RecordingStream) -> LogResult,
) -> Result<(), RecordingError> {
    let fail = |message: String| RecordingError {
        path: path.display().to_string(),
        message,
    };
    let partial = super::run_dir::Partial::new(path);
    let rec = rerun::RecordingStreamBuilder::new("twin")
        .recording_id(format!("twin-{}-seed-{}", scenario.name, scenario.seed))
        .enabled(true)
        .with_blueprint(blueprint)
        .save(partial.path())
        .map_err(|e| fail(e.to_string()))?;
    rec.set_log_time_enabled(false);
    rec.send_recording_name(format!("{} (seed {})", scenario.name, scenario.seed))
        .map_err(|e| fail(e.to_string()))?;
    log(&rec).map_err(|e| fail(e.to_string()))?;
    rec.flush_blocking().map_err(|e| fail(e.to_string()))?;
    drop(rec);
    partial.commit().map_err(|e| fail(e.to_string()))
}

/// One series of a comparison recording: its name, colour and per axis its values.
pub type CompareSeries<'a> = (&'a str, [u8; 3], &'a [Vec<f64>; 6]);

/// Writes the recording of `twin compare` to `path`: per axis the record beside the
/// twin before and after the fit (`/compare/<axis>/<series>`), the residual after it
/// (`/residual/<axis>`), on the command's time `times_s`, and `report` as text.
pub fn write_compare(
    path: &Path,
    scenario: &Scenario,
    times_s: &[f64],
    series: &[CompareSeries],
    residual: &[Vec<f64>; 6],
    report: String,
) -> Result<(), RecordingError> {
    let views = crate::study::AXES
        .iter()
        .map(|a| {
            ContainerLike::from(
                Vertical::new([
                    series_view(format!("{a}: record and twin"), format!("/compare/{a}")),
                    series_view(format!("{a}: residual"), format!("/residual/{a}")),
                ])
                .with_name(*a),
            )
        })
        .collect();
    let blueprint = framed(grid("record beside the twin", views));
    save(path, scenario, blueprint, |rec| {
        for (c, axis) in crate::study::AXES.iter().enumerate() {
            for (name, color, values) in series {
                send_series(
                    rec,
                    &format!("/compare/{axis}/{name}"),
                    name,
                    *color,
                    times_s,
                    values[c].iter().copied(),
                )?;
            }
            send_series(
                rec,
                &format!("/residual/{axis}"),
                "record − fitted twin",
                [230, 80, 80],
                times_s,
                residual[c].iter().copied(),
            )?;
        }
        rec.log_static("/report", &rerun::TextDocument::from_markdown(report))?;
        Ok(())
    })
}
