//! URDF → [`RigModel`]: urdf-rs reads the standard elements, one roxmltree pass reads
//! the `<twin:ball_constraint>` extension and gives every error its line number.
//!
//! This file reads: the document, its links and joints, in tree order. `check.rs`
//! checks the document before it is read (numbers, required elements, the extension's
//! element names); `legs.rs` finds the three legs in the tree, their closures and the
//! geometry the kinematics uses.

mod check;
mod legs;
mod source;

use check::{check_extension_elements, check_structure, interference_clearance};
use legs::{Home, closures, geometry, leg_joints, leg_trees, order_tree, tree_ball};
pub use source::TWIN_URDF_NS;
use source::{Source, isometry};

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Unit, Vector3};

use super::rig::{Joint, JointDynamics, JointKind, JointLimit, Link, ModelError, RigModel};

impl RigModel {
    /// Reads and validates a URDF file (see [`crate::model`] for the loop-closure convention).
    pub fn load(path: impl AsRef<std::path::Path>) -> Result<Self, ModelError> {
        load(path.as_ref())
    }

    /// Parses and validates URDF text; `source` names it in errors.
    pub fn from_urdf_str(text: &str, source: &str) -> Result<Self, ModelError> {
        parse(text, source)
    }
}

fn load(path: &Path) -> Result<RigModel, ModelError> {
    let source_name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|error| ModelError::Io {
        source_name: source_name.clone(),
        error,
    })?;
    parse(&text, &source_name)
}

fn geometry_numbers(geometry: &urdf_rs::Geometry) -> Vec<f64> {
    match geometry {
        urdf_rs::Geometry::Box { size } => size.0.to_vec(),
        urdf_rs::Geometry::Cylinder { radius, length }
        | urdf_rs::Geometry::Capsule { radius, length } => {
            vec![*radius, *length]
        }
        urdf_rs::Geometry::Sphere { radius } => vec![*radius],
        urdf_rs::Geometry::Mesh { scale, .. } => scale.map(|s| s.0.to_vec()).unwrap_or_default(),
    }
}

fn link(
    src: &Source,
    l: &urdf_rs::Link,
    materials: &[urdf_rs::Material],
) -> Result<Link, ModelError> {
    let i = &l.inertial.inertia;
    let origin = &l.inertial.origin;
    src.finite(
        "link",
        &l.name,
        "inertial origin",
        &[origin.xyz.0, origin.rpy.0].concat(),
    )?;
    src.finite("link", &l.name, "mass", &[l.inertial.mass.value])?;
    src.finite(
        "link",
        &l.name,
        "inertia",
        &[i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    )?;
    for v in &l.visual {
        src.finite(
            "link",
            &l.name,
            "visual origin",
            &[v.origin.xyz.0, v.origin.rpy.0].concat(),
        )?;
        src.finite(
            "link",
            &l.name,
            "visual geometry",
            &geometry_numbers(&v.geometry),
        )?;
    }
    for c in &l.collision {
        src.finite(
            "link",
            &l.name,
            "collision origin",
            &[c.origin.xyz.0, c.origin.rpy.0].concat(),
        )?;
        src.finite(
            "link",
            &l.name,
            "collision geometry",
            &geometry_numbers(&c.geometry),
        )?;
        if matches!(c.geometry, urdf_rs::Geometry::Mesh { .. }) {
            return Err(src.invalid(
                "link",
                &l.name,
                "collision geometry is a mesh; expected box, cylinder, capsule or sphere",
            ));
        }
    }
    let mass_kg = l.inertial.mass.value;
    if mass_kg < 0.0 {
        return Err(src.invalid(
            "link",
            &l.name,
            format!("mass is {mass_kg} kg; expected ≥ 0"),
        ));
    }
    let inertia = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    if mass_kg > 0.0 {
        // A physical inertia tensor: positive definite, principal moments obeying the
        // triangle inequality.
        let moments = inertia.symmetric_eigenvalues();
        let (a, b, c) = (moments[0], moments[1], moments[2]);
        if a.min(b).min(c) <= 0.0 || a > b + c + 1e-12 || b > a + c + 1e-12 || c > a + b + 1e-12 {
            return Err(src.invalid(
                "link",
                &l.name,
                format!("inertia has principal moments {a:.4e}, {b:.4e}, {c:.4e} kg·m²; expected positive values each at most the sum of the other two"),
            ));
        }
    }
    Ok(Link {
        name: l.name.clone(),
        mass_kg,
        link_from_inertial: isometry(origin),
        inertia_kg_m2: inertia,
        // A visual's material named at the robot's top level gets that colour.
        visuals: l
            .visual
            .iter()
            .map(|v| {
                let mut v = v.clone();
                if let Some(m) = v.material.as_mut().filter(|m| m.color.is_none()) {
                    m.color = materials
                        .iter()
                        .find(|g| g.name == m.name)
                        .and_then(|g| g.color.clone());
                }
                v
            })
            .collect(),
        collisions: l
            .collision
            .iter()
            .map(|c| (isometry(&c.origin), c.geometry.clone()))
            .collect(),
    })
}

fn joint(
    src: &Source,
    j: &urdf_rs::Joint,
    link_index: &HashMap<&str, usize>,
) -> Result<Joint, ModelError> {
    let o = &j.origin;
    src.finite("joint", &j.name, "origin", &[o.xyz.0, o.rpy.0].concat())?;
    src.finite("joint", &j.name, "axis", &j.axis.xyz.0)?;
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute => JointKind::Revolute,
        urdf_rs::JointType::Prismatic => JointKind::Prismatic,
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(src.invalid(
                "joint",
                &j.name,
                format!("type {other:?} is not supported; expected revolute, prismatic or fixed"),
            ));
        }
    };
    let find = |role: &str, name: &str| {
        link_index.get(name).copied().ok_or_else(|| {
            src.invalid(
                "joint",
                &j.name,
                format!("{role} link `{name}` does not exist"),
            )
        })
    };
    let (parent, child) = (
        find("parent", &j.parent.link)?,
        find("child", &j.child.link)?,
    );
    let axis = Unit::try_new(Vector3::from(j.axis.xyz.0), 1e-9).ok_or_else(|| {
        src.invalid(
            "joint",
            &j.name,
            "axis is the zero vector; expected a direction",
        )
    })?;
    let limit = if kind == JointKind::Fixed {
        None
    } else {
        let has_limit = src.doc.descendants().any(|n| {
            n.has_tag_name("joint")
                && n.attribute("name") == Some(j.name.as_str())
                && n.children().any(|c| c.has_tag_name("limit"))
        });
        if !has_limit {
            return Err(src.invalid(
                "joint",
                &j.name,
                "has no <limit>; expected lower, upper, effort and velocity",
            ));
        }
        let l = &j.limit;
        src.finite(
            "joint",
            &j.name,
            "limit",
            &[l.lower, l.upper, l.effort, l.velocity],
        )?;
        if !(l.lower <= 0.0 && 0.0 <= l.upper) {
            return Err(src.invalid(
                "joint",
                &j.name,
                format!(
                    "limit [{}, {}] does not contain the home position 0",
                    l.lower, l.upper
                ),
            ));
        }
        if l.acceleration.is_nan() || l.acceleration <= 0.0 {
            return Err(src.invalid(
                "joint",
                &j.name,
                format!("limit acceleration {} must be > 0", l.acceleration),
            ));
        }
        if l.effort < 0.0 || l.velocity <= 0.0 {
            return Err(src.invalid(
                "joint",
                &j.name,
                format!(
                    "limit effort {} must be ≥ 0 (0 for a passive joint) and velocity {} > 0",
                    l.effort, l.velocity
                ),
            ));
        }
        Some(JointLimit {
            joint: j.name.clone(),
            lower: l.lower,
            upper: l.upper,
            effort: l.effort,
            velocity: l.velocity,
            acceleration: l.acceleration,
        })
    };
    let dynamics = dynamics_of(src, j)?;
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        parent_from_joint: isometry(o),
        axis,
        limit,
        dynamics,
    })
}

/// A joint's `<dynamics friction damping>`, zero where absent; both must be ≥ 0.
fn dynamics_of(src: &Source, j: &urdf_rs::Joint) -> Result<JointDynamics, ModelError> {
    let Some(d) = &j.dynamics else {
        return Ok(JointDynamics::default());
    };
    if d.friction < 0.0 || d.damping < 0.0 {
        return Err(src.invalid(
            "joint",
            &j.name,
            format!(
                "<dynamics friction=\"{}\" damping=\"{}\">: expected both ≥ 0",
                d.friction, d.damping
            ),
        ));
    }
    Ok(JointDynamics {
        friction: d.friction,
        damping: d.damping,
    })
}

fn parse(text: &str, source_name: &str) -> Result<RigModel, ModelError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        ModelError::Xml {
            source_name: source_name.to_string(),
            line: pos.row,
            column: pos.col,
            message: e.to_string(),
        }
    })?;
    let src = Source {
        name: source_name,
        doc,
    };
    check_structure(&src)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| ModelError::Urdf {
        source_name: source_name.to_string(),
        message: e.to_string(),
    })?;
    check_extension_elements(&src)?;
    let (links, joints) = read_tree(&src, &robot)?;
    let home = Home::of(&links, &joints);
    let leg_trees = leg_trees(&src, &links, &home)?;
    let ball = tree_ball(&src, &links, &home, &leg_trees)?;
    let (closures, plate_joints_world) = closures(&src, &links, &home, &leg_trees, &ball)?;
    let geometry = geometry(
        &src,
        &robot.name,
        &home,
        &leg_trees,
        &ball,
        plate_joints_world,
    )?;
    let legs = leg_joints(&src, &links, &joints, &leg_trees, ball.plate_link)?;
    Ok(RigModel {
        name: robot.name.clone(),
        interference_clearance_m: interference_clearance(&src)?,
        links,
        joints,
        closures,
        plate_link: ball.plate_link,
        tree_leg: ball.tree_leg,
        legs,
        geometry,
    })
}

/// The links and joints of the URDF, each name once, ordered parents before children.
fn read_tree(src: &Source, robot: &urdf_rs::Robot) -> Result<(Vec<Link>, Vec<Joint>), ModelError> {
    let mut link_index = HashMap::new();
    let mut links = Vec::new();
    for l in &robot.links {
        if link_index.insert(l.name.as_str(), links.len()).is_some() {
            return Err(src.invalid("link", &l.name, "is declared twice"));
        }
        links.push(link(src, l, &robot.materials)?);
    }
    let mut joint_names = HashMap::new();
    let mut joints = Vec::new();
    for j in &robot.joints {
        if joint_names.insert(j.name.as_str(), ()).is_some() {
            return Err(src.invalid("joint", &j.name, "is declared twice"));
        }
        joints.push(joint(src, j, &link_index)?);
    }
    order_tree(src, links, joints)
}
