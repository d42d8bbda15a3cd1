//! What the sensor should read of the commanded motion: the thesis's expectation (eq. 6.1
//! for the body rates, eq. 6.2 for the accelerations, DIGEST §6) and the full physics at
//! the mounted sensor (specific force with gravity and the lever arm), through the
//! sensor's known one-pole bandwidth where asked. Reads the integrated [`Trajectory`] and
//! the sensor's spec; gives readings per time, and [`expected_record`] for `twin
//! expected`.

use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3, Vector6};

use super::results::StudyError;
use crate::model::kinematics::Pose;
use crate::pipeline::profile::{self, Trajectory};
use crate::scenario::Scenario;
use crate::sensor::imu::ImuSpec;

/// Body rates from Euler-angle rates (eq. 6.1) at attitude (α, β).
pub(super) fn body_rates(alpha: f64, beta: f64, rates: &Vector3<f64>) -> Vector3<f64> {
    let (a_dot, b_dot, g_dot) = (rates.x, rates.y, rates.z);
    Vector3::new(
        -g_dot * beta.sin() + a_dot,
        g_dot * beta.cos() * alpha.sin() + b_dot * alpha.cos(),
        g_dot * beta.cos() * alpha.cos() - b_dot * alpha.sin(),
    )
}

/// The commanded motion at time `t` (linear interpolation between samples): pose,
/// Euler rates and P̈.
pub(super) fn command_at(trajectory: &Trajectory, t: f64) -> (Pose, Vector6<f64>, Vector3<f64>) {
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
/// physics (specific force at the sensor point, with gravity and the lever arm). With
/// `static_gravity` (sensor axes) the full physics reads that fixed specific force of
/// gravity instead of g through the commanded attitude (the budget's
/// `gravity_projection` removed).
pub(super) fn expected(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    t: f64,
    gravity: &Vector3<f64>,
    static_gravity: Option<&Vector3<f64>>,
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
    // α by a difference of ω about t, one-sided at the command's ends (ω is held past
    // its last sample, and a difference across the end would halve α there).
    const DIFF_S: f64 = 1e-4;
    let omega = omega_at(t);
    let end = trajectory.samples.last().map_or(t, |s| s.time_s);
    let (lo, hi) = ((t - DIFF_S).max(0.0), (t + DIFF_S).min(end.max(t)));
    let alpha = (omega_at(hi) - omega_at(lo)) / (hi - lo);
    let p = r * spec.plate_from_sensor.translation.vector;
    let a_point = accel + alpha.cross(&p) + omega.cross(&omega.cross(&p));
    let world_from_sensor: Rotation3<f64> = r * mount;
    let physics_a = match static_gravity {
        None => world_from_sensor.transpose() * (a_point - gravity),
        Some(up) => world_from_sensor.transpose() * a_point + up,
    };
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

/// One DAQ sample of [`expected_record`]: time (s), the six readings (m/s², rad/s) and
/// the six voltages (V).
pub type ExpectedSample = (f64, [f64; 6], [f64; 6]);

/// What the sensor should read of the command, on the DAQ's time base (`twin
/// expected`): per DAQ sample n at t = n / f_DAQ, [`filtered_expectation`] of the
/// mounted sensor, then in the DAQ's volts, V = V₀ + k x clamped to the supply. An ideal
/// sensor: no scale, bias or noise, so that what the record differs by is the sensor's
/// own error.
pub fn expected_record(
    scenario: &Scenario,
    home: &Pose,
) -> Result<Vec<ExpectedSample>, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let trajectory = profile::integrate(&scenario.profile, home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let dt = 1.0 / spec.daq.sample_rate_hz;
    let n = (scenario.profile.duration_s * spec.daq.sample_rate_hz).round() as usize;
    let times: Vec<f64> = (0..=n).map(|k| k as f64 * dt).collect();
    let readings = filtered_expectation(
        spec,
        &trajectory,
        scenario.profile.duration_s,
        &gravity,
        None,
        &times,
    );
    let triads = [&spec.accel, &spec.gyro];
    Ok(times
        .iter()
        .zip(readings)
        .map(|(&t, y)| {
            let volts = std::array::from_fn(|c| {
                let triad = triads[c / 3];
                (triad.zero_v + triad.sensitivity_v * y[c]).clamp(0.0, spec.supply_v)
            });
            (t, y, volts)
        })
        .collect())
}

/// The full physics of the commanded motion at the mounted sensor `spec` ([`expected`]'s
/// second half; with `static_gravity` as there) at `times` (from t = 0 on), through the
/// sensor's known one-pole bandwidth: discretised exactly for an input linear between
/// the times (a first-order hold, y⁺ = E y + (1 − c) x⁺ + (c − E) x with E = e^{−Δt/τ},
/// c = τ (1 − E)/Δt). Before t = 0 the plate rests at the start pose, and the filter
/// starts there, as the virtual sensor's does; the command starts at t = 0 with its
/// first value, and is held after `duration_s`.
pub(super) fn filtered_expectation(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    duration_s: f64,
    gravity: &Vector3<f64>,
    static_gravity: Option<&Vector3<f64>>,
    times: &[f64],
) -> Vec<[f64; 6]> {
    let taus = [&spec.accel, &spec.gyro].map(|t| 1.0 / (2.0 * PI * t.bandwidth_hz));
    let reading = |t: f64| expected(spec, trajectory, t.min(duration_s), gravity, static_gravity).1;
    let mut y = rest_reading(spec, trajectory, gravity, static_gravity);
    let (mut x_prev, mut t_prev) = (reading(0.0), 0.0);
    let mut out = Vec::with_capacity(times.len());
    for &t in times {
        let span = t - t_prev;
        if span > 0.0 {
            let x = reading(t);
            for c in 0..6 {
                let tau = taus[c / 3];
                let e = (-span / tau).exp();
                let cc = if tau > 0.0 {
                    tau * (1.0 - e) / span
                } else {
                    0.0
                };
                y[c] = e * y[c] + (1.0 - cc) * x[c] + (cc - e) * x_prev[c];
            }
            (x_prev, t_prev) = (x, t);
        }
        out.push(y);
    }
    out
}

/// What the sensor `spec` reads on the plate at rest at the command's start pose:
/// gravity alone (or `static_gravity`, as [`expected`] takes it), no rate.
pub(super) fn rest_reading(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    gravity: &Vector3<f64>,
    static_gravity: Option<&Vector3<f64>>,
) -> [f64; 6] {
    let (pose, _, _) = command_at(trajectory, 0.0);
    let mount = spec.plate_from_sensor.rotation.to_rotation_matrix();
    let world_from_sensor: Rotation3<f64> = pose.rotation() * mount;
    let a = match static_gravity {
        None => world_from_sensor.transpose() * -gravity,
        Some(up) => *up,
    };
    [a.x, a.y, a.z, 0.0, 0.0, 0.0]
}
