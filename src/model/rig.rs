//! The immutable rig model: kinematic tree, inertias, limits, loop closures and the
//! leg geometry that kinematics uses. Built once from a URDF ([`RigModel::load`]);
//! nothing in it changes while the rig moves.
//!
//! # The loop-closure convention
//! URDF describes trees. The 3-RRPS rig has three closed loops, so `twin` reads its
//! URDF as follows:
//! - the **tree** holds the base, the three legs (active revolute → passive revolute
//!   → prismatic → rod) and, under exactly one leg's rod, the top plate, reached
//!   through that leg's spherical joint written as three standard `revolute` joints
//!   whose axes meet in one point, with massless links between them;
//! - each of the other two spherical joints is a `<twin:ball_constraint>` element
//!   (namespace [`crate::model::TWIN_URDF_NS`]), modelled on Drake's `<drake:ball_constraint>`:
//!   a point on the leg's rod and a point on the plate that must coincide.
//!
//! A tool that ignores the extension (ROS, rerun's URDF importer) sees an open
//! serial chain base → leg → plate with two more legs hanging free from the base,
//! all at their home pose.

use nalgebra::{Isometry3, Matrix3, Unit, Vector3};

use super::pose::Pose;

/// Kind of a joint in the kinematic tree.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// One rotational DOF about `axis`.
    Revolute,
    /// One translational DOF along `axis`.
    Prismatic,
    /// Rigid attachment.
    Fixed,
}

/// Limits of one joint, from its URDF `<limit>` element. Revolute limits in rad,
/// prismatic limits in m of travel from home; effort in N·m or N; velocity in rad/s
/// or m/s.
#[derive(Clone, Debug, PartialEq)]
pub struct JointLimit {
    /// URDF joint name.
    pub joint: String,
    /// Lower position limit (rad or m from home).
    pub lower: f64,
    /// Upper position limit (rad or m from home).
    pub upper: f64,
    /// Largest force or torque the actuator gives (N or N·m).
    pub effort: f64,
    /// Largest speed (m/s or rad/s).
    pub velocity: f64,
    /// Largest acceleration (m/s² or rad/s²): URDF 1.2's `<limit acceleration>`,
    /// infinite where the URDF declares none (URDF 1.0 cannot).
    pub acceleration: f64,
}

/// A link: a rigid body of the tree.
#[derive(Clone, Debug)]
pub struct Link {
    /// URDF link name.
    pub name: String,
    /// Mass (kg); zero for the massless links inside a spherical joint.
    pub mass_kg: f64,
    /// `link_from_inertial`: centre of mass and principal-axes frame, in the link frame.
    pub link_from_inertial: Isometry3<f64>,
    /// Inertia tensor about the centre of mass, in the inertial frame (kg·m²).
    pub inertia_kg_m2: Matrix3<f64>,
    /// Visual elements as URDF gives them (for recordings).
    pub visuals: Vec<urdf_rs::Visual>,
    /// Collision shapes: `link_from_shape` and the URDF geometry (no meshes).
    pub collisions: Vec<(Isometry3<f64>, urdf_rs::Geometry)>,
}

/// A joint of the tree.
#[derive(Clone, Debug)]
pub struct Joint {
    /// URDF joint name.
    pub name: String,
    /// Revolute, prismatic or fixed.
    pub kind: JointKind,
    /// Index of the parent link in [`RigModel::links`].
    pub parent: usize,
    /// Index of the child link in [`RigModel::links`].
    pub child: usize,
    /// `parent_from_joint`: the joint frame in the parent link's frame; the child
    /// link's frame coincides with it at joint value zero.
    pub parent_from_joint: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits; `None` for fixed joints.
    pub limit: Option<JointLimit>,
    /// Friction in the joint, from its URDF `<dynamics>` (zero where absent).
    pub dynamics: JointDynamics,
}

/// A joint's friction, from its URDF `<dynamics damping friction>`: what resists the
/// joint's motion besides its actuator. Coulomb in N or N·m, viscous in N·s/m or
/// N·m·s/rad; both zero where the URDF declares none (URDF's default).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointDynamics {
    /// Coulomb friction (N or N·m): the force the joint's motion must overcome,
    /// against its velocity, whatever its speed; at rest, up to this much holds it.
    pub friction: f64,
    /// Viscous damping (N·s/m or N·m·s/rad): a force against the velocity, in
    /// proportion to it.
    pub damping: f64,
}

impl JointDynamics {
    /// Whether the joint has any friction.
    pub fn any(&self) -> bool {
        self.friction != 0.0 || self.damping != 0.0
    }
}

/// A spherical loop closure: `point_on_rod_m` in the rod link and `point_on_plate_m`
/// in the plate link coincide.
#[derive(Clone, Debug)]
pub struct BallClosure {
    /// Name of the closure (the `name` attribute of `<twin:ball_constraint>`).
    pub name: String,
    /// Index of the rod link.
    pub rod_link: usize,
    /// The closure point in the rod frame (m).
    pub point_on_rod_m: Vector3<f64>,
    /// The closure point in the plate frame (m).
    pub point_on_plate_m: Vector3<f64>,
}

/// The joints of one leg, by role.
#[derive(Clone, Debug)]
pub struct LegJoints {
    /// Active revolute at the base (actuators #1, #3, #5).
    pub active: JointLimit,
    /// Passive revolute.
    pub passive: JointLimit,
    /// Active prismatic (actuators #2, #4, #6).
    pub prismatic: JointLimit,
    /// Index of the rod link (the link after the prismatic joint).
    pub rod_link: usize,
    /// Indices in [`RigModel::joints`] of the active, passive and prismatic joints.
    pub joint_indices: [usize; 3],
}

/// Geometry of one leg, everything kinematics needs (DIGEST §2–4).
#[derive(Clone, Debug, PartialEq)]
pub struct LegGeometry {
    /// Base joint B_i: where the active and passive axes meet, in the base frame (m).
    pub base_joint_m: Vector3<f64>,
    /// Top joint T_i: centre of the spherical joint, in the plate frame (m).
    pub plate_joint_m: Vector3<f64>,
    /// Active revolute axis â_i in base axes (the outward radial direction at B_i).
    pub active_axis: Unit<Vector3<f64>>,
    /// Passive revolute axis at home, in base axes (perpendicular to â_i and the leg).
    pub passive_axis: Unit<Vector3<f64>>,
    /// Leg direction B_i → T_i at home, in base axes.
    pub home_direction: Unit<Vector3<f64>>,
    /// Leg length at home |B_i T_i| (m).
    pub home_length_m: f64,
    /// n₀: the home leg direction's part perpendicular to â_i, unit; the reference
    /// direction N of eq. 2.7.
    pub theta_cos_ref: Vector3<f64>,
    /// m₀ = â_i × n₀: where a positive θ_i swings the leg.
    pub theta_sin_ref: Vector3<f64>,
}

/// Leg geometry of the whole rig and the plate's home pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// Legs 1..3.
    pub legs: [LegGeometry; 3],
    /// The plate's home pose in the base frame.
    pub home: Pose,
    /// Characteristic length for dimensionless Jacobians: mean |T_i| (m).
    pub characteristic_length_m: f64,
}

/// Why a leg geometry is invalid.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GeometryError {
    /// The leg has zero length at home.
    #[error("leg {leg}: base joint and top joint coincide at home")]
    ZeroLength {
        /// Leg number 1..3.
        leg: usize,
    },
    /// The leg lies along its active axis, so θ is undefined (eq. 2.7's denominator is zero).
    #[error("leg {leg}: the leg lies along its active axis at home, so θ is undefined")]
    LegAlongActiveAxis {
        /// Leg number 1..3.
        leg: usize,
    },
    /// The passive axis is not perpendicular to the active axis and the leg.
    #[error(
        "leg {leg}: passive axis is not perpendicular to the active axis and the leg (cosines {cos_active:.2e}, {cos_leg:.2e})"
    )]
    PassiveAxisNotPerpendicular {
        /// Leg number 1..3.
        leg: usize,
        /// cos of the angle to the active axis.
        cos_active: f64,
        /// cos of the angle to the home leg direction.
        cos_leg: f64,
    },
}

/// Axes closer to perpendicular than this (|cos|) count as perpendicular.
const PERPENDICULAR_COS: f64 = 1e-6;

impl Geometry {
    /// Builds the geometry from per-leg base joints B_i (base frame), top joints T_i
    /// (plate frame), active and passive axes (base axes, at home) and the plate's
    /// home pose, and derives the θ reference directions.
    pub fn new(
        base_joints_m: [Vector3<f64>; 3],
        plate_joints_m: [Vector3<f64>; 3],
        active_axes: [Unit<Vector3<f64>>; 3],
        passive_axes: [Unit<Vector3<f64>>; 3],
        home: Pose,
    ) -> Result<Self, GeometryError> {
        let r = home.rotation();
        let mut legs = Vec::with_capacity(3);
        for i in 0..3 {
            let leg = i + 1;
            let d0 = home.position_m + r * plate_joints_m[i] - base_joints_m[i];
            let length = d0.norm();
            if length <= f64::EPSILON {
                return Err(GeometryError::ZeroLength { leg });
            }
            let a = active_axes[i];
            let n0 = d0 - a.into_inner() * a.dot(&d0);
            if n0.norm() <= 1e-9 * length {
                return Err(GeometryError::LegAlongActiveAxis { leg });
            }
            let n0 = n0.normalize();
            let home_direction = Unit::new_normalize(d0);
            let p = passive_axes[i];
            let (cos_active, cos_leg) = (p.dot(&a), p.dot(&home_direction));
            if cos_active.abs() > PERPENDICULAR_COS || cos_leg.abs() > PERPENDICULAR_COS {
                return Err(GeometryError::PassiveAxisNotPerpendicular {
                    leg,
                    cos_active,
                    cos_leg,
                });
            }
            legs.push(LegGeometry {
                base_joint_m: base_joints_m[i],
                plate_joint_m: plate_joints_m[i],
                active_axis: a,
                passive_axis: p,
                home_direction,
                home_length_m: length,
                theta_cos_ref: n0,
                theta_sin_ref: a.cross(&n0),
            });
        }
        let characteristic_length_m = plate_joints_m.iter().map(|t| t.norm()).sum::<f64>() / 3.0;
        let legs: [LegGeometry; 3] = legs.try_into().expect("three legs were pushed");
        Ok(Self {
            legs,
            home,
            characteristic_length_m,
        })
    }

    /// The same rig with each top joint moved radially so that it sits `radial_offset_m`
    /// inside its base joint, and the home plate height set to `home_height_m` above
    /// the base-joint plane; base joints and axes stay. These are the two parameters
    /// that the thesis's IK cases determine (DIGEST §4); [`crate::model::calibrate`] fits them.
    pub fn with_radial_offset_and_height(
        &self,
        radial_offset_m: f64,
        home_height_m: f64,
    ) -> Result<Self, GeometryError> {
        let base_joints = self.legs.each_ref().map(|l| l.base_joint_m);
        let plate_joints = base_joints.map(|b| {
            let radial = Vector3::new(b.x, b.y, 0.0);
            let radius = radial.norm();
            radial * ((radius - radial_offset_m) / radius)
        });
        let mut home = self.home;
        home.position_m = Vector3::new(0.0, 0.0, base_joints[0].z + home_height_m);
        home.roll_rad = 0.0;
        home.pitch_rad = 0.0;
        home.yaw_rad = 0.0;
        let passive_axes = self
            .legs
            .each_ref()
            .map(|l| Unit::new_normalize(Vector3::z().cross(&l.active_axis)));
        Self::new(
            base_joints,
            plate_joints,
            self.legs.each_ref().map(|l| l.active_axis),
            passive_axes,
            home,
        )
    }

    /// Mean radial offset R − r between base joints and top joints (m).
    pub fn radial_offset_m(&self) -> f64 {
        self.legs
            .iter()
            .map(|l| l.base_joint_m.xy().norm() - l.plate_joint_m.xy().norm())
            .sum::<f64>()
            / 3.0
    }

    /// Height of the home plate's joint plane above the base joints' plane (m).
    pub fn home_height_m(&self) -> f64 {
        let r = self.home.rotation();
        self.legs
            .iter()
            .map(|l| (self.home.position_m + r * l.plate_joint_m).z - l.base_joint_m.z)
            .sum::<f64>()
            / 3.0
    }

    /// Mean base-joint radius R (m).
    pub fn base_radius_m(&self) -> f64 {
        self.legs
            .iter()
            .map(|l| l.base_joint_m.xy().norm())
            .sum::<f64>()
            / 3.0
    }
}

/// The validated rig: tree, closures, legs and geometry.
#[derive(Clone, Debug)]
pub struct RigModel {
    /// `<robot name>`.
    pub name: String,
    /// Links closer than this interfere (m), from `<twin:interference clearance_m>`
    /// (default 0: only touching counts).
    pub interference_clearance_m: f64,
    /// Links of the tree; index 0 is the root (the base).
    pub links: Vec<Link>,
    /// Joints of the tree, parents before children.
    pub joints: Vec<Joint>,
    /// The two declared spherical closures.
    pub closures: Vec<BallClosure>,
    /// Index of the top plate in `links`.
    pub plate_link: usize,
    /// Index (0..3) of the leg whose rod carries the plate in the tree.
    pub tree_leg: usize,
    /// Legs 1..3 (index 0..3), ordered by their active joints' names.
    pub legs: [LegJoints; 3],
    /// Geometry for kinematics.
    pub geometry: Geometry,
}

impl RigModel {
    /// Index of the link called `name`.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Whether any joint has friction.
    pub fn has_friction(&self) -> bool {
        self.joints.iter().any(|j| j.dynamics.any())
    }

    /// The same rig with every joint frictionless.
    pub fn without_friction(&self) -> RigModel {
        let mut rig = self.clone();
        for j in &mut rig.joints {
            j.dynamics = JointDynamics::default();
        }
        rig
    }
}

/// Why a URDF was refused. Every variant names the file (`source`).
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    /// The file could not be read.
    #[error("{source_name}: cannot read: {error}")]
    Io {
        /// File name.
        source_name: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// Not well-formed XML.
    #[error("{source_name}:{line}:{column}: malformed XML: {message}")]
    Xml {
        /// File name.
        source_name: String,
        /// 1-based line.
        line: u32,
        /// 1-based column.
        column: u32,
        /// Parser message.
        message: String,
    },
    /// urdf-rs refused the document.
    #[error("{source_name}: not a valid URDF: {message}")]
    Urdf {
        /// File name.
        source_name: String,
        /// urdf-rs's message.
        message: String,
    },
    /// An element is wrong; `reason` says how.
    #[error("{source_name}:{line}: {element}: {reason}")]
    Invalid {
        /// File name.
        source_name: String,
        /// 1-based line of the element (0 when unknown).
        line: u32,
        /// The element, e.g. "joint `leg1_active`".
        element: String,
        /// What is wrong and what was expected.
        reason: String,
    },
}
