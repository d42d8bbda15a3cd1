//! The sensor test rehearsed end to end (`twin scenario`): the pipeline drives the
//! physics twin, the virtual IMU on the plate is recorded by the DAQ, and the record is
//! compared with what the thesis expects from the command (eq. 6.1 for the rates,
//! eq. 6.2 for the accelerations) and with the full physics of the command (specific
//! force at the sensor point, gravity and lever arm included).
//!
//! The error budget explains the thesis-formula error (recorded − eq. 6.1/6.2): the same
//! run is repeated with one [`Source`] removed at a time, and each source's contribution
//! is the RMS change of the record it causes. The plate motions the variants need (the
//! physics twin with the card's real and commanded clocks, and a perfect servo that puts
//! the plate exactly where the card's set-points say, by forward kinematics) are
//! independent and run in parallel; the sensor variants re-read them.
//!
//! Beside the sensor test: [`rehearse`], a rocket flight rehearsed on the rig, and
//! [`regress`], the thesis regressions figure by figure.

pub mod compare;
pub mod cost;
pub mod design;
pub mod identify;
pub mod regress;
pub mod rehearse;
pub mod sweep;
pub mod tune;

use std::f64::consts::PI;

use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use rayon::prelude::*;
use serde::Serialize;

use crate::model::RigModel;
use crate::model::kinematics::{self, Pose};
use crate::physics::{self, PlateMotion, SimRig, StepReport};
use crate::pipeline::card::Card;
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::{self, Plan};
use crate::scenario::Scenario;
use crate::sensor::imu::{self, ImuSample, ImuSpec, ImuState};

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
    /// RMS of the thesis's expected signal itself, the scale of the errors.
    pub rms_thesis: f64,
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

/// An effect the error budget removes, one at a time; [`Source::key`] is its key in
/// `report.json`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Source {
    /// The tilted sensor reads part of g, which eq. 6.2 leaves out. Removed: the sensor
    /// reads gravity as at the start pose throughout (the static 1 g the thesis removes).
    GravityProjection,
    /// The sensor sits off the plate's centre and reads α×r + ω×(ω×r). Removed: the
    /// sensor at the plate's origin, its axes unchanged.
    LeverArm,
    /// The servos lag, sag and overshoot their set-points. Removed: the plate exactly on
    /// the commanded motion as the card's clock plays it (forward kinematics of the
    /// card's output with a point at every profile sample), so that a perfect servo does
    /// not expose the cubic's acceleration jumps that real servos smooth
    /// ([`Source::ContourInterpolation`]). Its contribution is therefore measured against
    /// the servos on that same every-sample card, not against the full run, so that the
    /// interpolation's share is not counted twice.
    ServoTracking,
    /// The card plays its 10 ms points at 10.12 ms (DIGEST §7). Removed: the card at its
    /// commanded interval.
    ContourClock,
    /// The card joins its points with a cubic (Catmull–Rom: continuous velocity, but an
    /// acceleration that is linear within each interval and jumps at every point).
    /// Removed: the card given a point at every profile sample instead of every contour
    /// interval.
    ContourInterpolation,
    /// The 50 Hz RC pole of the analog outputs. Removed: no bandwidth limit.
    SensorFilter,
    /// White noise, bias (constant and Gauss–Markov) and DAQ quantisation. Removed:
    /// none of them.
    Noise,
    /// Scale-factor error and cross-axis coupling. Removed: none.
    ScaleAlignment,
}

impl Source {
    /// Every source, in report order.
    pub const ALL: [Source; 8] = [
        Source::GravityProjection,
        Source::LeverArm,
        Source::ServoTracking,
        Source::ContourClock,
        Source::ContourInterpolation,
        Source::SensorFilter,
        Source::Noise,
        Source::ScaleAlignment,
    ];

    /// The key in `report.json` (`budget.<key>.<axis>`).
    pub fn key(self) -> &'static str {
        match self {
            Source::GravityProjection => "gravity_projection",
            Source::LeverArm => "lever_arm",
            Source::ServoTracking => "servo_tracking",
            Source::ContourClock => "contour_clock",
            Source::ContourInterpolation => "contour_interpolation",
            Source::SensorFilter => "sensor_filter",
            Source::Noise => "noise",
            Source::ScaleAlignment => "scale_alignment",
        }
    }

    /// Why the source makes the record differ from the thesis's formula, in words.
    pub fn cause(self) -> &'static str {
        match self {
            Source::GravityProjection => {
                "the plate's roll and pitch tilt the sensor, so it reads part of g, which eq. 6.2 leaves out"
            }
            Source::LeverArm => {
                "the sensor sits off the plate's centre and also reads the angular acceleration and centripetal terms α×r + ω×(ω×r)"
            }
            Source::ServoTracking => "the servos lag and sag behind the card's set-points",
            Source::ContourClock => {
                "the card plays its 10 ms points at 10.12 ms, so the motion falls behind the command more every period"
            }
            Source::ContourInterpolation => {
                "the card's cubic between its 10 ms points has an acceleration that is linear in each interval and jumps at every point"
            }
            Source::SensorFilter => "the sensor's 50 Hz pole delays and rounds the signal",
            Source::Noise => "the sensor's noise, bias and the DAQ's quantisation",
            Source::ScaleAlignment => "the sensor's scale-factor errors and cross-axis coupling",
        }
    }
}

/// What a study computes beyond the full run's record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// Build the error budget (its variants run in parallel).
    pub budget: bool,
    /// Keep every link's simulated pose this many times per second of simulated time
    /// (for recordings; 0 keeps none).
    pub frames_per_s: f64,
    /// Also run the full motion at [`CONVERGENCE_REFINEMENT`] times finer a step and
    /// report how much the record changes ([`Study::numerical_rms`]): the engine's own
    /// share of the error.
    pub convergence: bool,
}

/// How many times finer the step of the convergence run is: at a quarter of the
/// default step the twin is within 0.3 % of a converged MuJoCo reference on every
/// channel (`tests/physics_reference.rs`).
pub const CONVERGENCE_REFINEMENT: usize = 4;

impl Default for Options {
    /// The budget, no frames: what `twin scenario` needs without a recording.
    fn default() -> Self {
        Self {
            budget: true,
            frames_per_s: 0.0,
            convergence: false,
        }
    }
}

/// Every kept link's simulated pose at one time.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Time (s).
    pub time_s: f64,
    /// `world_from_link` per model link, `None` for the massless links the physics
    /// merges into a spherical joint.
    pub links: Vec<Option<Isometry3<f64>>>,
}

/// One physics step of the study's run, for recordings and figures.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTrace {
    /// Time at the end of the step (s).
    pub time_s: f64,
    /// The card's set-point at `time_s` (changes from home: m, m, m, rad, rad, rad).
    pub setpoint: [f64; 6],
    /// What the step reported: encoders, efforts, closure gaps, plate motion.
    pub report: StepReport,
}

/// The error budget: per source in [`Source::ALL`] order and per axis in [`AXES`]
/// order, RMS values in m/s² (accelerations) or rad/s (rates).
#[derive(Clone, Debug)]
pub struct Budget {
    /// Each source's contribution: the RMS change of the record when that source alone
    /// is removed.
    pub contributions: Vec<[f64; 6]>,
    /// RMS of the error against the thesis's signal (as `axes.<axis>.rms_error_vs_thesis`).
    pub total: [f64; 6],
    /// RMS of the contributions' signals summed.
    pub explained: [f64; 6],
    /// RMS of the error minus that sum: what one-at-a-time removal leaves unexplained.
    pub remainder: [f64; 6],
    /// RMS of the error with every source removed at once.
    pub all_removed: [f64; 6],
    /// RMS of the sensor's own error, the `noise` and `scale_alignment` contributions
    /// summed as signals: what a test of the sensor is after.
    pub sensor_own: [f64; 6],
}

/// How the budget's contributions combine, in words for the report.
pub const COMBINATION: &str = "Each contribution is the RMS change of the record when that source alone is removed. \
As signals the contributions add: their sum reproduces the error up to the remainder, which is the error left with \
every source removed (all_removed: the card's interpolation between set-points and the physics' time discretisation) \
plus the interactions between sources (one source changing another's term, such as the clock shifting the gravity \
term in time). The RMS values themselves do not add; they combine as a root-sum-square only where the sources are \
uncorrelated.";

impl Budget {
    /// The source with the largest contribution on `axis` (index into [`AXES`]).
    pub fn dominant(&self, axis: usize) -> Source {
        Source::ALL
            .into_iter()
            .zip(&self.contributions)
            .max_by(|a, b| a.1[axis].total_cmp(&b.1[axis]))
            .map(|(s, _)| s)
            .unwrap_or(Source::Noise)
    }

    /// One plain sentence on `axis`: the error against the thesis, the dominant source
    /// and why, and the runner-up.
    pub fn conclusion(&self, axis: usize) -> String {
        let formula = if axis < 3 { "eq. 6.2" } else { "eq. 6.1" };
        let amount = |v: f64| {
            if axis < 3 {
                format!("{v:.3} m/s²")
            } else {
                format!("{v:.4} rad/s ({:.2} °/s)", v.to_degrees())
            }
        };
        let mut ranked: Vec<(Source, f64)> = Source::ALL
            .into_iter()
            .zip(&self.contributions)
            .map(|(s, c)| (s, c[axis]))
            .collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
        let (first, second) = (ranked[0], ranked[1]);
        format!(
            "{}: the record differs from {formula} by {} RMS; {} dominates with {} ({}), followed by {} with {}.",
            AXES[axis],
            amount(self.total[axis]),
            first.0.key(),
            amount(first.1),
            first.0.cause(),
            second.0.key(),
            amount(second.1),
        )
    }
}

/// A rehearsed run and its error budget.
pub struct Study {
    /// Every DAQ sample.
    pub rows: Vec<Row>,
    /// Per axis, in [`AXES`] order.
    pub axes: Vec<AxisStudy>,
    /// What the record reads at rest at the start pose, in [`AXES`] order: the static
    /// 1 g in sensor axes (m/s²) and zero rates. The thesis removes it before comparing.
    pub static_reading: [f64; 6],
    /// Where the error against the thesis comes from (when asked for).
    pub budget: Option<Budget>,
    /// The same against the corrected expectation ([`expected_record`]'s, at the
    /// record's times): each source's contribution is the change of the record less
    /// the change of the expectation when it is removed, so gravity, the lever arm and
    /// the filter count only as far as the expectation misses them. What is left is
    /// the rig's share and the sensor's own error.
    pub budget_vs_expected: Option<Budget>,
    /// The engine's numerical error (when asked for, [`Options::convergence`]): per
    /// axis, the RMS change of the noiseless record when the full run's step is made
    /// [`CONVERGENCE_REFINEMENT`] times finer (m/s², rad/s).
    pub numerical_rms: Option<[f64; 6]>,
    /// Every physics step of the full run (the budget's variants are not kept).
    pub trace: Vec<StepTrace>,
    /// The full run's link poses at [`Options::frames_per_s`].
    pub frames: Vec<Frame>,
    /// Largest loop-closure gap (m).
    pub loop_closure_max_m: f64,
    /// RMS distance of the plate from the commanded pose at the same time (m).
    pub plate_tracking_rms_m: f64,
    /// Physics steps of the full run, the settling before the record included.
    pub physics_steps: usize,
    /// Wall time of the full run's physics (s).
    pub physics_wall_s: f64,
    /// Runs the study made: the full run and the budget's variants.
    pub runs: usize,
    /// Wall time of the whole study, the budget's parallel runs included (s).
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
    /// The sensor is mounted where no sensor on the plate can be.
    #[error(
        "sensor.position_mm = [{}, {}, {}]: {distance_mm:.0} mm from the plate's centre; expected a sensor on the plate, within {limit_mm:.0} mm (its size: twice the top joints' radius)",
        position_mm[0], position_mm[1], position_mm[2]
    )]
    OffThePlate {
        /// The mounting (mm, plate axes).
        position_mm: [f64; 3],
        /// Its distance from the plate's centre (mm).
        distance_mm: f64,
        /// The farthest a sensor on the plate can be (mm).
        limit_mm: f64,
    },
}

/// Refuses a sensor farther from the plate's centre than the plate's size (twice the
/// radius of its top joints): a typo in `sensor.position_mm` (metres for millimetres)
/// would otherwise put a lever arm of metres into every reading.
pub fn check_mounting(model: &RigModel, spec: &ImuSpec) -> Result<(), StudyError> {
    let radius = model
        .geometry
        .legs
        .iter()
        .map(|l| l.plate_joint_m.norm())
        .fold(0.0, f64::max);
    let p = spec.plate_from_sensor.translation.vector;
    if p.norm() <= 2.0 * radius {
        return Ok(());
    }
    Err(StudyError::OffThePlate {
        position_mm: [p.x * 1e3, p.y * 1e3, p.z * 1e3],
        distance_mm: p.norm() * 1e3,
        limit_mm: 2e3 * radius,
    })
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
/// physics (specific force at the sensor point, with gravity and the lever arm). With
/// `static_gravity` (sensor axes) the full physics reads that fixed specific force of
/// gravity instead of g through the commanded attitude (the budget's
/// `gravity_projection` removed).
fn expected(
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
    const DIFF_S: f64 = 1e-4;
    let omega = omega_at(t);
    let alpha = (omega_at(t + DIFF_S) - omega_at((t - DIFF_S).max(0.0)))
        / (t + DIFF_S - (t - DIFF_S).max(0.0));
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
fn filtered_expectation(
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
fn rest_reading(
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

/// How the plate moves in one variant, one entry per physics step of the record.
struct Motion {
    /// The plate at the end of each step.
    plate: Vec<PlateMotion>,
    /// The physics steps (empty for the perfect servo).
    trace: Vec<StepTrace>,
    /// Link poses at the asked frame rate (physics only).
    frames: Vec<Frame>,
    /// Largest closure gap (m).
    loop_closure_max_m: f64,
    /// Sum of squared plate-to-command distances (m²).
    tracking_sq_m2: f64,
    /// Physics steps run, settling included.
    physics_steps: usize,
    /// Wall time of this motion (s).
    wall_s: f64,
}

/// The physics twin's plate, its servos following `card` after settling on the first
/// point ([`physics::SETTLE_S`]).
fn physics_motion(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
    steps: usize,
    frames_per_s: f64,
) -> Result<Motion, StudyError> {
    let wall = std::time::Instant::now();
    let options = scenario.simulation;
    let frame_every = if frames_per_s > 0.0 {
        ((1.0 / (frames_per_s * options.dt_s)).round() as usize).max(1)
    } else {
        usize::MAX
    };
    let mut frames = Vec::new();
    let dt = options.dt_s;
    let failed = |e: physics::PhysicsError| StudyError::Failed(e.to_string());
    let mut rig = SimRig::new(model, &trajectory.samples[0].pose, options).map_err(failed)?;
    rig.settle(card, physics::SETTLE_S).map_err(failed)?;
    let mut plate = Vec::with_capacity(steps);
    let mut trace = Vec::with_capacity(steps);
    let (mut gap, mut track_sq) = (0.0f64, 0.0);
    for k in 0..steps {
        let report = rig.follow(card).map_err(failed)?;
        let setpoint = card.setpoint(rig.time_s);
        gap = gap
            .max(report.closure_gap_m[0])
            .max(report.closure_gap_m[1]);
        let (commanded, _, _) = command_at(trajectory, rig.time_s.min(scenario.profile.duration_s));
        track_sq += (report.plate.world_from_plate.translation.vector - commanded.position_m)
            .norm_squared();
        plate.push(report.plate);
        if k % frame_every == 0 {
            frames.push(Frame {
                time_s: rig.time_s,
                links: (0..model.links.len()).map(|i| rig.link_pose(i)).collect(),
            });
        }
        trace.push(StepTrace {
            time_s: rig.time_s,
            setpoint,
            report,
        });
    }
    Ok(Motion {
        plate,
        trace,
        frames,
        loop_closure_max_m: gap,
        tracking_sq_m2: track_sq,
        physics_steps: steps + (physics::SETTLE_S / dt).round() as usize,
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

fn isometry(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.position_m),
        UnitQuaternion::from_rotation_matrix(&pose.rotation()),
    )
}

/// The plate of a perfect servo: at the end of each step exactly where forward
/// kinematics of the card's output puts it; velocities and accelerations by central
/// differences over one step (the card's cubic makes them piecewise smooth), one-sided
/// at the card's last point, where the card stops.
fn perfect_servo_motion(
    model: &RigModel,
    start: &Pose,
    card: &Card,
    steps: usize,
    dt: f64,
) -> Result<Motion, StudyError> {
    let wall = std::time::Instant::now();
    let g = &model.geometry;
    let home = kinematics::inverse(g, &g.home).q();
    // Poses at t = (i − 1) dt from one step before the start (the rig at rest on the
    // first point) to two steps past the record or the card's end, whichever is first;
    // step k ends at i = k + 2.
    let last = (steps + 3).min(((card.duration_s() / dt).round() as usize + 1).max(3));
    let mut guess = *start;
    let mut poses = Vec::with_capacity(last + 1);
    for i in 0..=last {
        let t = (i as f64 - 1.0) * dt;
        let q = home + Vector6::from(card.setpoint(t.max(0.0)));
        let fk = kinematics::forward(g, &q, &guess)
            .map_err(|e| StudyError::Failed(format!("perfect servo at t = {t:.3} s: {e}")))?;
        guess = fk.pose;
        poses.push(isometry(&fk.pose));
    }
    let p = |j: usize| poses[j].translation.vector;
    // Central differences about `j`, moved inward where the stencil would leave the poses.
    let omega = |j: usize| {
        let j = j.clamp(1, last - 1);
        (poses[j + 1].rotation * poses[j - 1].rotation.inverse()).scaled_axis() / (2.0 * dt)
    };
    let plate = (0..steps)
        .map(|k| {
            let i = k + 2;
            if i > last {
                // The card has stopped: the plate is held at its last point.
                return PlateMotion {
                    com_m: p(last),
                    com_accel_m_s2: Vector3::zeros(),
                    angvel_rad_s: Vector3::zeros(),
                    ang_accel_rad_s2: Vector3::zeros(),
                    world_from_plate: poses[last],
                };
            }
            let c = i.min(last - 1);
            let a = i.clamp(2, last - 2);
            PlateMotion {
                com_m: p(i),
                com_accel_m_s2: (p(c + 1) - 2.0 * p(c) + p(c - 1)) / (dt * dt),
                angvel_rad_s: omega(i),
                ang_accel_rad_s2: (omega(a + 1) - omega(a - 1)) / (2.0 * dt),
                world_from_plate: poses[i],
            }
        })
        .collect();
    Ok(Motion {
        plate,
        trace: Vec::new(),
        frames: Vec::new(),
        loop_closure_max_m: 0.0,
        tracking_sq_m2: 0.0,
        physics_steps: 0,
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// When the DAQ reads the physics: every `every`-th step of `dt` (s), from step `phase`.
#[derive(Clone, Copy)]
struct DaqClock {
    dt: f64,
    every: usize,
    phase: usize,
}

/// Reads `motion` with `spec` as the DAQ records it: every `every`-th step. With
/// `static_gravity` the sensor reads that fixed specific force of gravity (sensor axes)
/// instead of projecting g through the plate's attitude.
fn record(
    spec: &ImuSpec,
    motion: &[PlateMotion],
    gravity: &Vector3<f64>,
    static_gravity: Option<&Vector3<f64>>,
    seed: u64,
    clock: DaqClock,
) -> Vec<ImuSample> {
    let DaqClock { dt, every, phase } = clock;
    let mut state = ImuState::new(spec, seed);
    let mut out = Vec::with_capacity(motion.len() / every + 1);
    let sensed = |plate: &PlateMotion| match static_gravity {
        None => spec.sensed(plate, gravity),
        Some(up) => {
            let (a, w) = spec.sensed(plate, &Vector3::zeros());
            (a + up, w)
        }
    };
    // Before the first step the sensor sat on the plate at rest, the first step's
    // attitude to within its turn in one step.
    if let Some(first) = motion.first() {
        let (f, w) = sensed(&first.at_rest());
        state.settle(spec, &f, &w, dt);
    }
    for (k, plate) in motion.iter().enumerate() {
        let (f, w) = sensed(plate);
        let sample = imu::sample(spec, &mut state, &f, &w, dt);
        if k % every == phase {
            out.push(sample);
        }
    }
    out
}

fn channels(sample: &ImuSample) -> [f64; 6] {
    let (a, g) = (sample.accel_m_s2, sample.gyro_rad_s);
    [a.x, a.y, a.z, g.x, g.y, g.z]
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

/// Which plate motion a set of removed sources needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
struct MotionKind {
    /// The plate exactly at the card's set-points (`servo_tracking` removed).
    perfect_servo: bool,
    /// The card on its commanded clock (`contour_clock` removed).
    on_time: bool,
    /// A card point at every profile sample (`contour_interpolation` removed).
    every_sample: bool,
}

impl MotionKind {
    fn without(removed: &[Source]) -> Self {
        Self {
            perfect_servo: removed.contains(&Source::ServoTracking),
            on_time: removed.contains(&Source::ContourClock),
            every_sample: removed.contains(&Source::ContourInterpolation)
                || removed.contains(&Source::ServoTracking),
        }
    }
}

/// Runs `scenario` with its sensor on the physics twin and compares the record with the
/// thesis's and the full-physics expectations; as `options` ask, also builds the error
/// budget from the variants run in parallel and keeps the link poses for a recording.
/// `omega_rad_s` is the profile's frequency for amplitude and phase (10 rad/s for the
/// thesis's tests).
pub fn run(
    model: &RigModel,
    scenario: &Scenario,
    omega_rad_s: f64,
    options: Options,
) -> Result<Study, StudyError> {
    let wall = std::time::Instant::now();
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    check_mounting(model, spec)?;
    // Stages 1–3, refused if anything would break.
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let plan = safe_plan(model, scenario, &trajectory)?;
    let dt = scenario.simulation.dt_s;
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let every = (1.0 / (spec.daq.sample_rate_hz * dt)).round().max(1.0) as usize;
    // The commanded profile's end: the card plays it out more slowly; compare over the
    // command's own duration, as the thesis does.
    let steps = (scenario.profile.duration_s / dt).round() as usize;
    let start = trajectory.samples[0].pose;

    // The full run alone, or with the budget's variants (see `budget_variants`).
    let variants = if options.budget {
        budget_variants()
    } else {
        vec![Vec::new()]
    };
    // The plate motions the variants need, in parallel.
    let motions = plate_motions(
        model,
        scenario,
        &trajectory,
        &plan,
        &variants,
        steps,
        options,
    )?;
    let motion = |kind: MotionKind| {
        &motions
            .iter()
            .find(|(k, _)| *k == kind)
            .expect("every needed motion ran")
            .1
    };

    // The sensor of each variant reading its motion. The thesis removes the static 1 g:
    // gravity as the sensor reads it at the start pose.
    let start_rotation = start.rotation() * spec.plate_from_sensor.rotation.to_rotation_matrix();
    let static_g = start_rotation.transpose() * -gravity;
    let records: Vec<Vec<ImuSample>> = variants
        .par_iter()
        .map(|removed| {
            let fixed = removed
                .contains(&Source::GravityProjection)
                .then_some(&static_g);
            let plate = &motion(MotionKind::without(removed)).plate;
            let s = sensor_without(spec, removed);
            record(
                &s,
                plate,
                &gravity,
                fixed,
                scenario.seed,
                DaqClock {
                    dt,
                    every,
                    phase: 0,
                },
            )
        })
        .collect();

    // The full record against the expectations, and the budget from the variants.
    let rows = compared_rows(spec, &trajectory, &records[0], scenario, &gravity, every);
    let minus_g = |c: usize| if c < 3 { static_g[c] } else { 0.0 };
    let axes = axis_studies(&rows, &minus_g, omega_rad_s);
    let budget_against = |reference: &dyn Fn() -> Reference| {
        options
            .budget
            .then(|| error_budget(&variants, &records, &reference()))
    };
    let budget = budget_against(&|| Reference::thesis(&rows, &minus_g));
    let budget_vs_expected =
        budget_against(&|| Reference::expected(spec, &trajectory, scenario, &static_g, &rows));
    let numerical_rms = if options.convergence {
        let coarse = &motion(MotionKind::without(&[])).plate;
        Some(numerical_rms(
            model,
            scenario,
            &trajectory,
            &plan,
            coarse,
            steps,
            every,
        )?)
    } else {
        None
    };
    let full = motions
        .into_iter()
        .find(|(k, _)| *k == MotionKind::without(&[]))
        .expect("the full run ran")
        .1;
    Ok(Study {
        static_reading: std::array::from_fn(minus_g),
        rows,
        axes,
        budget,
        budget_vs_expected,
        numerical_rms,
        loop_closure_max_m: full.loop_closure_max_m,
        plate_tracking_rms_m: (full.tracking_sq_m2 / steps.max(1) as f64).sqrt(),
        physics_steps: full.physics_steps,
        physics_wall_s: full.wall_s,
        trace: full.trace,
        frames: full.frames,
        runs: variants.len(),
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// The physics twin's plate, one motion per step of `scenario`'s physics, its servos
/// following `card` after settling on the first point, for `duration_s` from the
/// card's start: what the identification re-runs when a parameter moves the plate.
pub(crate) fn simulated_plate(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
    duration_s: f64,
) -> Result<Vec<PlateMotion>, StudyError> {
    let steps = (duration_s / scenario.simulation.dt_s).ceil() as usize;
    Ok(physics_motion(model, scenario, trajectory, card, steps, 0.0)?.plate)
}

/// Stages 2 and 3 of `trajectory` at the card's planning interval, refused if anything
/// would break a limit or clash.
pub(crate) fn safe_plan(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
) -> Result<Plan, StudyError> {
    let plan = setpoints::plan(model, trajectory, scenario.controller.planning_interval_s());
    if let Some(v) = plan.violations.first() {
        return Err(StudyError::Unsafe(v.to_string()));
    }
    if let Some(c) = plan.clashes.first() {
        return Err(StudyError::Unsafe(c.to_string()));
    }
    Ok(plan)
}

/// Every plate motion that `variants` need, run in parallel: the physics twin or the
/// perfect servo, each on the card it needs (the plan's set-points or one point per
/// profile sample, played at the real or the commanded interval). Only the full run
/// keeps frames for a recording.
fn plate_motions(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    plan: &Plan,
    variants: &[Vec<Source>],
    steps: usize,
    options: Options,
) -> Result<Vec<(MotionKind, Motion)>, StudyError> {
    let dt = scenario.simulation.dt_s;
    let start = trajectory.samples[0].pose;
    let mut needed: Vec<MotionKind> = variants.iter().map(|v| MotionKind::without(v)).collect();
    needed.sort_unstable();
    needed.dedup();
    let c = &scenario.controller;
    let fine = needed
        .iter()
        .any(|k| k.every_sample)
        .then(|| setpoints::plan(model, trajectory, scenario.profile.sample_interval_s).setpoints);
    // A card on time plays a table planned for the commanded interval at that interval.
    let commanded = (c.retime && needed.iter().any(|k| k.on_time && !k.every_sample))
        .then(|| setpoints::plan(model, trajectory, c.contour_interval_s).setpoints);
    let card_for = |kind: MotionKind| {
        let table = match (&fine, &commanded) {
            (Some(table), _) if kind.every_sample => table,
            (_, Some(table)) if kind.on_time => table,
            _ => &plan.setpoints,
        };
        // How much slower than planned the card plays its points.
        let stretch = if kind.on_time {
            1.0
        } else {
            c.actual_interval_s / c.planning_interval_s()
        };
        let mut controller = c.clone();
        controller.contour_interval_s = table.interval_s;
        controller.actual_interval_s = table.interval_s * stretch;
        Card::load(
            model,
            trajectory,
            table,
            &controller,
            scenario.simulation.gravity_m_s2,
        )
    };
    needed
        .par_iter()
        .map(|&kind| {
            let card = card_for(kind);
            let motion = if kind.perfect_servo {
                perfect_servo_motion(model, &start, &card, steps, dt)
            } else {
                let full = kind == MotionKind::without(&[]);
                let frames_per_s = if full { options.frames_per_s } else { 0.0 };
                physics_motion(model, scenario, trajectory, &card, steps, frames_per_s)
            };
            motion.map(|m| (kind, m))
        })
        .collect()
}

/// The engine's share of the error: the full run again at a [`CONVERGENCE_REFINEMENT`]
/// times finer step, both motions read by the noiseless sensor at the same DAQ times;
/// per axis the RMS of the difference.
fn numerical_rms(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    plan: &Plan,
    coarse: &[PlateMotion],
    steps: usize,
    every: usize,
) -> Result<[f64; 6], StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let r = CONVERGENCE_REFINEMENT;
    let mut fine = scenario.clone();
    fine.simulation.dt_s /= r as f64;
    let card = scenario.card(model, trajectory, &plan.setpoints);
    let motion = physics_motion(model, &fine, trajectory, &card, steps * r, 0.0)?;
    let (quiet, dt) = (spec.without_noise(), scenario.simulation.dt_s);
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let seed = scenario.seed;
    let a = record(
        &quiet,
        coarse,
        &gravity,
        None,
        seed,
        DaqClock {
            dt,
            every,
            phase: 0,
        },
    );
    // The fine run's sample at the end of the same coarse step.
    let fine_clock = DaqClock {
        dt: dt / r as f64,
        every: every * r,
        phase: r - 1,
    };
    let b = record(&quiet, &motion.plate, &gravity, None, seed, fine_clock);
    let n = a.len().min(b.len());
    Ok(std::array::from_fn(|c| {
        rms((0..n).map(|k| channels(&a[k])[c] - channels(&b[k])[c]))
    }))
}

/// The sensor with the sensor-side sources in `removed` taken out.
fn sensor_without(spec: &ImuSpec, removed: &[Source]) -> ImuSpec {
    let mut s = spec.clone();
    for source in removed {
        s = match source {
            Source::LeverArm => s.at_plate_origin(),
            Source::SensorFilter => s.without_filter(),
            Source::Noise => s.without_noise(),
            Source::ScaleAlignment => s.without_scale_alignment(),
            _ => s,
        };
    }
    s
}

/// One row per DAQ sample of `record`: the reading beside the thesis's and the full
/// physics's expectations from the command at that time.
fn compared_rows(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    record: &[ImuSample],
    scenario: &Scenario,
    gravity: &Vector3<f64>,
    every: usize,
) -> Vec<Row> {
    let dt = scenario.simulation.dt_s;
    record
        .iter()
        .enumerate()
        .map(|(n, sample)| {
            let time_s = (n * every + 1) as f64 * dt;
            let (thesis, physics) = expected(
                spec,
                trajectory,
                time_s.min(scenario.profile.duration_s),
                gravity,
                None,
            );
            Row {
                time_s,
                recorded: channels(sample),
                volts: sample.volts,
                thesis,
                physics,
            }
        })
        .collect()
}

/// Per axis, the record against the thesis (less the static reading `minus_g`) and
/// against the full physics: errors, correlation, amplitude and phase at `omega_rad_s`.
fn axis_studies(rows: &[Row], minus_g: &dyn Fn(usize) -> f64, omega_rad_s: f64) -> Vec<AxisStudy> {
    let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    (0..6)
        .map(|c| {
            let recorded: Vec<f64> = rows.iter().map(|r| r.recorded[c]).collect();
            let without_g: Vec<f64> = recorded.iter().map(|v| v - minus_g(c)).collect();
            let thesis: Vec<f64> = rows.iter().map(|r| r.thesis[c]).collect();
            let physics: Vec<f64> = rows.iter().map(|r| r.physics[c]).collect();
            let (rms_t, max_t, corr, amp_t, lag_t) = compare(&t, &without_g, &thesis, omega_rad_s);
            let (rms_p, max_p, _, amp_p, lag_p) = compare(&t, &recorded, &physics, omega_rad_s);
            AxisStudy {
                rms_error_vs_thesis: rms_t,
                max_error_vs_thesis: max_t,
                rms_error_vs_physics: rms_p,
                max_error_vs_physics: max_p,
                rms_thesis: rms(thesis.iter().copied()),
                correlation_vs_thesis: corr,
                amplitude_ratio: amp_t,
                phase_lag_deg: lag_t,
                amplitude_ratio_vs_physics: amp_p,
                phase_lag_deg_vs_physics: lag_p,
            }
        })
        .collect()
}

/// The runs of the budget: the full run, the noiseless sensor, the noiseless sensor with
/// each other source removed, and every source removed. Noise is the one random
/// source: its contribution is the full record minus the noiseless one, and every other
/// source is removed from the noiseless sensor, so that removing the filter, say, does
/// not also widen the noise's band.
fn budget_variants() -> Vec<Vec<Source>> {
    let mut variants = vec![Vec::new(), vec![Source::Noise]];
    variants.extend(
        Source::ALL
            .into_iter()
            .filter(|&s| s != Source::Noise)
            .map(|s| vec![Source::Noise, s]),
    );
    variants.push(Source::ALL.to_vec());
    variants
}

/// What a budget compares the record with, per row and axis: the reference the record
/// should read, and the reference with a source taken out of it.
struct Reference {
    /// The full reference.
    full: Vec<[f64; 6]>,
    /// The reference without each source it models.
    without: Vec<(Source, Vec<[f64; 6]>)>,
    /// The reference without every source it models.
    all_removed: Vec<[f64; 6]>,
}

impl Reference {
    /// The sources the corrected expectation models.
    const EXPECTED: [Source; 3] = [
        Source::GravityProjection,
        Source::LeverArm,
        Source::SensorFilter,
    ];

    /// Eqs. 6.1 and 6.2 as the thesis compares them, plus the static reading
    /// `minus_g` it removes: a reference that models no source.
    fn thesis(rows: &[Row], minus_g: &dyn Fn(usize) -> f64) -> Self {
        let full: Vec<[f64; 6]> = rows
            .iter()
            .map(|r| std::array::from_fn(|c| r.thesis[c] + minus_g(c)))
            .collect();
        Self {
            all_removed: full.clone(),
            full,
            without: Vec::new(),
        }
    }

    /// The corrected expectation ([`filtered_expectation`]) at the times of `rows`, with
    /// and without each source it models; `static_g` is the reading of gravity at rest.
    fn expected(
        spec: &ImuSpec,
        trajectory: &Trajectory,
        scenario: &Scenario,
        static_g: &Vector3<f64>,
        rows: &[Row],
    ) -> Self {
        let times: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
        let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
        let expectation = |removed: &[Source]| {
            let fixed = removed
                .contains(&Source::GravityProjection)
                .then_some(static_g);
            filtered_expectation(
                &sensor_without(spec, removed),
                trajectory,
                scenario.profile.duration_s,
                &gravity,
                fixed,
                &times,
            )
        };
        Self {
            full: expectation(&[]),
            without: Self::EXPECTED
                .iter()
                .map(|&s| (s, expectation(&[s])))
                .collect(),
            all_removed: expectation(&Self::EXPECTED),
        }
    }

    /// How the reference changes at row `k`, axis `c`, when `source` is taken out.
    fn change(&self, source: Source, k: usize, c: usize) -> f64 {
        self.without
            .iter()
            .find(|(s, _)| *s == source)
            .map_or(0.0, |(_, v)| self.full[k][c] - v[k][c])
    }
}

/// The budget from the records of [`budget_variants`] (`variants[0]` is the full run)
/// against `reference`: a source's contribution is the change of the record between
/// the variant without it and the variant that differs from that by the source alone,
/// less the change of the reference without that source.
fn error_budget(
    variants: &[Vec<Source>],
    records: &[Vec<ImuSample>],
    reference: &Reference,
) -> Budget {
    let find = |v: &[Source]| {
        variants
            .iter()
            .position(|x| x.as_slice() == v)
            .expect("a budget variant")
    };
    let noiseless = find(&[Source::Noise]);
    let pairs: Vec<(Source, usize, usize)> = Source::ALL
        .into_iter()
        .map(|s| {
            let (with, without) = match s {
                Source::Noise => (0, noiseless),
                // The perfect servo has a point at every sample: compare it with the
                // servos given the same card.
                Source::ServoTracking => (
                    find(&[Source::Noise, Source::ContourInterpolation]),
                    find(&[Source::Noise, s]),
                ),
                _ => (noiseless, find(&[Source::Noise, s])),
            };
            (s, with, without)
        })
        .collect();
    let all = find(&Source::ALL);
    let scale = find(&[Source::Noise, Source::ScaleAlignment]);
    let rows = reference.full.len();
    let value = |r: usize, k: usize, c: usize| channels(&records[r][k])[c];
    let per_axis = |f: &dyn Fn(usize, usize) -> f64| -> [f64; 6] {
        std::array::from_fn(|c| rms((0..rows).map(|k| f(k, c))))
    };
    let change = |(s, with, without): (Source, usize, usize), k: usize, c: usize| {
        value(with, k, c) - value(without, k, c) - reference.change(s, k, c)
    };
    let explained_at = |k: usize, c: usize| -> f64 { pairs.iter().map(|&p| change(p, k, c)).sum() };
    let error = |k: usize, c: usize| value(0, k, c) - reference.full[k][c];
    Budget {
        contributions: pairs
            .iter()
            .map(|&p| per_axis(&|k, c| change(p, k, c)))
            .collect(),
        total: per_axis(&error),
        explained: per_axis(&explained_at),
        remainder: per_axis(&|k, c| error(k, c) - explained_at(k, c)),
        all_removed: per_axis(&|k, c| value(all, k, c) - reference.all_removed[k][c]),
        sensor_own: per_axis(&|k, c| value(0, k, c) - value(scale, k, c)),
    }
}
