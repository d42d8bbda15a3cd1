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
//!      a first-order hold: y⁺ = E y + (1 − c) x⁺ + (c − E) x, with
//!      c = τ (1 − E)/dt, the same discretisation as the expectation `twin expected`
//!      writes (a zero-order hold would lead the signal by half a step, shortening
//!      the pole's 3.2 ms delay by 0.5 ms);
//!    - the white noise of step 4 is held over the step: a zero-order hold for both;
//!    - the filter starts where the sensor sat at rest before the move
//!      ([`ImuState::settle`]);
//! 6. range saturation, then the analog output V = V₀ + k x, clamped to the supply;
//! 7. the DAQ: 16-bit over ±10 V, rounded to the nearest code and clamped;
//! 8. converted back to physical units with the nominal sensitivity.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Deserialize;

use crate::config::{self, Invalid};
use crate::physics::PlateMotion;
use crate::units::{M_PER_MM, STANDARD_GRAVITY};

/// `[sensor]`: the preset, where the sensor sits on the plate, and preset values
/// replaced for this scenario (under the preset's own keys).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorToml {
    /// The sensor preset, relative to the scenario file.
    preset: String,
    #[serde(default, deserialize_with = "config::numbers")]
    position_mm: [f64; 3],
    #[serde(default, deserialize_with = "config::numbers")]
    rotation_deg: [f64; 3],
    supply_v: Option<toml::Value>,
    accelerometer: Option<toml::Table>,
    gyroscope: Option<toml::Table>,
    daq: Option<toml::Table>,
}

/// Why `[sensor]` was refused.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// A key's value (the key relative to `[sensor]`).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The preset, or an override of it.
    #[error(transparent)]
    Preset(#[from] ImuError),
}

impl SensorToml {
    /// The sensor `[sensor]` describes, its preset resolved in `dir` (the scenario's
    /// folder) and mounted at `position_mm`, turned by `rotation_deg` (roll, pitch, yaw).
    pub fn spec(&self, dir: &Path) -> Result<ImuSpec, SensorError> {
        let position = config::finite3("position_mm", self.position_mm, M_PER_MM)?;
        let rpy = config::finite3("rotation_deg", self.rotation_deg, 1f64.to_radians())?;
        let mount = Isometry3::from_parts(
            position.into(),
            nalgebra::UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
        );
        let mut overrides = toml::Table::new();
        if let Some(v) = &self.supply_v {
            overrides.insert("supply_v".into(), v.clone());
        }
        for (name, table) in [
            ("accelerometer", &self.accelerometer),
            ("gyroscope", &self.gyroscope),
            ("daq", &self.daq),
        ] {
            if let Some(t) = table {
                overrides.insert(name.into(), toml::Value::Table(t.clone()));
            }
        }
        Ok(ImuSpec::load_with_overrides(
            dir.join(&self.preset),
            &overrides,
            mount,
        )?)
    }
}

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct PresetToml {
    supply_v: f64,
    accelerometer: AccelToml,
    gyroscope: GyroToml,
    daq: DaqToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct AccelToml {
    range_g: f64,
    bandwidth_hz: f64,
    #[serde(deserialize_with = "config::numbers")]
    scale_factor_error: [f64; 3],
    #[serde(deserialize_with = "config::numbers")]
    bias_mg: [f64; 3],
    #[serde(deserialize_with = "config::square")]
    cross_axis: [[f64; 3]; 3],
    noise_density_ug_rthz: f64,
    bias_instability_mg: f64,
    bias_correlation_time_s: f64,
    zero_v: f64,
    sensitivity_v_per_g: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct GyroToml {
    range_deg_s: f64,
    bandwidth_hz: f64,
    #[serde(deserialize_with = "config::numbers")]
    scale_factor_error: [f64; 3],
    #[serde(deserialize_with = "config::numbers")]
    bias_deg_s: [f64; 3],
    #[serde(deserialize_with = "config::square")]
    cross_axis: [[f64; 3]; 3],
    noise_density_deg_s_rthz: f64,
    bias_instability_deg_s: f64,
    bias_correlation_time_s: f64,
    zero_v: f64,
    sensitivity_mv_per_deg_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct DaqToml {
    bits: u32,
    range_v: f64,
    sample_rate_hz: f64,
}

impl ImuSpec {
    /// Reads a preset (see `assets/sensors/ar10.toml`) and mounts the sensor at
    /// `plate_from_sensor`.
    pub fn load(
        path: impl AsRef<Path>,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        Self::load_with_overrides(path, &toml::Table::new(), plate_from_sensor)
    }

    /// Loads the preset at `path` with some of its values replaced: `overrides` has the
    /// preset's own tables and keys (`accelerometer.noise_density_ug_rthz = 150`, say).
    /// A key the preset does not have is refused, naming it and the keys it could be.
    pub fn load_with_overrides(
        path: impl AsRef<Path>,
        overrides: &toml::Table,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ImuError::Io {
            path: p.clone(),
            error,
        })?;
        if overrides.is_empty() {
            // Parsed from the text, so that errors carry toml's line and column.
            return Self::parse(&text, &p, plate_from_sensor);
        }
        let mut preset: toml::Table = toml::from_str(&text).map_err(|e| ImuError::Toml {
            path: p.clone(),
            message: config::toml_error(Some(&text), &e),
        })?;
        merge(&mut preset, overrides, "").map_err(|e| match e {
            ImuError::UnknownOverride { key, expected, .. } => ImuError::UnknownOverride {
                path: p.clone(),
                key,
                expected,
            },
            other => other,
        })?;
        let label = format!("{p} with the scenario's overrides");
        let raw: PresetToml = preset
            .try_into()
            .map_err(|e: toml::de::Error| ImuError::Toml {
                path: label.clone(),
                message: config::toml_error(None, &e),
            })?;
        Self::from_raw(raw, &label, plate_from_sensor)
    }

    /// Parses preset text; `path` names it in errors.
    pub fn parse(
        text: &str,
        path: &str,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let raw: PresetToml = toml::from_str(text).map_err(|e| ImuError::Toml {
            path: path.to_string(),
            message: config::toml_error(Some(text), &e),
        })?;
        Self::from_raw(raw, path, plate_from_sensor)
    }

    fn from_raw(
        raw: PresetToml,
        path: &str,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let c = Checker { path };
        let accel = accelerometer(&raw.accelerometer, raw.supply_v, &c)?;
        let gyro = gyroscope(&raw.gyroscope, raw.supply_v, &c)?;
        let d = &raw.daq;
        let bits = d.bits;
        if !(2..=24).contains(&bits) {
            return Err(ImuError::Invalid {
                path: path.to_string(),
                key: "daq.bits".into(),
                value: bits.to_string(),
                expected: "2 to 24",
            });
        }
        let daq = DaqSpec {
            bits,
            range_v: c.positive("daq.range_v", d.range_v)?,
            sample_rate_hz: c.positive("daq.sample_rate_hz", d.sample_rate_hz)?,
            quantise: true,
        };
        Ok(Self {
            accel,
            gyro,
            daq,
            supply_v: c.positive("supply_v", raw.supply_v)?,
            plate_from_sensor,
        })
    }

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

    /// Where the sensor is, world frame (m).
    pub fn position(&self, plate: &PlateMotion) -> Vector3<f64> {
        (plate.world_from_plate * Point3::from(self.plate_from_sensor.translation.vector)).coords
    }
}

/// The checks of a preset's values; errors name the preset's `path` and the key.
struct Checker<'a> {
    path: &'a str,
}

impl Checker<'_> {
    fn check(&self, key: &str, v: f64, ok: bool, expected: &'static str) -> Result<f64, ImuError> {
        if v.is_finite() && ok {
            Ok(v)
        } else {
            Err(ImuError::Invalid {
                path: self.path.to_string(),
                key: key.to_string(),
                value: v.to_string(),
                expected,
            })
        }
    }

    fn positive(&self, key: &str, v: f64) -> Result<f64, ImuError> {
        self.check(key, v, v > 0.0, "a finite number > 0")
    }

    fn non_negative(&self, key: &str, v: f64) -> Result<f64, ImuError> {
        self.check(key, v, v >= 0.0, "a finite number ≥ 0")
    }

    fn finite3(&self, key: &str, v: [f64; 3]) -> Result<Vector3<f64>, ImuError> {
        for x in v {
            self.check(key, x, true, "finite numbers")?;
        }
        Ok(Vector3::from(v))
    }

    fn matrix(&self, key: &str, m: [[f64; 3]; 3]) -> Result<Matrix3<f64>, ImuError> {
        let mut out = Matrix3::zeros();
        for (r, row) in m.iter().enumerate() {
            for (c, &x) in row.iter().enumerate() {
                self.check(
                    key,
                    x,
                    r != c || x == 0.0,
                    "finite numbers with a zero diagonal",
                )?;
                out[(r, c)] = x;
            }
        }
        Ok(out)
    }
}

/// The accelerometer's triad from the preset's `[accelerometer]`, in SI (g → m/s²).
fn accelerometer(a: &AccelToml, supply_v: f64, c: &Checker) -> Result<TriadSpec, ImuError> {
    let g = STANDARD_GRAVITY;
    Ok(TriadSpec {
        range: c.positive("accelerometer.range_g", a.range_g)? * g,
        bandwidth_hz: c.positive("accelerometer.bandwidth_hz", a.bandwidth_hz)?,
        scale_factor_error: c.finite3("accelerometer.scale_factor_error", a.scale_factor_error)?,
        bias: c.finite3("accelerometer.bias_mg", a.bias_mg)? * 1e-3 * g,
        cross_axis: c.matrix("accelerometer.cross_axis", a.cross_axis)?,
        noise_density: c.non_negative(
            "accelerometer.noise_density_ug_rthz",
            a.noise_density_ug_rthz,
        )? * 1e-6
            * g,
        bias_instability: c
            .non_negative("accelerometer.bias_instability_mg", a.bias_instability_mg)?
            * 1e-3
            * g,
        bias_correlation_time_s: c.positive(
            "accelerometer.bias_correlation_time_s",
            a.bias_correlation_time_s,
        )?,
        zero_v: c.check(
            "accelerometer.zero_v",
            a.zero_v,
            (0.0..=supply_v).contains(&a.zero_v),
            "a voltage within the supply",
        )?,
        sensitivity_v: c.positive("accelerometer.sensitivity_v_per_g", a.sensitivity_v_per_g)? / g,
    })
}

/// The gyroscope's triad from the preset's `[gyroscope]`, in SI (° → rad).
fn gyroscope(w: &GyroToml, supply_v: f64, c: &Checker) -> Result<TriadSpec, ImuError> {
    let deg = 1f64.to_radians();
    Ok(TriadSpec {
        range: c.positive("gyroscope.range_deg_s", w.range_deg_s)? * deg,
        bandwidth_hz: c.positive("gyroscope.bandwidth_hz", w.bandwidth_hz)?,
        scale_factor_error: c.finite3("gyroscope.scale_factor_error", w.scale_factor_error)?,
        bias: c.finite3("gyroscope.bias_deg_s", w.bias_deg_s)? * deg,
        cross_axis: c.matrix("gyroscope.cross_axis", w.cross_axis)?,
        noise_density: c.non_negative(
            "gyroscope.noise_density_deg_s_rthz",
            w.noise_density_deg_s_rthz,
        )? * deg,
        bias_instability: c
            .non_negative("gyroscope.bias_instability_deg_s", w.bias_instability_deg_s)?
            * deg,
        bias_correlation_time_s: c.positive(
            "gyroscope.bias_correlation_time_s",
            w.bias_correlation_time_s,
        )?,
        zero_v: c.check(
            "gyroscope.zero_v",
            w.zero_v,
            (0.0..=supply_v).contains(&w.zero_v),
            "a voltage within the supply",
        )?,
        sensitivity_v: c.positive(
            "gyroscope.sensitivity_mv_per_deg_s",
            w.sensitivity_mv_per_deg_s,
        )? * 1e-3
            / deg,
    })
}

/// Replaces `preset`'s values by those of `overrides`, table by table; every key must
/// already be in the preset (`prefix` is the dotted path so far, for the error).
fn merge(preset: &mut toml::Table, overrides: &toml::Table, prefix: &str) -> Result<(), ImuError> {
    for (key, value) in overrides {
        let dotted = format!("{prefix}{key}");
        let Some(slot) = preset.get_mut(key) else {
            let mut keys: Vec<&str> = preset.keys().map(String::as_str).collect();
            keys.sort_by_key(|k| strsim::damerau_levenshtein(k, key));
            return Err(ImuError::UnknownOverride {
                path: String::new(),
                key: dotted,
                expected: keys.join(", "),
            });
        };
        match (slot, value) {
            (toml::Value::Table(inner), toml::Value::Table(v)) => {
                merge(inner, v, &format!("{dotted}."))?
            }
            (slot, value) => *slot = value.clone(),
        }
    }
    Ok(())
}

/// One standard normal draw.
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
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

/// Advances the sensor by `dt_s` with the sensed inputs (sensor axes, SI) and returns
/// what the DAQ records (steps 2–8 of the module doc).
pub fn sample(
    spec: &ImuSpec,
    state: &mut ImuState,
    specific_force: &Vector3<f64>,
    rate: &Vector3<f64>,
    dt_s: f64,
) -> ImuSample {
    let lsb = 2.0 * spec.daq.range_v / (1u64 << spec.daq.bits) as f64;
    let mut volts = [0.0; 6];
    let mut recorded = [Vector3::zeros(); 2];
    for (k, (triad, input)) in [(&spec.accel, specific_force), (&spec.gyro, rate)]
        .into_iter()
        .enumerate()
    {
        let decay = (-dt_s / triad.bias_correlation_time_s).exp();
        let kick = triad.bias_instability * (1.0 - decay * decay).sqrt();
        let rng = &mut state.rng;
        let walk = state.walk[k].map(|b| decay * b + kick * normal(rng));
        state.walk[k] = walk;
        let sigma = triad.noise_density * (0.5 / dt_s).sqrt();
        let noise = Vector3::from_fn(|_, _| sigma * normal(&mut state.rng));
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
        }
        state.input[k] = signal;
        let analog_out = state.filter[k] + state.noise[k];
        for axis in 0..3 {
            let x = analog_out[axis].clamp(-triad.range, triad.range);
            let v = (triad.zero_v + triad.sensitivity_v * x).clamp(0.0, spec.supply_v);
            let half = (1u64 << (spec.daq.bits - 1)) as f64;
            let v_daq = if spec.daq.quantise {
                (v / lsb).round().clamp(-half, half - 1.0) * lsb
            } else {
                v
            };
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
