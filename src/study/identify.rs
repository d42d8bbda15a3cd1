//! What a hardware record determines about the rig (issue #13, step 3): the card's
//! actual contour interval, the servos' gain, the record's time of the command's start,
//! the sensor's position and rotation on the plate, and its biases and scale factors,
//! fitted together by nonlinear least squares (the `levenberg-marquardt` crate, a port
//! of MINPACK's `lmder`).
//!
//! **The model.** The physics twin plays the scenario's own set-point table with the
//! card at the fitted interval and every PD gain times the fitted scale; the noiseless
//! sensor ([`crate::sensor::imu`]: no white noise, walk or quantisation) with the
//! fitted mounting, biases and scale factors reads the plate at every physics step,
//! and the reading at the record's sample `k` is that at command time t_k − τ, linear
//! between steps and held at the ends. Only the interval and the gain re-run the
//! physics (cached by their value); the sensor's parameters re-read the stored motion.
//! Cross-axis coupling and the filter stay as the preset assumes.
//!
//! **The noise.** The record's noise is coloured: the sensor's 50 Hz pole correlates
//! neighbouring samples (0.54 at 500 Hz). Each channel's residual is modelled as AR(1)
//! with the spread σ and lag-one correlation ρ measured on the record's own residual
//! after a first fit, and the residuals are whitened, e_k = (r_k − ρ r_{k−1}) /
//! (σ √(1 − ρ²)), so that the least squares are generalised least squares and the
//! covariance (JᵀJ)⁻¹, scaled by the fit's χ² per degree of freedom, is honest.
//!
//! **Identifiability.** Every parameter is scaled by its [`Parameter::tolerance_si`],
//! the resolution a test of the sensor needs. The Fisher information JᵀJ of the
//! whitened residuals in those units is split into its eigen-directions; a direction
//! the record determines to worse than [`NOT_IDENTIFIABLE_BEYOND`] tolerances is not
//! identifiable: it is held at the assumed values and the fit moves only in the
//! directions the record determines, so nothing is fitted to noise. A parameter with
//! half its weight or more in the held directions is reported as not identifiable and
//! keeps its assumed value exactly. Each parameter's σ is reported twice: with every
//! parameter fitted together (what the record alone determines, the Cramér–Rao σ at
//! the fit) and given the held directions at their assumed values.
//!
//! The same machinery, evaluated at the assumed parameters with the noise the sensor
//! preset predicts instead of a record, is the Cramér–Rao bound of a test not yet run
//! ([`bound`], for `twin design-test`).

use std::sync::{Arc, Mutex};

use nalgebra::{DMatrix, SymmetricEigen, UnitQuaternion, Vector3};
use nalgebra034 as na34;
use rayon::prelude::*;

use super::{StudyError, safe_plan, simulated_plate};
use crate::model::RigModel;
use crate::physics::PlateMotion;
use crate::pipeline::card::Card;
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::SetpointTable;
use crate::scenario::Scenario;
use crate::sensor::imu::{self, ImuSpec, ImuState};
use crate::units::STANDARD_GRAVITY;

/// One identified parameter: its key in `compare.json` and `fitted.toml`'s comments,
/// the display unit, and the resolution a sensor test needs of it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameter {
    /// Key (`sensor_position_x_mm`, …).
    pub key: &'static str,
    /// Display unit.
    pub unit: &'static str,
    /// Display units per SI unit.
    pub per_si: f64,
    /// The resolution a test needs (SI): issue #13's tolerances of the designed test
    /// (position 1 mm, rotation 0.1°, interval 0.005 ms, scale 0.2 %, bias 2 mg and
    /// 0.05 °/s), and 1 % of the servo gain and 0.05 ms of the time offset.
    pub tolerance_si: f64,
    /// Whether it changes the plate's motion (the physics is re-run when it moves).
    pub moves_plate: bool,
    /// Whether a designed identification test must determine it within its tolerance
    /// (the sensor's and the card's parameters; the servo gain and the DAQ's start
    /// are fitted for the others' sake).
    pub required: bool,
}

const fn parameter(
    key: &'static str,
    unit: &'static str,
    per_si: f64,
    tolerance_si: f64,
    moves_plate: bool,
    required: bool,
) -> Parameter {
    Parameter {
        key,
        unit,
        per_si,
        tolerance_si,
        moves_plate,
        required,
    }
}

const DEG: f64 = 180.0 / std::f64::consts::PI;
const MG: f64 = 1.0 / (1e-3 * STANDARD_GRAVITY);

/// How many parameters are fitted.
pub const COUNT: usize = 21;
/// Index of the card's actual contour interval (s).
pub const INTERVAL: usize = 0;
/// Index of the servos' gain scale: every PD gain times it.
pub const SERVO_GAIN: usize = 1;
/// Index of the record's time of the command's start, in the record's time base (s).
pub const TIME_OFFSET: usize = 2;
/// First index of the sensor's position on the plate (3, m).
pub const POSITION: usize = 3;
/// First index of the sensor's rotation from its assumed mounting, a rotation vector
/// in sensor axes (3, rad).
pub const ROTATION: usize = 6;
/// First index of the accelerometer biases (3, m/s²).
pub const ACCEL_BIAS: usize = 9;
/// First index of the gyro biases (3, rad/s).
pub const GYRO_BIAS: usize = 12;
/// First index of the accelerometer scale-factor errors (3, fraction).
pub const ACCEL_SCALE: usize = 15;
/// First index of the gyro scale-factor errors (3, fraction).
pub const GYRO_SCALE: usize = 18;

/// The parameters, in index order.
pub const PARAMETERS: [Parameter; COUNT] = [
    parameter("actual_interval_ms", "ms", 1e3, 0.005e-3, true, true),
    parameter("servo_gain_scale", "", 1.0, 0.01, true, false),
    parameter("command_start_in_record_s", "s", 1.0, 0.05e-3, false, false),
    parameter("sensor_position_x_mm", "mm", 1e3, 1e-3, false, true),
    parameter("sensor_position_y_mm", "mm", 1e3, 1e-3, false, true),
    parameter("sensor_position_z_mm", "mm", 1e3, 1e-3, false, true),
    parameter("sensor_rotation_x_deg", "°", DEG, 0.1 / DEG, false, true),
    parameter("sensor_rotation_y_deg", "°", DEG, 0.1 / DEG, false, true),
    parameter("sensor_rotation_z_deg", "°", DEG, 0.1 / DEG, false, true),
    parameter("accel_bias_x_mg", "mg", MG, 2.0 / MG, false, true),
    parameter("accel_bias_y_mg", "mg", MG, 2.0 / MG, false, true),
    parameter("accel_bias_z_mg", "mg", MG, 2.0 / MG, false, true),
    parameter("gyro_bias_x_deg_s", "°/s", DEG, 0.05 / DEG, false, true),
    parameter("gyro_bias_y_deg_s", "°/s", DEG, 0.05 / DEG, false, true),
    parameter("gyro_bias_z_deg_s", "°/s", DEG, 0.05 / DEG, false, true),
    parameter("accel_scale_x_percent", "%", 100.0, 0.002, false, true),
    parameter("accel_scale_y_percent", "%", 100.0, 0.002, false, true),
    parameter("accel_scale_z_percent", "%", 100.0, 0.002, false, true),
    parameter("gyro_scale_x_percent", "%", 100.0, 0.002, false, true),
    parameter("gyro_scale_y_percent", "%", 100.0, 0.002, false, true),
    parameter("gyro_scale_z_percent", "%", 100.0, 0.002, false, true),
];

/// A direction of the parameters that the record determines to worse than this many
/// of its tolerances is not identifiable and held at the assumed values. On the
/// thesis's mixed six-axis test the directions' σ fall into two groups with a gap
/// between them: up to 1.4 tolerances (the card's interval to 0.0008 ms, the DAQ's
/// start to 0.07 ms, the servo gain to 1.2 %, the gyro biases to 0.03 °/s, the
/// sensor's position across the turning axis to 0.3 mm), and from 7.6 up (the
/// position along the axis the plate turns about, 7.6 mm; the mounting's tilt, the
/// scale factors and the z bias in combinations that read alike, to 11–114).
/// Five sits in the gap.
pub const NOT_IDENTIFIABLE_BEYOND: f64 = 5.0;

/// The central difference of a parameter that moves the plate steps this many of its
/// tolerances each way: the record's change for one tolerance of the servo gain is
/// near the physics' own round-off between runs, and the difference with one step
/// made its σ vary 1.5× between two records of one test.
pub const PHYSICS_DIFFERENCE: f64 = 5.0;

/// Pairs correlated beyond this are flagged as degenerate.
pub const DEGENERATE_CORRELATION: f64 = 0.95;

/// The noise of one channel: AR(1) of spread `sigma` and lag-one correlation `rho`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ChannelNoise {
    /// Standard deviation (m/s² or rad/s).
    pub sigma: f64,
    /// Correlation of neighbouring samples.
    pub rho: f64,
}

/// Per channel, in [`super::AXES`] order.
pub type Noise = [ChannelNoise; 6];

/// The record as the fit sees it: per channel the samples in physical units at
/// `times_s` (the record's own time base).
pub struct Data {
    /// Record times of the samples (s), uniform.
    pub times_s: Vec<f64>,
    /// Per channel, the samples (m/s², rad/s).
    pub values: [Vec<f64>; 6],
}

/// The parameters a physics run depends on: the card's interval and the gain scale.
type PhysicsKey = (f64, f64);
/// A physics run's plate, one motion per step, shared between the fit's threads.
type Motion = Arc<Vec<PlateMotion>>;

impl Data {
    /// The samples whose time less `offset_s` lies within [0, `duration_s`]: the move,
    /// the command starting at `offset_s`.
    pub fn during(&self, offset_s: f64, duration_s: f64) -> Self {
        let inside: Vec<usize> = (0..self.times_s.len())
            .filter(|&k| (0.0..=duration_s).contains(&(self.times_s[k] - offset_s)))
            .collect();
        Self {
            times_s: inside.iter().map(|&k| self.times_s[k]).collect(),
            values: std::array::from_fn(|c| inside.iter().map(|&k| self.values[c][k]).collect()),
        }
    }
}

/// The twin as a function of the parameters.
pub struct Problem<'a> {
    model: &'a RigModel,
    scenario: &'a Scenario,
    trajectory: Trajectory,
    table: SetpointTable,
    /// The noiseless sensor with the scenario's assumptions.
    base: ImuSpec,
    /// How long each physics run lasts from the card's start (s).
    simulate_s: f64,
    /// Physics runs made, by (interval, gain scale).
    cache: Mutex<Vec<(PhysicsKey, Motion)>>,
    /// Physics runs and their wall time (s).
    physics: Mutex<(usize, f64)>,
}

impl<'a> Problem<'a> {
    /// The twin of `scenario` (its assumptions the starting point), simulated for
    /// `simulate_s` from the card's start.
    pub fn new(
        model: &'a RigModel,
        scenario: &'a Scenario,
        simulate_s: f64,
    ) -> Result<Self, StudyError> {
        let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
        let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
            .map_err(|e| StudyError::Failed(e.to_string()))?;
        let table = safe_plan(model, scenario, &trajectory)?.setpoints;
        let mut base = spec.clone();
        for triad in [&mut base.accel, &mut base.gyro] {
            triad.noise_density = 0.0;
            triad.bias_instability = 0.0;
        }
        base.daq.quantise = false;
        Ok(Self {
            model,
            scenario,
            trajectory,
            table,
            base,
            simulate_s,
            cache: Mutex::new(Vec::new()),
            physics: Mutex::new((0, 0.0)),
        })
    }

    /// The parameters the scenario assumes, with `time_offset_s` for the record's start.
    pub fn assumed(&self, time_offset_s: f64) -> [f64; COUNT] {
        let mut theta = [0.0; COUNT];
        let s = &self.base;
        theta[INTERVAL] = self.scenario.controller.actual_interval_s;
        theta[SERVO_GAIN] = 1.0;
        theta[TIME_OFFSET] = time_offset_s;
        for i in 0..3 {
            theta[POSITION + i] = s.plate_from_sensor.translation.vector[i];
            theta[ACCEL_BIAS + i] = s.accel.bias[i];
            theta[GYRO_BIAS + i] = s.gyro.bias[i];
            theta[ACCEL_SCALE + i] = s.accel.scale_factor_error[i];
            theta[GYRO_SCALE + i] = s.gyro.scale_factor_error[i];
        }
        theta
    }

    /// The sensor with the parameters `theta` (noiseless).
    pub fn sensor(&self, theta: &[f64; COUNT]) -> ImuSpec {
        let mut s = self.base.clone();
        let v = |first: usize| Vector3::new(theta[first], theta[first + 1], theta[first + 2]);
        s.plate_from_sensor.translation.vector = v(POSITION);
        s.plate_from_sensor.rotation =
            self.base.plate_from_sensor.rotation * UnitQuaternion::from_scaled_axis(v(ROTATION));
        s.accel.bias = v(ACCEL_BIAS);
        s.gyro.bias = v(GYRO_BIAS);
        s.accel.scale_factor_error = v(ACCEL_SCALE);
        s.gyro.scale_factor_error = v(GYRO_SCALE);
        s
    }

    /// The scenario with the physics parameters of `theta`: the card at the fitted
    /// interval, every PD gain scaled.
    pub fn physics_scenario(&self, theta: &[f64; COUNT]) -> Scenario {
        let mut s = self.scenario.clone();
        s.controller.actual_interval_s = theta[INTERVAL];
        let g = &mut s.simulation.gains;
        let k = theta[SERVO_GAIN];
        g.prismatic_kp_n_m *= k;
        g.prismatic_kd_n_s_m *= k;
        g.revolute_kp_nm_rad *= k;
        g.revolute_kd_nm_s_rad *= k;
        s
    }

    /// The plate's motion at the interval and gain of `theta`, run once per value.
    fn motion(&self, theta: &[f64; COUNT]) -> Result<Motion, StudyError> {
        let key = (theta[INTERVAL], theta[SERVO_GAIN]);
        if let Some((_, m)) = self
            .cache
            .lock()
            .expect("cache")
            .iter()
            .find(|(k, _)| *k == key)
        {
            return Ok(m.clone());
        }
        if !(key.0 > 0.0 && key.1 > 0.0) {
            return Err(StudyError::Failed(format!(
                "the fit left the rig: interval {} ms, servo gain scale {}",
                key.0 * 1e3,
                key.1
            )));
        }
        let wall = std::time::Instant::now();
        let scenario = self.physics_scenario(theta);
        let card = Card::load(
            self.model,
            &self.trajectory,
            &self.table,
            &scenario.controller,
            scenario.simulation.gravity_m_s2,
        );
        let motion = Arc::new(simulated_plate(
            self.model,
            &scenario,
            &self.trajectory,
            &card,
            self.simulate_s,
        )?);
        let mut p = self.physics.lock().expect("physics");
        p.0 += 1;
        p.1 += wall.elapsed().as_secs_f64();
        let mut cache = self.cache.lock().expect("cache");
        if cache.len() > 64 {
            cache.remove(0);
        }
        cache.push((key, motion.clone()));
        Ok(motion)
    }

    /// Physics runs made and their summed wall time (s).
    pub fn physics_runs(&self) -> (usize, f64) {
        *self.physics.lock().expect("physics")
    }

    /// The twin's noiseless reading at every record time of `data` with `theta`.
    pub fn predict(
        &self,
        theta: &[f64; COUNT],
        times_s: &[f64],
    ) -> Result<[Vec<f64>; 6], StudyError> {
        let motion = self.motion(theta)?;
        Ok(self.read(theta, &motion, times_s))
    }

    fn read(&self, theta: &[f64; COUNT], motion: &[PlateMotion], times_s: &[f64]) -> [Vec<f64>; 6] {
        let spec = self.sensor(theta);
        let dt = self.scenario.simulation.dt_s;
        let gravity = Vector3::new(0.0, 0.0, self.scenario.simulation.gravity_m_s2);
        let mut state = ImuState::new(&spec, 0);
        // As the record's sensor: at rest on the plate before the first step.
        if let Some(first) = motion.first() {
            let (f, w) = spec.sensed(&first.at_rest(), &gravity);
            state.settle(&spec, &f, &w, dt);
        }
        let steps: Vec<[f64; 6]> = motion
            .iter()
            .map(|plate| {
                let (f, w) = spec.sensed(plate, &gravity);
                let s = imu::sample(&spec, &mut state, &f, &w, dt);
                let (a, g) = (s.accel_m_s2, s.gyro_rad_s);
                [a.x, a.y, a.z, g.x, g.y, g.z]
            })
            .collect();
        let n = steps.len();
        // Step k ends at (k + 1) dt; before the first the rig rests on it.
        std::array::from_fn(|c| {
            times_s
                .iter()
                .map(|&t| {
                    let x = ((t - theta[TIME_OFFSET]) / dt - 1.0).clamp(0.0, (n - 1) as f64);
                    let k = (x.floor() as usize).min(n.saturating_sub(2));
                    let u = x - k as f64;
                    let (a, b) = (steps[k][c], steps[(k + 1).min(n - 1)][c]);
                    a + u * (b - a)
                })
                .collect()
        })
    }

    /// The record less the twin, per channel (not whitened).
    pub fn residual(&self, theta: &[f64; COUNT], data: &Data) -> Result<[Vec<f64>; 6], StudyError> {
        let m = self.predict(theta, &data.times_s)?;
        Ok(std::array::from_fn(|c| {
            data.values[c]
                .iter()
                .zip(&m[c])
                .map(|(y, p)| y - p)
                .collect()
        }))
    }

    /// The derivatives of the twin's reading at `times_s` along each parameter in
    /// tolerance units, by central differences of one tolerance (the interval and the
    /// gain re-run the physics, in parallel): per parameter, per channel, per sample.
    pub fn sensitivities(
        &self,
        theta: &[f64; COUNT],
        times_s: &[f64],
    ) -> Result<Vec<[Vec<f64>; 6]>, StudyError> {
        // The step of the central difference, in tolerances.
        let h = |i: usize| {
            if PARAMETERS[i].moves_plate {
                PHYSICS_DIFFERENCE
            } else {
                1.0
            }
        };
        let shifted = |i: usize, sign: f64| {
            let mut t = *theta;
            t[i] += sign * h(i) * PARAMETERS[i].tolerance_si;
            t
        };
        // The physics runs first, in parallel (each cached).
        let runs: Vec<[f64; COUNT]> = std::iter::once(*theta)
            .chain(
                (0..COUNT)
                    .filter(|&i| PARAMETERS[i].moves_plate)
                    .flat_map(|i| [shifted(i, 1.0), shifted(i, -1.0)]),
            )
            .collect();
        runs.par_iter()
            .map(|t| self.motion(t).map(|_| ()))
            .collect::<Result<Vec<()>, _>>()?;
        (0..COUNT)
            .into_par_iter()
            .map(|i| {
                let (up, down) = (shifted(i, 1.0), shifted(i, -1.0));
                let (a, b) = (self.predict(&up, times_s)?, self.predict(&down, times_s)?);
                Ok(std::array::from_fn(|c| {
                    a[c].iter()
                        .zip(&b[c])
                        .map(|(x, y)| 0.5 * (x - y) / h(i))
                        .collect()
                }))
            })
            .collect()
    }
}

/// `r` whitened by `noise`: e_k = (r_k − ρ r_{k−1}) / (σ √(1 − ρ²)), e_0 = r_0 / σ.
fn whiten(r: &[f64], noise: ChannelNoise) -> impl Iterator<Item = f64> + '_ {
    let ChannelNoise { sigma, rho } = noise;
    let innovation = sigma * (1.0 - rho * rho).sqrt();
    (0..r.len()).map(move |k| {
        if k == 0 {
            r[0] / sigma
        } else {
            (r[k] - rho * r[k - 1]) / innovation
        }
    })
}

/// The noise of each channel of `residual`: its spread about its mean and its lag-one
/// correlation (clamped to [0, 0.99]).
pub fn measured_noise(residual: &[Vec<f64>; 6]) -> Noise {
    std::array::from_fn(|c| {
        let r = &residual[c];
        let n = r.len().max(2) as f64;
        let mean = r.iter().sum::<f64>() / n;
        let var = r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n;
        let lag = r
            .windows(2)
            .map(|w| (w[0] - mean) * (w[1] - mean))
            .sum::<f64>()
            / (n - 1.0);
        ChannelNoise {
            sigma: var.sqrt().max(1e-12),
            rho: if var > 0.0 {
                (lag / var).clamp(0.0, 0.99)
            } else {
                0.0
            },
        }
    })
}

/// The noise the sensor `spec` adds to a record at `rate_hz` read from a physics of
/// step `dt_s`: white noise held over each step through the RC pole (AR(1) with
/// ρ = e^{−dt/τ} per step, so e^{−every·dt/τ} per sample) plus the DAQ's quantisation.
pub fn predicted_noise(spec: &ImuSpec, rate_hz: f64, dt_s: f64) -> Noise {
    let every = (1.0 / (rate_hz * dt_s)).round().max(1.0);
    let lsb_v = 2.0 * spec.daq.range_v / (1u64 << spec.daq.bits) as f64;
    std::array::from_fn(|c| {
        let triad = if c < 3 { &spec.accel } else { &spec.gyro };
        let tau = 1.0 / (2.0 * std::f64::consts::PI * triad.bandwidth_hz);
        let e = (-dt_s / tau).exp();
        let white = triad.noise_density * (0.5 / dt_s).sqrt();
        let filtered = white * white * (1.0 - e).powi(2) / (1.0 - e * e);
        let quantised = (lsb_v / triad.sensitivity_v).powi(2) / 12.0;
        let total = filtered + quantised;
        ChannelNoise {
            sigma: total.sqrt(),
            rho: e.powf(every) * filtered / total,
        }
    })
}

/// The Fisher information (in tolerance units) of the whitened record along the
/// parameter directions whose sensitivities are `d`.
fn information(d: &[[Vec<f64>; 6]], noise: &Noise) -> DMatrix<f64> {
    let white: Vec<Vec<f64>> = d
        .iter()
        .map(|col| {
            (0..6)
                .flat_map(|c| whiten(&col[c], noise[c]).collect::<Vec<_>>())
                .collect()
        })
        .collect();
    let n = white.len();
    DMatrix::from_fn(n, n, |i, j| {
        white[i].iter().zip(&white[j]).map(|(a, b)| a * b).sum()
    })
}

/// One parameter as identified.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Estimate {
    /// [`Parameter::key`].
    pub key: &'static str,
    /// Display unit.
    pub unit: &'static str,
    /// The scenario's assumption (display units).
    pub assumed: f64,
    /// The fitted value (display units); the assumed where not identifiable.
    pub fitted: f64,
    /// 1σ of what the record determines, every parameter fitted together (display
    /// units): the Cramér–Rao σ at the fit, with the record's own noise.
    pub sigma: f64,
    /// 1σ of the fitted value given the directions held at their assumed values.
    pub sigma_held: f64,
    /// The tolerance a test needs (display units).
    pub tolerance: f64,
    /// Whether the record determines it (less than half its weight in directions
    /// beyond [`NOT_IDENTIFIABLE_BEYOND`]); if not, `fitted` is `assumed`.
    pub identifiable: bool,
}

/// A direction of the parameters the record does not determine.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Unidentified {
    /// Its σ, in tolerances, had it been fitted.
    pub sigma_tolerances: f64,
    /// Its largest components: parameter key and weight (unit vector in tolerance
    /// units), largest first, down to a tenth of the largest.
    pub along: Vec<(&'static str, f64)>,
}

/// A pair of parameters the fit hardly tells apart.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Degenerate {
    /// The two keys.
    pub pair: (&'static str, &'static str),
    /// Their correlation.
    pub correlation: f64,
}

/// The result of [`identify`].
#[derive(Clone, Debug)]
pub struct Identification {
    /// Per parameter, in index order.
    pub estimates: Vec<Estimate>,
    /// The fitted parameters (SI), the unidentifiable directions at the assumed values.
    pub theta: [f64; COUNT],
    /// The assumed parameters (SI).
    pub assumed: [f64; COUNT],
    /// Directions held at the assumed values.
    pub unidentified: Vec<Unidentified>,
    /// Pairs correlated beyond [`DEGENERATE_CORRELATION`].
    pub degenerate: Vec<Degenerate>,
    /// The correlation matrix of the parameters, every one fitted together.
    pub correlation: Vec<Vec<f64>>,
    /// The record's noise per channel, from the residual after the first fit.
    pub noise: Noise,
    /// RMS of the residual per channel before and after the fit.
    pub rms_before: [f64; 6],
    /// After.
    pub rms_after: [f64; 6],
    /// χ² of the whitened residual per degree of freedom.
    pub chi2_per_dof: f64,
    /// The record's times of the samples fitted: the move as the fit times it (s).
    pub times_s: Vec<f64>,
    /// The residual after the fit, per channel at those times.
    pub residual: [Vec<f64>; 6],
    /// The twin's reading after the fit.
    pub fitted: [Vec<f64>; 6],
    /// Levenberg–Marquardt evaluations (first fit, second fit).
    pub evaluations: (usize, usize),
    /// Physics runs and their summed wall time (s).
    pub physics: (usize, f64),
    /// Wall time of the whole identification (s).
    pub wall_s: f64,
}

/// The least-squares problem handed to the crate: the parameters move from `origin`
/// along `basis` (columns, tolerance units), the residual is the whitened record
/// less the twin.
struct Fit<'p, 'a> {
    problem: &'p Problem<'a>,
    data: &'p Data,
    noise: Noise,
    origin: [f64; COUNT],
    basis: Vec<[f64; COUNT]>,
    z: na34::DVector<f64>,
    failure: Mutex<Option<StudyError>>,
}

impl Fit<'_, '_> {
    fn theta(&self, z: &na34::DVector<f64>) -> [f64; COUNT] {
        let mut theta = self.origin;
        for (b, zj) in self.basis.iter().zip(z.iter()) {
            for i in 0..COUNT {
                theta[i] += b[i] * zj * PARAMETERS[i].tolerance_si;
            }
        }
        theta
    }

    fn fail<T>(&self, r: Result<T, StudyError>) -> Option<T> {
        r.map_err(|e| *self.failure.lock().expect("failure") = Some(e))
            .ok()
    }
}

impl levenberg_marquardt::LeastSquaresProblem<f64, na34::Dyn, na34::Dyn> for Fit<'_, '_> {
    type ResidualStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;
    type JacobianStorage = na34::VecStorage<f64, na34::Dyn, na34::Dyn>;
    type ParameterStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;

    fn set_params(&mut self, z: &na34::DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> na34::DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<na34::DVector<f64>> {
        let r = self.fail(self.problem.residual(&self.theta(&self.z), self.data))?;
        let white: Vec<f64> = (0..6)
            .flat_map(|c| whiten(&r[c], self.noise[c]).collect::<Vec<_>>())
            .collect();
        Some(na34::DVector::from_vec(white))
    }

    fn jacobian(&self) -> Option<na34::DMatrix<f64>> {
        let d = self.fail(
            self.problem
                .sensitivities(&self.theta(&self.z), &self.data.times_s),
        )?;
        let m: usize = self.data.values.iter().map(Vec::len).sum();
        let mut j = na34::DMatrix::zeros(m, self.basis.len());
        let white: Vec<Vec<f64>> = d
            .iter()
            .map(|col| {
                (0..6)
                    .flat_map(|c| whiten(&col[c], self.noise[c]).collect::<Vec<_>>())
                    .collect()
            })
            .collect();
        for (col, b) in self.basis.iter().enumerate() {
            for (i, w) in white.iter().enumerate() {
                if b[i] != 0.0 {
                    for (row, v) in w.iter().enumerate() {
                        // The residual is record − twin: its derivative is −d.
                        j[(row, col)] -= b[i] * v;
                    }
                }
            }
        }
        Some(j)
    }
}

/// Runs the crate's Levenberg–Marquardt from `origin` along `basis`, starting at `z0`;
/// the parameters it ends at and its evaluations.
fn minimise(
    problem: &Problem,
    data: &Data,
    noise: Noise,
    origin: [f64; COUNT],
    basis: Vec<[f64; COUNT]>,
    z0: Vec<f64>,
) -> Result<([f64; COUNT], usize), StudyError> {
    let fit = Fit {
        problem,
        data,
        noise,
        origin,
        basis,
        z: na34::DVector::from_vec(z0),
        failure: Mutex::new(None),
    };
    let (fit, report) = levenberg_marquardt::LevenbergMarquardt::new()
        .with_xtol(1e-6)
        .with_ftol(1e-8)
        .minimize(fit);
    if let Some(e) = fit.failure.lock().expect("failure").take() {
        return Err(e);
    }
    if report.termination.was_usage_issue() {
        return Err(StudyError::Failed(format!(
            "the identification's least squares stopped: {:?}",
            report.termination
        )));
    }
    Ok((fit.theta(&fit.z), report.number_of_evaluations))
}

fn rms_of(r: &[Vec<f64>; 6]) -> [f64; 6] {
    std::array::from_fn(|c| super::rms(r[c].iter().copied()))
}

/// The eigen-split of `info` over the parameters `free` (the others held): the
/// directions determined (σ within [`NOT_IDENTIFIABLE_BEYOND`] tolerances), those
/// not, and the latter as vectors.
fn split(
    info: &DMatrix<f64>,
    free: &[bool; COUNT],
) -> (Vec<[f64; COUNT]>, Vec<Unidentified>, Vec<[f64; COUNT]>) {
    let index: Vec<usize> = (0..COUNT).filter(|&i| free[i]).collect();
    let sub = DMatrix::from_fn(index.len(), index.len(), |a, b| info[(index[a], index[b])]);
    let eigen = SymmetricEigen::new(sub);
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    let mut dropped_dirs = Vec::new();
    for (k, &lambda) in eigen.eigenvalues.iter().enumerate() {
        let mut v = [0.0; COUNT];
        for (a, &i) in index.iter().enumerate() {
            v[i] = eigen.eigenvectors[(a, k)];
        }
        let sigma = 1.0 / lambda.max(1e-300).sqrt();
        if sigma <= NOT_IDENTIFIABLE_BEYOND {
            kept.push(v);
        } else {
            let largest = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut along: Vec<(&'static str, f64)> = (0..COUNT)
                .filter(|&i| v[i].abs() >= 0.1 * largest)
                .map(|i| (PARAMETERS[i].key, v[i]))
                .collect();
            along.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            dropped.push(Unidentified {
                sigma_tolerances: sigma,
                along,
            });
            dropped_dirs.push(v);
        }
    }
    dropped.sort_by(|a, b| b.sigma_tolerances.total_cmp(&a.sigma_tolerances));
    (kept, dropped, dropped_dirs)
}

/// What `info` determines: the directions the fit moves in, the directions of all
/// parameters it does not determine (for the report), and the parameters held at
/// their assumed values: every parameter with at least half its weight in the
/// undetermined directions, taken out until none is left (the directions among the
/// rest then recomputed), so that a parameter reported as not identifiable keeps its
/// assumed value exactly.
fn determined(info: &DMatrix<f64>) -> (Vec<[f64; COUNT]>, Vec<Unidentified>, [bool; COUNT]) {
    let (_, unidentified, _) = split(info, &[true; COUNT]);
    let mut free = [true; COUNT];
    loop {
        let (kept, _, dropped) = split(info, &free);
        let held = |i: usize| dropped.iter().map(|d| d[i] * d[i]).sum::<f64>();
        let newly: Vec<usize> = (0..COUNT).filter(|&i| free[i] && held(i) >= 0.5).collect();
        if newly.is_empty() {
            return (kept, unidentified, free.map(|f| !f));
        }
        for i in newly {
            free[i] = false;
        }
    }
}

/// Identifies the parameters from `data`, starting from the scenario's assumptions
/// and the record's aligned start `time_offset_s`: a first fit in the directions the
/// record determines with the sensor's stated noise ([`predicted_noise`]), the noise
/// measured on its residual, the identifiable directions from the information there
/// with that noise, and the final fit in those directions from the assumed values.
pub fn identify(
    problem: &Problem,
    record: &Data,
    time_offset_s: f64,
) -> Result<Identification, StudyError> {
    let wall = std::time::Instant::now();
    let duration = problem.scenario.profile.duration_s;
    let data = &record.during(time_offset_s, duration);
    if data.times_s.len() < 2 * COUNT {
        return Err(StudyError::Failed(format!(
            "the record holds {} samples of the move; the identification needs at least {}",
            data.times_s.len(),
            2 * COUNT
        )));
    }
    let assumed = problem.assumed(time_offset_s);
    let before = problem.residual(&assumed, data)?;
    // First in the directions the record would determine with the sensor's stated noise.
    let spec = problem
        .scenario
        .sensor
        .as_ref()
        .ok_or(StudyError::NoSensor)?;
    let interval = data.times_s.get(1).map_or(1.0, |t| t - data.times_s[0]);
    let stated = predicted_noise(spec, 1.0 / interval, problem.scenario.simulation.dt_s);
    let d = problem.sensitivities(&assumed, &data.times_s)?;
    let (kept, _, _) = determined(&information(&d, &stated));
    let zeros = vec![0.0; kept.len()];
    let (first, evaluations_a) = minimise(problem, data, stated, assumed, kept, zeros)?;
    // The move as the first fit times it: the pre-fit alignment is off where the
    // card's clock is (18 ms over a 12 s test at 0.3 %).
    let data = &record.during(first[TIME_OFFSET], duration);
    let noise = measured_noise(&problem.residual(&first, data)?);
    let d = problem.sensitivities(&first, &data.times_s)?;
    let (kept, unidentified, fixed) = determined(&information(&d, &noise));
    // Start the final fit at the first fit's place within the determined directions.
    let u_first: [f64; COUNT] =
        std::array::from_fn(|i| (first[i] - assumed[i]) / PARAMETERS[i].tolerance_si);
    let z0: Vec<f64> = kept
        .iter()
        .map(|b| b.iter().zip(&u_first).map(|(x, y)| x * y).sum())
        .collect();
    let (theta, evaluations_b) = minimise(problem, data, noise, assumed, kept.clone(), z0)?;

    // The covariance of the final fit, in tolerance units: V (J_zᵀ J_z)⁻¹ Vᵀ · χ²/dof.
    let residual = problem.residual(&theta, data)?;
    let m: usize = residual.iter().map(Vec::len).sum();
    let chi2: f64 = (0..6)
        .map(|c| whiten(&residual[c], noise[c]).map(|e| e * e).sum::<f64>())
        .sum();
    let dof = (m - kept.len()).max(1) as f64;
    let chi2_per_dof = chi2 / dof;
    let d = problem.sensitivities(&theta, &data.times_s)?;
    let info = information(&d, &noise);
    let v = DMatrix::from_fn(COUNT, kept.len(), |i, k| kept[k][i]);
    let reduced = v.transpose() * &info * &v;
    let cov_z = reduced
        .try_inverse()
        .ok_or_else(|| StudyError::Failed("the identification's information is singular".into()))?;
    let cov = &v * cov_z * v.transpose() * chi2_per_dof;
    let full = (info.clone() * chi2_per_dof.recip())
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(COUNT, COUNT, f64::INFINITY));
    let estimates: Vec<Estimate> = (0..COUNT)
        .map(|i| {
            let p = PARAMETERS[i];
            let identifiable = !fixed[i];
            let shown = |x: f64| x * p.per_si;
            Estimate {
                key: p.key,
                unit: p.unit,
                assumed: shown(assumed[i]),
                fitted: shown(theta[i]),
                sigma: full[(i, i)].max(0.0).sqrt() * p.tolerance_si * p.per_si,
                sigma_held: cov[(i, i)].max(0.0).sqrt() * p.tolerance_si * p.per_si,
                tolerance: p.tolerance_si * p.per_si,
                identifiable,
            }
        })
        .collect();
    let (correlation, degenerate) = correlations(&full);
    let fitted = problem.predict(&theta, &data.times_s)?;
    Ok(Identification {
        times_s: data.times_s.clone(),
        estimates,
        theta,
        assumed,
        unidentified,
        degenerate,
        correlation,
        noise,
        rms_before: rms_of(&before),
        rms_after: rms_of(&residual),
        chi2_per_dof,
        residual,
        fitted,
        evaluations: (evaluations_a, evaluations_b),
        physics: problem.physics_runs(),
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// The correlation matrix of the covariance `full` (0 where a variance is not finite)
/// and the pairs correlated beyond [`DEGENERATE_CORRELATION`].
fn correlations(full: &DMatrix<f64>) -> (Vec<Vec<f64>>, Vec<Degenerate>) {
    let correlation: Vec<Vec<f64>> = (0..COUNT)
        .map(|i| {
            (0..COUNT)
                .map(|j| {
                    let s = (full[(i, i)] * full[(j, j)]).sqrt();
                    if s > 0.0 && s.is_finite() {
                        full[(i, j)] / s
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let mut degenerate = Vec::new();
    for i in 0..COUNT {
        for j in i + 1..COUNT {
            if correlation[i][j].abs() > DEGENERATE_CORRELATION {
                degenerate.push(Degenerate {
                    pair: (PARAMETERS[i].key, PARAMETERS[j].key),
                    correlation: correlation[i][j],
                });
            }
        }
    }
    (correlation, degenerate)
}

/// The Cramér–Rao bound of a record of `problem`'s test at `rate_hz` over the
/// command's `duration_s`, with the sensor's own noise ([`predicted_noise`]) at the
/// assumed parameters: per parameter its σ (display units) with every parameter
/// fitted together, and the directions beyond [`NOT_IDENTIFIABLE_BEYOND`].
pub fn bound(
    problem: &Problem,
    rate_hz: f64,
    duration_s: f64,
) -> Result<(Vec<f64>, Vec<Unidentified>), StudyError> {
    let spec = problem
        .scenario
        .sensor
        .as_ref()
        .ok_or(StudyError::NoSensor)?;
    let n = (duration_s * rate_hz).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 / rate_hz).collect();
    let theta = problem.assumed(0.0);
    let noise = predicted_noise(spec, rate_hz, problem.scenario.simulation.dt_s);
    let d = problem.sensitivities(&theta, &times)?;
    let info = information(&d, &noise);
    let (_, unidentified, _) = split(&info, &[true; COUNT]);
    let cov = info
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(COUNT, COUNT, f64::INFINITY));
    let sigma = (0..COUNT)
        .map(|i| cov[(i, i)].max(0.0).sqrt() * PARAMETERS[i].tolerance_si * PARAMETERS[i].per_si)
        .collect();
    Ok((sigma, unidentified))
}

impl Identification {
    /// `fitted.toml`: the fitted values as an overlay of `problem`'s scenario (the
    /// scenario's own keys: the card's interval, the servos' PD gains, the sensor's
    /// mounting, biases and scale factors), for `twin scenario --overlay` and
    /// `twin rehearse --overlay`. `source` names the record in its header, and
    /// `scenario_path` the scenario it overlays.
    pub fn overlay(&self, problem: &Problem, source: &str, scenario_path: &str) -> String {
        let t = &self.theta;
        let gains = problem.physics_scenario(t).simulation.gains;
        let spec = problem.sensor(t);
        let (roll, pitch, yaw) = spec.plate_from_sensor.rotation.euler_angles();
        let p = spec.plate_from_sensor.translation.vector * 1e3;
        let three = |v: [f64; 3]| format!("[{}, {}, {}]", v[0], v[1], v[2]);
        let round = |x: f64, digits: i32| {
            let f = 10f64.powi(digits);
            (x * f).round() / f
        };
        let held: Vec<&str> = self
            .estimates
            .iter()
            .filter(|e| !e.identifiable)
            .map(|e| e.key)
            .collect();
        let mg = |v: Vector3<f64>| three(std::array::from_fn(|i| round(v[i] * MG, 4)));
        let dps = |v: Vector3<f64>| three(std::array::from_fn(|i| round(v[i] * DEG, 5)));
        let frac = |v: Vector3<f64>| three(std::array::from_fn(|i| round(v[i], 6)));
        format!(
            "# fitted.toml: what the record {source} taught the twin, written by `twin compare`.\n\
             # An overlay of the scenario {scenario}: `twin scenario {path} --overlay fitted.toml`.\n\
             # Values the record does not determine stay as the scenario assumes them{held}.\n\
             # Each value's 1σ is in compare.json (identification.parameters).\n\
             \n\
             [controller]\n\
             actual_interval_ms = {interval}\n\
             \n\
             [controller.servo]                 # the scenario's PD gains times {scale}\n\
             prismatic_kp_n_m = {pkp}\n\
             prismatic_kd_n_s_m = {pkd}\n\
             revolute_kp_nm_rad = {rkp}\n\
             revolute_kd_nm_s_rad = {rkd}\n\
             \n\
             [sensor]\n\
             position_mm = {position}\n\
             rotation_deg = {rotation}\n\
             \n\
             [sensor.accelerometer]\n\
             bias_mg = {abias}\n\
             scale_factor_error = {ascale}\n\
             \n\
             [sensor.gyroscope]\n\
             bias_deg_s = {gbias}\n\
             scale_factor_error = {gscale}\n",
            scenario = problem.scenario.name,
            path = scenario_path,
            held = if held.is_empty() {
                String::new()
            } else {
                format!(" ({})", held.join(", "))
            },
            interval = round(t[INTERVAL] * 1e3, 6),
            scale = round(t[SERVO_GAIN], 4),
            pkp = round(gains.prismatic_kp_n_m, 1),
            pkd = round(gains.prismatic_kd_n_s_m, 2),
            rkp = round(gains.revolute_kp_nm_rad, 1),
            rkd = round(gains.revolute_kd_nm_s_rad, 2),
            position = three(std::array::from_fn(|i| round(p[i], 3))),
            rotation = three([roll, pitch, yaw].map(|a| round(a * DEG, 4))),
            abias = mg(spec.accel.bias),
            ascale = frac(spec.accel.scale_factor_error),
            gbias = dps(spec.gyro.bias),
            gscale = frac(spec.gyro.scale_factor_error),
        )
    }
}
