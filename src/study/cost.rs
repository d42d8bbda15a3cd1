//! What a run will cost, estimated before it starts: physics steps, wall time and
//! memory, from the scenario's duration and step and the constants below, measured on
//! the reference machine (2 cores) by `cargo bench --bench physics` (the step) and
//! `/usr/bin/time` on `twin scenario` over the mixed test stretched to 18.9 s, 189 s and
//! 1890 s at 1 and 0.5 ms (1890 s: 178 s and 6.3 GB). A run that would not fit in memory is refused with the estimate;
//! a long one shows it, and its progress.

use super::budget::budget_variants;
use super::motion::MotionKind;
use super::results::{CONVERGENCE_REFINEMENT, Options};
use crate::model::RigModel;
use crate::scenario::Scenario;

/// Wall time of one physics step of one motion (s): the bench's 23 µs, with margin.
pub const WALL_PER_STEP_S: f64 = 27e-6;
/// Wall time per profile or DAQ sample and variant of the study (s): integration,
/// set-points, the sensor's record of each variant, the compared rows.
pub const WALL_PER_SAMPLE_S: f64 = 2.5e-6;
/// Memory per physics step of the study, every motion together (bytes): the plate
/// motions and traces kept for the sensor and the budget.
pub const MEMORY_PER_STEP_B: f64 = 1.2e3;
/// Memory per profile sample and DAQ sample (bytes): trajectory, set-points, rows.
pub const MEMORY_PER_SAMPLE_B: f64 = 1.1e3;
/// What every run holds regardless of its length (bytes).
pub const MEMORY_BASE_B: f64 = 20e6;
/// The longest run twin starts (s of estimated wall time): beyond it the scenario is
/// almost surely a mistake (a step or a duration off by orders of magnitude).
pub const MAX_WALL_S: f64 = 24.0 * 3600.0;
/// Above this estimated wall time a run says its estimate and shows progress (s).
pub const LONG_RUN_S: f64 = 5.0;

/// The estimate of one run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cost {
    /// Physics steps of every motion together: what [`crate::physics::steps_taken`]
    /// counts to, or fewer by the settle's (each settle counted in full, where it ends
    /// as soon as the rig is at rest, `SimRig::settle`).
    pub physics_steps: u64,
    /// Physics motions run (the full run, the budget's variants, the convergence run).
    pub motions: usize,
    /// Wall time on this machine's cores (s).
    pub wall_s: f64,
    /// Peak memory (bytes).
    pub memory_bytes: f64,
}

/// The cost of [`super::run::run`] of `model` on `scenario` with its profile
/// `duration_s` long.
pub fn estimate(model: &RigModel, scenario: &Scenario, duration_s: f64, options: Options) -> Cost {
    let dt = scenario.simulation.dt_s;
    // The motions of one rig start from one settle on the card's first point.
    let record = (duration_s / dt).round().max(1.0);
    let settle = (crate::physics::SETTLE_S / dt).round();
    let steps = record + settle;
    let friction = model.has_friction();
    let variants = if options.budget {
        budget_variants(friction)
    } else {
        vec![Vec::new()]
    };
    let mut kinds: Vec<MotionKind> = variants
        .iter()
        .map(|v| MotionKind::without(v, friction))
        .collect();
    kinds.sort_unstable();
    kinds.dedup();
    let physics = kinds.iter().filter(|k| !k.perfect_servo).count().max(1);
    // The rig itself and, where a variant takes its friction out, the frictionless.
    let rigs = 1 + usize::from(kinds.iter().any(|k| k.frictionless));
    let refined = if options.convergence {
        CONVERGENCE_REFINEMENT as f64
    } else {
        0.0
    };
    let physics_steps = record * physics as f64 + settle * rigs as f64 + steps * refined;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let parallel = |n: usize| cores.min(n).max(1) as f64;
    let daq_hz = scenario
        .sensor
        .as_ref()
        .map_or(0.0, |s| s.daq.sample_rate_hz);
    let samples = duration_s / scenario.profile.sample_interval_s + duration_s * daq_hz;
    Cost {
        physics_steps: physics_steps as u64,
        motions: physics + usize::from(options.convergence),
        wall_s: (record * physics as f64 / parallel(physics)
            + settle * rigs as f64 / parallel(rigs))
            * WALL_PER_STEP_S
            + steps * refined * WALL_PER_STEP_S
            + samples * variants.len() as f64 * WALL_PER_SAMPLE_S,
        memory_bytes: MEMORY_BASE_B
            + steps * (1.0 + refined / physics as f64) * MEMORY_PER_STEP_B
            + samples * MEMORY_PER_SAMPLE_B,
    }
}

/// Wall time of the washout and pipeline check per rig sample and bisection pass (s):
/// `twin rehearse` of the sample flight played 20 times slower (50 s of rig time):
/// 3.8 s, of which the cueing 2.1 s.
pub const WALL_PER_CUE_SAMPLE_S: f64 = 3e-6;

/// The cost of a rehearsal on `base` whose cue lasts `duration_s` of rig time: the
/// cueing's passes (one, and the bisection's when a limit binds), then one run.
pub fn rehearsal(model: &RigModel, base: &Scenario, duration_s: f64) -> Cost {
    let passes = 1 + crate::flight::cueing::BISECTION_STEPS;
    let samples = duration_s / base.profile.sample_interval_s;
    let options = Options {
        budget: false,
        frames_per_s: 0.0,
        convergence: false,
    };
    let run = estimate(model, base, duration_s, options);
    Cost {
        wall_s: run.wall_s + passes as f64 * samples * WALL_PER_CUE_SAMPLE_S,
        ..run
    }
}

/// The memory a run may take: half of this machine's.
pub fn memory_limit_bytes() -> f64 {
    #[cfg(unix)]
    {
        // SAFETY: sysconf reads two system constants.
        let (pages, size) = unsafe {
            (
                libc::sysconf(libc::_SC_PHYS_PAGES),
                libc::sysconf(libc::_SC_PAGESIZE),
            )
        };
        if pages > 0 && size > 0 {
            return 0.5 * pages as f64 * size as f64;
        }
    }
    8e9
}

impl Cost {
    /// Refuses a run that would not fit in memory or would run for more than
    /// [`MAX_WALL_S`]; `what` names the keys that set its size.
    pub fn check(&self, what: &str) -> Result<(), String> {
        let limit = memory_limit_bytes();
        if self.memory_bytes > limit {
            return Err(format!(
                "{what}: the run would need about {} of memory ({self}); expected at most {}, half of this machine's",
                bytes(self.memory_bytes),
                bytes(limit)
            ));
        }
        if self.wall_s > MAX_WALL_S {
            return Err(format!(
                "{what}: the run would take about {} ({self}); expected at most {}",
                duration(self.wall_s),
                duration(MAX_WALL_S)
            ));
        }
        Ok(())
    }

    /// Whether the run is long enough to show its estimate and progress.
    pub fn is_long(&self) -> bool {
        self.wall_s > LONG_RUN_S
    }
}

impl std::fmt::Display for Cost {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{:.3e} physics steps in {} motion(s), about {} and {}",
            self.physics_steps as f64,
            self.motions,
            duration(self.wall_s),
            bytes(self.memory_bytes)
        )
    }
}

/// `3.2 GB`, `640 MB`.
fn bytes(b: f64) -> String {
    if b >= 1e12 {
        format!("{:.1} TB", b / 1e12)
    } else if b >= 1e9 {
        format!("{:.1} GB", b / 1e9)
    } else {
        format!("{:.0} MB", b / 1e6)
    }
}

/// `45 s`, `12 min`, `3.4 h`, `2.1 days`.
fn duration(s: f64) -> String {
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 5400.0 {
        format!("{:.0} min", s / 60.0)
    } else if s < 2.0 * 86400.0 {
        format!("{:.1} h", s / 3600.0)
    } else {
        format!("{:.1} days", s / 86400.0)
    }
}

/// `x` to six significant digits, as a user would type it (`0.000001`, not
/// `0.0000010000000000000002`), for the keys named in a refusal.
pub fn short(x: f64) -> String {
    format!("{x:.5e}")
        .parse::<f64>()
        .map_or_else(|_| x.to_string(), |v| v.to_string())
}
