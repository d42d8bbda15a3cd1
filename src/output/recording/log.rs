//! Each part of a recording logged: the rig's links and closures over time, the sensor's
//! record beside its expectations, the joints, the error budget, a rehearsal's flight
//! and cue.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rerun::{RecordingStream, TimeColumn};

use crate::model::RigModel;
use crate::model::kinematics::Pose;
use crate::output::thesis_unit;
use crate::pipeline::profile;
use crate::rehearse::Rehearsal;
use crate::scenario::Scenario;
use crate::study::{AXES, Source, Study};

/// The timeline of every entity.
pub const SIM_TIME: &str = "sim_time";
/// 3D frames per second of simulated time.
pub const FRAMES_PER_S: f64 = 60.0;

pub(super) fn isometry_of(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.position_m),
        UnitQuaternion::from_rotation_matrix(&pose.rotation()),
    )
}

pub(super) fn transform(iso: &Isometry3<f64>) -> rerun::Transform3D {
    let t = iso.translation.vector;
    let q = iso.rotation.coords;
    rerun::Transform3D::from_translation_rotation(
        [t.x as f32, t.y as f32, t.z as f32],
        rerun::Quaternion::from_xyzw([q.x as f32, q.y as f32, q.z as f32, q.w as f32]),
    )
}

/// Sends a pose over time as Transform3D columns.
pub(super) fn send_poses(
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
pub(super) fn send_series(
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
pub(super) const EXPECTED: [u8; 3] = [255, 190, 0];

/// Logs a URDF visual's shape (link-local coordinates) at `path`: in its material's
/// colour, or as a wireframe `ghost` in [`EXPECTED`]'s colour.
pub(super) fn log_visual(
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

pub(super) type LogResult = Result<(), Box<dyn std::error::Error>>;

pub(super) const PALETTE: [[u8; 3]; 8] = [
    [214, 39, 40],
    [31, 119, 180],
    [44, 160, 44],
    [148, 103, 189],
    [255, 127, 14],
    [140, 86, 75],
    [227, 119, 194],
    [23, 190, 207],
];

/// What every recording has: the view coordinates, the rig, the joints.
pub(super) fn log_common(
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
pub(super) fn log_rig(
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
pub(super) fn log_sensor(rec: &RecordingStream, study: &Study) -> LogResult {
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
pub(super) const RECORDED: [u8; 3] = [214, 39, 40];

/// A rehearsal per sensor axis (`/rehearsal/<axis>/{flight, cue, recorded}`, each less
/// the rig's reading at rest), the flight's events and the bounds' stretches as text on
/// `/events`, and each bound as a 0/1 level on `/bounds/<name>`.
pub(super) fn log_rehearsal(rec: &RecordingStream, r: &Rehearsal) -> LogResult {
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
pub(super) fn log_joints(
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
pub(super) fn log_budget(
    rec: &RecordingStream,
    study: &Study,
) -> Result<(), Box<dyn std::error::Error>> {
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
