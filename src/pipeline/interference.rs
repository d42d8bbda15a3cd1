//! Part of stage 2 (DIGEST §6): interference between the rig's moving parts. The
//! URDF's `<collision>` shapes of the legs and the plate are placed at each checked
//! pose (from the inverse kinematics) and every pair that may clash is measured with
//! parry3d; a pair closer than the model's clearance (`<twin:interference
//! clearance_m>`) interferes.
//!
//! Pairs that touch by design are not checked: the parts of one leg (the rod runs in its
//! housing) and each leg's rod with the plate (they meet at the spherical joint).

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rapier3d_f64::parry::query;
use rapier3d_f64::parry::shape::SharedShape;

use crate::model::RigModel;
use crate::model::kinematics::{self, Pose};
use crate::units::pose_to_glam;

/// One collision shape of one link.
struct Part {
    link: usize,
    link_from_shape: Isometry3<f64>,
    shape: SharedShape,
    /// Bounding sphere in the shape frame: centre and radius (m).
    bound: (Vector3<f64>, f64),
}

/// The rig's collision shapes and the pairs to check, built once from the model.
pub struct CollisionModel {
    parts: Vec<Part>,
    pairs: Vec<(usize, usize)>,
    /// The model's clearance (m).
    pub clearance_m: f64,
}

/// Two links closer than the clearance at one pose.
#[derive(Clone, Debug, PartialEq)]
pub struct Contact {
    /// Link names.
    pub links: (String, String),
    /// Their distance (m); 0 when they overlap.
    pub distance_m: f64,
}

impl CollisionModel {
    /// Collects the shapes and the pairs that may clash.
    pub fn new(model: &RigModel) -> Self {
        // Which leg each link belongs to (yoke, housing, rod), by walking down from the
        // leg's active joint.
        let mut leg_of = vec![None; model.links.len()];
        for (i, leg) in model.legs.iter().enumerate() {
            let mut link = model
                .joints
                .iter()
                .find(|j| j.name == leg.active.joint)
                .map(|j| j.child);
            while let Some(l) = link {
                leg_of[l] = Some(i);
                if l == leg.rod_link {
                    break;
                }
                link = model.joints.iter().find(|j| j.parent == l).map(|j| j.child);
            }
        }
        let mut parts = Vec::new();
        for (index, link) in model.links.iter().enumerate() {
            if index == 0 {
                continue;
            }
            for (link_from_shape, geometry) in &link.collisions {
                // parry's cylinders and capsules run along y; URDF's along z.
                let z_to_y = UnitQuaternion::from_axis_angle(
                    &Vector3::x_axis(),
                    -std::f64::consts::FRAC_PI_2,
                );
                let along_z = Isometry3::from_parts(Translation3::identity(), z_to_y);
                let (shape, frame) = match geometry {
                    urdf_rs::Geometry::Box { size } => (
                        SharedShape::cuboid(size.0[0] / 2.0, size.0[1] / 2.0, size.0[2] / 2.0),
                        Isometry3::identity(),
                    ),
                    urdf_rs::Geometry::Cylinder { radius, length } => (
                        SharedShape::cylinder(length / 2.0, *radius),
                        along_z.inverse(),
                    ),
                    urdf_rs::Geometry::Capsule { radius, length } => (
                        SharedShape::capsule_z(length / 2.0, *radius),
                        Isometry3::identity(),
                    ),
                    urdf_rs::Geometry::Sphere { radius } => {
                        (SharedShape::ball(*radius), Isometry3::identity())
                    }
                    urdf_rs::Geometry::Mesh { .. } => continue, // refused by the loader
                };
                let sphere = shape.compute_local_bounding_sphere();
                let c = sphere.center();
                parts.push(Part {
                    link: index,
                    link_from_shape: link_from_shape * frame,
                    shape,
                    bound: (Vector3::new(c.x, c.y, c.z), sphere.radius()),
                });
            }
        }
        let mut pairs = Vec::new();
        for a in 0..parts.len() {
            for b in a + 1..parts.len() {
                let (la, lb) = (parts[a].link, parts[b].link);
                let same_leg = leg_of[la].is_some() && leg_of[la] == leg_of[lb];
                let rod_on_plate = |l: usize, other: usize| {
                    other == model.plate_link && model.legs.iter().any(|leg| leg.rod_link == l)
                };
                if la == lb || same_leg || rod_on_plate(la, lb) || rod_on_plate(lb, la) {
                    continue;
                }
                pairs.push((a, b));
            }
        }
        Self {
            parts,
            pairs,
            clearance_m: model.interference_clearance_m,
        }
    }

    /// Number of pairs checked at each pose.
    pub fn pair_count(&self) -> usize {
        self.pairs.len()
    }

    /// Every checked pair closer than the clearance at `pose`.
    pub fn contacts(&self, model: &RigModel, pose: &Pose) -> Vec<Contact> {
        let world = kinematics::link_poses(model, pose);
        let placed: Vec<Isometry3<f64>> = self
            .parts
            .iter()
            .map(|p| world[p.link] * p.link_from_shape)
            .collect();
        let mut out = Vec::new();
        for &(a, b) in &self.pairs {
            let (pa, pb) = (&self.parts[a], &self.parts[b]);
            let centre = |k: usize, p: &Part| placed[k] * nalgebra::Point3::from(p.bound.0);
            let gap = (centre(a, pa) - centre(b, pb)).norm() - pa.bound.1 - pb.bound.1;
            if gap > self.clearance_m {
                continue;
            }
            let d = query::distance(
                &pose_to_glam(&placed[a]),
                pa.shape.as_ref(),
                &pose_to_glam(&placed[b]),
                pb.shape.as_ref(),
            )
            .map(|d| d.distance)
            .unwrap_or(0.0);
            if d < self.clearance_m || (self.clearance_m == 0.0 && d <= 0.0) {
                out.push(Contact {
                    links: (
                        model.links[pa.link].name.clone(),
                        model.links[pb.link].name.clone(),
                    ),
                    distance_m: d,
                });
            }
        }
        out
    }
}
