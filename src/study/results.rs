//! What a study is asked ([`Options`]) and what it gives ([`Study`]: the DAQ's rows
//! beside the expectations, the per-axis comparison, the budgets, the physics' trace
//! and frames), the error budget's [`Source`]s and [`Budget`], and why it could not run
//! ([`StudyError`], [`check_mounting`]).

use nalgebra::Isometry3;
use serde::Serialize;

use crate::model::RigModel;
use crate::physics::StepReport;
use crate::sensor::imu::ImuSpec;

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

/// The share of the sensor's noise per sample ([`ImuSpec::noise_rms`]) past which
/// `--convergence` warns of the engine's own error on an axis: a tenth (issue #25).
pub const NUMERICAL_SHARE_OF_NOISE: f64 = 0.1;

impl Study {
    /// The axes (indices into [`AXES`]) whose numerical error is more than
    /// [`NUMERICAL_SHARE_OF_NOISE`] of `spec`'s noise per sample: where the engine's own
    /// error could pass for a parameter in a fit. Empty without the convergence run.
    pub fn numerical_above_noise(&self, spec: &ImuSpec) -> Vec<usize> {
        let noise = spec.noise_rms();
        self.numerical_rms.map_or(Vec::new(), |rms| {
            (0..6)
                .filter(|&c| rms[c] > NUMERICAL_SHARE_OF_NOISE * noise[c])
                .collect()
        })
    }
}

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
    /// Wall time of the full run's physics (s): the rig's build and settle, its steps
    /// and what is read at each.
    pub physics_wall_s: f64,
    /// Wall time of the full run's record steps alone (`SimRig::follow`), summed (s):
    /// over [`Study::record_steps`], the physics step's own cost.
    pub physics_steps_wall_s: f64,
    /// The full run's record steps (the settle's apart).
    pub record_steps: usize,
    /// Wall time of every motion the study ran (the full run and the budget's variants,
    /// run in parallel), summed (s).
    pub motions_summed_s: f64,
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
    /// The actuated joints' Coulomb and viscous friction (the URDF's `<dynamics>`).
    /// Removed: the joints frictionless. A rig whose URDF declares none has nothing to
    /// remove, and no run is made for it.
    JointFriction,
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
    pub const ALL: [Source; 9] = [
        Source::GravityProjection,
        Source::LeverArm,
        Source::ServoTracking,
        Source::JointFriction,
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
            Source::JointFriction => "joint_friction",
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
            Source::JointFriction => {
                "the joints' friction resists the servos, and sticks a joint where it stops or reverses"
            }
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
        self.ranked(axis).first().map_or(Source::Noise, |r| r.0)
    }

    /// The sources on `axis` with their contributions, largest first.
    pub fn ranked(&self, axis: usize) -> Vec<(Source, f64)> {
        let mut ranked: Vec<(Source, f64)> = Source::ALL
            .into_iter()
            .zip(&self.contributions)
            .map(|(s, c)| (s, c[axis]))
            .collect();
        ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
        ranked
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
        let ranked = self.ranked(axis);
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
