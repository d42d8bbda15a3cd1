//! Building the physics twin from the rig model: one rapier multibody for the tree,
//! impulse joints for the declared closures, the six actuators, and the assembly at
//! the start pose.

use nalgebra::{Isometry3, Matrix3, Matrix6, UnitQuaternion, Vector3};
use rapier3d_f64::glamx::{DMat3, DVec3};
use rapier3d_f64::prelude::*;

use super::{Actuator, PhysicsError, SimOptions, SimRig};
use crate::model::kinematics::{self, JointState, Pose as PlatePose};
use crate::model::{JointDynamics, JointKind, RigModel};
use crate::pipeline::feedforward;
use crate::units::{pose_to_glam, pose_to_na, to_glam};

/// The rotation taking x̂ to `axis` (rapier's one-DOF joints act along or about the
/// joint frame's x axis).
fn x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// A copy of the rig in its state now, to go on from there on another card (a study
/// settles its runs once, [`SimRig::settle`]): every body, joint and impulse of rapier's
/// sets copied, and fresh pipelines, which hold only workspace (rapier's
/// `PhysicsPipeline` docs). The copy steps as the rig would, to the last bit
/// (`tests/physics_twin.rs`).
impl Clone for SimRig {
    fn clone(&self) -> Self {
        let w = &self.world;
        Self {
            world: PhysicsWorld {
                gravity: w.gravity,
                integration_parameters: w.integration_parameters,
                physics_pipeline: PhysicsPipeline::new(),
                collision_pipeline: CollisionPipeline::new(),
                islands: w.islands.clone(),
                broad_phase: w.broad_phase.clone(),
                narrow_phase: w.narrow_phase.clone(),
                bodies: w.bodies.clone(),
                colliders: w.colliders.clone(),
                impulse_joints: w.impulse_joints.clone(),
                multibody_joints: w.multibody_joints.clone(),
                soft_bodies: w.soft_bodies.clone(),
                ccd_solver: w.ccd_solver.clone(),
            },
            multibodies: self.multibodies.clone(),
            bodies: self.bodies.clone(),
            plate: self.plate,
            actuators: self.actuators.clone(),
            closures: self.closures.clone(),
            options: self.options,
            model: self.model.clone(),
            open_legs: self.open_legs.clone(),
            home_length_m: self.home_length_m,
            joint_names: self.joint_names.clone(),
            mobility: self.mobility,
            mobility_offset: self.mobility_offset,
            last_residual: self.last_residual,
            last_joint_accel: self.last_joint_accel,
            length: self.length.clone(),
            settle_steps: self.settle_steps,
            shaping: self.shaping,
            time_s: self.time_s,
        }
    }
}

/// Constraint iterations of the steps that measure the rig's mobility: their
/// closures' solver starts cold, where the running rig's carries its impulses on.
const PROBE_ITERATIONS: usize = 100;

impl SimRig {
    /// Builds the rig from `model`, assembled at `start` (every closure satisfied), and
    /// measures its plate's response to each actuator there on a copy
    /// (`SimRig::probe_mobility`).
    pub fn new(
        model: &RigModel,
        start: &PlatePose,
        options: SimOptions,
    ) -> Result<Self, PhysicsError> {
        let probe = SimOptions {
            gravity_m_s2: 0.0,
            solver_iterations: 1,
            constraint_iterations: PROBE_ITERATIONS,
            project_closures: false,
            ..options
        };
        let mobility = Self::assembled(model, start, probe)?.probe_mobility()?;
        let offset =
            feedforward::plate_mobility(model, start).map_or(Matrix6::zeros(), |m| mobility - m);
        Ok(Self {
            mobility,
            mobility_offset: offset,
            ..Self::assembled(model, start, options)?
        })
    }

    /// The rig from `model`, assembled at `start`, its mobility not yet measured.
    fn assembled(
        model: &RigModel,
        start: &PlatePose,
        options: SimOptions,
    ) -> Result<Self, PhysicsError> {
        check_options(&options)?;
        let g = &model.geometry;
        let q = kinematics::inverse(g, start);
        kinematics::check_limits(model, &q)?;

        let mut world = PhysicsWorld::new();
        world.gravity = DVec3::new(0.0, 0.0, options.gravity_m_s2);
        world.integration_parameters.dt = options.dt_s;
        world.integration_parameters.num_solver_iterations = options.solver_iterations;
        world.integration_parameters.num_internal_pgs_iterations = options.constraint_iterations;
        // The rig has no colliders: no continuous collision detection to prepare for
        // (rapier's `max_ccd_substeps = 0`: its fast-body flags are not computed).
        world.integration_parameters.max_ccd_substeps = 0;

        // Insertion order matters to rapier's results: bodies, the tree's joints in
        // tree order, the tree leg's ball, then the closures.
        let ball_joints = ball_chain(model);
        let bodies = insert_bodies(&mut world, model, &ball_joints)?;
        let joint_handles = insert_tree_joints(&mut world, model, &bodies, &ball_joints)?;
        let ball_handle = insert_ball(&mut world, model, &bodies, &ball_joints)?;
        let closures = insert_closures(&mut world, model, &bodies);
        let actuators = actuators(model, &bodies, &joint_handles, &options);

        let open_legs = (0..3)
            .filter(|&i| i != model.tree_leg)
            .map(|i| {
                let handles = model.legs[i]
                    .joint_indices
                    .map(|k| joint_handles[k].expect("leg joints are multibody joints"));
                (i, handles)
            })
            .collect();
        // One joint of each multibody: every leg's active revolute.
        let multibodies = model
            .legs
            .iter()
            .map(|leg| {
                joint_handles[leg.joint_indices[0]].expect("leg joints are multibody joints")
            })
            .collect();
        let mut rig = Self {
            world,
            multibodies,
            plate: bodies[model.plate_link].expect("kept link"),
            bodies,
            actuators,
            closures,
            options,
            model: model.clone(),
            open_legs,
            home_length_m: kinematics::inverse(g, &g.home).leg_length_m,
            joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
            mobility: Matrix6::zeros(),
            mobility_offset: Matrix6::zeros(),
            last_residual: None,
            last_joint_accel: None,
            length: super::StepLength::new(options.dt_s),
            settle_steps: 0,
            shaping: [0.0; 6],
            time_s: 0.0,
        };
        rig.assemble(model, &q, start, &joint_handles, ball_handle);
        // rapier gives angular DOFs a default damping of 0.1; the rig's passive joints
        // have none modelled, and the servos set their own.
        for k in 0..rig.multibodies.len() {
            if let Some((mb, _)) = rig.world.multibody_joints.get_mut(rig.multibodies[k]) {
                mb.damping_mut().fill(0.0);
            }
        }
        Ok(rig)
    }

    /// Sets every multibody coordinate from the IK of `start`, so that the closures
    /// start satisfied.
    fn assemble(
        &mut self,
        model: &RigModel,
        q: &JointState,
        start: &PlatePose,
        joint_handles: &[Option<MultibodyJointHandle>],
        ball: MultibodyJointHandle,
    ) {
        let mut values = Vec::new();
        for (i, leg) in model.legs.iter().enumerate() {
            let [active, passive, prismatic] = leg.joint_indices;
            values.push((active, q.theta_rad[i]));
            values.push((passive, q.passive_rad[i]));
            values.push((
                prismatic,
                q.leg_length_m[i] - model.geometry.legs[i].home_length_m,
            ));
        }
        for (k, value) in values {
            let handle = joint_handles[k].expect("leg joints are multibody joints");
            if let Some((mb, link)) = self.world.multibody_joints.get_mut(handle)
                && let Some(l) = mb.link_mut(link)
            {
                l.joint.apply_displacement(&[value]);
            }
        }
        self.forward_kinematics(true);
        // The ball: the rotation that puts the plate at the start attitude.
        let plate_target = Isometry3::from_parts(
            start.position_m.into(),
            UnitQuaternion::from_rotation_matrix(&start.rotation()),
        );
        if let Some((mb, link)) = self.world.multibody_joints.get_mut(ball) {
            let l = mb.link(link).expect("ball link");
            let parent = mb
                .link(l.parent_id().expect("ball has a parent"))
                .expect("parent link");
            let world_from_rod = pose_to_na(parent.local_to_world());
            let data = l.joint.data;
            let frame1 = pose_to_na(&data.local_frame1);
            let frame2 = pose_to_na(&data.local_frame2);
            let rod_from_plate = world_from_rod.inverse() * plate_target;
            let joint_rot = (frame1.inverse() * rod_from_plate * frame2).rotation;
            let current = pose_to_na(&rapier3d_f64::math::Pose::from_rotation(
                l.joint.joint_rot(),
            ))
            .rotation;
            let delta = (joint_rot * current.inverse()).scaled_axis();
            if let Some(l) = mb.link_mut(link) {
                l.joint.apply_displacement(&[delta.x, delta.y, delta.z]);
            }
        }
        self.forward_kinematics(true);
    }
}

/// Refuses a time step that is not a finite number > 0 and zero iteration counts.
fn check_options(options: &SimOptions) -> Result<(), PhysicsError> {
    if !(options.dt_s.is_finite() && options.dt_s > 0.0) {
        return Err(PhysicsError::BadOption {
            option: "dt_s",
            value: options.dt_s,
            expected: "a finite number > 0",
        });
    }
    for (option, value) in [
        ("solver_iterations", options.solver_iterations),
        ("constraint_iterations", options.constraint_iterations),
    ] {
        if value == 0 {
            return Err(PhysicsError::BadOption {
                option,
                value: 0.0,
                expected: "at least 1",
            });
        }
    }
    Ok(())
}

/// The joints from the tree leg's rod to the plate (the spherical joint written as
/// three revolutes), in order.
fn ball_chain(model: &RigModel) -> Vec<usize> {
    let mut ball_joints = Vec::new();
    let mut link = model.legs[model.tree_leg].rod_link;
    while link != model.plate_link {
        let k = model
            .joints
            .iter()
            .position(|j| j.parent == link)
            .expect("validated ball chain");
        ball_joints.push(k);
        link = model.joints[k].child;
    }
    ball_joints
}

/// One rapier body per model link (the base fixed), with the URDF inertial; the
/// massless links inside the tree leg's ball are dropped (`None`): its joints become
/// one spherical joint. Refuses a kept link without mass or inertia.
fn insert_bodies(
    world: &mut PhysicsWorld,
    model: &RigModel,
    ball_joints: &[usize],
) -> Result<Vec<Option<RigidBodyHandle>>, PhysicsError> {
    let dropped: Vec<usize> = ball_joints[..ball_joints.len() - 1]
        .iter()
        .map(|&k| model.joints[k].child)
        .collect();
    let mut bodies = vec![None; model.links.len()];
    for (i, l) in model.links.iter().enumerate() {
        if dropped.contains(&i) {
            continue;
        }
        let smallest = l.inertia_kg_m2.symmetric_eigenvalues().min();
        if i != 0 && !(l.mass_kg > 0.0 && smallest > 0.0) {
            return Err(PhysicsError::Massless {
                link: l.name.clone(),
                mass_kg: l.mass_kg,
                inertia_kg_m2: smallest,
            });
        }
        let builder = if i == 0 {
            RigidBodyBuilder::fixed()
        } else {
            RigidBodyBuilder::dynamic()
        };
        let r = l.link_from_inertial.rotation.to_rotation_matrix();
        let m: Matrix3<f64> = r.matrix() * l.inertia_kg_m2 * r.matrix().transpose();
        let mprops = MassProperties::with_inertia_matrix(
            to_glam(&l.link_from_inertial.translation.vector),
            l.mass_kg,
            DMat3::from_cols_array(&[
                m[(0, 0)],
                m[(1, 0)],
                m[(2, 0)],
                m[(0, 1)],
                m[(1, 1)],
                m[(2, 1)],
                m[(0, 2)],
                m[(1, 2)],
                m[(2, 2)],
            ]),
        );
        bodies[i] =
            Some(world.insert_body(builder.additional_mass_properties(mprops).can_sleep(false)));
    }
    Ok(bodies)
}

/// The tree's joints, but those of the ball, as multibody joints in tree order; the
/// handle of each model joint inserted. Each leg the tree leaves open becomes a
/// multibody of its own, rooted at a fixed copy of the base: rapier builds a
/// multibody's mass matrix densely over all its DOFs every substep, so three small
/// multibodies cost far less than one that holds the legs together only through the
/// fixed base (the closures couple them either way, as impulse joints).
fn insert_tree_joints(
    world: &mut PhysicsWorld,
    model: &RigModel,
    bodies: &[Option<RigidBodyHandle>],
    ball_joints: &[usize],
) -> Result<Vec<Option<MultibodyJointHandle>>, PhysicsError> {
    let body = |i: usize| bodies[i].expect("kept link");
    let open_actives: Vec<usize> = (0..3)
        .filter(|&i| i != model.tree_leg)
        .map(|i| model.legs[i].joint_indices[0])
        .collect();
    let mut joint_handles = vec![None; model.joints.len()];
    for (k, j) in model.joints.iter().enumerate() {
        if ball_joints.contains(&k) {
            continue;
        }
        let parent = if open_actives.contains(&k) {
            world.insert_body(
                RigidBodyBuilder::fixed().pose(*world.bodies[body(j.parent)].position()),
            )
        } else {
            body(j.parent)
        };
        let align = Isometry3::from_parts(Vector3::zeros().into(), x_to(&j.axis));
        let mask = match j.kind {
            JointKind::Revolute => JointAxesMask::LOCKED_REVOLUTE_AXES,
            JointKind::Prismatic => JointAxesMask::LOCKED_PRISMATIC_AXES,
            JointKind::Fixed => JointAxesMask::LOCKED_FIXED_AXES,
        };
        let joint = GenericJointBuilder::new(mask)
            .local_frame1(pose_to_glam(&(j.parent_from_joint * align)))
            .local_frame2(pose_to_glam(&align))
            .build();
        joint_handles[k] = Some(
            world
                .insert_multibody_joint(parent, body(j.child), joint)
                .ok_or_else(|| PhysicsError::JointRefused {
                    joint: j.name.clone(),
                })?,
        );
    }
    Ok(joint_handles)
}

/// The tree leg's ball, rod → plate, as one spherical multibody joint at the point
/// where its three revolutes meet.
fn insert_ball(
    world: &mut PhysicsWorld,
    model: &RigModel,
    bodies: &[Option<RigidBodyHandle>],
    ball_joints: &[usize],
) -> Result<MultibodyJointHandle, PhysicsError> {
    let body = |i: usize| bodies[i].expect("kept link");
    let rod_from_plate = ball_joints.iter().fold(Isometry3::identity(), |acc, &k| {
        acc * model.joints[k].parent_from_joint
    });
    let ball_centre = model.joints[ball_joints[0]].parent_from_joint;
    let ball = GenericJointBuilder::new(JointAxesMask::LOCKED_SPHERICAL_AXES)
        .local_frame1(pose_to_glam(&ball_centre))
        .local_frame2(pose_to_glam(&(rod_from_plate.inverse() * ball_centre)))
        .build();
    let tree_rod = model.legs[model.tree_leg].rod_link;
    world
        .insert_multibody_joint(body(tree_rod), body(model.plate_link), ball)
        .ok_or_else(|| PhysicsError::JointRefused {
            joint: model.joints[ball_joints[0]].name.clone(),
        })
}

/// The declared closures as impulse spherical joints; per closure the rod's body and
/// the paired points on the rod and on the plate, for measuring its gap.
fn insert_closures(
    world: &mut PhysicsWorld,
    model: &RigModel,
    bodies: &[Option<RigidBodyHandle>],
) -> Vec<(RigidBodyHandle, DVec3, DVec3)> {
    let body = |i: usize| bodies[i].expect("kept link");
    let plate = body(model.plate_link);
    let mut closures = Vec::new();
    for c in &model.closures {
        let joint = SphericalJointBuilder::new()
            .local_anchor1(to_glam(&c.point_on_rod_m))
            .local_anchor2(to_glam(&c.point_on_plate_m));
        world.insert_impulse_joint(body(c.rod_link), plate, joint);
        closures.push((
            body(c.rod_link),
            to_glam(&c.point_on_rod_m),
            to_glam(&c.point_on_plate_m),
        ));
    }
    closures
}

/// The six actuators in q order: three prismatics, then three active revolutes, with
/// their URDF effort and velocity limits and friction (its Coulomb part scaled by `options`).
fn actuators(
    model: &RigModel,
    bodies: &[Option<RigidBodyHandle>],
    joint_handles: &[Option<MultibodyJointHandle>],
    options: &SimOptions,
) -> Vec<Actuator> {
    let body = |i: usize| bodies[i].expect("kept link");
    let mut actuators = Vec::new();
    for prismatic in [true, false] {
        for leg in &model.legs {
            let [active, _, prismatic_joint] = leg.joint_indices;
            let (limit, k) = if prismatic {
                (&leg.prismatic, prismatic_joint)
            } else {
                (&leg.active, active)
            };
            let j = &model.joints[k];
            actuators.push(Actuator {
                joint: k,
                child: body(j.child),
                parent: body(j.parent),
                multibody_joint: joint_handles[k].expect("actuated joints are multibody joints"),
                prismatic,
                effort: limit.effort,
                velocity_limit: limit.velocity,
                friction: JointDynamics {
                    friction: j.dynamics.friction * options.joint_friction_scale,
                    damping: j.dynamics.damping * options.joint_damping_scale,
                },
            });
        }
    }
    actuators
}
