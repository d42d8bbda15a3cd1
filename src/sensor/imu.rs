//! The virtual IMU: the MEMSense AR10 on the plate (DIGEST §6), read from the physics
//! twin's simulated plate motion, never from the command.
//!
//! [`ImuSpec`] is model data (a preset such as `assets/sensors/ar10.toml` and the
//! mounting); [`ImuState`] holds the filter, the bias walk and the seeded generator.
//! One sample goes through, per axis:
//! 1. the sensed quantity in sensor axes: specific force f = Rᵀ(a_P − g) with
//!    a_P = a_C + α×r + ω×(ω×r) at the sensor point, and angular velocity Rᵀω;
//! 2. scale factor and cross-axis: (I + diag(s) + C) x;
//! 3. bias: constant plus a first-order Gauss–Markov walk
//!    b⁺ = e^{−dt/T} b + σ √(1 − e^{−2dt/T}) w;
//! 4. white noise of one-sided density N: σ = N √(1/(2 dt)) per step;
//! 5. the bandwidth: one RC pole at f_c (time constant τ = 1/(2π f_c)), discretised
//!    exactly for the input the physics step gives, with E = e^{−dt/τ}:
//!    - both inputs are the values at the step's end (the physics reads the
//!      acceleration there, [`crate::physics::PlateMotion`]), linear over the step, so
//!      a first-order hold: y⁺ = E y + (1 − c) x⁺ + (c − E) x (where the card has a
//!      corner within the step, the specific force's jump there is integrated apart,
//!      [`sample_across`]), with
//!      c = τ (1 − E)/dt, the same discretisation as the expectation `twin expected`
//!      writes (a zero-order hold would lead the signal by half a step, shortening
//!      the pole's 3.2 ms delay by 0.5 ms);
//!    - the white noise of step 4 is held over the step: a zero-order hold for both;
//!    - the filter starts where the sensor sat at rest before the move
//!      ([`ImuState::settle`]);
//! 6. range saturation, then the analog output V = V₀ + k x, clamped to the supply;
//! 7. the DAQ: 16-bit over ±10 V, rounded to the nearest code and clamped;
//! 8. converted back to physical units with the nominal sensitivity.
//!
//! The sensor's `[sensor]` table and its preset files are read in `preset.rs`.

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use crate::physics::PlateMotion;

/// One sensor triad (accelerometer or gyroscope), SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct TriadSpec {
    /// Full-scale range, ± (m/s² or rad/s).
    pub range: f64,
    /// One-pole bandwidth (Hz).
    pub bandwidth_hz: f64,
    /// Scale-factor errors per axis (fraction).
    pub scale_factor_error: Vector3<f64>,
    /// Constant bias per axis (m/s² or rad/s).
    pub bias: Vector3<f64>,
    /// Cross-axis coupling, zero diagonal (fraction).
    pub cross_axis: Matrix3<f64>,
    /// White-noise one-sided amplitude density (unit/√Hz).
    pub noise_density: f64,
    /// Gauss–Markov bias σ (m/s² or rad/s).
    pub bias_instability: f64,
    /// Gauss–Markov correlation time (s).
    pub bias_correlation_time_s: f64,
    /// Output at zero input (V).
    pub zero_v: f64,
    /// Output per unit input (V per m/s² or V per rad/s).
    pub sensitivity_v: f64,
}

/// The DAQ: bits over ±range.
#[derive(Clone, Debug, PartialEq)]
pub struct DaqSpec {
    /// Resolution (bits).
    pub bits: u32,
    /// Input range ± (V).
    pub range_v: f64,
    /// Sample rate (Hz).
    pub sample_rate_hz: f64,
    /// Whether samples are rounded to the DAQ's codes (always, but for the error
    /// budget's sensor without noise, [`ImuSpec::without_noise`]).
    pub quantise: bool,
}

/// The sensor model: preset and mounting.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuSpec {
    /// Accelerometer triad.
    pub accel: TriadSpec,
    /// Gyroscope triad.
    pub gyro: TriadSpec,
    /// The DAQ.
    pub daq: DaqSpec,
    /// Supply voltage: the analog outputs stay within [0, supply] (V).
    pub supply_v: f64,
    /// `plate_from_sensor`: the sensor's pose on the plate.
    pub plate_from_sensor: Isometry3<f64>,
}

/// A preset could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ImuError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// Syntax, type or unknown key (toml names the line and key).
    #[error("{path}: {message}")]
    Toml {
        /// File path.
        path: String,
        /// toml's message.
        message: String,
    },
    /// An override names a key the preset does not have.
    #[error("sensor.{key}: not a key of the preset {path}; expected one of {expected}")]
    UnknownOverride {
        /// The preset's path.
        path: String,
        /// Dotted key of the override.
        key: String,
        /// The keys at that level of the preset.
        expected: String,
    },
    /// A value is out of its range.
    #[error("{path}: {key} = {value}: expected {expected}")]
    Invalid {
        /// File path.
        path: String,
        /// Dotted key.
        key: String,
        /// The value.
        value: String,
        /// What is accepted.
        expected: &'static str,
    },
}

impl ImuSpec {
    /// The same sensor without its bandwidth limit: the RC pole removed (the error
    /// budget's `sensor_filter`).
    pub fn without_filter(&self) -> Self {
        let mut spec = self.clone();
        for triad in [&mut spec.accel, &mut spec.gyro] {
            triad.bandwidth_hz = f64::INFINITY;
        }
        spec
    }

    /// The same sensor without white noise, bias (constant and walking) and DAQ
    /// quantisation (the error budget's `noise`).
    pub fn without_noise(&self) -> Self {
        let mut spec = self.clone();
        for triad in [&mut spec.accel, &mut spec.gyro] {
            triad.noise_density = 0.0;
            triad.bias = Vector3::zeros();
            triad.bias_instability = 0.0;
        }
        spec.daq.quantise = false;
        spec
    }

    /// The same sensor without scale-factor error and cross-axis coupling (the error
    /// budget's `scale_alignment`).
    pub fn without_scale_alignment(&self) -> Self {
        let mut spec = self.clone();
        for triad in [&mut spec.accel, &mut spec.gyro] {
            triad.scale_factor_error = Vector3::zeros();
            triad.cross_axis = Matrix3::zeros();
        }
        spec
    }

    /// The same sensor mounted at the plate's origin, its axes as before (the error
    /// budget's `lever_arm`).
    pub fn at_plate_origin(&self) -> Self {
        let mut spec = self.clone();
        spec.plate_from_sensor.translation.vector = Vector3::zeros();
        spec
    }

    /// The sensed quantities in sensor axes, from the simulated plate motion: specific
    /// force f = Rᵀ(a_P − g) at the sensor point and angular velocity Rᵀω, R being
    /// `world_from_sensor`'s rotation; `gravity_m_s2` is g in world axes.
    pub fn sensed(
        &self,
        plate: &PlateMotion,
        gravity_m_s2: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let p_sensor = self.plate_from_sensor.translation.vector;
        let a = plate.accel_at(&p_sensor);
        let world_from_sensor = plate.world_from_plate * self.plate_from_sensor;
        let r_t = world_from_sensor.rotation.inverse();
        (r_t * (a - gravity_m_s2), r_t * plate.angvel_rad_s)
    }

    /// The RMS of the white noise per sample after the pole (m/s² on ax ay az, rad/s on
    /// wx wy wz): N √(π f_c / 2) for a one-sided density N through one pole at f_c.
    pub fn noise_rms(&self) -> [f64; 6] {
        std::array::from_fn(|c| {
            let triad = if c < 3 { &self.accel } else { &self.gyro };
            triad.noise_density * (0.5 * std::f64::consts::PI * triad.bandwidth_hz).sqrt()
        })
    }

    /// The jump of the specific force (sensor axes) within the step `plate` ends, and
    /// its instant as the fraction of the step before it ([`PlateMotion::jump_at`]).
    pub fn sensed_jump(&self, plate: &PlateMotion) -> Option<(f64, Vector3<f64>)> {
        let p_sensor = self.plate_from_sensor.translation.vector;
        let world_from_sensor = plate.world_from_plate * self.plate_from_sensor;
        plate
            .jump_at(&p_sensor)
            .map(|(at, a)| (at, world_from_sensor.rotation.inverse() * a))
    }

    /// Where the sensor is, world frame (m).
    pub fn position(&self, plate: &PlateMotion) -> Vector3<f64> {
        (plate.world_from_plate * Point3::from(self.plate_from_sensor.translation.vector)).coords
    }
}

/// The changing state of the sensor: RC filters, bias walks, the generator.
#[derive(Clone, Debug)]
pub struct ImuState {
    filter: [Vector3<f64>; 2],
    /// The previous step's filter input (for the gyro's first-order hold).
    input: [Vector3<f64>; 2],
    /// The white noise after the filter (linear, so filtered apart from the signal).
    noise: [Vector3<f64>; 2],
    walk: [Vector3<f64>; 2],
    rng: ChaCha8Rng,
    started: bool,
}

impl ImuState {
    /// A sensor just powered up, its noise seeded with `seed`; the bias walks start
    /// from their stationary distribution.
    pub fn new(spec: &ImuSpec, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut walk = [Vector3::zeros(); 2];
        for (w, triad) in walk.iter_mut().zip([&spec.accel, &spec.gyro]) {
            *w = Vector3::from_fn(|_, _| triad.bias_instability * normal(&mut rng));
        }
        Self {
            filter: [Vector3::zeros(); 2],
            input: [Vector3::zeros(); 2],
            noise: [Vector3::zeros(); 2],
            walk,
            rng,
            started: false,
        }
    }

    /// The sensor as it has sat on the plate at rest through the rig's settle, reading
    /// `specific_force` and `rate` (sensor axes, SI): its filters settled there and its
    /// filtered noise at its stationary spread for steps of `dt_s`. A record started so
    /// begins from where the sensor was before the move, whatever its step; started at
    /// its first step's reading instead, it would begin from wherever the move took
    /// the sensor in that step.
    pub fn settle(
        &mut self,
        spec: &ImuSpec,
        specific_force: &Vector3<f64>,
        rate: &Vector3<f64>,
        dt_s: f64,
    ) {
        for (k, (triad, input)) in [(&spec.accel, specific_force), (&spec.gyro, rate)]
            .into_iter()
            .enumerate()
        {
            let signal = triad.signal(input, &self.walk[k]);
            let e = (-dt_s / triad.time_constant_s()).exp();
            let sigma = triad.noise_density * (0.5 / dt_s).sqrt();
            let noise = Vector3::from_fn(|_, _| sigma * normal(&mut self.rng));
            self.filter[k] = signal;
            self.input[k] = signal;
            self.noise[k] = noise * ((1.0 - e) / (1.0 + e)).sqrt();
        }
        self.started = true;
    }
}

impl TriadSpec {
    /// What the triad's element puts out for `input` with its bias walk at `walk`:
    /// scale factor and cross-axis, then the bias (steps 2 and 3 of the module doc).
    fn signal(&self, input: &Vector3<f64>, walk: &Vector3<f64>) -> Vector3<f64> {
        (Matrix3::identity() + Matrix3::from_diagonal(&self.scale_factor_error) + self.cross_axis)
            * input
            + self.bias
            + walk
    }

    /// The time constant of the bandwidth's pole (s).
    fn time_constant_s(&self) -> f64 {
        1.0 / (2.0 * std::f64::consts::PI * self.bandwidth_hz)
    }
}

/// What the DAQ recorded at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Specific force, sensor axes, from the recorded voltages (m/s²).
    pub accel_m_s2: Vector3<f64>,
    /// Angular rate, sensor axes, from the recorded voltages (rad/s).
    pub gyro_rad_s: Vector3<f64>,
    /// The recorded voltages: accelerometer x, y, z, then gyroscope x, y, z (V).
    pub volts: [f64; 6],
}

/// Advances the sensor by `dt_s` with the sensed inputs (sensor axes, SI) at the step's
/// end, each linear over the step from the last step's end, and returns what the DAQ
/// records (steps 2–8 of the module doc).
pub fn sample(
    spec: &ImuSpec,
    state: &mut ImuState,
    specific_force: &Vector3<f64>,
    rate: &Vector3<f64>,
    dt_s: f64,
) -> ImuSample {
    sample_across(spec, state, specific_force, rate, None, dt_s)
}

/// [`sample`] over a step in which the specific force jumped by `jump.1` (sensor axes)
/// at the fraction `jump.0` of the step ([`ImuSpec::sensed_jump`]): the input is the
/// line from the last step's end to this one's less the jump, plus the jump from its
/// instant on, which the pole integrates exactly: y⁺ = E y + (1 − c)(x⁺ − J) + (c − E) x
/// + (1 − e^{−(1 − θ) dt/τ}) J.
pub fn sample_across(
    spec: &ImuSpec,
    state: &mut ImuState,
    specific_force: &Vector3<f64>,
    rate: &Vector3<f64>,
    jump: Option<(f64, Vector3<f64>)>,
    dt_s: f64,
) -> ImuSample {
    let mut volts = [0.0; 6];
    let mut recorded = [Vector3::zeros(); 2];
    // A sensor without noise or bias walk draws nothing (a fit reads it hundreds of
    // times): its walk only decays and its noise is none, as the draws times zero.
    let quiet = [&spec.accel, &spec.gyro]
        .iter()
        .all(|t| t.noise_density == 0.0 && t.bias_instability == 0.0);
    for (k, (triad, input)) in [(&spec.accel, specific_force), (&spec.gyro, rate)]
        .into_iter()
        .enumerate()
    {
        let decay = (-dt_s / triad.bias_correlation_time_s).exp();
        let (walk, noise) = if quiet {
            (state.walk[k] * decay, Vector3::zeros())
        } else {
            let kick = triad.bias_instability * (1.0 - decay * decay).sqrt();
            let rng = &mut state.rng;
            let walk = state.walk[k].map(|b| decay * b + kick * normal(rng));
            let sigma = triad.noise_density * (0.5 / dt_s).sqrt();
            (
                walk,
                Vector3::from_fn(|_, _| sigma * normal(&mut state.rng)),
            )
        };
        state.walk[k] = walk;
        let signal = triad.signal(input, &walk);
        let tau = triad.time_constant_s();
        let e = (-dt_s / tau).exp();
        if !state.started {
            state.filter[k] = signal;
            // The filtered noise starts from its stationary spread.
            state.noise[k] = noise * ((1.0 - e) / (1.0 + e)).sqrt();
        } else {
            // White noise is held over the step: always a zero-order hold.
            state.noise[k] = e * state.noise[k] + (1.0 - e) * noise;
            let c = if tau > 0.0 {
                tau * (1.0 - e) / dt_s
            } else {
                0.0
            };
            state.filter[k] = e * state.filter[k] + (1.0 - c) * signal + (c - e) * state.input[k];
            if k == 0
                && let Some((step, rise)) = jumped(triad, jump, dt_s, 1.0)
            {
                state.filter[k] += (rise - (1.0 - c)) * step;
            }
        }
        state.input[k] = signal;
        let analog_out = state.filter[k] + state.noise[k];
        for axis in 0..3 {
            let v_daq = daq_volts(spec, triad, analog_out[axis]);
            volts[3 * k + axis] = v_daq;
            recorded[k][axis] = (v_daq - triad.zero_v) / triad.sensitivity_v;
        }
    }
    state.started = true;
    ImuSample {
        accel_m_s2: recorded[0],
        gyro_rad_s: recorded[1],
        volts,
    }
}

/// What the sensor reads (m/s², rad/s) at the fraction `u` (0 < u ≤ 1) into the step that
/// [`sample_across`] would take from `state` with the same input, the state not
/// advanced: the pole integrated exactly over the first u·dt of the step's input (the
/// line from the last step's end toward this one's, and the jump from its instant), so
/// that a sample between physics steps reads the filter's own curve, not a line
/// between its step ends (which, across the card's start, where the reading rises on
/// the pole's 3 ms from a jump of the feed-forward, is steeper than the reading by a
/// tenth at the step's end and gives a fit a tenth more slope to time it by). Without
/// the noise or the bias walk's step: for the noiseless sensor a fit reads.
pub fn reading_within(
    spec: &ImuSpec,
    state: &ImuState,
    specific_force: &Vector3<f64>,
    rate: &Vector3<f64>,
    jump: Option<(f64, Vector3<f64>)>,
    dt_s: f64,
    u: f64,
) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (k, (triad, input)) in [(&spec.accel, specific_force), (&spec.gyro, rate)]
        .into_iter()
        .enumerate()
    {
        let signal = triad.signal(input, &state.walk[k]);
        let (x, tau, s) = (state.input[k], triad.time_constant_s(), u * dt_s);
        let (step, rise) = match (k, jumped(triad, jump, dt_s, u)) {
            (0, Some(jumped)) => jumped,
            _ => (Vector3::zeros(), 0.0),
        };
        // ∫₀ˢ e^{−(s−t)/τ}/τ (x + m t) dt = x (1 − e) + m (s − τ (1 − e)), m the line's slope.
        let e = if tau > 0.0 { (-s / tau).exp() } else { 0.0 };
        let slope = (signal - step - x) / dt_s;
        let line = if tau > 0.0 { s - tau * (1.0 - e) } else { s };
        let filtered = if state.started {
            e * state.filter[k] + (1.0 - e) * x + slope * line + rise * step
        } else {
            signal
        };
        for axis in 0..3 {
            let v = daq_volts(spec, triad, filtered[axis]);
            out[3 * k + axis] = (v - triad.zero_v) / triad.sensitivity_v;
        }
    }
    out
}

/// The step of a specific-force `jump` at the fraction `jump.0` of a step of `dt_s`
/// through `triad` (the scale factor and cross-axis; the bias is continuous), and how
/// far the pole has risen toward it at the fraction `u` of the step (0 before the jump).
fn jumped(
    triad: &TriadSpec,
    jump: Option<(f64, Vector3<f64>)>,
    dt_s: f64,
    u: f64,
) -> Option<(Vector3<f64>, f64)> {
    let (at_fraction, force) = jump?;
    let step = triad.signal(&force, &Vector3::zeros()) - triad.bias;
    let (after, tau) = ((u - at_fraction) * dt_s, triad.time_constant_s());
    let rise = if after <= 0.0 {
        0.0
    } else if tau > 0.0 {
        1.0 - (-after / tau).exp()
    } else {
        1.0
    };
    Some((step, rise))
}

/// The DAQ's voltage of the triad's analog output `x` (its range and the supply
/// clipping it, the converter's codes where it quantises).
fn daq_volts(spec: &ImuSpec, triad: &TriadSpec, x: f64) -> f64 {
    let x = x.clamp(-triad.range, triad.range);
    let v = (triad.zero_v + triad.sensitivity_v * x).clamp(0.0, spec.supply_v);
    if spec.daq.quantise {
        let lsb = 2.0 * spec.daq.range_v / (1u64 << spec.daq.bits) as f64;
        let half = (1u64 << (spec.daq.bits - 1)) as f64;
        (v / lsb).round().clamp(-half, half - 1.0) * lsb
    } else {
        v
    }
}

/// One standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}
