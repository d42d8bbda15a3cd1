//! The servos' model feed-forward, the thesis's future work ("a better, dynamics-based
//! controller"): the actuator efforts the rig's own model needs to move along the
//! planned trajectory, every link's inertia (plate, yokes, housings, rods) and gravity,
//! by virtual work through the Jacobian (eqs. 2.9, 2.10).
//!
//! With X the plate pose [P α β γ] and q = [d1 d2 d3 θ1 θ2 θ3] the actuated joints,
//! each link b moves with X (inverse kinematics places the whole rig); its centre of
//! mass c_b(X) and orientation R_b(X) need the wrench
//! W_b = (m_b (c̈_b − g), I_b α_b + ω_b × I_b ω_b). The actuators deliver it when
//! Jᵀ τ = Σ_b (∂c_b/∂X)ᵀ F_b + (∂θ_b/∂X)ᵀ M_b, with J = ∂q/∂X. At rest this is
//! [`kinematics::static_actuator_forces`]. Derivatives are central differences of the
//! link poses: in X by 10⁻⁶, in time by 1 ms (errors ~10⁻⁸ and (ω · 1 ms)² ≈ 10⁻⁴ of
//! the effort at the thesis's 10 rad/s).

use nalgebra::{Complex, Matrix3, Matrix6, Rotation3, UnitQuaternion, Vector3, Vector6};
use rayon::prelude::*;

use crate::model::kinematics::{self, link_poses};
use crate::model::{Pose, RigModel};

/// Step of the time differences (s).
const TIME_STEP_S: f64 = 1e-3;
/// Step of the pose differences (m, rad).
const POSE_STEP: f64 = 1e-6;

/// Per link with mass: its centre of mass (world, m) and orientation at one pose.
fn bodies(model: &RigModel, x: &Vector6<f64>) -> Vec<(Vector3<f64>, Rotation3<f64>)> {
    link_poses(model, &Pose::from_vector(x))
        .iter()
        .zip(&model.links)
        .filter(|(_, link)| link.mass_kg > 0.0)
        .map(|(world, link)| {
            let inertial = world * link.link_from_inertial;
            (
                inertial.translation.vector,
                inertial.rotation.to_rotation_matrix(),
            )
        })
        .collect()
}

/// Per link with mass, in [`bodies`]'s order: its mass (kg) and its inertia about its
/// centre of mass in its inertial frame (kg·m²).
fn masses(model: &RigModel) -> Vec<(f64, Matrix3<f64>)> {
    model
        .links
        .iter()
        .filter(|l| l.mass_kg > 0.0)
        .map(|l| (l.mass_kg, l.inertia_kg_m2))
        .collect()
}

/// The rotation vector turning `from` into `to` (world axes, rad), through the
/// quaternion: a rotation matrix's own angle, an arccosine of its trace, is not finite
/// for the rounding of a turn this small.
fn turn(from: &Rotation3<f64>, to: &Rotation3<f64>) -> Vector3<f64> {
    UnitQuaternion::from_rotation_matrix(&(to * from.inverse())).scaled_axis()
}

/// The actuator efforts [N N N N·m N·m N·m] that move the rig along `pose_at` (the plate
/// pose as [P α β γ] at any time) at each of `times`, under gravity `gravity_z_m_s2`
/// along z; `None` where the pose is singular.
pub fn model_efforts(
    model: &RigModel,
    pose_at: &(dyn Fn(f64) -> Vector6<f64> + Sync),
    times: &[f64],
    gravity_z_m_s2: f64,
) -> Vec<Option<[f64; 6]>> {
    let masses = masses(model);
    let gravity = Vector3::new(0.0, 0.0, gravity_z_m_s2);
    times
        .par_iter()
        .map(|&t| {
            let x = pose_at(t);
            // Link motion from the poses at t − 2δ … t + 2δ.
            let at: Vec<_> = (-2..=2)
                .map(|j| bodies(model, &pose_at(t + j as f64 * TIME_STEP_S)))
                .collect();
            let h = TIME_STEP_S;
            let wrenches: Vec<(Vector3<f64>, Vector3<f64>)> = masses
                .iter()
                .enumerate()
                .map(|(b, (mass, inertia))| {
                    let c = |j: usize| at[j][b].0;
                    let r = |j: usize| at[j][b].1;
                    let accel = (c(3) - 2.0 * c(2) + c(1)) / (h * h);
                    let omega = |j: usize| turn(&r(j - 1), &r(j + 1)) / (2.0 * h);
                    let (w, alpha) = (omega(2), (omega(3) - omega(1)) / (2.0 * h));
                    let world_inertia = r(2).matrix() * inertia * r(2).matrix().transpose();
                    (
                        *mass * (accel - gravity),
                        world_inertia * alpha + w.cross(&(world_inertia * w)),
                    )
                })
                .collect();
            // Generalised force in X: each link's wrench through its pose's Jacobian.
            let mut force = Vector6::zeros();
            for c in 0..6 {
                let mut d = Vector6::zeros();
                d[c] = POSE_STEP;
                let (plus, minus) = (bodies(model, &(x + d)), bodies(model, &(x - d)));
                force[c] = wrenches
                    .iter()
                    .enumerate()
                    .map(|(b, (f, m))| {
                        let dc = (plus[b].0 - minus[b].0) / (2.0 * POSE_STEP);
                        let dtheta = turn(&minus[b].1, &plus[b].1) / (2.0 * POSE_STEP);
                        f.dot(&dc) + m.dot(&dtheta)
                    })
                    .sum();
            }
            let jacobian = kinematics::jacobian(&model.geometry, &Pose::from_vector(&x));
            jacobian
                .transpose()
                .lu()
                .solve(&force)
                .map(|tau| std::array::from_fn(|c| tau[c]))
        })
        .collect()
}

/// The rig's inertia in the pose coordinates X = [P α β γ] at `x`, by virtual work as
/// [`model_efforts`]: with Jc_b = ∂c_b/∂X and Jθ_b = ∂θ_b/∂X of each link with mass,
/// H = Σ_b m_b Jc_bᵀ Jc_b + Jθ_bᵀ I_b Jθ_b. Also each link's [Jc; Jθ], in
/// [`bodies`]'s order.
fn inertia_in_pose(model: &RigModel, x: &Vector6<f64>) -> (Matrix6<f64>, Vec<Matrix6<f64>>) {
    let masses = masses(model);
    let here = bodies(model, x);
    // Per link, its 6 × 6 [Jc; Jθ] by central differences of the poses.
    let mut jacobians = vec![Matrix6::zeros(); masses.len()];
    for c in 0..6 {
        let mut d = Vector6::zeros();
        d[c] = POSE_STEP;
        let (plus, minus) = (bodies(model, &(x + d)), bodies(model, &(x - d)));
        for (b, j) in jacobians.iter_mut().enumerate() {
            let dc = (plus[b].0 - minus[b].0) / (2.0 * POSE_STEP);
            let dtheta = turn(&minus[b].1, &plus[b].1) / (2.0 * POSE_STEP);
            for k in 0..3 {
                j[(k, c)] = dc[k];
                j[(k + 3, c)] = dtheta[k];
            }
        }
    }
    let mut inertia = Matrix6::zeros();
    for (b, (mass, local)) in masses.iter().enumerate() {
        let r = here[b].1.matrix();
        let mut m = Matrix6::zeros();
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * *mass));
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(r * local * r.transpose()));
        inertia += jacobians[b].transpose() * m * jacobians[b];
    }
    (inertia, jacobians)
}

/// The plate's mobility in the rig's own model at `pose`: column c is the plate's
/// centre-of-mass acceleration and angular acceleration (world axes) per unit effort
/// of actuator c, from rest (gravity and the motion's own terms apart). With the
/// rig's inertia H in X ([`inertia_in_pose`]) and the actuators' generalised force
/// Jᵀ τ, Ẍ = H⁻¹ Jᵀ τ, and the plate's accelerations are [Jc; Jθ]_plate Ẍ. `None`
/// where the pose is singular. At the mixed test's start it is rapier's measured one
/// to 3e-6 of its largest entry.
pub fn plate_mobility(model: &RigModel, pose: &Pose) -> Option<Matrix6<f64>> {
    let plate = model
        .links
        .iter()
        .take(model.plate_link)
        .filter(|l| l.mass_kg > 0.0)
        .count();
    let (inertia, jacobians) = inertia_in_pose(model, &pose.to_vector());
    let jacobian = kinematics::jacobian(&model.geometry, pose);
    let accel = inertia.lu().solve(&jacobian.transpose())?;
    Some(jacobians[plate] * accel)
}

/// The servos' closed loop linearised at `pose`, at the angular frequency `omega_rad_s`:
/// the plate pose's response X = G(jω) X_sp to a sinusoidal set-point (column c: a unit
/// set-point in coordinate c of [P α β γ]). Each actuator's law
/// Kp (q_sp − q) + Kd (q̇_sp − q̇) + Ka q̈_sp drives the rig's inertia H through q = J X,
/// so (Jᵀ Z_fb J − ω² H) G = Jᵀ Z_sp J with Z_fb = Kp + jωKd and Z_sp = Z_fb − ω² Ka per
/// actuator. Gravity's stiffness and the motion's own terms are left out: at the
/// thesis's amplitudes they are below 10⁻³ of Kp. `law` is each actuator's (Kp, Kd, Ka)
/// in [`model_efforts`]'s order (`ServoGains::of_joint`). `None` where the pose is
/// singular.
pub fn servo_response(
    model: &RigModel,
    pose: &Pose,
    law: &[(f64, f64, f64); 6],
    omega_rad_s: f64,
) -> Option<Matrix6<Complex<f64>>> {
    let (inertia, _) = inertia_in_pose(model, &pose.to_vector());
    let j = kinematics::jacobian(&model.geometry, pose).map(|v| Complex::new(v, 0.0));
    let w = omega_rad_s;
    let (feedback, setpoint): (Vec<_>, Vec<_>) = law
        .iter()
        .map(|&(kp, kd, ka)| {
            let fb = Complex::new(kp, w * kd);
            (fb, fb - w * w * ka)
        })
        .unzip();
    let diag = |z: &[Complex<f64>]| Matrix6::from_diagonal(&Vector6::from_column_slice(z));
    let jt = j.transpose();
    let lhs = jt * diag(&feedback) * j - inertia.map(|v| Complex::new(w * w * v, 0.0));
    lhs.lu().solve(&(jt * diag(&setpoint) * j))
}
