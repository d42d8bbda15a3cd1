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

use std::path::Path;

use nalgebra::{Vector3, Vector6};
use rayon::prelude::*;
use serde::Deserialize;

use super::channel::{Channel, Table, TableError};
use crate::config::{self, Invalid};
use crate::model::Pose;
use crate::units::M_PER_MM;

/// The command profile (DIGEST §6, stage 1).
#[derive(Clone, Debug)]
pub struct Profile {
    /// Length of the profile (s).
    pub duration_s: f64,
    /// Integration and check step (s).
    pub sample_interval_s: f64,
    /// Plate-centre acceleration P̈x, P̈y, P̈z in inertial axes (m/s²).
    pub accel: [Channel; 3],
    /// Euler-angle rates α̇, β̇, γ̇ (rad/s).
    pub rate: [Channel; 3],
    /// Initial position change from home (m).
    pub initial_position_m: Vector3<f64>,
    /// Initial attitude change from home, α β γ (rad).
    pub initial_attitude_rad: Vector3<f64>,
    /// Initial velocity (m/s).
    pub initial_velocity_m_s: Vector3<f64>,
}

/// `[profile]`: the command profile's keys (units in their names).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileToml {
    duration_s: f64,
    #[serde(default = "default_sample_interval_ms")]
    sample_interval_ms: f64,
    #[serde(default)]
    accel_mm_s2: AxesToml,
    #[serde(default)]
    rate_deg_s: AnglesToml,
    #[serde(default)]
    initial: InitialToml,
    table: Option<TableToml>,
}

/// `[profile.table]`: channels read from a CSV table; column names per channel.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TableToml {
    /// The CSV file, relative to the scenario file.
    file: String,
    /// The column of times, in seconds.
    time_column_s: String,
    #[serde(default)]
    accel_mm_s2: AxesToml,
    #[serde(default)]
    rate_deg_s: AnglesToml,
}

fn default_sample_interval_ms() -> f64 {
    1.0
}

/// A channel left out is "0".
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct AxesToml {
    x: Option<String>,
    y: Option<String>,
    z: Option<String>,
}

/// A channel left out is "0".
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct AnglesToml {
    roll: Option<String>,
    pitch: Option<String>,
    yaw: Option<String>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct InitialToml {
    #[serde(default, deserialize_with = "config::numbers")]
    position_mm: [f64; 3],
    #[serde(default, deserialize_with = "config::numbers")]
    attitude_deg: [f64; 3],
    #[serde(default, deserialize_with = "config::numbers")]
    velocity_mm_s: [f64; 3],
}

/// Why `[profile]` was refused.
#[derive(Debug, thiserror::Error)]
pub enum ProfileError {
    /// A key's value (the key relative to `[profile]`).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The CSV table.
    #[error(transparent)]
    Table(#[from] TableError),
}

impl ProfileToml {
    /// The sample interval as written (ms), for messages.
    pub fn sample_interval_ms(&self) -> f64 {
        self.sample_interval_ms
    }
}

impl Profile {
    /// The profile `[profile]` describes; a table file is resolved in `dir` (the
    /// scenario's folder). Refuses non-positive durations and intervals, a duration
    /// that is not a whole number (at least [`MIN_SAMPLES`] − 1) of sample intervals,
    /// a channel with two sources, an expression that does not parse or is in more
    /// than `t`, and non-finite initial values.
    pub fn from_toml(raw: &ProfileToml, dir: &Path) -> Result<Self, ProfileError> {
        let duration_s = config::positive("duration_s", raw.duration_s)?;
        let sample_interval_s =
            config::positive("sample_interval_ms", raw.sample_interval_ms)? * 1e-3;
        let samples = duration_s / sample_interval_s;
        if (samples - samples.round()).abs() > 1e-9 * samples.max(1.0) {
            return Err(Invalid::new(
                "duration_s",
                duration_s.to_string(),
                "a whole number of sample intervals",
            )
            .into());
        }
        if (samples.round() as usize) < MIN_SAMPLES - 1 {
            return Err(Invalid::new(
                "duration_s",
                duration_s.to_string(),
                format!("at least {} sample intervals", MIN_SAMPLES - 1),
            )
            .into());
        }
        let none = (AxesToml::default(), AnglesToml::default());
        let (ta, tr) = raw
            .table
            .as_ref()
            .map_or((&none.0, &none.1), |t| (&t.accel_mm_s2, &t.rate_deg_s));
        // The CSV table, when there is one: its times and the columns it is asked for.
        let table = match &raw.table {
            None => None,
            Some(t) => {
                let declared: Vec<&String> = [&ta.x, &ta.y, &ta.z, &tr.roll, &tr.pitch, &tr.yaw]
                    .into_iter()
                    .flatten()
                    .collect();
                Some(Table::read(
                    dir,
                    &t.file,
                    &t.time_column_s,
                    &declared,
                    duration_s,
                )?)
            }
        };
        let channel = |key: &str, text: &Option<String>, column: &Option<String>, to_si: f64| match (
            text, column, &table,
        ) {
            (Some(_), Some(c), _) => Err(Invalid::new(
                key,
                format!("an expression and the table column `{c}`"),
                "one source per channel",
            )),
            (None, Some(column), Some(table)) => Ok(table.channel(column, to_si)),
            _ => Channel::expression(key, text.as_deref().unwrap_or("0"), to_si),
        };
        let (a, r, deg) = (&raw.accel_mm_s2, &raw.rate_deg_s, 1f64.to_radians());
        let accel = [
            channel("accel_mm_s2.x", &a.x, &ta.x, M_PER_MM)?,
            channel("accel_mm_s2.y", &a.y, &ta.y, M_PER_MM)?,
            channel("accel_mm_s2.z", &a.z, &ta.z, M_PER_MM)?,
        ];
        let rate = [
            channel("rate_deg_s.roll", &r.roll, &tr.roll, deg)?,
            channel("rate_deg_s.pitch", &r.pitch, &tr.pitch, deg)?,
            channel("rate_deg_s.yaw", &r.yaw, &tr.yaw, deg)?,
        ];
        let i = &raw.initial;
        Ok(Self {
            duration_s,
            sample_interval_s,
            accel,
            rate,
            initial_position_m: config::finite3("initial.position_mm", i.position_mm, M_PER_MM)?,
            initial_attitude_rad: config::finite3("initial.attitude_deg", i.attitude_deg, deg)?,
            initial_velocity_m_s: config::finite3(
                "initial.velocity_mm_s",
                i.velocity_mm_s,
                M_PER_MM,
            )?,
        })
    }
}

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

impl Trajectory {
    /// The pose at any time `t_s`, as [Px Py Pz α β γ] (m, rad): between samples the
    /// cubic Hermite through their poses and velocities (error O(h⁴), far below the
    /// integration's own); outside the profile the end sample carried on with its
    /// velocity and acceleration (the acceleration from the two end velocities): for a
    /// card point that falls just past the profile's end, and for differences in time
    /// across its ends. (The card itself holds its first point before the start.)
    pub fn pose_at(&self, t_s: f64) -> Vector6<f64> {
        let s = &self.samples;
        let h = self.sample_interval_s;
        let n = s.len();
        if n < 2 {
            return s[0].pose.to_vector();
        }
        let x = t_s / h;
        let carried = |end: &Sample, other: &Sample| {
            let d = t_s - end.time_s;
            let accel = (end.velocity - other.velocity) / (end.time_s - other.time_s);
            end.pose.to_vector() + end.velocity * d + accel * (0.5 * d * d)
        };
        if x <= 0.0 {
            return carried(&s[0], &s[1]);
        }
        if x >= (n - 1) as f64 {
            return carried(&s[n - 1], &s[n - 2]);
        }
        let k = x.floor() as usize;
        let u = x - k as f64;
        let (a, b) = (&s[k], &s[k + 1]);
        let (u2, u3) = (u * u, u * u * u);
        a.pose.to_vector() * (2.0 * u3 - 3.0 * u2 + 1.0)
            + a.velocity * ((u3 - 2.0 * u2 + u) * h)
            + b.pose.to_vector() * (-2.0 * u3 + 3.0 * u2)
            + b.velocity * ((u3 - u2) * h)
    }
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
