//! Stage 1 of the pipeline (DIGEST §6, Fig. 4.2(a)): integrate the commanded
//! plate-centre acceleration and Euler-angle rates to the plate's pose, velocity and
//! attitude rate at every sample.
//!
//! The profile depends on time alone, so integration is quadrature. Each sample step
//! uses Simpson's rule on the step's ends and midpoint (RK4 for ẍ = a(t)):
//! v₊ = v + h/6 (a₀ + 4a½ + a₁), p₊ = p + h v + h²/6 (a₀ + 2a½), θ₊ = θ + h/6 (θ̇₀ + 4θ̇½ + θ̇₁).
//! Its global error is about h⁴/2880 · [f‴] (Euler–Maclaurin), 1e-11 of the amplitude
//! for the thesis's 10 rad/s profiles at 1 ms.

use nalgebra::{Vector3, Vector6};

use crate::kinematics::Pose;
use crate::scenario::{Channel, Profile};

/// The commanded motion at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time from the start (s).
    pub time_s: f64,
    /// Plate pose in the base frame (home plus the integrated change).
    pub pose: Pose,
    /// Ẋ = [Ṗx Ṗy Ṗz α̇ β̇ γ̇] (m/s, rad/s).
    pub velocity: Vector6<f64>,
    /// Commanded P̈ in inertial axes (m/s²).
    pub accel_m_s2: Vector3<f64>,
}

/// The integrated profile: one [`Sample`] per sample interval, from t = 0 to the
/// duration inclusive.
#[derive(Clone, Debug)]
pub struct Trajectory {
    /// Sample interval (s).
    pub sample_interval_s: f64,
    /// Samples, in time order.
    pub samples: Vec<Sample>,
}

/// A profile value that is not a finite number.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("profile.{key} = \"{text}\" is {value} at t = {time_s} s; expected a finite number")]
pub struct NonFiniteProfile {
    /// Scenario key of the channel.
    pub key: &'static str,
    /// Its expression.
    pub text: String,
    /// Where it fails (s).
    pub time_s: f64,
    /// The value.
    pub value: f64,
}

const ACCEL_KEYS: [&str; 3] = ["accel_mm_s2.x", "accel_mm_s2.y", "accel_mm_s2.z"];
const RATE_KEYS: [&str; 3] = ["rate_deg_s.roll", "rate_deg_s.pitch", "rate_deg_s.yaw"];

fn eval(
    channels: &[Channel; 3],
    keys: &[&'static str; 3],
    t: f64,
) -> Result<Vector3<f64>, NonFiniteProfile> {
    let mut out = Vector3::zeros();
    for k in 0..3 {
        let value = channels[k].at(t);
        if !value.is_finite() {
            return Err(NonFiniteProfile {
                key: keys[k],
                text: channels[k].text.clone(),
                time_s: t,
                value,
            });
        }
        out[k] = value;
    }
    Ok(out)
}

/// Integrates `profile` from `home` (stage 1).
pub fn integrate(profile: &Profile, home: &Pose) -> Result<Trajectory, NonFiniteProfile> {
    let h = profile.sample_interval_s;
    let n = (profile.duration_s / h).round() as usize;
    let mut samples = Vec::with_capacity(n + 1);
    let mut p = profile.initial_position_m;
    let mut v = profile.initial_velocity_m_s;
    let mut angles = profile.initial_attitude_rad;
    let mut a0 = eval(&profile.accel, &ACCEL_KEYS, 0.0)?;
    let mut r0 = eval(&profile.rate, &RATE_KEYS, 0.0)?;
    let x_home = home.to_vector();
    for k in 0..=n {
        let t = k as f64 * h;
        let x = x_home + Vector6::new(p.x, p.y, p.z, angles.x, angles.y, angles.z);
        samples.push(Sample {
            time_s: t,
            pose: Pose::from_vector(&x),
            velocity: Vector6::new(v.x, v.y, v.z, r0.x, r0.y, r0.z),
            accel_m_s2: a0,
        });
        if k == n {
            break;
        }
        let (a_mid, a1) = (
            eval(&profile.accel, &ACCEL_KEYS, t + 0.5 * h)?,
            eval(&profile.accel, &ACCEL_KEYS, t + h)?,
        );
        let (r_mid, r1) = (
            eval(&profile.rate, &RATE_KEYS, t + 0.5 * h)?,
            eval(&profile.rate, &RATE_KEYS, t + h)?,
        );
        p += h * v + h * h / 6.0 * (a0 + 2.0 * a_mid);
        v += h / 6.0 * (a0 + 4.0 * a_mid + a1);
        angles += h / 6.0 * (r0 + 4.0 * r_mid + r1);
        (a0, r0) = (a1, r1);
    }
    Ok(Trajectory {
        sample_interval_s: h,
        samples,
    })
}

/// A coordinate of the integrated pose that runs away from where it started.
#[derive(Clone, Debug, PartialEq)]
pub struct Drift {
    /// Which coordinate: "Px", ..., "yaw".
    pub coordinate: &'static str,
    /// Mean rate over the run times the duration (m or rad).
    pub drift: f64,
    /// Half the peak-to-peak of the rate (m/s or rad/s).
    pub rate_swing: f64,
}

/// A mean rate larger than this fraction of the rate's half peak-to-peak is drift.
pub const DRIFT_FRACTION: f64 = 0.5;
/// Net motions smaller than this (m or rad) are never drift.
pub const DRIFT_FLOOR: f64 = 1e-6;

/// Coordinates whose integral runs away, such as a sine acceleration from rest, whose
/// velocity (A/ω)(1 − cos ωt) never comes back through zero: the mean rate over the
/// run exceeds [`DRIFT_FRACTION`] of the rate's half peak-to-peak, and moves the
/// coordinate by more than [`DRIFT_FLOOR`]. An oscillating rate (a cosine acceleration
/// from rest) has a mean near zero over any whole number of periods, and small against
/// its swing over a part of one.
pub fn drift(trajectory: &Trajectory) -> Vec<Drift> {
    const NAMES: [&str; 6] = ["Px", "Py", "Pz", "roll", "pitch", "yaw"];
    let s = &trajectory.samples;
    let duration = s.last().map_or(0.0, |l| l.time_s);
    let mut out = Vec::new();
    for (c, coordinate) in NAMES.iter().copied().enumerate() {
        let mean = s.iter().map(|x| x.velocity[c]).sum::<f64>() / s.len() as f64;
        let (lo, hi) = s.iter().fold((f64::MAX, f64::MIN), |(lo, hi), x| {
            (lo.min(x.velocity[c]), hi.max(x.velocity[c]))
        });
        let rate_swing = 0.5 * (hi - lo);
        let drift = mean * duration;
        if drift.abs() > DRIFT_FLOOR && mean.abs() > DRIFT_FRACTION * rate_swing {
            out.push(Drift {
                coordinate,
                drift,
                rate_swing,
            });
        }
    }
    out
}
