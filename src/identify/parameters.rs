//! What the identification fits: each parameter's key, display unit and the tolerance
//! a sensor test needs of it, by index into the parameter vector, and the thresholds of
//! identifiability.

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
    /// 0.05 °/s), 1 % of the servo gain, 0.05 ms of the time offset, and 5 % of the
    /// Coulomb friction and of the viscous damping the rig's URDF declares.
    pub tolerance_si: f64,
    /// Whether it changes the plate's motion (the physics is re-run when it moves).
    pub moves_plate: bool,
    /// Whether a designed identification test must determine it within its tolerance
    /// (the sensor's and the card's parameters; the servo gain, the DAQ's start and
    /// the joints' friction are fitted for the others' sake).
    pub required: bool,
}

pub(super) const fn parameter(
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

pub(super) const DEG: f64 = 180.0 / std::f64::consts::PI;
pub(super) const MG: f64 = 1.0 / (1e-3 * STANDARD_GRAVITY);

/// How many parameters are fitted.
pub const COUNT: usize = 23;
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
/// Index of the joints' Coulomb friction scale: every actuated joint's URDF
/// `<dynamics friction>` times it (`simulation.joint_friction_scale`). It acts only on
/// a rig whose URDF declares Coulomb friction ([`Problem::acts`](super::Problem::acts)).
pub const JOINT_FRICTION: usize = 21;
/// Index of the joints' viscous damping scale: every actuated joint's URDF
/// `<dynamics damping>` times it (`simulation.joint_damping_scale`). It acts only on a
/// rig whose URDF declares damping.
pub const JOINT_DAMPING: usize = 22;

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
    parameter("joint_friction_scale", "", 1.0, 0.05, true, false),
    parameter("joint_damping_scale", "", 1.0, 0.05, true, false),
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
