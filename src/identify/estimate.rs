//! The identification's answer: each parameter's estimate and σ, what the record does
//! not determine, the degenerate pairs, and the overlay (`fitted.toml`) it writes.

use nalgebra::Vector3;

use super::noise::*;
use super::parameters::*;
use super::problem::*;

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
    /// Whether it acts on this rig at all ([`Problem::acts`]): the friction scale does
    /// not where the URDF declares no Coulomb friction (then not identifiable, σ
    /// infinite, `null` in JSON).
    pub applies: bool,
    /// How far the fitted value moves when the fit is repeated with the physics at a
    /// quarter of its step (display units): the engine's own share of it.
    pub engine_shift: f64,
    /// How far it moves when the first and last [`TRANSIENT_S`] of the move are left
    /// out (display units): the share of the start's and the stop's transients.
    pub transient_shift: f64,
    /// The model's own error in it (display units): the engine's and the transients'
    /// shares together, √(engine² + transient²). A record that says more than the twin
    /// reproduces of a rig (the card's encoder log: its counts pin the servo gain to
    /// parts in a million) is as sure as this, not as its noise alone.
    pub sigma_model: f64,
    /// 1σ with the model's error: √(σ² + σ_model²) (display units).
    pub sigma_total: f64,
}

/// The record at rest is taken up to this long before the command's start (s).
pub const REST_GUARD_S: f64 = 0.020;
/// The fewest samples at rest the noise there is measured from.
pub const REST_SAMPLES: usize = 100;

/// The start and the end of the move that the transients' refit leaves out (s).
pub const TRANSIENT_S: f64 = 0.050;

impl Estimate {
    /// A sentence for each share of the model's error beyond 1σ, naming what the twin
    /// does not model well.
    pub fn model_error(&self) -> Vec<String> {
        let mut out = Vec::new();
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        if !self.identifiable || self.sigma <= 0.0 {
            return out;
        }
        let engine = self.engine_shift / self.sigma;
        if engine.abs() > 1.0 {
            out.push(format!(
                "{} depends on the physics step by {:.1}σ ({:+.3e}{unit} at a quarter step): the engine's own error is in it; shorten [simulation] dt_ms",
                self.key,
                engine.abs(),
                self.engine_shift,
            ));
        }
        let transient = self.transient_shift / self.sigma;
        if transient.abs() > 1.0 {
            out.push(format!(
                "{} depends on the move's first and last {:.0} ms by {:.1}σ ({:+.3e}{unit}): the twin does not model the start or the stop of this record well",
                self.key,
                TRANSIENT_S * 1e3,
                transient.abs(),
                self.transient_shift,
            ));
        }
        out
    }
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
    /// RMS of the residual per channel ([`Noise`]'s order) before and after the fit.
    pub rms_before: Vec<f64>,
    /// After.
    pub rms_after: Vec<f64>,
    /// χ² of the whitened residual per degree of freedom.
    pub chi2_per_dof: f64,
    /// The record's noise at rest before the move, where the fit does not reach: per
    /// channel, from the samples before the command's start less [`REST_GUARD_S`]
    /// (None with fewer than [`REST_SAMPLES`] of them).
    pub rest_noise: Option<Noise>,
    /// χ² per degree of freedom of the residual whitened by [`Identification::rest_noise`]:
    /// the model's error shows here as more than 1, where `chi2_per_dof`, whose noise
    /// is measured on the same residual, is 1 by construction.
    pub chi2_per_dof_at_rest: Option<f64>,
    /// The record's times of the samples fitted: the move as the fit times it (s).
    pub times_s: Vec<f64>,
    /// The residual after the fit, per channel at those times.
    pub residual: Channels,
    /// The twin's reading after the fit.
    pub fitted: Channels,
    /// The record's encoder logs fitted, in the channels' order after the sensor's.
    pub encoders: Vec<Encoder>,
    /// Levenberg–Marquardt evaluations (first fit, second fit).
    pub evaluations: (usize, usize),
    /// Physics runs and their summed wall time (s).
    pub physics: (usize, f64),
    /// Wall time of the whole identification (s).
    pub wall_s: f64,
}

impl Identification {
    /// `fitted.toml`: the fitted values as an overlay of `problem`'s scenario (the
    /// scenario's own keys: the card's interval, the servos' PD gains, the sensor's
    /// mounting, biases and scale factors, and the joints' friction scale on a rig
    /// whose URDF declares Coulomb friction), for `twin scenario --overlay` and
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
            .filter(|e| e.applies && !e.identifiable)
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
             scale_factor_error = {gscale}\n{friction}",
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
            friction = friction_overlay(problem, t),
        )
    }
}

/// `fitted.toml`'s `[simulation]`: the friction's scales of `theta`, those that act on
/// the rig (nothing on a rig without friction).
fn friction_overlay(problem: &Problem, theta: &[f64; COUNT]) -> String {
    let acts = problem.acts();
    let keys = [
        (JOINT_FRICTION, "joint_friction_scale", "friction"),
        (JOINT_DAMPING, "joint_damping_scale", "damping"),
    ];
    let lines: Vec<String> = keys
        .iter()
        .filter(|(i, _, _)| acts[*i])
        .map(|&(i, key, what)| {
            let value = (theta[i].max(0.0) * 1e4).round() / 1e4;
            format!("{key} = {value:<18} # the URDF's joint <dynamics {what}> times it\n")
        })
        .collect();
    if lines.is_empty() {
        return String::new();
    }
    format!("\n[simulation]\n{}", lines.concat())
}
