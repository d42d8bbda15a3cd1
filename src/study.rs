//! The sensor test rehearsed end to end (`twin scenario`): the pipeline drives the
//! physics twin, the virtual IMU on the plate is recorded by the DAQ, and the record is
//! compared with what the thesis expects from the command (eq. 6.1 for the rates,
//! eq. 6.2 for the accelerations) and with the full physics of the command (specific
//! force at the sensor point, gravity and lever arm included).

use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3, Vector6};
use serde::Serialize;

use crate::card::Card;
use crate::imu::{self, ImuSpec, ImuState};
use crate::kinematics::Pose;
use crate::model::RigModel;
use crate::physics::{self, SimRig};
use crate::profile::{self, Trajectory};
use crate::scenario::Scenario;
use crate::setpoints::{self, Plan};

/// The six sensor axes, in record order.
pub const AXES: [&str; 6] = ["ax", "ay", "az", "wx", "wy", "wz"];

/// One recorded DAQ sample and the two expected signals at its time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row {
    /// Time (s).
    pub time_s: f64,
    /// What the DAQ recorded, physical units: ax ay az (m/s²), wx wy wz (rad/s).
    pub recorded: [f64; 6],
    /// The recorded voltages (V).
    pub volts: [f64; 6],
    /// The thesis's expectation from the command: eq. 6.2 (no gravity, no lever arm)
    /// and eq. 6.1.
    pub thesis: [f64; 6],
    /// Full physics of the command at the sensor point, gravity included.
    pub physics: [f64; 6],
}

/// How one axis compares.
#[derive(Clone, Debug, Serialize)]
pub struct AxisStudy {
    /// RMS of recorded − thesis (static 1 g removed from the record) (m/s² or rad/s).
    pub rms_error_vs_thesis: f64,
    /// Largest |recorded − thesis|.
    pub max_error_vs_thesis: f64,
    /// RMS of recorded − full physics.
    pub rms_error_vs_physics: f64,
    /// Largest |recorded − full physics|.
    pub max_error_vs_physics: f64,
    /// Correlation of the record with the thesis's signal.
    pub correlation_vs_thesis: f64,
    /// Amplitude at the profile's frequency, record over thesis.
    pub amplitude_ratio: f64,
    /// Phase of the record behind the thesis's signal at the profile's frequency (deg).
    pub phase_lag_deg: f64,
    /// Amplitude ratio against the full-physics signal.
    pub amplitude_ratio_vs_physics: f64,
    /// Phase lag against the full-physics signal (deg).
    pub phase_lag_deg_vs_physics: f64,
}

/// A rehearsed run.
pub struct Study {
    /// Every DAQ sample.
    pub rows: Vec<Row>,
    /// Per axis, in [`AXES`] order.
    pub axes: Vec<AxisStudy>,
    /// Largest loop-closure gap (m).
    pub loop_closure_max_m: f64,
    /// RMS distance of the plate from the commanded pose at the same time (m).
    pub plate_tracking_rms_m: f64,
    /// Physics steps run, the settling before the record included.
    pub physics_steps: usize,
    /// Wall time of the physics and the sensor (s).
    pub wall_s: f64,
}

/// Why a study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The scenario has no `[sensor]`.
    #[error("the scenario has no [sensor] table; expected a sensor preset and its mounting")]
    NoSensor,
    /// The profile breaks a limit or makes parts clash.
    #[error("refused: {0} (see `twin check`)")]
    Unsafe(String),
    /// The profile or the physics failed.
    #[error("{0}")]
    Failed(String),
}

/// Body rates from Euler-angle rates (eq. 6.1) at attitude (α, β).
fn body_rates(alpha: f64, beta: f64, rates: &Vector3<f64>) -> Vector3<f64> {
    let (a_dot, b_dot, g_dot) = (rates.x, rates.y, rates.z);
    Vector3::new(
        -g_dot * beta.sin() + a_dot,
        g_dot * beta.cos() * alpha.sin() + b_dot * alpha.cos(),
        g_dot * beta.cos() * alpha.cos() - b_dot * alpha.sin(),
    )
}

/// The commanded motion at time `t` (linear interpolation between samples): pose,
/// Euler rates and P̈.
fn command_at(trajectory: &Trajectory, t: f64) -> (Pose, Vector6<f64>, Vector3<f64>) {
    let s = &trajectory.samples;
    let h = trajectory.sample_interval_s;
    let k = ((t / h).floor() as usize).min(s.len() - 2);
    let u = ((t - s[k].time_s) / h).clamp(0.0, 1.0);
    let x = s[k].pose.to_vector() * (1.0 - u) + s[k + 1].pose.to_vector() * u;
    let v = s[k].velocity * (1.0 - u) + s[k + 1].velocity * u;
    let a = s[k].accel_m_s2 * (1.0 - u) + s[k + 1].accel_m_s2 * u;
    (Pose::from_vector(&x), v, a)
}

/// The expected readings from the command at `t`: the thesis's (eqs. 6.1, 6.2) and full
/// physics (specific force at the sensor point, with gravity and the lever arm).
fn expected(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    t: f64,
    gravity: &Vector3<f64>,
) -> ([f64; 6], [f64; 6]) {
    let (pose, xdot, accel) = command_at(trajectory, t);
    let r = pose.rotation();
    let body = body_rates(
        pose.roll_rad,
        pose.pitch_rad,
        &xdot.fixed_rows::<3>(3).into_owned(),
    );
    let mount = spec.plate_from_sensor.rotation.to_rotation_matrix();
    let thesis_a = mount.transpose() * (r.transpose() * accel);
    let thesis_w = mount.transpose() * body;
    // Full physics: ω and α of the plate from the commanded attitude, a_P = P̈ + α×p + ω×(ω×p).
    let omega_at = |tt: f64| {
        let (p, v, _) = command_at(trajectory, tt);
        p.rotation() * body_rates(p.roll_rad, p.pitch_rad, &v.fixed_rows::<3>(3).into_owned())
    };
    const DIFF_S: f64 = 1e-4;
    let omega = omega_at(t);
    let alpha = (omega_at(t + DIFF_S) - omega_at((t - DIFF_S).max(0.0)))
        / (t + DIFF_S - (t - DIFF_S).max(0.0));
    let p = r * spec.plate_from_sensor.translation.vector;
    let a_point = accel + alpha.cross(&p) + omega.cross(&omega.cross(&p));
    let world_from_sensor: Rotation3<f64> = r * mount;
    let physics_a = world_from_sensor.transpose() * (a_point - gravity);
    let physics_w = world_from_sensor.transpose() * omega;
    (
        [
            thesis_a.x, thesis_a.y, thesis_a.z, thesis_w.x, thesis_w.y, thesis_w.z,
        ],
        [
            physics_a.x,
            physics_a.y,
            physics_a.z,
            physics_w.x,
            physics_w.y,
            physics_w.z,
        ],
    )
}

/// Least-squares a cos ωt + b sin ωt + c over samples (t, y); returns the amplitude and
/// phase of y ≈ A cos(ωt − φ) + c.
pub fn fit_sinusoid(t: &[f64], y: &[f64], omega: f64) -> (f64, f64) {
    let mut ata = nalgebra::Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (&tt, &yy) in t.iter().zip(y) {
        let row = Vector3::new((omega * tt).cos(), (omega * tt).sin(), 1.0);
        ata += row * row.transpose();
        atb += row * yy;
    }
    let x = ata.lu().solve(&atb).unwrap_or_else(Vector3::zeros);
    (x[0].hypot(x[1]), x[1].atan2(x[0]))
}

fn compare(t: &[f64], got: &[f64], want: &[f64], omega: f64) -> (f64, f64, f64, f64, f64) {
    let n = got.len() as f64;
    let errors: Vec<f64> = got.iter().zip(want).map(|(g, w)| g - w).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let max = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let (mg, mw) = (mean(got), mean(want));
    let cov: f64 = got.iter().zip(want).map(|(g, w)| (g - mg) * (w - mw)).sum();
    let var_g: f64 = got.iter().map(|g| (g - mg).powi(2)).sum();
    let var_w: f64 = want.iter().map(|w| (w - mw).powi(2)).sum();
    let correlation = cov / (var_g * var_w).sqrt();
    let (amp_g, ph_g) = fit_sinusoid(t, got, omega);
    let (amp_w, ph_w) = fit_sinusoid(t, want, omega);
    let lag = ((ph_g - ph_w + PI).rem_euclid(2.0 * PI) - PI).to_degrees();
    (rms, max, correlation, amp_g / amp_w, lag)
}

/// Runs `scenario` with its sensor on the physics twin and compares the record.
/// `omega_rad_s` is the profile's frequency for amplitude and phase (10 rad/s for the
/// thesis's tests).
pub fn run(model: &RigModel, scenario: &Scenario, omega_rad_s: f64) -> Result<Study, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let plan: Plan = setpoints::plan(model, &trajectory, scenario.controller.contour_interval_s);
    if let Some(v) = plan.violations.first() {
        return Err(StudyError::Unsafe(v.to_string()));
    }
    if let Some(c) = plan.clashes.first() {
        return Err(StudyError::Unsafe(c.to_string()));
    }
    let card = Card::new(&plan.setpoints, &scenario.controller);
    let options = scenario.simulation;
    let gravity = Vector3::new(0.0, 0.0, options.gravity_m_s2);
    let dt = options.dt_s;
    let every = (1.0 / (spec.daq.sample_rate_hz * dt)).round().max(1.0) as usize;
    let wall = std::time::Instant::now();
    let mut rig = SimRig::new(model, &trajectory.samples[0].pose, options)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    rig.settle(&card.setpoint(0.0), physics::SETTLE_S)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let mut state = ImuState::new(spec, scenario.seed);
    // The commanded profile's end: the card plays it out more slowly; compare over the
    // command's own duration, as the thesis does.
    let steps = (scenario.profile.duration_s / dt).round() as usize;
    let mut rows = Vec::with_capacity(steps / every + 1);
    let (mut gap, mut track_sq) = (0.0f64, 0.0);
    for k in 0..steps {
        let (setpoint, velocity) = card.setpoint_and_velocity(k as f64 * dt);
        let report = rig
            .step(&setpoint, &velocity)
            .map_err(|e| StudyError::Failed(e.to_string()))?;
        gap = gap
            .max(report.closure_gap_m[0])
            .max(report.closure_gap_m[1]);
        let (f, w) = spec.sensed(&report.plate, &gravity);
        let sample = imu::sample(spec, &mut state, &f, &w, dt);
        let t_end = rig.time_s;
        let (commanded, _, _) = command_at(&trajectory, t_end.min(scenario.profile.duration_s));
        track_sq += (rig.plate_pose().position_m - commanded.position_m).norm_squared();
        if k % every == 0 {
            let (thesis, physics) = expected(
                spec,
                &trajectory,
                t_end.min(scenario.profile.duration_s),
                &gravity,
            );
            let a = sample.accel_m_s2;
            let g = sample.gyro_rad_s;
            rows.push(Row {
                time_s: t_end,
                recorded: [a.x, a.y, a.z, g.x, g.y, g.z],
                volts: sample.volts,
                thesis,
                physics,
            });
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    // The thesis compares with the static 1 g removed: gravity as the sensor sees it at
    // the start pose.
    let start = trajectory.samples[0].pose.rotation()
        * spec.plate_from_sensor.rotation.to_rotation_matrix();
    let static_g = start.transpose() * -gravity;
    let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    let axes = (0..6)
        .map(|c| {
            let recorded: Vec<f64> = rows.iter().map(|r| r.recorded[c]).collect();
            let minus_g: Vec<f64> = rows
                .iter()
                .map(|r| r.recorded[c] - if c < 3 { static_g[c] } else { 0.0 })
                .collect();
            let thesis: Vec<f64> = rows.iter().map(|r| r.thesis[c]).collect();
            let physics: Vec<f64> = rows.iter().map(|r| r.physics[c]).collect();
            let (rms_t, max_t, corr, amp_t, lag_t) = compare(&t, &minus_g, &thesis, omega_rad_s);
            let (rms_p, max_p, _, amp_p, lag_p) = compare(&t, &recorded, &physics, omega_rad_s);
            AxisStudy {
                rms_error_vs_thesis: rms_t,
                max_error_vs_thesis: max_t,
                rms_error_vs_physics: rms_p,
                max_error_vs_physics: max_p,
                correlation_vs_thesis: corr,
                amplitude_ratio: amp_t,
                phase_lag_deg: lag_t,
                amplitude_ratio_vs_physics: amp_p,
                phase_lag_deg_vs_physics: lag_p,
            }
        })
        .collect();
    Ok(Study {
        rows,
        axes,
        loop_closure_max_m: gap,
        plate_tracking_rms_m: (track_sq / steps.max(1) as f64).sqrt(),
        // The settling steps ran inside the same wall time.
        physics_steps: steps + (physics::SETTLE_S / dt).round() as usize,
        wall_s,
    })
}
