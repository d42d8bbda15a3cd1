//! Stage 1 of the pipeline (DIGEST §6, Fig. 4.2(a)): integrate the commanded
//! plate-centre acceleration and Euler-angle rates to the plate's pose, velocity and
//! attitude rate at every sample.
//!
//! The profile depends on time alone, so integration is quadrature on the profile's
//! values at the samples: over each step [t_k, t_k+1] the profile is the cubic through
//! the four nearest samples (k−1..k+2; one-sided at the ends), integrated exactly once
//! for the velocity and twice for the position:
//! v₊ = v + h (−f₋₁ + 13f₀ + 13f₁ − f₂)/24,
//! p₊ = p + h v + h² (−8f₋₁ + 129f₀ + 66f₁ − 7f₂)/360.
//! Fourth order: 2e-10 of the amplitude for the thesis's 10 rad/s profiles at 1 ms.
//! The six channels are evaluated in parallel (rayon), each once per sample, and
//! channels with the same source once between them.

use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;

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

const KEYS: [&str; 6] = [
    "accel_mm_s2.x",
    "accel_mm_s2.y",
    "accel_mm_s2.z",
    "rate_deg_s.roll",
    "rate_deg_s.pitch",
    "rate_deg_s.yaw",
];

/// Quadrature weights of the cubic through four samples, over one step, for
/// ∫f and for ∫(t₁ − s) f(s) ds (in units of h and h²): interior steps (nodes k−1..k+2),
/// the first step (nodes 0..3) and the last (nodes n−3..n).
const INTERIOR: ([f64; 4], [f64; 4]) = (
    [-1.0 / 24.0, 13.0 / 24.0, 13.0 / 24.0, -1.0 / 24.0],
    [-8.0 / 360.0, 129.0 / 360.0, 66.0 / 360.0, -7.0 / 360.0],
);
const FIRST: ([f64; 4], [f64; 4]) = (
    [9.0 / 24.0, 19.0 / 24.0, -5.0 / 24.0, 1.0 / 24.0],
    [97.0 / 360.0, 114.0 / 360.0, -39.0 / 360.0, 8.0 / 360.0],
);
const LAST: ([f64; 4], [f64; 4]) = (
    [1.0 / 24.0, -5.0 / 24.0, 19.0 / 24.0, 9.0 / 24.0],
    [7.0 / 360.0, -36.0 / 360.0, 171.0 / 360.0, 38.0 / 360.0],
);

/// The fewest samples the four-point quadrature needs.
pub const MIN_SAMPLES: usize = 4;

/// Integrates `profile` from `home` (stage 1).
pub fn integrate(profile: &Profile, home: &Pose) -> Result<Trajectory, NonFiniteProfile> {
    let h = profile.sample_interval_s;
    let n = (profile.duration_s / h).round() as usize;
    let channels: Vec<&Channel> = profile.accel.iter().chain(&profile.rate).collect();
    // Channels with the same source (a mixed test often commands one waveform on
    // several axes) are evaluated once.
    let first_alike: Vec<usize> = (0..channels.len())
        .map(|c| {
            (0..c)
                .find(|&d| channels[d].same_source(channels[c]))
                .unwrap_or(c)
        })
        .collect();
    // values[c][k]: channel c at t_k (empty for a channel that repeats an earlier one).
    let values: Vec<Vec<f64>> = channels
        .par_iter()
        .enumerate()
        .map(|(c, channel)| {
            if first_alike[c] != c {
                return Ok(Vec::new());
            }
            (0..=n)
                .map(|k| {
                    let t = k as f64 * h;
                    let value = channel.at(t);
                    if value.is_finite() {
                        Ok(value)
                    } else {
                        Err(NonFiniteProfile {
                            key: KEYS[c],
                            text: channel.text.clone(),
                            time_s: t,
                            value,
                        })
                    }
                })
                .collect()
        })
        .collect::<Result<_, _>>()?;
    let at = |c: usize, k: usize| values[first_alike[c]][k];

    let x_home = home.to_vector();
    let mut p = profile.initial_position_m;
    let mut v = profile.initial_velocity_m_s;
    let mut angles = profile.initial_attitude_rad;
    let mut samples = Vec::with_capacity(n + 1);
    for k in 0..=n {
        let x = x_home + Vector6::new(p.x, p.y, p.z, angles.x, angles.y, angles.z);
        samples.push(Sample {
            time_s: k as f64 * h,
            pose: Pose::from_vector(&x),
            velocity: Vector6::new(v.x, v.y, v.z, at(3, k), at(4, k), at(5, k)),
            accel_m_s2: Vector3::new(at(0, k), at(1, k), at(2, k)),
        });
        if k == n {
            break;
        }
        let (first, (once, twice)) = match k {
            0 => (0, FIRST),
            k if k + 1 == n => (n - 3, LAST),
            k => (k - 1, INTERIOR),
        };
        let quad = |c: usize, w: &[f64; 4]| (0..4).map(|j| w[j] * at(c, first + j)).sum::<f64>();
        for axis in 0..3 {
            p[axis] += h * v[axis] + h * h * quad(axis, &twice);
            v[axis] += h * quad(axis, &once);
            angles[axis] += h * quad(axis + 3, &once);
        }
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
