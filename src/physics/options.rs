//! The physics twin's options and `[simulation]`, the table that sets them.

use serde::Deserialize;

use crate::config::{self, Invalid};
use crate::pipeline::card::ServoGains;
use crate::units::GRAVITY_Z_M_S2;

/// Options of the simulated rig.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimOptions {
    /// Time step (s) (default 1e-3).
    pub dt_s: f64,
    /// Gravity along Z (m/s²) (default −9.81).
    pub gravity_m_s2: f64,
    /// rapier solver iterations, i.e. substeps, per step (default 1). Each costs about
    /// 20 µs (the multibodies' dynamics are rebuilt per substep). Against a converged
    /// MuJoCo reference of the mixed six-axis test (`tests/physics_reference.rs`), one
    /// substep puts the encoders and the plate within 0.03 % of their signal, the gyros
    /// within 0.05 % and the accelerometer within 0.1 %, with no delay beyond 0.015 ms;
    /// the error is second order in the step.
    pub solver_iterations: usize,
    /// Constraint (PGS) iterations inside each substep (default 4). Cheap; they close
    /// the loops: with 2 substeps the mixed run's largest gap is 1.03 µm with 1
    /// iteration, 0.096 µm with 2 and 0.023 µm with 4; with 1 substep of 4, 0.093 µm.
    pub constraint_iterations: usize,
    /// Project the open legs back onto the plate after every step (default false).
    /// It closes the loop to the URDF's rounding at any iteration count, but it was
    /// measured to cost dynamic fidelity: held by its static forces alone, the plate
    /// drifts 16 µm in 0.3 s with 2 substeps of 1 constraint iteration and the
    /// projection, 0.25 µm without.
    pub project_closures: bool,
    /// What the actuated joints' Coulomb friction (URDF `<dynamics friction>`) is
    /// multiplied by (default 1): `twin compare` fits it on a rig whose URDF declares
    /// Coulomb friction and writes it into `fitted.toml`.
    pub joint_friction_scale: f64,
    /// What the actuated joints' viscous damping (URDF `<dynamics damping>`) is
    /// multiplied by (default 1): `twin compare` fits it where the record has the
    /// card's encoder log (README, "Joint friction").
    pub joint_damping_scale: f64,
    /// Servo gains.
    pub gains: ServoGains,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            gravity_m_s2: GRAVITY_Z_M_S2,
            solver_iterations: 1,
            constraint_iterations: 4,
            project_closures: false,
            joint_friction_scale: 1.0,
            joint_damping_scale: 1.0,
            gains: ServoGains::default(),
        }
    }
}

/// `[simulation]`: the physics keys, and the run's `seed` and `output_dir`, which the
/// scenario reads ([`SimulationToml::seed`], [`SimulationToml::output_dir`]).
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct SimulationToml {
    seed: Option<u64>,
    output_dir: Option<String>,
    dt_ms: Option<f64>,
    solver_iterations: Option<usize>,
    constraint_iterations: Option<usize>,
    project_closures: Option<bool>,
    joint_friction_scale: Option<f64>,
    joint_damping_scale: Option<f64>,
}

impl SimulationToml {
    /// `seed`: the seed of the sensor noise, if given.
    pub fn seed(&self) -> Option<u64> {
        self.seed
    }

    /// `output_dir`: where the run writes, if given.
    pub fn output_dir(&self) -> Option<&str> {
        self.output_dir.as_deref()
    }

    /// The physics options, with `gains` for the servos: dt > 0 and at least one
    /// substep and one constraint iteration, the friction's scales ≥ 0;
    /// [`SimOptions::default`] where not given.
    pub fn options(&self, gains: ServoGains) -> Result<SimOptions, Invalid> {
        let defaults = SimOptions::default();
        let at_least_one = |key: &str, v: Option<usize>, default: usize| match v {
            None => Ok(default),
            Some(0) => Err(Invalid::new(key, "0", "at least 1")),
            Some(n) => Ok(n),
        };
        Ok(SimOptions {
            dt_s: match self.dt_ms {
                None => defaults.dt_s,
                Some(v) => config::positive("dt_ms", v)? * 1e-3,
            },
            solver_iterations: at_least_one(
                "solver_iterations",
                self.solver_iterations,
                defaults.solver_iterations,
            )?,
            constraint_iterations: at_least_one(
                "constraint_iterations",
                self.constraint_iterations,
                defaults.constraint_iterations,
            )?,
            project_closures: self.project_closures.unwrap_or(defaults.project_closures),
            joint_friction_scale: match self.joint_friction_scale {
                None => defaults.joint_friction_scale,
                Some(v) => config::non_negative("joint_friction_scale", v)?,
            },
            joint_damping_scale: match self.joint_damping_scale {
                None => defaults.joint_damping_scale,
                Some(v) => config::non_negative("joint_damping_scale", v)?,
            },
            gains,
            ..defaults
        })
    }
}
