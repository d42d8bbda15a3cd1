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

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rerun::blueprint::components::PanelState;
use rerun::blueprint::{
    Blueprint, BlueprintPanel, ContainerLike, Grid, Horizontal, SelectionPanel, Spatial3DView,
    Tabs, TextDocumentView, TextLogView, TimePanel, TimeSeriesView, Vertical,
};
use rerun::{RecordingStream, TimeColumn};

use super::thesis_unit;
use crate::model::RigModel;
use crate::model::kinematics::Pose;
use crate::pipeline::profile;
use crate::scenario::Scenario;
use crate::study::rehearse::Rehearsal;
use crate::study::{AXES, Source, Study};

/// The timeline of every entity.
pub const SIM_TIME: &str = "sim_time";
/// 3D frames per second of simulated time.
pub const FRAMES_PER_S: f64 = 60.0;

/// The recording could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot write the recording: {message}")]
pub struct RecordingError {
    /// The file.
    pub path: String,
    /// What went wrong.
    pub message: String,
}

fn isometry_of(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.position_m),
        UnitQuaternion::from_rotation_matrix(&pose.rotation()),
    )
}

fn transform(iso: &Isometry3<f64>) -> rerun::Transform3D {
    let t = iso.translation.vector;
    let q = iso.rotation.coords;
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

/// Sends a pose over time as Transform3D columns.
fn send_poses(
    rec: &RecordingStream,
    path: &str,
    times: &[f64],
    poses: &[Isometry3<f64>],
) -> rerun::RecordingStreamResult<()> {
    let translations = poses.iter().map(|p| {
        let t = p.translation.vector;
        [t.x as f32, t.y as f32, t.z as f32]
    });
    let rotations = poses.iter().map(|p| {
        let q = p.rotation.coords;
        rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32])
    });
    rec.send_columns(
        path,
        [TimeColumn::new_duration_secs(
            SIM_TIME,
            times.iter().copied(),
        )],
        rerun::Transform3D::new()
            .with_many_translation(translations)
            .with_many_quaternion(rotations)
            .columns_of_unit_batches()?,
    )
}

/// Sends one scalar series as columns.
fn send_series(
    rec: &RecordingStream,
    path: &str,
    name: &str,
    color: [u8; 3],
    times: &[f64],
    values: impl Iterator<Item = f64>,
) -> rerun::RecordingStreamResult<()> {
    rec.log_static(
        path,
        &rerun::SeriesLines::new()
            .with_names([name])
            .with_colors([color]),
    )?;
    rec.send_columns(
        path,
        [TimeColumn::new_duration_secs(
            SIM_TIME,
            times.iter().copied(),
        )],
        rerun::Scalars::new(values.collect::<Vec<f64>>()).columns_of_unit_batches()?,
    )
}

/// The colour of what the command expects (set-points, the thesis's signals, the
/// ghost plate): amber, visible on the viewer's dark background.
const EXPECTED: [u8; 3] = [255, 190, 0];

/// Logs a URDF visual's shape (link-local coordinates) at `path`: in its material's
/// colour, or as a wireframe `ghost` in [`EXPECTED`]'s colour.
fn log_visual(
    rec: &RecordingStream,
    path: &str,
    visual: &urdf_rs::Visual,
    ghost: bool,
) -> rerun::RecordingStreamResult<()> {
    let o = &visual.origin;
    let origin = Isometry3::from_parts(
        Translation3::new(o.xyz.0[0], o.xyz.0[1], o.xyz.0[2]),
        UnitQuaternion::from_euler_angles(o.rpy.0[0], o.rpy.0[1], o.rpy.0[2]),
    );
    rec.log_static(path, &transform(&origin))?;
    let rgba = visual
        .material
        .as_ref()
        .and_then(|m| m.color.as_ref())
        .map_or([0.6, 0.6, 0.6, 1.0], |c| c.rgba.0);
    let rgba8 = if ghost {
        [EXPECTED[0], EXPECTED[1], EXPECTED[2], 255]
    } else {
        rgba.map(|v| (v.clamp(0.0, 1.0) * 255.0) as u8)
    };
    let color = rerun::Color::from_unmultiplied_rgba(rgba8[0], rgba8[1], rgba8[2], rgba8[3]);
    let solid = if ghost {
        rerun::FillMode::DenseWireframe
    } else {
        rerun::FillMode::Solid
    };
    match &visual.geometry {
        urdf_rs::Geometry::Box { size } => rec.log_static(
            path,
            &rerun::Boxes3D::from_sizes([[size.0[0] as f32, size.0[1] as f32, size.0[2] as f32]])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        urdf_rs::Geometry::Cylinder { radius, length } => rec.log_static(
            path,
            &rerun::Cylinders3D::from_lengths_and_radii([*length as f32], [*radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        urdf_rs::Geometry::Capsule { radius, length } => rec.log_static(
            path,
            &rerun::Capsules3D::from_endpoints_and_radii(
                [[0.0, 0.0, -*length as f32 / 2.0]],
                [[0.0, 0.0, *length as f32 / 2.0]],
                [*radius as f32],
            )
            .with_colors([color]),
        ),
        urdf_rs::Geometry::Sphere { radius } => rec.log_static(
            path,
            &rerun::Ellipsoids3D::from_radii([*radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        urdf_rs::Geometry::Mesh { filename, .. } => {
            match rerun::Asset3D::from_file_path(filename) {
                Ok(asset) => rec.log_static(path, &asset.with_albedo_factor(rgba8)),
                Err(e) => rec.log_static(
                    path,
                    &rerun::TextLog::new(format!("mesh {filename} not shown: {e}"))
                        .with_level(rerun::TextLogLevel::WARN),
                ),
            }
        }
    }
}

fn grid(name: &str, views: Vec<ContainerLike>) -> ContainerLike {
    ContainerLike::from(Grid::new(views).with_grid_columns(2).with_name(name))
}

fn series_view(name: impl Into<String>, origin: impl Into<String>) -> ContainerLike {
    ContainerLike::from(TimeSeriesView::new(name.into()).with_origin(origin.into()))
}

fn rig_view() -> ContainerLike {
    ContainerLike::from(
        Spatial3DView::new("rig (simulated) and command (ghost)")
            .with_origin("/")
            .with_contents(["+ /rig/**"]),
    )
}

/// The joints' set-points and encoders, then the efforts with the loop's closure.
fn joint_tabs(model: &RigModel) -> [ContainerLike; 2] {
    let joints = model
        .legs
        .iter()
        .flat_map(|l| [&l.prismatic.joint, &l.active.joint])
        .map(|j| series_view(j.clone(), format!("/joints/{j}")))
        .collect();
    [
        grid("joints", joints),
        ContainerLike::from(
            Vertical::new([
                series_view("actuator efforts", "/efforts"),
                series_view("loop-closure gap", "/fidelity"),
            ])
            .with_name("efforts and closures"),
        ),
    ]
}

/// The panels around the layout: all collapsed but the time panel's timeline.
fn framed(root: impl Into<ContainerLike>) -> Blueprint {
    Blueprint::new(root)
        .with_auto_views(false)
        .with_blueprint_panel(BlueprintPanel::new().with_state(PanelState::Collapsed))
        .with_selection_panel(SelectionPanel::new().with_state(PanelState::Collapsed))
        .with_time_panel(
            TimePanel::new()
                .with_timeline(SIM_TIME)
                .with_state(PanelState::Collapsed),
        )
}

/// The layout a study's recording opens with: the rig and the report on the left; on
/// the right, tabs of the sensor against the thesis, the joints, the budget, and
/// efforts with the loop's closure.
fn blueprint(model: &RigModel) -> Blueprint {
    let imu = AXES
        .iter()
        .map(|a| {
            series_view(
                format!("{a}: thesis, recorded, physics"),
                format!("/imu/{a}"),
            )
        })
        .collect();
    let budget = AXES
        .iter()
        .map(|a| series_view(format!("{a}: error budget"), format!("/budget/{a}")))
        .collect();
    let [joints, efforts] = joint_tabs(model);
    let left = Vertical::new([
        rig_view(),
        ContainerLike::from(TextDocumentView::new("report").with_origin("/report")),
    ])
    .with_row_shares([3.0, 2.0]);
    let right = Tabs::new([
        grid("sensor vs thesis", imu),
        joints,
        grid("error budget", budget),
        efforts,
    ]);
    framed(
        Horizontal::new([ContainerLike::from(left), ContainerLike::from(right)])
            .with_column_shares([1.0, 1.4]),
    )
}

/// The layout a rehearsal's recording opens with: the rig, the verdict and the
/// timeline of events and bounds on the left; on the right, per sensor axis the flight
/// above the cue at the sensor and the record (each on its own scale), the bounds over
/// time, the report, the joints, and efforts with the loop's closure.
fn rehearsal_blueprint(model: &RigModel) -> Blueprint {
    let axes: Vec<ContainerLike> = AXES
        .iter()
        .map(|a| {
            ContainerLike::from(
                Vertical::new([
                    series_view(format!("{a}: in flight"), format!("/rehearsal/{a}/flight")),
                    ContainerLike::from(
                        TimeSeriesView::new(format!("{a}: the cue at the sensor and the record"))
                            .with_origin(format!("/rehearsal/{a}"))
                            .with_contents([
                                format!("+ /rehearsal/{a}/cue"),
                                format!("+ /rehearsal/{a}/recorded"),
                            ]),
                    ),
                ])
                .with_name(*a),
            )
        })
        .collect();
    let [joints, efforts] = joint_tabs(model);
    let left = Vertical::new([
        rig_view(),
        ContainerLike::from(TextDocumentView::new("verdict").with_origin("/verdict")),
        ContainerLike::from(TextLogView::new("events and bounds").with_origin("/events")),
    ])
    .with_row_shares([3.0, 1.5, 1.5]);
    let right = Tabs::new([
        ContainerLike::from(
            Grid::new(axes)
                .with_grid_columns(3)
                .with_name("flight and rig"),
        ),
        series_view("bounds active (1: holding the cue)", "/bounds"),
        ContainerLike::from(TextDocumentView::new("report").with_origin("/report")),
        joints,
        efforts,
    ]);
    framed(
        Horizontal::new([ContainerLike::from(left), ContainerLike::from(right)])
            .with_column_shares([1.0, 1.6]),
    )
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

type LogResult = Result<(), Box<dyn std::error::Error>>;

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

/// What every recording has: the view coordinates, the rig, the joints.
fn log_common(
    rec: &RecordingStream,
    model: &RigModel,
    scenario: &Scenario,
    study: &Study,
) -> LogResult {
    rec.log_static("/", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())?;
    log_rig(rec, model, scenario, study)?;
    log_joints(rec, model, study)
}

/// The rig in 3D: each link's simulated pose with its visuals, the sensor's frame on
/// the plate, and the commanded plate as a ghost beside the simulated one.
fn log_rig(
    rec: &RecordingStream,
    model: &RigModel,
    scenario: &Scenario,
    study: &Study,
) -> Result<(), Box<dyn std::error::Error>> {
    // Each link's simulated pose, its visuals below it.
    let frame_times: Vec<f64> = study.frames.iter().map(|f| f.time_s).collect();
    for (i, link) in model.links.iter().enumerate() {
        let poses: Option<Vec<Isometry3<f64>>> = study
            .frames
            .iter()
            .map(|f| f.links.get(i).copied().flatten())
            .collect();
        let Some(poses) = poses.filter(|p| !p.is_empty()) else {
            continue;
        };
        let entity = format!("/rig/{}", link.name);
        send_poses(rec, &entity, &frame_times, &poses)?;
        for (k, v) in link.visuals.iter().enumerate() {
            log_visual(rec, &format!("{entity}/visual_{k}"), v, false)?;
        }
    }
    // The sensor's frame on the plate.
    let plate = &model.links[model.plate_link];
    if let Some(spec) = &scenario.sensor {
        let sensor = format!("/rig/{}/sensor", plate.name);
        rec.log_static(sensor.as_str(), &transform(&spec.plate_from_sensor))?;
        rec.log_static(
            sensor.as_str(),
            &rerun::TransformAxes3D::new(0.08).with_show_frame(true),
        )?;
    }
    // The commanded plate, a ghost beside the simulated one.
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)?;
    let h = trajectory.sample_interval_s;
    let commanded: Vec<Isometry3<f64>> = frame_times
        .iter()
        .map(|&t| {
            let k = ((t.min(scenario.profile.duration_s) / h).round() as usize)
                .min(trajectory.samples.len() - 1);
            isometry_of(&trajectory.samples[k].pose)
        })
        .collect();
    let ghost = format!("/rig/command/{}", plate.name);
    if !commanded.is_empty() {
        send_poses(rec, &ghost, &frame_times, &commanded)?;
        for (k, v) in plate.visuals.iter().enumerate() {
            log_visual(rec, &format!("{ghost}/visual_{k}"), v, true)?;
        }
    }
    Ok(())
}

/// The sensor's record against the thesis and the full physics, in the thesis's units.
fn log_sensor(rec: &RecordingStream, study: &Study) -> LogResult {
    let row_times: Vec<f64> = study.rows.iter().map(|r| r.time_s).collect();
    for (c, axis) in AXES.iter().enumerate() {
        let (scale, unit) = thesis_unit(c);
        let g = study.static_reading[c];
        let formula = if c < 3 { "eq. 6.2" } else { "eq. 6.1" };
        let rows = &study.rows;
        send_series(
            rec,
            &format!("/imu/{axis}/thesis"),
            &format!("{axis} expected, {formula} ({unit})"),
            EXPECTED,
            &row_times,
            rows.iter().map(|r| scale * r.thesis[c]),
        )?;
        send_series(
            rec,
            &format!("/imu/{axis}/recorded"),
            &format!("{axis} recorded, 1 g removed ({unit})"),
            RECORDED,
            &row_times,
            rows.iter().map(|r| scale * (r.recorded[c] - g)),
        )?;
        send_series(
            rec,
            &format!("/imu/{axis}/physics"),
            &format!("{axis} full physics, 1 g removed ({unit})"),
            [31, 119, 180],
            &row_times,
            rows.iter().map(|r| scale * (r.physics[c] - g)),
        )?;
    }
    Ok(())
}

/// The record's colour.
const RECORDED: [u8; 3] = [214, 39, 40];

/// A rehearsal per sensor axis (`/rehearsal/<axis>/{flight, cue, recorded}`, each less
/// the rig's reading at rest), the flight's events and the bounds' stretches as text on
/// `/events`, and each bound as a 0/1 level on `/bounds/<name>`.
fn log_rehearsal(rec: &RecordingStream, r: &Rehearsal) -> LogResult {
    let study = &r.study;
    let row_times: Vec<f64> = study.rows.iter().map(|row| row.time_s).collect();
    for (c, axis) in AXES.iter().enumerate() {
        let (scale, unit) = thesis_unit(c);
        let g = study.static_reading[c];
        send_series(
            rec,
            &format!("/rehearsal/{axis}/flight"),
            &format!("{axis} in flight, less the pad's reading ({unit})"),
            [44, 200, 80],
            &row_times,
            r.flight_signal.iter().map(|v| scale * (v[c] - g)),
        )?;
        send_series(
            rec,
            &format!("/rehearsal/{axis}/cue"),
            &format!(
                "{axis} the cue at the sensor, scaled by {:.3} ({unit})",
                r.cue.scale
            ),
            EXPECTED,
            &row_times,
            study.rows.iter().map(|row| scale * (row.physics[c] - g)),
        )?;
        send_series(
            rec,
            &format!("/rehearsal/{axis}/recorded"),
            &format!("{axis} recorded on the rig, less rest ({unit})"),
            RECORDED,
            &row_times,
            study.rows.iter().map(|row| scale * (row.recorded[c] - g)),
        )?;
    }
    let mut text: Vec<(f64, String, rerun::TextLogLevel)> = r
        .events
        .iter()
        .map(|(name, flight_s, rig_s)| {
            (
                *rig_s,
                format!("{name} (flight time {flight_s:.3} s)"),
                rerun::TextLogLevel::INFO.into(),
            )
        })
        .collect();
    for (k, b) in r.bounds.iter().enumerate() {
        for [from, to] in &b.stretches {
            text.push((
                *from,
                format!("{} holds the cue: {}", b.name, b.limit),
                rerun::TextLogLevel::WARN.into(),
            ));
            text.push((
                *to,
                format!("{} releases the cue", b.name),
                rerun::TextLogLevel::INFO.into(),
            ));
        }
        // The level: 1 inside a stretch, 0 outside, with a step at each end.
        let mut times = vec![row_times.first().copied().unwrap_or(0.0)];
        let mut values = vec![0.0];
        for [from, to] in &b.stretches {
            times.extend([*from, *from, *to, *to]);
            values.extend([0.0, 1.0, 1.0, 0.0]);
        }
        times.push(row_times.last().copied().unwrap_or(0.0));
        values.push(0.0);
        send_series(
            rec,
            &format!("/bounds/{}", b.name.replace(' ', "_").replace('\'', "")),
            b.name,
            PALETTE[k % PALETTE.len()],
            &times,
            values.into_iter(),
        )?;
    }
    text.sort_by(|a, b| a.0.total_cmp(&b.0));
    for (t, line, level) in text {
        rec.set_time(SIM_TIME, rerun::time::Duration::from_secs(t));
        rec.log("/events", &rerun::TextLog::new(line).with_level(level))?;
    }
    rec.reset_time();
    Ok(())
}

/// Joints (set-point and encoder), efforts and the closures' gaps, every physics step.
fn log_joints(
    rec: &RecordingStream,
    model: &RigModel,
    study: &Study,
) -> Result<(), Box<dyn std::error::Error>> {
    let step_times: Vec<f64> = study.trace.iter().map(|s| s.time_s).collect();
    let joints: Vec<&str> = (0..3)
        .map(|l| model.legs[l].prismatic.joint.as_str())
        .chain((0..3).map(|l| model.legs[l].active.joint.as_str()))
        .collect();
    for (c, joint) in joints.iter().enumerate() {
        let (scale, unit, force) = if c < 3 {
            (1e3, "mm", "N")
        } else {
            (1f64.to_degrees(), "°", "N·m")
        };
        let trace = &study.trace;
        send_series(
            rec,
            &format!("/joints/{joint}/setpoint"),
            &format!("card set-point ({unit})"),
            EXPECTED,
            &step_times,
            trace.iter().map(|s| scale * s.setpoint[c]),
        )?;
        send_series(
            rec,
            &format!("/joints/{joint}/encoder"),
            &format!("simulated encoder ({unit})"),
            [214, 39, 40],
            &step_times,
            trace.iter().map(|s| scale * s.report.position[c]),
        )?;
        send_series(
            rec,
            &format!("/efforts/{joint}"),
            &format!("{joint} ({force})"),
            PALETTE[c],
            &step_times,
            trace.iter().map(|s| s.report.effort[c]),
        )?;
    }
    for (k, closure) in model.closures.iter().enumerate() {
        send_series(
            rec,
            &format!("/fidelity/closure_gap/{}", closure.name),
            &format!("{} gap (µm)", closure.name),
            PALETTE[k],
            &step_times,
            study.trace.iter().map(|s| 1e6 * s.report.closure_gap_m[k]),
        )?;
    }
    Ok(())
}

/// The budget: each source's contribution as a level over the run.
fn log_budget(rec: &RecordingStream, study: &Study) -> Result<(), Box<dyn std::error::Error>> {
    let row_times: Vec<f64> = study.rows.iter().map(|r| r.time_s).collect();
    if let (Some(b), Some(&end)) = (&study.budget, row_times.last()) {
        let span = [row_times[0], end];
        for (c, axis) in AXES.iter().enumerate() {
            let unit = if c < 3 { "m/s²" } else { "rad/s" };
            for (k, (source, values)) in Source::ALL.iter().zip(&b.contributions).enumerate() {
                send_series(
                    rec,
                    &format!("/budget/{axis}/{}", source.key()),
                    &format!("{} ({unit} RMS)", source.key()),
                    PALETTE[k % PALETTE.len()],
                    &span,
                    [values[c]; 2].into_iter(),
                )?;
            }
            send_series(
                rec,
                &format!("/budget/{axis}/total"),
                &format!("total error ({unit} RMS)"),
                [230, 230, 230],
                &span,
                [b.total[c]; 2].into_iter(),
            )?;
        }
    }
    Ok(())
}

const PALETTE: [[u8; 3]; 8] = [
    [214, 39, 40],
    [31, 119, 180],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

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
