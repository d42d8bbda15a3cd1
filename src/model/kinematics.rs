//! Inverse and forward kinematics of the 3-RRPS rig (thesis §2.4–2.5, DIGEST §3–4).
//!
//! Pose X = [Px Py Pz α β γ] of the top plate in the inertial (base) frame, with
//! R = Rz(γ) Ry(β) Rx(α) (eq. 2.1) mapping plate axes to base axes (eq. 2.2).
//! Joint vector q = [d1 d2 d3 θ1 θ2 θ3] (eq. 2.4): leg lengths and the signed angles
//! of the three active revolutes.
//!
//! All functions take the immutable [`Geometry`] and return values; nothing here
//! holds state.

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

pub use super::pose::Pose;
use super::rig::{Geometry, JointKind, JointLimit, RigModel};

/// Joint values of all three legs for one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointState {
    /// Leg length d_i = |B_i T_i| (eq. 2.6), legs 1..3 (m).
    pub leg_length_m: [f64; 3],
    /// Active revolute angle θ_i: right-hand rotation of the leg about the active
    /// axis through B_i, zero at home (eq. 2.7 with a sign) (rad).
    pub theta_rad: [f64; 3],
    /// Passive revolute angle ψ_i: right-hand rotation about the passive axis, zero at
    /// home (rad). Not part of the thesis's q; needed for its joint limit.
    pub passive_rad: [f64; 3],
}

impl JointState {
    /// The actuated joint vector q = [d1 d2 d3 θ1 θ2 θ3] (eq. 2.4).
    pub fn q(&self) -> Vector6<f64> {
        let [d1, d2, d3] = self.leg_length_m;
        let [t1, t2, t3] = self.theta_rad;
        Vector6::new(d1, d2, d3, t1, t2, t3)
    }
}

/// A kinematics failure.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum KinematicsError {
    /// Newton–Raphson did not bring the joint residual below tolerance.
    #[error(
        "forward kinematics did not converge in {iterations} iterations (joint residual {residual:.3e})"
    )]
    FkNotConverged {
        /// Iterations run.
        iterations: usize,
        /// Final |q(X) − q*|∞ (m or rad).
        residual: f64,
    },
    /// The Jacobian is singular or too ill-conditioned to trust.
    #[error("pose is singular: Jacobian condition number {condition_number:.3e} exceeds {max:.1e}")]
    Singular {
        /// Scaled condition number (see [`condition_number`]).
        condition_number: f64,
        /// The largest accepted.
        max: f64,
    },
    /// A joint would leave its limits.
    #[error(
        "leg {leg}: joint `{joint}` would be at {value:.6} {unit}, outside its limits [{lower:.6}, {upper:.6}] {unit}"
    )]
    JointLimit {
        /// Leg number, 1..3.
        leg: usize,
        /// URDF joint name.
        joint: String,
        /// The value it would take (m or rad, relative to home).
        value: f64,
        /// Lower limit (same unit).
        lower: f64,
        /// Upper limit (same unit).
        upper: f64,
        /// "m" or "rad".
        unit: &'static str,
    },
}

/// The largest scaled condition number at which a pose still counts as regular.
pub const MAX_CONDITION_NUMBER: f64 = 1e6;

/// Leg vector d_i = P + R T_i − B_i (thesis Fig. 2.3(b)), in base axes (m).
fn leg_vector(
    geometry: &Geometry,
    rotation: &Matrix3<f64>,
    p: &Vector3<f64>,
    i: usize,
) -> Vector3<f64> {
    let leg = &geometry.legs[i];
    p + rotation * leg.plate_joint_m - leg.base_joint_m
}

/// Inverse kinematics (eqs. 2.6, 2.7): joint values of the three legs at `pose`.
///
/// d_i = |P + R T_i − B_i| (eq. 2.6). θ_i is eq. 2.7 made signed: with
/// n = d_i − (d_i·â_i)â_i the part of the leg vector perpendicular to the active axis
/// â_i (eq. 2.7's (−B_i × d_i) × −B_i for a radial axis), n₀ its home direction and
/// m₀ = â_i × n₀, θ_i = atan2(m₀·d_i, n₀·d_i).
pub fn inverse(geometry: &Geometry, pose: &Pose) -> JointState {
    let r = *pose.rotation().matrix();
    let p = pose.position_m;
    let mut state = JointState {
        leg_length_m: [0.0; 3],
        theta_rad: [0.0; 3],
        passive_rad: [0.0; 3],
    };
    for i in 0..3 {
        let leg = &geometry.legs[i];
        let d = leg_vector(geometry, &r, &p, i);
        let (s, c) = (leg.theta_sin_ref.dot(&d), leg.theta_cos_ref.dot(&d));
        // ψ: undo the active rotation, which turns the perpendicular part of d back
        // onto n₀ (d' = (d·â)â + |n| n₀), then measure the swing about the passive
        // axis from the home leg direction.
        let d_unrotated = leg.active_axis.into_inner() * leg.active_axis.dot(&d)
            + leg.theta_cos_ref * (s * s + c * c).sqrt();
        let u0 = leg.home_direction;
        state.leg_length_m[i] = d.norm();
        state.theta_rad[i] = s.atan2(c);
        state.passive_rad[i] = leg
            .passive_axis
            .dot(&u0.cross(&d_unrotated))
            .atan2(u0.dot(&d_unrotated));
    }
    state
}

/// The actuated joint vector q = F(X) (eq. 2.8: eqs. 2.6 and 2.7) alone, equal to
/// `inverse(..).q()` without the passive angles: what the set-point pipeline and the
/// Newton loop of [`forward`] evaluate per sample.
pub fn actuated(geometry: &Geometry, pose: &Pose) -> Vector6<f64> {
    let r = *pose.rotation().matrix();
    let mut q = Vector6::zeros();
    for i in 0..3 {
        let leg = &geometry.legs[i];
        let d = leg_vector(geometry, &r, &pose.position_m, i);
        q[i] = d.norm();
        q[i + 3] = leg.theta_sin_ref.dot(&d).atan2(leg.theta_cos_ref.dot(&d));
    }
    q
}

/// Partial derivatives ∂R/∂α, ∂R/∂β, ∂R/∂γ of eq. 2.1.
fn rotation_partials(pose: &Pose) -> [Matrix3<f64>; 3] {
    let (sa, ca) = pose.roll_rad.sin_cos();
    let (sb, cb) = pose.pitch_rad.sin_cos();
    let (sg, cg) = pose.yaw_rad.sin_cos();
    let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, ca, -sa, 0.0, sa, ca);
    let ry = Matrix3::new(cb, 0.0, sb, 0.0, 1.0, 0.0, -sb, 0.0, cb);
    let rz = Matrix3::new(cg, -sg, 0.0, sg, cg, 0.0, 0.0, 0.0, 1.0);
    let drx = Matrix3::new(0.0, 0.0, 0.0, 0.0, -sa, -ca, 0.0, ca, -sa);
    let dry = Matrix3::new(-sb, 0.0, cb, 0.0, 0.0, 0.0, -cb, 0.0, -sb);
    let drz = Matrix3::new(-sg, -cg, 0.0, cg, -sg, 0.0, 0.0, 0.0, 0.0);
    [rz * ry * drx, rz * dry * rx, drz * ry * rx]
}

/// Velocity Jacobian J = ∂q/∂X (eqs. 2.9, 2.10) in closed form, rows
/// [d1 d2 d3 θ1 θ2 θ3], columns [Px Py Pz α β γ]; q̇ = J Ẋ.
///
/// With v = d_i: ∂d_i/∂X = v̂ᵀ ∂v/∂X, and for θ = atan2(s, c), s = m₀·v, c = n₀·v,
/// ∂θ_i/∂X = ((c m₀ − s n₀)/(s² + c²))ᵀ ∂v/∂X, where ∂v/∂P = I and
/// ∂v/∂α = (∂R/∂α) T_i, etc.
pub fn jacobian(geometry: &Geometry, pose: &Pose) -> Matrix6<f64> {
    let r = *pose.rotation().matrix();
    let partials = rotation_partials(pose);
    let p = pose.position_m;
    let mut j = Matrix6::zeros();
    for i in 0..3 {
        let leg = &geometry.legs[i];
        let v = leg_vector(geometry, &r, &p, i);
        let length_row = v / v.norm();
        let (s, c) = (leg.theta_sin_ref.dot(&v), leg.theta_cos_ref.dot(&v));
        let theta_row = (leg.theta_sin_ref * c - leg.theta_cos_ref * s) / (s * s + c * c);
        let dv_dangle = partials.map(|dr| dr * leg.plate_joint_m);
        for (row, grad) in [(i, length_row), (i + 3, theta_row)] {
            for k in 0..3 {
                j[(row, k)] = grad[k];
                j[(row, 3 + k)] = grad.dot(&dv_dangle[k]);
            }
        }
    }
    j
}

/// Condition number σ_max/σ_min of the Jacobian made dimensionless with the
/// geometry's characteristic length L (the mean plate-joint radius): lengths in both
/// q and X are divided by L, so that metres and radians weigh alike.
pub fn condition_number(geometry: &Geometry, jacobian: &Matrix6<f64>) -> f64 {
    let l = geometry.characteristic_length_m;
    let mut scaled = *jacobian;
    for row in 0..6 {
        for col in 0..6 {
            let row_is_length = row < 3;
            let col_is_length = col < 3;
            match (row_is_length, col_is_length) {
                (true, false) => scaled[(row, col)] /= l,
                (false, true) => scaled[(row, col)] *= l,
                _ => {}
            }
        }
    }
    // nalgebra's unbounded SVD can spin forever on a matrix with exactly zero
    // columns; the bounded one gives up, and a matrix it cannot decompose is singular.
    const SVD_MAX_ITERATIONS: usize = 100;
    let Some(svd) = scaled.try_svd(false, false, f64::EPSILON, SVD_MAX_ITERATIONS) else {
        return f64::INFINITY;
    };
    let sv = svd.singular_values;
    let (max, min) = sv.iter().fold((0.0f64, f64::INFINITY), |(mx, mn), &s| {
        (mx.max(s), mn.min(s))
    });
    if min > 0.0 { max / min } else { f64::INFINITY }
}

/// Result of forward kinematics.
#[derive(Clone, Copy, Debug)]
pub struct FkSolution {
    /// The pose found.
    pub pose: Pose,
    /// |q(pose) − q*|∞ at that pose (m or rad).
    pub residual: f64,
    /// Newton iterations used.
    pub iterations: usize,
}

/// Convergence threshold of forward kinematics on |q(X) − q*|∞ (m or rad).
pub const FK_TOLERANCE: f64 = 1e-12;
/// Iteration cap of forward kinematics.
pub const FK_MAX_ITERATIONS: usize = 50;

/// Forward kinematics: Newton–Raphson X ← X − J⁻¹ (q(X) − q*) on the six actuated
/// joint values, from `guess` (the home pose or a previous pose). The thesis notes
/// that FK has several solutions (Shi & Fenton); Newton returns the one the guess
/// leads to.
pub fn forward(
    geometry: &Geometry,
    q_target: &Vector6<f64>,
    guess: &Pose,
) -> Result<FkSolution, KinematicsError> {
    let mut x = guess.to_vector();
    let mut residual = f64::INFINITY;
    for iteration in 0..=FK_MAX_ITERATIONS {
        let pose = Pose::from_vector(&x);
        let error = actuated(geometry, &pose) - q_target;
        residual = error.amax();
        if !residual.is_finite() {
            break;
        }
        let j = jacobian(geometry, &pose);
        if residual <= FK_TOLERANCE {
            let condition_number = condition_number(geometry, &j);
            if condition_number > MAX_CONDITION_NUMBER {
                return Err(KinematicsError::Singular {
                    condition_number,
                    max: MAX_CONDITION_NUMBER,
                });
            }
            return Ok(FkSolution {
                pose,
                residual,
                iterations: iteration,
            });
        }
        match j.lu().solve(&error) {
            Some(step) => x -= step,
            None => {
                return Err(KinematicsError::Singular {
                    condition_number: f64::INFINITY,
                    max: MAX_CONDITION_NUMBER,
                });
            }
        }
    }
    Err(KinematicsError::FkNotConverged {
        iterations: FK_MAX_ITERATIONS,
        residual,
    })
}

/// Checks every joint of `state` against the model's limits (URDF `<limit>`), in
/// leg order, actuated joints first. Prismatic limits are on the length change from
/// home.
pub fn check_limits(model: &RigModel, state: &JointState) -> Result<(), KinematicsError> {
    for (i, leg) in model.legs.iter().enumerate() {
        let home = &model.geometry.legs[i];
        let checks: [(&JointLimit, f64, &'static str); 3] = [
            (
                &leg.prismatic,
                state.leg_length_m[i] - home.home_length_m,
                "m",
            ),
            (&leg.active, state.theta_rad[i], "rad"),
            (&leg.passive, state.passive_rad[i], "rad"),
        ];
        for (limit, value, unit) in checks {
            within(i, limit, value, unit)?;
        }
    }
    Ok(())
}

/// `value` (in `unit`) of leg `i`'s joint against its `limit`.
fn within(
    i: usize,
    limit: &JointLimit,
    value: f64,
    unit: &'static str,
) -> Result<(), KinematicsError> {
    if (limit.lower..=limit.upper).contains(&value) {
        return Ok(());
    }
    Err(KinematicsError::JointLimit {
        leg: i + 1,
        joint: limit.joint.clone(),
        value,
        lower: limit.lower,
        upper: limit.upper,
        unit,
    })
}

/// Checks the six actuated joint values `q` (leg lengths (m), then θ (rad), the order
/// of [`JointState::q`]) against the model's limits before anything is solved from them:
/// a target past a limit is unreachable, whatever the pose.
pub fn check_actuated(model: &RigModel, q: &nalgebra::Vector6<f64>) -> Result<(), KinematicsError> {
    for (i, leg) in model.legs.iter().enumerate() {
        let change = q[i] - model.geometry.legs[i].home_length_m;
        within(i, &leg.prismatic, change, "m")?;
        within(i, &leg.active, q[3 + i], "rad")?;
    }
    Ok(())
}

/// `world_from_link` of every model link at `pose`, from the inverse kinematics'
/// joint values (active, passive, prismatic) down each leg's chain, and the plate at
/// `pose`. Links inside the tree leg's spherical joint are massless and are placed
/// with their joint angles at zero.
pub fn link_poses(model: &RigModel, pose: &Pose) -> Vec<nalgebra::Isometry3<f64>> {
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};
    let q = inverse(&model.geometry, pose);
    let mut value = vec![0.0; model.joints.len()];
    for (i, leg) in model.legs.iter().enumerate() {
        let [active, passive, prismatic] = leg.joint_indices;
        value[active] = q.theta_rad[i];
        value[passive] = q.passive_rad[i];
        value[prismatic] = q.leg_length_m[i] - model.geometry.legs[i].home_length_m;
    }
    let mut world = vec![Isometry3::identity(); model.links.len()];
    for (k, j) in model.joints.iter().enumerate() {
        let motion = match j.kind {
            JointKind::Revolute => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&j.axis, value[k]),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(j.axis.into_inner() * value[k]),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Isometry3::identity(),
        };
        world[j.child] = world[j.parent] * j.parent_from_joint * motion;
    }
    world[model.plate_link] = Isometry3::from_parts(
        pose.position_m.into(),
        UnitQuaternion::from_rotation_matrix(&pose.rotation()),
    );
    world
}

/// Static actuator forces by virtual work: the six actuated-joint forces
/// τ = [f1 f2 f3 (N), τ1 τ2 τ3 (N·m)] that hold the whole mechanism still at `pose`
/// under gravity `gravity_z_m_s2`. With V(X) the potential energy of every link,
/// τᵀ δq = δV for every motion δX, so Jᵀ τ = ∂V/∂X (J of eq. 2.10); ∂V/∂X by central
/// differences of the link poses.
pub fn static_actuator_forces(
    model: &RigModel,
    pose: &Pose,
    gravity_z_m_s2: f64,
) -> Option<Vector6<f64>> {
    let potential = |x: &Pose| -> f64 {
        link_poses(model, x)
            .iter()
            .zip(&model.links)
            .map(|(world, link)| {
                -link.mass_kg * gravity_z_m_s2 * (world * link.link_from_inertial).translation.z
            })
            .sum()
    };
    const STEP: f64 = 1e-6;
    let mut dv = Vector6::zeros();
    for c in 0..6 {
        let mut d = Vector6::zeros();
        d[c] = STEP;
        dv[c] = (potential(&pose.offset_by(&d)) - potential(&pose.offset_by(&-d))) / (2.0 * STEP);
    }
    jacobian(&model.geometry, pose).transpose().lu().solve(&dv)
}
