//! The physics twin: the closed-chain rig as a rapier (`rapier3d-f64`) multibody, built
//! from the [`RigModel`] (no geometry typed twice).
//!
//! - The tree of the URDF becomes one multibody per leg, rooted at the fixed base (the
//!   open legs at fixed copies of it): the active revolute, passive revolute and
//!   prismatic joints as rapier multibody joints, and on the tree leg the spherical
//!   joint (three revolutes meeting in a point in the URDF) as one rapier spherical
//!   multibody joint to the plate, the massless links between them dropped.
//! - The other two spherical closures are rapier impulse joints (a multibody is a
//!   tree and refuses a loop).
//! - Masses and inertias come from the URDF inertials; there are no colliders.
//! - The six actuators apply explicit forces: the prismatic force along the leg on the
//!   rod and its reaction on the housing at the same point, the revolute torque about
//!   the active axis on the yoke (its reaction goes to the fixed base). So the applied
//!   force is known, limited by the URDF effort, and reported.
//! - An actuated joint's URDF `<dynamics>` friction acts in the joint: its viscous part
//!   as the multibody joint's damping, its Coulomb part as a rapier velocity motor
//!   toward rest with its force capped at the friction (sticking the joint while less
//!   pushes it), and the plate's reading adds what the twin knows of both.
//!
//! `rapier`'s math is glam's; conversions to nalgebra happen at this module's edge.
//!
//! One piece: [`SimRig`]'s step is one timing convention that every one of its methods
//! keeps (each servo impulse acts over its substep's own window [t − h/2, t + dt − h/2],
//! the damping is split with rapier's by a negative armature, the plate is read at the
//! step's end from the efforts there), so the step, the servo law and the readings stay
//! in one file where that convention is read once, as MuJoCo keeps its step in
//! `engine_forward.c`.

mod build;
mod options;
mod refine;

use nalgebra::{Isometry3, Matrix6, Vector3, Vector6};
use rapier3d_f64::glamx::DVec3;
use rapier3d_f64::prelude::*;

pub use options::{SimOptions, SimulationToml};

use crate::model::kinematics::{self, Pose as PlatePose};
use crate::model::{JointDynamics, RigModel};
use crate::pipeline::card::{Card, Corner};
use crate::pipeline::feedforward;
use crate::units::{pose_to_na, to_na};

/// The effort jump at a card's corner, as a fraction of the actuator's limit, past
/// which the corner is one (the mobility refreshed there, the steps about it halved,
/// [`refine`]): the Catmull–Rom's and the C² spline's inner points, whose rate is
/// continuous, jump by their differences' error alone.
const JUMP_REFRESH: f64 = 1e-6;

/// Physics steps this process has taken, every rig together: what a progress bar
/// counts (a step taken in halves about a corner of the card, [`refine`], once).
static STEPS_TAKEN: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// Physics steps this process has taken so far, every rig together.
pub fn steps_taken() -> u64 {
    STEPS_TAKEN.load(std::sync::atomic::Ordering::Relaxed)
}

/// Why the rig could not be simulated.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum PhysicsError {
    /// A bad option.
    #[error("{option} = {value}: expected {expected}")]
    BadOption {
        /// The option.
        option: &'static str,
        /// Its value.
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
    /// The start pose breaks a limit.
    #[error("cannot assemble the rig at its start pose: {0}")]
    Unreachable(#[from] kinematics::KinematicsError),
    /// A link the simulation keeps has no mass or inertia.
    #[error(
        "link `{link}` has mass {mass_kg} kg and smallest principal inertia {inertia_kg_m2} kg·m²; a simulated link needs both > 0"
    )]
    Massless {
        /// URDF link name.
        link: String,
        /// Its mass (kg).
        mass_kg: f64,
        /// Its smallest principal moment (kg·m²).
        inertia_kg_m2: f64,
    },
    /// rapier refused a joint.
    #[error("rapier refused the multibody joint `{joint}`")]
    JointRefused {
        /// URDF joint name.
        joint: String,
    },
    /// The state went non-finite.
    #[error("the simulation became non-finite at t = {time_s} s in {quantity}")]
    NonFinite {
        /// Time (s).
        time_s: f64,
        /// What went non-finite.
        quantity: String,
    },
}

/// One actuated joint in the simulation.
#[derive(Clone, Copy, Debug)]
struct Actuator {
    /// Index of the joint in [`RigModel::joints`].
    joint: usize,
    /// Rapier bodies: the driven child and (for the prismatic) the reacting parent.
    child: RigidBodyHandle,
    parent: RigidBodyHandle,
    multibody_joint: MultibodyJointHandle,
    prismatic: bool,
    effort: f64,
    velocity_limit: f64,
    /// The joint's friction (URDF `<dynamics>`).
    friction: JointDynamics,
}

/// The damping of the velocity motor that holds a joint's Coulomb friction (rapier's
/// acceleration-based motor, 1/s): its constraint's compliance 1/(h D) is nil beside
/// the joint's inverse inertia, so the joint sticks while less than the friction pushes
/// it, as MuJoCo's frictionloss does.
const COULOMB_MOTOR_DAMPING: f64 = 1e12;

impl Actuator {
    /// The joint's friction the twin knows the force of at velocity `v` (N, N·m): the
    /// viscous −b v, and the Coulomb −F sign(v) while the joint slides (sticking, the
    /// Coulomb force is what holds it, carried with the plate's other accelerations).
    fn friction_at(&self, v: f64) -> f64 {
        let JointDynamics { friction, damping } = self.friction;
        let sliding = if v.abs() > SLIDING_SPEED_OF_LIMIT * self.velocity_limit {
            -friction * v.signum()
        } else {
            0.0
        };
        sliding - damping * v
    }
}

/// A joint faster than this fraction of its velocity limit slides.
const SLIDING_SPEED_OF_LIMIT: f64 = 1e-6;

/// What one step reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Encoder positions of the actuated joints [Δd1 Δd2 Δd3 θ1 θ2 θ3] (m, rad, changes from home).
    pub position: [f64; 6],
    /// Encoder velocities (m/s, rad/s).
    pub velocity: [f64; 6],
    /// Force or torque each actuator applied this step (N, N·m), after limits.
    pub effort: [f64; 6],
    /// Which actuators were held at their effort limit this step.
    pub effort_saturated: [bool; 6],
    /// Which actuators were past their velocity limit this step.
    pub velocity_saturated: [bool; 6],
    /// Distance between the paired points of the two declared closures (m).
    pub closure_gap_m: [f64; 2],
    /// The plate's motion over this step.
    pub plate: PlateMotion,
    /// Where the step was taken in two (about a corner of the card, [`refine`]), the
    /// plate's motion at the end of its first half; `plate` is then the second's.
    pub within: Option<PlateMotion>,
}

/// The plate's motion at the end of a step, for reading acceleration at any point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlateMotion {
    /// Centre of mass, world frame (m).
    pub com_m: Vector3<f64>,
    /// Linear acceleration of the centre of mass at the step's end, world axes (m/s²)
    /// (`SimRig::plate_motion_since`).
    pub com_accel_m_s2: Vector3<f64>,
    /// Angular velocity at the end of the step, world axes (rad/s).
    pub angvel_rad_s: Vector3<f64>,
    /// Angular acceleration at the step's end, world axes (rad/s²).
    pub ang_accel_rad_s2: Vector3<f64>,
    /// `world_from_plate` at the end of the step.
    pub world_from_plate: Isometry3<f64>,
    /// Where the plate's acceleration jumped within the step: at a corner of the card,
    /// where the servos' velocity feed-forward steps.
    pub jump: Option<Jump>,
    /// The part of the physics step this motion ends, as fractions of the step: [0, 1]
    /// for a whole step; [0, ½] and [½, 1] where the step was taken in two
    /// ([`StepReport::within`]).
    pub part: [f64; 2],
}

/// A jump of the plate's acceleration within a step, from the card's corner there
/// ([`Card::corner_in`]): the actuators' effort jump times the plate's mobility.
/// Over the step, the accelerations are the line from the last step's end to this
/// one's, less the jump, plus the jump from its instant on: what a sensor reading the
/// step must integrate ([`crate::sensor::imu::sample_across`]), as a line joining the
/// two ends would spread the jump over the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jump {
    /// When, as the fraction of the step before it, in [0, 1).
    pub at_fraction: f64,
    /// The jump of the centre of mass's acceleration (m/s²), world axes.
    pub com_accel_m_s2: Vector3<f64>,
    /// The jump of the angular acceleration (rad/s²), world axes.
    pub ang_accel_rad_s2: Vector3<f64>,
}

impl PlateMotion {
    /// The plate held still in this pose: no velocity, no acceleration.
    pub fn at_rest(&self) -> Self {
        Self {
            com_accel_m_s2: Vector3::zeros(),
            angvel_rad_s: Vector3::zeros(),
            ang_accel_rad_s2: Vector3::zeros(),
            jump: None,
            ..*self
        }
    }

    /// The jump of the acceleration of the plate point `p_plate` (plate frame, m) within
    /// the step, world axes, and its instant as the fraction of the step before it: the
    /// angular velocity is continuous, so Δa_P = Δa_C + Δα × r.
    pub fn jump_at(&self, p_plate: &Vector3<f64>) -> Option<(f64, Vector3<f64>)> {
        self.jump.map(|jump| {
            let r = (self.world_from_plate * nalgebra::Point3::from(*p_plate)).coords - self.com_m;
            (
                jump.at_fraction,
                jump.com_accel_m_s2 + jump.ang_accel_rad_s2.cross(&r),
            )
        })
    }

    /// Acceleration of the plate point `p_plate` (plate frame, m), world axes:
    /// a_P = a_C + α × r + ω × (ω × r), r from the centre of mass to P.
    pub fn accel_at(&self, p_plate: &Vector3<f64>) -> Vector3<f64> {
        let r = (self.world_from_plate * nalgebra::Point3::from(*p_plate)).coords - self.com_m;
        self.com_accel_m_s2
            + self.ang_accel_rad_s2.cross(&r)
            + self.angvel_rad_s.cross(&self.angvel_rad_s.cross(&r))
    }
}

/// The servo law's inputs: a set-point, its rate and a feed-forward effort per
/// actuator (m or rad, per s, N or N·m).
#[derive(Clone, Copy, Debug)]
struct Law {
    setpoint: [f64; 6],
    rate: [f64; 6],
    feedforward: [f64; 6],
}

/// What drives the actuators for one step.
#[derive(Clone, Copy, Debug)]
enum Drive<'a> {
    /// The servos follow the law: `step` is its mean over the step's impulse (see
    /// [`SimRig::follow`]), `end` its value at the step's end, `corner` the card's
    /// corner within the step (its fraction of the step, the law's effort jump there).
    Servo {
        step: &'a Law,
        end: &'a Law,
        corner: Option<(f64, [f64; 6])>,
    },
    /// The actuators apply these efforts.
    Effort(&'a [f64; 6]),
}

/// The step's length and what changing it needs ([`refine`]).
#[derive(Clone, Debug)]
struct StepLength {
    /// The step being taken (s): the options' `dt_s`, or a part of it.
    now_s: f64,
    /// The steps starting from this and before `halved_until_s` are halved (s).
    halved_from_s: f64,
    halved_until_s: f64,
    /// The card's next point not yet looked at for a corner.
    next_point: usize,
    /// The multibodies' generalized accelerations (all their degrees of freedom in
    /// turn) over the last two steps' impulse windows, and the windows' middles (s),
    /// the older first.
    windows: [(f64, Vec<f64>); 2],
    /// The generalized velocities at the step's start.
    before: Vec<f64>,
}

/// The simulated rig: the rapier world and the handles into it.
pub struct SimRig {
    world: PhysicsWorld,
    /// One joint of each multibody (a leg each; the tree leg's carries the plate).
    multibodies: Vec<MultibodyJointHandle>,
    /// rapier body of each model link (None for the massless links inside the ball).
    bodies: Vec<Option<RigidBodyHandle>>,
    plate: RigidBodyHandle,
    actuators: Vec<Actuator>,
    closures: Vec<(RigidBodyHandle, DVec3, DVec3)>,
    options: SimOptions,
    /// The rig's model: its geometry for the closure projection, its inertias for the
    /// mobility's change with the pose.
    model: RigModel,
    /// Per leg that the tree leaves open: (leg index, its active, passive and prismatic
    /// multibody joints).
    open_legs: Vec<(usize, [MultibodyJointHandle; 3])>,
    /// Leg lengths at home (m).
    home_length_m: [f64; 3],
    /// The model's joint names, for messages.
    joint_names: Vec<String>,
    /// The plate's response to the actuators: column c is the centre of mass's
    /// acceleration and the angular acceleration (world axes) per unit effort of
    /// actuator c. [`SimRig::new`] measures it at the start pose; at each of the card's
    /// corners it follows the pose by the model's own ([`SimRig::refresh_mobility`]).
    mobility: Matrix6<f64>,
    /// The measured mobility less the model's at the start pose.
    mobility_offset: Matrix6<f64>,
    /// The last step's plate acceleration that the actuators' efforts do not explain
    /// (gravity's and the motion's own), for carrying it to the next step's end, the
    /// mean efforts it was taken with, and its window's middle (s).
    last_residual: Option<(Vector6<f64>, Vector6<f64>, f64)>,
    /// The actuated joints' mean accelerations over the last step's impulse, and its
    /// window's middle (s), for the rate of their acceleration.
    last_joint_accel: Option<([f64; 6], f64)>,
    /// The step being taken, halved about the card's corners ([`refine`]).
    length: StepLength,
    /// The steps the last settle took ([`SimRig::settle`]).
    settle_steps: usize,
    /// The effort the last step lent each actuator at a corner of the card, paid back
    /// this step ([`corner_shaping`]).
    shaping: [f64; 6],
    /// Simulated time (s).
    pub time_s: f64,
}

impl SimRig {
    /// Forward kinematics of every multibody (of the open legs only, if the tree leg's
    /// joints have not moved since rapier's step), and their rigid bodies moved to
    /// match, their world mass properties (what a force at a point acts about) with
    /// them: rapier's step leaves those of the last substep's start.
    fn forward_kinematics(&mut self, tree_moved: bool) {
        let bodies = &mut self.world.bodies;
        for (leg, handle) in self.multibodies.iter().enumerate() {
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(*handle) {
                if tree_moved || leg != self.model.tree_leg {
                    mb.forward_kinematics(bodies, false);
                }
                mb.update_rigid_bodies(bodies, true);
            }
        }
    }

    /// The plate's simulated pose.
    pub fn plate_pose(&self) -> PlatePose {
        let iso = pose_to_na(self.world.bodies[self.plate].position());
        let (roll, pitch, yaw) = iso.rotation.euler_angles();
        PlatePose {
            position_m: iso.translation.vector,
            roll_rad: roll,
            pitch_rad: pitch,
            yaw_rad: yaw,
        }
    }

    /// `world_from_link` of model link `i`, for links the simulation keeps.
    pub fn link_pose(&self, i: usize) -> Option<Isometry3<f64>> {
        self.bodies
            .get(i)
            .copied()
            .flatten()
            .map(|h| pose_to_na(self.world.bodies[h].position()))
    }

    /// The plate's centre-of-mass velocity and angular velocity now, world axes, from
    /// the multibody's own state: the plate link's body Jacobian (refreshed by the last
    /// substep's forward kinematics) times the generalised velocities. rapier copies a
    /// multibody's velocities onto its rigid bodies only after the non-final substeps,
    /// so the plate body's own `linvel` and `angvel` trail its pose by a substep.
    fn plate_velocity(&self) -> (Vector3<f64>, Vector3<f64>) {
        let joints = &self.world.multibody_joints;
        let link = joints
            .rigid_body_link(self.plate)
            .expect("the plate is a multibody link");
        let mb = joints
            .get_multibody(link.multibody)
            .expect("the plate's multibody");
        let mut v = Vector6::zeros();
        v.gemv(
            1.0,
            mb.body_jacobian(link.id),
            &mb.generalized_velocity(),
            0.0,
        );
        (
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// The plate's pose and centre of mass now, with `angvel_rad_s` (world axes), the
    /// accelerations zero ([`SimRig::step`] fills them in). The centre of mass is taken
    /// from the pose: rapier refreshes a multibody link's world mass properties only
    /// after the non-final substeps.
    fn plate_motion(&self, angvel_rad_s: Vector3<f64>) -> PlateMotion {
        let rb = &self.world.bodies[self.plate];
        let world_from_plate = pose_to_na(rb.position());
        PlateMotion {
            com_m: (world_from_plate * nalgebra::Point3::from(to_na(rb.local_center_of_mass())))
                .coords,
            com_accel_m_s2: Vector3::zeros(),
            angvel_rad_s,
            ang_accel_rad_s2: Vector3::zeros(),
            world_from_plate,
            jump: None,
            part: [0.0, 1.0],
        }
    }

    /// Gap of each declared closure (m).
    pub fn closure_gaps(&self) -> [f64; 2] {
        let plate = self.world.bodies[self.plate].position();
        let mut out = [0.0; 2];
        for (o, (rod, on_rod, on_plate)) in out.iter_mut().zip(&self.closures) {
            let a = self.world.bodies[*rod].position().transform_point(*on_rod);
            let b = plate.transform_point(*on_plate);
            *o = (a - b).length();
        }
        out
    }

    /// The actuated joints' positions now, changes from home (m, rad), in the step
    /// report's order: what the card's encoders read.
    pub fn joint_positions(&self) -> [f64; 6] {
        std::array::from_fn(|c| self.encoder(&self.actuators[c]).0)
    }

    fn encoder(&self, a: &Actuator) -> (f64, f64) {
        let (mb, link) = self
            .world
            .multibody_joints
            .get(a.multibody_joint)
            .expect("actuator joint");
        let l = mb.link(link).expect("actuator link");
        let coords = l.joint.coords();
        let position = if a.prismatic { coords[0] } else { coords[3] };
        let velocity = mb.joint_velocity(l)[0];
        (position, velocity)
    }

    /// One step: the servos drive toward `setpoint`, held over the step (with
    /// `setpoint_velocity` as feed-forward), then rapier steps.
    ///
    /// Each servo is a PD law f = Kp (q_sp − q) + Kd (q̇_sp − q̇) with the joint's
    /// state at each substep's start, on rapier's multibody joint spring (stiffness Kp)
    /// and joint damping (Kd), the damping Crank–Nicolson (`SimRig::set_servo`), plus
    /// the explicit feed-forward force Kd q̇_sp. When the law would exceed the URDF
    /// effort, the servo instead applies the effort limit explicitly; past the velocity
    /// limit it stops pushing further. Both are counted. The effort reported is the
    /// law's at the step's end.
    pub fn step(
        &mut self,
        setpoint: &[f64; 6],
        setpoint_velocity: &[f64; 6],
    ) -> Result<StepReport, PhysicsError> {
        let law = Law {
            setpoint: *setpoint,
            rate: *setpoint_velocity,
            feedforward: [0.0; 6],
        };
        self.counted(Drive::Servo {
            step: &law,
            end: &law,
            corner: None,
        })
    }

    /// One step following `card` from the rig's time t: [`SimRig::step`] toward the
    /// card's set-point, with its rate as the feed-forward, and the feed-forward
    /// efforts: the acceleration's, Ka q̈_sp, and the card's loaded ones
    /// ([`Card::feedforward`]).
    ///
    /// Each is what the continuous law delivers over the step's impulse. rapier's
    /// substeps of h = dt / S are symplectic Euler: positions are those of the
    /// substeps' ends, and a velocity is the mean over the substep that ended, that of
    /// h/2 before its end. So a substep's impulse moves the velocity from h/2 before
    /// its start to h/2 after it, the step's from t − h/2 to t + dt − h/2, and the
    /// step's impulse is the law's over that window W.
    /// - The set-point is the card's mean over W ([`Card::over`]). A point value is
    ///   off at first order wherever the curve bends within W, as the Catmull–Rom's
    ///   end segments do (their q̈ swings from 2 to −1 times the profile's), and W
    ///   holds the test's start at t = 0 for a part only: a step that took the
    ///   velocity feed-forward from t = 0 for the whole step gave the plate 3 µm of
    ///   transient.
    /// - The rate is its mean over W, the chord.
    /// - The feed-forward efforts are the mean of Ka q̈_sp over W (from the rates at
    ///   its ends) and the loaded effort at W's middle.
    ///
    /// The law at the step's end (the set-point, its left-limit rate and acceleration)
    /// is what the plate's acceleration there is read with
    /// (`SimRig::plate_motion_since`).
    ///
    /// About the card's corners the step is taken in two halves ([`refine`]), each
    /// followed so, and the first's motion reported in [`StepReport::within`].
    pub fn follow(&mut self, card: &Card) -> Result<StepReport, PhysicsError> {
        STEPS_TAKEN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let (t, dt) = (self.time_s, self.options.dt_s);
        if !self.halves_step(card) {
            self.resize_step(dt);
            return self.follow_part(card);
        }
        self.resize_step(0.5 * dt);
        let mut first = self.follow_part(card)?;
        let mut report = self.follow_part(card)?;
        self.time_s = t + dt;
        first.plate.part = [0.0, 0.5];
        report.plate.part = [0.5, 1.0];
        for c in 0..6 {
            report.effort_saturated[c] |= first.effort_saturated[c];
            report.velocity_saturated[c] |= first.velocity_saturated[c];
        }
        report.within = Some(first.plate);
        Ok(report)
    }

    /// [`SimRig::follow`] over the step of the length being taken.
    fn follow_part(&mut self, card: &Card) -> Result<StepReport, PhysicsError> {
        let (t, dt) = (self.time_s, self.length.now_s);
        let h = dt / self.options.solver_iterations as f64;
        let (from, to) = (t - 0.5 * h, t + dt - 0.5 * h);
        let ka: [f64; 6] = std::array::from_fn(|c| self.feedforward_gain(c));
        let (mean, chord) = card.over(from, to);
        let (reached, rate) = card.reached(t + dt);
        // The set-point's mean acceleration over W and at the end, for Ka only.
        let (over_w, at_end) = if ka.iter().any(|&k| k != 0.0) {
            let [rate_from, rate_to] = [from, to].map(|t| card.reached(t).1);
            (
                std::array::from_fn(|c| (rate_to[c] - rate_from[c]) / dt),
                card.acceleration(t + dt),
            )
        } else {
            ([0.0; 6], [0.0; 6])
        };
        let loaded = [
            card.feedforward(0.5 * (from + to)),
            card.feedforward(t + dt),
        ];
        let step = Law {
            setpoint: mean,
            rate: chord,
            feedforward: std::array::from_fn(|c| ka[c] * over_w[c] + loaded[0][c]),
        };
        let end = Law {
            setpoint: reached,
            rate,
            feedforward: std::array::from_fn(|c| ka[c] * at_end[c] + loaded[1][c]),
        };
        // The card's corner within the step: the law's effort jumps there by Kd Δq̇_sp
        // and Ka Δq̈_sp (the set-point and the loaded efforts are continuous).
        let corner = card
            .corner_in(t, t + dt)
            .map(|corner| ((corner.time_s - t) / dt, self.effort_jump(&corner)));
        self.advance(
            Drive::Servo {
                step: &step,
                end: &end,
                corner,
            },
            true,
        )
    }

    /// The law's effort jump at the card's `corner`: Kd Δq̇_sp + Ka Δq̈_sp per actuator
    /// (the set-point and the loaded efforts are continuous).
    fn effort_jump(&self, corner: &Corner) -> [f64; 6] {
        std::array::from_fn(|c| {
            let (_, kd) = self.gains_of(&self.actuators[c]);
            kd * corner.rate[c] + self.feedforward_gain(c) * corner.acceleration[c]
        })
    }

    /// Whether some actuator's `effort` jump passes [`JUMP_REFRESH`] of its limit.
    fn jumps(&self, effort: &[f64; 6]) -> bool {
        (0..6).any(|c| effort[c].abs() > JUMP_REFRESH * self.actuators[c].effort)
    }

    /// The acceleration feed-forward gain of actuator `c`.
    fn feedforward_gain(&self, c: usize) -> f64 {
        self.options.gains.of_joint(self.actuators[c].prismatic).2
    }

    /// One step with the six actuators applying `effort` (N, N·m) directly, servos off;
    /// efforts past the URDF limit are clamped and counted.
    pub fn step_with_efforts(&mut self, effort: &[f64; 6]) -> Result<StepReport, PhysicsError> {
        self.counted(Drive::Effort(effort))
    }

    /// One step as `drive` says, counted in [`steps_taken`].
    fn counted(&mut self, drive: Drive) -> Result<StepReport, PhysicsError> {
        STEPS_TAKEN.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        self.advance(drive, true)
    }

    /// One step as `drive` says, the joints' friction acting if `with_friction`.
    fn advance(&mut self, drive: Drive, with_friction: bool) -> Result<StepReport, PhysicsError> {
        let (t, dt) = (self.time_s, self.length.now_s);
        let h = dt / self.options.solver_iterations as f64;
        // The middle of the step's impulse window (see [`SimRig::follow`]).
        let middle = t + 0.5 * (dt - h);
        let before = self.plate_velocity();
        let start: [(f64, f64); 6] = std::array::from_fn(|c| self.encoder(&self.actuators[c]));
        let mut report = StepReport {
            position: [0.0; 6],
            velocity: [0.0; 6],
            effort: [0.0; 6],
            effort_saturated: [false; 6],
            velocity_saturated: [false; 6],
            closure_gap_m: [0.0; 2],
            plate: self.plate_motion(before.1),
            within: None,
        };
        for (_, rb) in self.world.bodies.iter_mut() {
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
        let (explicit, shaped) = self.set_actuators(&drive, &start, &mut report, with_friction);
        self.window_opens();
        self.world.step();
        self.window_closes(middle);
        self.time_s += dt;
        if self.options.project_closures {
            self.project_closures();
        }
        for (c, a) in self.actuators.iter().enumerate() {
            (report.position[c], report.velocity[c]) = self.encoder(a);
        }
        // An actuator the law did not drive (held at a limit) does not jump.
        let jump = match drive {
            Drive::Servo {
                corner: Some((at_fraction, jump)),
                ..
            } => Some((
                at_fraction,
                Vector6::from_fn(|c, _| if explicit[c].is_some() { 0.0 } else { jump[c] }),
            )),
            _ => None,
        };
        if let Some((_, effort)) = jump
            && self.jumps(&effort.into())
        {
            self.refresh_mobility();
        }
        let (mut mean_force, mut end_force) =
            self.efforts(&drive, &start, &explicit, &report, middle);
        // What the shaping lent or took back moved the plate too.
        for (m, s) in mean_force.iter_mut().zip(shaped) {
            *m += s;
        }
        self.last_joint_accel = Some((
            std::array::from_fn(|c| (report.velocity[c] - start[c].1) / dt),
            middle,
        ));
        report.effort = end_force;
        report.closure_gap_m = self.closure_gaps();
        // What moves the plate is the actuators' efforts and the joints' friction.
        for (c, a) in self.actuators.iter().enumerate() {
            if with_friction && a.friction.any() {
                mean_force[c] += a.friction_at(0.5 * (start[c].1 + report.velocity[c]));
                end_force[c] += a.friction_at(report.velocity[c]);
            }
        }
        report.plate = self.plate_motion_since(before, &mean_force, &end_force, middle);
        if let Some((at_fraction, jump)) = jump {
            let accel = self.mobility * jump;
            report.plate.jump = Some(Jump {
                at_fraction,
                com_accel_m_s2: Vector3::new(accel[0], accel[1], accel[2]),
                ang_accel_rad_s2: Vector3::new(accel[3], accel[4], accel[5]),
            });
        }
        self.check_finite(&report)?;
        Ok(report)
    }

    /// Sets each actuator for the step as `drive` says, from the joints' state at its
    /// `start`: the servo's spring and damping and its explicit force, or the explicit
    /// effort where the law is off (counted in `report`), the joint's friction if
    /// `with_friction`. Per actuator the explicit effort where the law is off, and the
    /// effort the corner's shaping added ([`corner_shaping`]).
    fn set_actuators(
        &mut self,
        drive: &Drive,
        start: &[(f64, f64); 6],
        report: &mut StepReport,
        with_friction: bool,
    ) -> ([Option<f64>; 6], [f64; 6]) {
        let dt = self.length.now_s;
        let h = dt / self.options.solver_iterations as f64;
        // Per actuator: Some(explicit effort) when the law is off this step.
        let mut explicit = [None; 6];
        // A corner's shaping (one substep a step: the impulse window is the step's).
        let corner = match *drive {
            Drive::Servo { corner, .. } if self.options.solver_iterations == 1 => corner,
            _ => None,
        };
        let repaid = std::mem::take(&mut self.shaping);
        let mut shaped = [0.0; 6];
        for (c, &(q, v)) in start.iter().enumerate() {
            let a = self.actuators[c];
            let (kp, kd) = self.gains_of(&a);
            let law = match *drive {
                Drive::Servo { step, .. } => *step,
                Drive::Effort(effort) => {
                    report.effort_saturated[c] = effort[c].abs() > a.effort;
                    explicit[c] = Some(effort[c].clamp(-a.effort, a.effort));
                    Law {
                        setpoint: [0.0; 6],
                        rate: [0.0; 6],
                        feedforward: [0.0; 6],
                    }
                }
            };
            let predicted =
                kp * (law.setpoint[c] - q - dt * v) + kd * (law.rate[c] - v) + law.feedforward[c];
            if explicit[c].is_some() {
            } else if v.abs() > a.velocity_limit && predicted * v > 0.0 {
                report.velocity_saturated[c] = true;
                explicit[c] = Some(0.0);
            } else if predicted.abs() > a.effort {
                report.effort_saturated[c] = true;
                explicit[c] = Some(predicted.signum() * a.effort);
            }
            let (k, d) = if explicit[c].is_some() {
                (0.0, 0.0)
            } else {
                (kp, kd)
            };
            let friction = if with_friction {
                a.friction
            } else {
                JointDynamics::default()
            };
            self.set_servo(&a, k, d, friction.damping, law.setpoint[c] + h * v);
            if a.friction.friction != 0.0 {
                self.set_coulomb(&a, friction.friction);
            }
            if explicit[c].is_none() {
                let lent = corner.map_or(0.0, |(f, jump)| corner_shaping(f, jump[c]));
                self.shaping[c] = lent;
                shaped[c] = lent - repaid[c];
            }
            let force = explicit[c].unwrap_or(kd * law.rate[c] + law.feedforward[c] + shaped[c]);
            self.apply_joint_force(&a, force);
        }
        (explicit, shaped)
    }

    /// rapier makes a joint's spring and damping backward Euler: over a substep of h it
    /// pulls with −Kp (q + h v⁺ − r) − Kd v⁺, v⁺ the substep's new velocity, which is
    /// that of h/2 after the substep's start (see [`SimRig::follow`]). The law's
    /// impulse over the substep's window is −Kp (q − r) − Kd (v + v⁺)/2, with the state
    /// at that start. So of the diagonal that rapier adds for the implicit parts,
    /// h Kd + h² Kp, half the first and none of the second is kept, by a negative
    /// armature: the damping is then Crank–Nicolson and the spring explicit (ωh ≈ 0.3
    /// on the lightest link alone). `rest` carries the explicit h v of the spring's
    /// h v⁺.
    ///
    /// The joint's `viscous` friction is added to the damping, Crank–Nicolson with it,
    /// as the plate's reading takes it (the friction at the step's mean velocity): kept
    /// backward Euler, its error was first order in the step, and a fit of the damping
    /// from the card's encoders moved by 11σ at a quarter step.
    fn set_servo(&mut self, a: &Actuator, kp: f64, kd: f64, viscous: f64, rest: f64) {
        let h = self.length.now_s / self.options.solver_iterations as f64;
        let axis = if a.prismatic { 0 } else { 3 };
        let (mb, link) = self
            .world
            .multibody_joints
            .get_mut(a.multibody_joint)
            .expect("actuator joint");
        let dof = mb.link(link).expect("link").assembly_id();
        mb.damping_mut()[dof] = kd + viscous;
        mb.armature_mut()[dof] = -(0.5 * h * (kd + viscous) + h * h * kp);
        if let Some(l) = mb.link_mut(link) {
            l.joint.set_spring(axis, kp, rest);
        }
    }

    /// The joint's Coulomb friction as rapier's velocity motor toward rest, its force
    /// at most `friction` (N, N·m): a constraint of rapier's solver with the closures',
    /// sticking the joint while less pushes it and resisting by `friction` while it
    /// slides.
    fn set_coulomb(&mut self, a: &Actuator, friction: f64) {
        let axis = if a.prismatic {
            JointAxis::LinX
        } else {
            JointAxis::AngX
        };
        let (mb, link) = self
            .world
            .multibody_joints
            .get_mut(a.multibody_joint)
            .expect("actuator joint");
        if let Some(l) = mb.link_mut(link) {
            l.joint
                .data
                .set_motor_velocity(axis, 0.0, COULOMB_MOTOR_DAMPING)
                .set_motor_max_force(axis, friction);
        }
    }

    /// Each actuator's effort over the step's impulse and at its end (N, N·m), from its
    /// encoder at the step's `start` and in `report` at its end: the
    /// explicit effort where the law was off, else the law with the joint's state at
    /// the impulse's instant (the substeps' mean start, h/2 before the step's middle;
    /// its rate the mean of the velocities before and after) and at the step's end
    /// (the rate carried on by h/2 with the joint's acceleration, taken at its mean
    /// time over that half substep from the last two steps').
    fn efforts(
        &self,
        drive: &Drive,
        start: &[(f64, f64); 6],
        explicit: &[Option<f64>; 6],
        report: &StepReport,
        middle: f64,
    ) -> ([f64; 6], [f64; 6]) {
        let dt = self.length.now_s;
        let h = dt / self.options.solver_iterations as f64;
        let (mut mean, mut end) = ([0.0; 6], [0.0; 6]);
        for (c, a) in self.actuators.iter().enumerate() {
            let ((q0, v0), (q1, v1)) = (start[c], (report.position[c], report.velocity[c]));
            // The joint's mean acceleration over the step's impulse, at its instant,
            // and its rate from the last step's.
            let acceleration = (v1 - v0) / dt;
            let jerk = self
                .last_joint_accel
                .map_or(0.0, |(last, at)| (acceleration - last[c]) / (middle - at));
            let v_end = v1 + 0.5 * h * (acceleration + jerk * (0.5 * dt + 0.25 * h));
            let (kp, kd) = self.gains_of(a);
            let law = |law: &Law, q: f64, v: f64| {
                kp * (law.setpoint[c] - q) + kd * (law.rate[c] - v) + law.feedforward[c]
            };
            (mean[c], end[c]) = match drive {
                Drive::Effort(_) => (explicit[c].unwrap_or(0.0), explicit[c].unwrap_or(0.0)),
                Drive::Servo { step, end, .. } => {
                    let at_end = if report.velocity_saturated[c] {
                        0.0
                    } else {
                        law(end, q1, v_end).clamp(-a.effort, a.effort)
                    };
                    let q = 0.5 * (q0 + q1) - 0.5 * h * (q1 - q0) / dt;
                    (explicit[c].unwrap_or(law(step, q, 0.5 * (v0 + v1))), at_end)
                }
            };
        }
        (mean, end)
    }

    /// A non-finite encoder, effort or plate pose is refused, naming it.
    fn check_finite(&self, report: &StepReport) -> Result<(), PhysicsError> {
        for (c, a) in self.actuators.iter().enumerate() {
            for (what, value) in [
                ("encoder position", report.position[c]),
                ("encoder velocity", report.velocity[c]),
                ("effort", report.effort[c]),
            ] {
                if !value.is_finite() {
                    return Err(PhysicsError::NonFinite {
                        time_s: self.time_s,
                        quantity: format!("{what} of `{}`", self.joint_names[a.joint]),
                    });
                }
            }
        }
        let pose = self.plate_pose().to_vector();
        if let Some(k) = (0..6).find(|&k| !pose[k].is_finite()) {
            return Err(PhysicsError::NonFinite {
                time_s: self.time_s,
                quantity: format!("plate pose component {k}"),
            });
        }
        Ok(())
    }

    /// The plate's motion at the end of the step that started with velocities
    /// `before`, the actuators' efforts `mean` over its impulse and `end` at its end.
    ///
    /// rapier's velocities over the step give the plate's mean acceleration over the
    /// impulse, that of the instant h/2 before the step's middle. The part of it the
    /// efforts explain, [`SimRig::mobility`] times them, changes at the end's instant
    /// as the efforts do, corners and jumps included (the card's end, a saturation);
    /// the rest (gravity's and the motion's own) is smooth and carried on from the last
    /// two steps by dt/2 + h/2. The angular velocity is carried on by h/2 with it.
    fn plate_motion_since(
        &mut self,
        before: (Vector3<f64>, Vector3<f64>),
        mean: &[f64; 6],
        end: &[f64; 6],
        middle: f64,
    ) -> PlateMotion {
        let dt = self.length.now_s;
        let h = dt / self.options.solver_iterations as f64;
        let after = self.plate_velocity();
        let change = |k: usize| {
            if k < 3 {
                (after.0[k] - before.0[k]) / dt
            } else {
                (after.1[k - 3] - before.1[k - 3]) / dt
            }
        };
        let mean = Vector6::from(*mean);
        let residual = Vector6::from_fn(|k, _| change(k)) - self.mobility * mean;
        let rate = self.last_residual.map_or(Vector6::zeros(), |(r, _, at)| {
            (residual - r) / (middle - at)
        });
        self.last_residual = Some((residual, mean, middle));
        let accel = self.mobility * Vector6::from(*end) + residual + (0.5 * dt + 0.5 * h) * rate;
        let angular = Vector3::new(accel[3], accel[4], accel[5]);
        PlateMotion {
            com_accel_m_s2: Vector3::new(accel[0], accel[1], accel[2]),
            ang_accel_rad_s2: angular,
            ..self.plate_motion(after.1 + 0.5 * h * angular)
        }
    }

    /// The mobility at the plate's pose now: the model's there
    /// ([`feedforward::plate_mobility`]) plus what the measured one differed from the
    /// model's at the start, so that a jump of the efforts moves the plate as the rig at
    /// this pose does (on the linear card the start's mobility left 24 mm/s² RMS on az
    /// at the corners in mid-test). The last step's residual is re-taken with it, so
    /// that the residual's trend does not see the change.
    fn refresh_mobility(&mut self) {
        let Some(model) = feedforward::plate_mobility(&self.model, &self.plate_pose()) else {
            return;
        };
        let mobility = model + self.mobility_offset;
        if let Some((residual, mean, _)) = &mut self.last_residual {
            *residual += (self.mobility - mobility) * *mean;
        }
        self.mobility = mobility;
    }

    /// The plate's response to a unit effort of each actuator from rest, with no
    /// gravity (see [`SimRig::mobility`]): one step per actuator on this rig, which it
    /// leaves moving. The closures' solver starts cold here, so it is given
    /// [`PROBE_ITERATIONS`].
    fn probe_mobility(&mut self) -> Result<Matrix6<f64>, PhysicsError> {
        let dt = self.length.now_s;
        let mut mobility = Matrix6::zeros();
        for c in 0..6 {
            let before = self.plate_velocity();
            let mut effort = [0.0; 6];
            effort[c] = 1.0;
            self.advance(Drive::Effort(&effort), false)?;
            let after = self.plate_velocity();
            let change = (after.0 - before.0, after.1 - before.1);
            for k in 0..3 {
                mobility[(k, c)] = change.0[k] / dt;
                mobility[(k + 3, c)] = change.1[k] / dt;
            }
        }
        Ok(mobility)
    }

    /// Post-step projection onto the closure constraints (see
    /// [`SimOptions::project_closures`]): the plate's pose is kept
    /// (the tree leg carries it), and the joints of each leg the tree leaves open are
    /// set to the inverse kinematics of that pose (eqs. 2.6, 2.7 with the passive
    /// angle), which puts the positions exactly on the constraint manifold.
    ///
    /// Velocities are left to rapier's impulse solve: also projecting them onto the
    /// tangent space (q̇ = J Ẋ) was measured to double the error of the settled
    /// actuator forces against virtual work, by discarding the solver's
    /// constraint-force history each step.
    fn project_closures(&mut self) {
        let pose = self.plate_pose();
        let q = kinematics::inverse(&self.model.geometry, &pose);
        for k in 0..self.open_legs.len() {
            let (i, handles) = self.open_legs[k];
            // (position, coordinate index: 3 = about x, 0 = along x).
            let targets = [
                (q.theta_rad[i], 3),
                (q.passive_rad[i], 3),
                (q.leg_length_m[i] - self.home_length_m[i], 0),
            ];
            for (handle, (position, axis)) in handles.iter().zip(targets) {
                if let Some((mb, link)) = self.world.multibody_joints.get_mut(*handle) {
                    let current = mb.link(link).expect("link").joint.coords()[axis];
                    if let Some(l) = mb.link_mut(link) {
                        l.joint.apply_displacement(&[position - current]);
                    }
                }
            }
        }
        // The tree leg carries the plate, where rapier's step left it.
        self.forward_kinematics(false);
    }

    /// Holds `card`'s first point, with the effort that holds it ([`Card::holding`]),
    /// for `duration_s` or until the rig is at rest ([`SimRig::at_rest`]), whichever
    /// is first, then restarts the clock at zero: the rig at rest on its servos, as a
    /// test begins.
    pub fn settle(&mut self, card: &Card, duration_s: f64) -> Result<(), PhysicsError> {
        let steps = (duration_s / self.options.dt_s).round() as usize;
        self.resize_step(self.options.dt_s);
        let law = Law {
            setpoint: card.setpoint(0.0),
            rate: [0.0; 6],
            feedforward: card.holding(),
        };
        self.settle_steps = 0;
        while self.settle_steps < steps {
            self.counted(Drive::Servo {
                step: &law,
                end: &law,
                corner: None,
            })?;
            self.settle_steps += 1;
            if self.at_rest() {
                break;
            }
        }
        self.restart_clock();
        Ok(())
    }

    /// The steps the last [`SimRig::settle`] took.
    pub fn settle_steps(&self) -> usize {
        self.settle_steps
    }

    fn gains_of(&self, a: &Actuator) -> (f64, f64) {
        let (kp, kd, _) = self.options.gains.of_joint(a.prismatic);
        (kp, kd)
    }

    /// Applies a generalized force on an actuated joint as body forces: along the
    /// prismatic axis on the child and its reaction on the parent at the same point, or
    /// a torque about the revolute axis on the child and its reaction on the parent.
    fn apply_joint_force(&mut self, a: &Actuator, effort: f64) {
        let child_pose = *self.world.bodies[a.child].position();
        let (mb, link) = self
            .world
            .multibody_joints
            .get(a.multibody_joint)
            .expect("actuator joint");
        // The joint frame's x axis is the joint axis (see `x_to`).
        let world_frame = child_pose * mb.link(link).expect("link").joint.data.local_frame2;
        let axis = world_frame.rotation * DVec3::X;
        if a.prismatic {
            let point = world_frame.translation;
            self.world.bodies[a.child].add_force_at_point(axis * effort, point, true);
            self.world.bodies[a.parent].add_force_at_point(-axis * effort, point, true);
        } else {
            self.world.bodies[a.child].add_torque(axis * effort, true);
            self.world.bodies[a.parent].add_torque(-axis * effort, true);
        }
    }
}

/// The effort lent over a step with a corner of the card at `fraction` of it, where the
/// law's effort jumps by `jump`, and paid back over the next step. Symplectic Euler
/// moves the position over a step by the velocity at the step's middle, which is the
/// mean velocity over the step only where the velocity has no kink; a jump of the
/// effort at fraction f of the step kinks it, and the step's impulse being the law's,
/// the step's end position is off by ΔF dt² min(f, 1 − f)²/(2m). Lent ΔF min(f, 1 − f)²/2
/// over the step and taken back over the next, both steps end where the law takes the
/// joint, and the velocity after the next is unchanged, whatever the mass. On the linear
/// card (a corner every point) the worst 20 ms of ay against MuJoCo fell from 7.8 to
/// 4.7 mm/s²; its numerical share at the default step from 3.5 to 2.7 mm/s² (before
/// the steps about the corners were halved, [`refine`]).
fn corner_shaping(fraction: f64, jump: f64) -> f64 {
    jump * fraction.min(1.0 - fraction).powi(2) / 2.0
}

/// One simulated step of a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimSample {
    /// Time at the end of the step (s).
    pub time_s: f64,
    /// The card's set-point at `time_s` (changes from home).
    pub setpoint: [f64; 6],
    /// What the step reported.
    pub report: StepReport,
    /// The plate's simulated pose.
    pub plate: PlatePose,
}

/// A simulated run; `error` is set when the run stopped early, and `samples` keeps
/// everything computed until then.
#[derive(Clone, Debug)]
pub struct SimRun {
    /// Every step.
    pub samples: Vec<SimSample>,
    /// Why the run stopped early, if it did.
    pub error: Option<PhysicsError>,
}

impl SimRun {
    /// Largest closure gap over the run (m).
    pub fn max_closure_gap_m(&self) -> f64 {
        self.samples
            .iter()
            .flat_map(|s| s.report.closure_gap_m)
            .fold(0.0, f64::max)
    }

    /// Steps at which each actuator hit its effort or velocity limit.
    pub fn saturated_steps(&self) -> [usize; 6] {
        let mut out = [0; 6];
        for s in &self.samples {
            for (c, o) in out.iter_mut().enumerate() {
                *o += usize::from(s.report.effort_saturated[c] || s.report.velocity_saturated[c]);
            }
        }
        out
    }
}

/// How long at most the rig holds the card's first point before a run, so that the
/// servos have taken up the rig's weight (s): a test starts from rest, not from
/// unloaded servos catching a falling plate. The settle ends sooner where the rig is
/// at rest ([`SimRig::settle`]).
pub const SETTLE_S: f64 = 0.5;

/// Runs `rig` for `duration_s`, its servos following `card`, after settling it on the
/// card's first point for [`SETTLE_S`].
pub fn simulate(rig: &mut SimRig, card: &Card, duration_s: f64) -> SimRun {
    if let Err(error) = rig.settle(card, SETTLE_S) {
        return SimRun {
            samples: Vec::new(),
            error: Some(error),
        };
    }
    let dt = rig.options.dt_s;
    let steps = (duration_s / dt).round() as usize;
    let mut samples = Vec::with_capacity(steps);
    for _ in 0..steps {
        match rig.follow(card) {
            Ok(report) => samples.push(SimSample {
                time_s: rig.time_s,
                setpoint: card.setpoint(rig.time_s),
                report,
                plate: rig.plate_pose(),
            }),
            Err(error) => {
                return SimRun {
                    samples,
                    error: Some(error),
                };
            }
        }
    }
    SimRun {
        samples,
        error: None,
    }
}

/// How far `effort` is from the static forces that virtual work gives at `pose` under
/// `gravity_z_m_s2` ([`kinematics::static_actuator_forces`]): the largest difference,
/// forces relative to the largest leg force and torques relative to the largest of the
/// torques and that force's moment over the plate radius (at home the torques vanish
/// by symmetry and cannot be their own scale). `None` at a singular pose.
pub fn static_error(
    model: &RigModel,
    pose: &PlatePose,
    effort: &[f64; 6],
    gravity_z_m_s2: f64,
) -> Option<f64> {
    let expected = kinematics::static_actuator_forces(model, pose, gravity_z_m_s2)?;
    let force = expected.rows(0, 3).amax();
    let scale = [
        force,
        expected
            .rows(3, 3)
            .amax()
            .max(force * model.geometry.characteristic_length_m),
    ];
    Some(
        (0..6)
            .map(|c| (effort[c] - expected[c]).abs() / scale[c / 3])
            .fold(0.0, f64::max),
    )
}
