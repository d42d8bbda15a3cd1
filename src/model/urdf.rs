//! URDF → [`RigModel`]: urdf-rs reads the standard elements, one roxmltree pass reads
//! the `<twin:ball_constraint>` extension and gives every error its line number.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};

use super::pose::Pose;
use super::rig::{
    BallClosure, Geometry, Joint, JointKind, JointLimit, LegJoints, Link, ModelError, RigModel,
};

/// XML namespace of `twin`'s URDF extension elements.
pub const TWIN_URDF_NS: &str = "urn:twin:urdf";

/// Points closer than this coincide (m): closures, axis intersections.
const COINCIDENT_M: f64 = 1e-6;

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

/// Where errors point: the file and its XML tree.
struct Source<'a> {
    name: &'a str,
    doc: roxmltree::Document<'a>,
}

impl Source<'_> {
    /// Line of `<tag name="name">`, 0 when absent.
    fn line_of(&self, tag: &str, name: &str) -> u32 {
        self.doc
            .descendants()
            .find(|n| n.tag_name().name() == tag && n.attribute("name") == Some(name))
            .map_or(0, |n| self.doc.text_pos_at(n.range().start).row)
    }

    fn invalid(&self, tag: &str, name: &str, reason: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            source_name: self.name.to_string(),
            line: self.line_of(tag, name),
            element: format!("{tag} `{name}`"),
            reason: reason.into(),
        }
    }

    fn invalid_at(
        &self,
        node: roxmltree::Node,
        element: String,
        reason: impl Into<String>,
    ) -> ModelError {
        ModelError::Invalid {
            source_name: self.name.to_string(),
            line: self.doc.text_pos_at(node.range().start).row,
            element,
            reason: reason.into(),
        }
    }

    /// Refuses a NaN or infinite number in `field` of `<tag name>`.
    fn finite(&self, tag: &str, name: &str, field: &str, values: &[f64]) -> Result<(), ModelError> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.invalid(
                tag,
                name,
                format!("{field} has the non-finite value {v}; expected a finite number"),
            )),
            None => Ok(()),
        }
    }
}

fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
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
    Ok(Joint {
        name: j.name.clone(),
        kind,
        parent,
        child,
        parent_from_joint: isometry(o),
        axis,
        limit,
    })
}

/// Orders links and joints breadth-first from the single root, refusing forests and
/// links with two parents.
fn order_tree(
    src: &Source,
    links: Vec<Link>,
    joints: Vec<Joint>,
) -> Result<(Vec<Link>, Vec<Joint>), ModelError> {
    let mut parent_joint: Vec<Option<usize>> = vec![None; links.len()];
    for (k, j) in joints.iter().enumerate() {
        if let Some(other) = parent_joint[j.child] {
            return Err(src.invalid(
                "joint",
                &j.name,
                format!("link `{}` already has parent joint `{}`; URDF is a tree (declare loops with <twin:ball_constraint>)", links[j.child].name, joints[other].name),
            ));
        }
        parent_joint[j.child] = Some(k);
    }
    let roots: Vec<usize> = (0..links.len())
        .filter(|&l| parent_joint[l].is_none())
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        _ => {
            let names: Vec<&str> = roots.iter().map(|&r| links[r].name.as_str()).collect();
            return Err(ModelError::Invalid {
                source_name: src.name.to_string(),
                line: src
                    .doc
                    .text_pos_at(src.doc.root_element().range().start)
                    .row,
                element: "robot".into(),
                reason: format!(
                    "expected one root link (the base), found {}: {names:?}",
                    names.len()
                ),
            });
        }
    };
    let mut link_order = vec![root];
    let mut joint_order = Vec::new();
    let mut k = 0;
    while k < link_order.len() {
        let parent = link_order[k];
        for (ji, j) in joints.iter().enumerate() {
            if j.parent == parent {
                joint_order.push(ji);
                link_order.push(j.child);
            }
        }
        k += 1;
    }
    if link_order.len() != links.len() {
        let lost = (0..links.len())
            .find(|l| !link_order.contains(l))
            .unwrap_or(0);
        return Err(src.invalid(
            "link",
            &links[lost].name,
            "is not reachable from the base (a loop in the tree?)",
        ));
    }
    let mut new_index = vec![0; links.len()];
    for (new, &old) in link_order.iter().enumerate() {
        new_index[old] = new;
    }
    let joints = joint_order
        .iter()
        .map(|&ji| {
            let mut j = joints[ji].clone();
            j.parent = new_index[j.parent];
            j.child = new_index[j.child];
            j
        })
        .collect();
    let mut slots: Vec<Option<Link>> = links.into_iter().map(Some).collect();
    let links = link_order
        .iter()
        .map(|&old| slots[old].take().expect("each link once"))
        .collect();
    Ok((links, joints))
}

/// The parsed `<twin:ball_constraint>` before it is matched to a leg.
struct DeclaredClosure<'a> {
    node: roxmltree::Node<'a, 'a>,
    name: String,
    body_a: (String, Vector3<f64>),
    body_b: (String, Vector3<f64>),
}

fn declared_closures<'a>(src: &'a Source<'a>) -> Result<Vec<DeclaredClosure<'a>>, ModelError> {
    let mut out = Vec::new();
    for node in src
        .doc
        .descendants()
        .filter(|n| n.has_tag_name((TWIN_URDF_NS, "ball_constraint")))
    {
        let name = node.attribute("name").unwrap_or("").to_string();
        let element = format!("twin:ball_constraint `{name}`");
        let body = |tag: &str| -> Result<(String, Vector3<f64>), ModelError> {
            let b = node
                .children()
                .find(|c| c.has_tag_name((TWIN_URDF_NS, tag)))
                .ok_or_else(|| {
                    src.invalid_at(
                        node,
                        element.clone(),
                        format!("has no <twin:{tag} link=\"…\" xyz=\"…\"/>"),
                    )
                })?;
            let link = b.attribute("link").ok_or_else(|| {
                src.invalid_at(
                    b,
                    element.clone(),
                    format!("<twin:{tag}> has no link attribute"),
                )
            })?;
            let xyz_text = b.attribute("xyz").unwrap_or("0 0 0");
            let xyz: Vec<f64> = xyz_text
                .split_whitespace()
                .map(|s| s.parse::<f64>())
                .collect::<Result<_, _>>()
                .map_err(|_| {
                    src.invalid_at(
                        b,
                        element.clone(),
                        format!("<twin:{tag}> xyz=\"{xyz_text}\" is not three numbers"),
                    )
                })?;
            match xyz.as_slice() {
                [x, y, z] if xyz.iter().all(|v| v.is_finite()) => {
                    Ok((link.to_string(), Vector3::new(*x, *y, *z)))
                }
                _ => Err(src.invalid_at(
                    b,
                    element.clone(),
                    format!("<twin:{tag}> xyz=\"{xyz_text}\" must be three finite numbers"),
                )),
            }
        };
        out.push(DeclaredClosure {
            node,
            name: name.clone(),
            body_a: body("body_a")?,
            body_b: body("body_b")?,
        });
    }
    Ok(out)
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

/// URDF's numeric attributes and how many numbers each holds.
const NUMERIC_ATTRIBUTES: [(&str, &str, usize); 20] = [
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
];

/// What urdf-rs reads without a line number, checked first with one: every joint has a
/// name, a type and its `<parent link>` and `<child link>`, every link a name, and every
/// numeric attribute exactly its count of finite numbers (urdf-rs read `xyz="a 0 0
/// -0.05"` as three numbers and dropped the `a`).
fn check_structure(src: &Source) -> Result<(), ModelError> {
    for node in src.doc.descendants().filter(|n| n.is_element()) {
        let tag = node.tag_name().name();
        let label = || match node.attribute("name") {
            Some(name) => format!("{tag} `{name}`"),
            None => format!("<{tag}>"),
        };
        let parent_is_robot = node
            .parent_element()
            .is_some_and(|p| p.tag_name().name() == "robot");
        if parent_is_robot && (tag == "link" || tag == "joint") && node.attribute("name").is_none()
        {
            return Err(src.invalid_at(node, label(), "has no `name`; expected a name"));
        }
        if parent_is_robot && tag == "joint" {
            if node.attribute("type").is_none() {
                return Err(src.invalid_at(node, label(), "has no `type`; expected revolute, prismatic, fixed, continuous, floating or planar"));
            }
            for child in ["parent", "child"] {
                let named = node
                    .children()
                    .any(|c| c.tag_name().name() == child && c.attribute("link").is_some());
                if !named {
                    return Err(src.invalid_at(
                        node,
                        label(),
                        format!("has no <{child} link=\"…\"/>; expected one"),
                    ));
                }
            }
        }
        for (element, attribute, count) in NUMERIC_ATTRIBUTES {
            if tag != element {
                continue;
            }
            let Some(value) = node.attribute(attribute) else {
                continue;
            };
            let numbers: Vec<Option<f64>> = value
                .split_whitespace()
                .map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()))
                .collect();
            if numbers.len() != count || numbers.iter().any(Option::is_none) {
                let owner = node
                    .ancestors()
                    .skip(1)
                    .find(|a| a.attribute("name").is_some() && a.tag_name().name() != "robot")
                    .map_or_else(label, |a| {
                        format!(
                            "{} `{}`",
                            a.tag_name().name(),
                            a.attribute("name").unwrap_or("")
                        )
                    });
                return Err(src.invalid_at(
                    node,
                    owner,
                    format!(
                        "<{tag} {attribute}=\"{value}\">: expected {count} finite number{}",
                        if count == 1 { "" } else { "s" }
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// The elements of `twin`'s extension: the closure, its two bodies, the clearance.
const TWIN_ELEMENTS: [&str; 4] = ["ball_constraint", "body_a", "body_b", "interference"];

/// Refuses an element in `twin`'s namespace that the loader does not read (a misspelt
/// `<twin:ball_constrant>` was skipped silently, and the leg left open), naming its
/// line and the element it most likely meant.
fn check_extension_elements(src: &Source) -> Result<(), ModelError> {
    for node in src.doc.descendants().filter(|n| n.is_element()) {
        if node.tag_name().namespace() != Some(TWIN_URDF_NS) {
            continue;
        }
        let name = node.tag_name().name();
        if TWIN_ELEMENTS.contains(&name) {
            continue;
        }
        let closest = TWIN_ELEMENTS
            .iter()
            .min_by_key(|known| strsim::damerau_levenshtein(name, known))
            .expect("known elements");
        return Err(src.invalid_at(
            node,
            format!("twin:{name}"),
            format!(
                "is not an element of the twin extension ({TWIN_URDF_NS}); expected one of {}; did you mean <twin:{closest}>?",
                TWIN_ELEMENTS.map(|e| format!("<twin:{e}>")).join(", ")
            ),
        ));
    }
    Ok(())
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

/// The tree at its home configuration, every joint at zero.
struct Home<'a> {
    joints: &'a [Joint],
    world_from_link: Vec<Isometry3<f64>>,
    world_from_joint: Vec<Isometry3<f64>>,
}

impl<'a> Home<'a> {
    fn of(links: &[Link], joints: &'a [Joint]) -> Self {
        let mut world_from_link = vec![Isometry3::identity(); links.len()];
        let mut world_from_joint = vec![Isometry3::identity(); joints.len()];
        for (k, j) in joints.iter().enumerate() {
            world_from_joint[k] = world_from_link[j.parent] * j.parent_from_joint;
            world_from_link[j.child] = world_from_joint[k];
        }
        Self {
            joints,
            world_from_link,
            world_from_joint,
        }
    }

    /// Joint `k`'s axis in world axes.
    fn axis(&self, k: usize) -> Unit<Vector3<f64>> {
        Unit::new_normalize(self.world_from_joint[k].rotation * self.joints[k].axis.into_inner())
    }

    /// Joint `k`'s origin in the world (m).
    fn origin(&self, k: usize) -> Vector3<f64> {
        self.world_from_joint[k].translation.vector
    }

    /// The joints whose parent is `link`.
    fn children(&self, link: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == link)
            .map(|(k, _)| k)
    }

    /// The one child joint of `link`, of `kind`, or an error naming the leg's `role`.
    fn single_child(
        &self,
        src: &Source,
        links: &[Link],
        link: usize,
        kind: JointKind,
        role: &str,
    ) -> Result<usize, ModelError> {
        let found: Vec<usize> = self.children(link).collect();
        match found.as_slice() {
            [k] if self.joints[*k].kind == kind => Ok(*k),
            _ => Err(src.invalid(
                "link",
                &links[link].name,
                format!(
                    "expected exactly one child joint, the leg's {role} ({kind:?}); found {}",
                    found.len()
                ),
            )),
        }
    }
}

/// One leg's joints in the tree, and its rod link.
struct LegTree {
    active: usize,
    passive: usize,
    prismatic: usize,
    rod: usize,
}

/// The legs: the base's three revolute children, ordered by name, each followed by a
/// passive revolute and a prismatic joint.
fn leg_trees(src: &Source, links: &[Link], home: &Home) -> Result<Vec<LegTree>, ModelError> {
    let joints = home.joints;
    let mut actives: Vec<usize> = home.children(0).collect();
    actives.sort_by(|&a, &b| joints[a].name.cmp(&joints[b].name));
    if actives.len() != 3
        || actives
            .iter()
            .any(|&k| joints[k].kind != JointKind::Revolute)
    {
        return Err(src.invalid("link", &links[0].name, format!("the base must carry three revolute joints (the legs' active revolutes); found {} joints", actives.len())));
    }
    let mut leg_trees = Vec::new();
    for &active in &actives {
        let passive = home.single_child(
            src,
            links,
            joints[active].child,
            JointKind::Revolute,
            "passive revolute",
        )?;
        let prismatic = home.single_child(
            src,
            links,
            joints[passive].child,
            JointKind::Prismatic,
            "prismatic joint",
        )?;
        leg_trees.push(LegTree {
            active,
            passive,
            prismatic,
            rod: joints[prismatic].child,
        });
    }
    Ok(leg_trees)
}

/// The tree leg's spherical joint: which leg, the plate it carries, and the point where
/// its three revolutes meet.
struct TreeBall {
    tree_leg: usize,
    plate_link: usize,
    centre_m: Vector3<f64>,
}

/// The tree leg: its rod carries the plate through three revolutes meeting in a point,
/// with massless links between them and axes not coplanar.
fn tree_ball(
    src: &Source,
    links: &[Link],
    home: &Home,
    leg_trees: &[LegTree],
) -> Result<TreeBall, ModelError> {
    let joints = home.joints;
    let tree_legs: Vec<usize> = (0..3)
        .filter(|&i| home.children(leg_trees[i].rod).next().is_some())
        .collect();
    let tree_leg = match tree_legs.as_slice() {
        [i] => *i,
        _ => {
            return Err(src.invalid(
                "link",
                &links[0].name,
                format!(
                    "exactly one leg's rod must carry the plate in the tree; {} do",
                    tree_legs.len()
                ),
            ));
        }
    };
    let rod = leg_trees[tree_leg].rod;
    let revolute = JointKind::Revolute;
    let ball1 = home.single_child(src, links, rod, revolute, "first spherical-joint revolute")?;
    let ball2 = home.single_child(
        src,
        links,
        joints[ball1].child,
        revolute,
        "second spherical-joint revolute",
    )?;
    let ball3 = home.single_child(
        src,
        links,
        joints[ball2].child,
        revolute,
        "third spherical-joint revolute",
    )?;
    let centre_m = home.origin(ball1);
    for k in [ball1, ball2, ball3] {
        let miss = (centre_m - home.origin(k)).cross(&home.axis(k)).norm();
        if miss > COINCIDENT_M {
            return Err(src.invalid("joint", &joints[k].name, format!(
                "axis passes {:.3} mm from the spherical joint's centre; the three revolutes of a spherical joint must meet in one point",
                miss * 1e3
            )));
        }
    }
    for link_between in [joints[ball1].child, joints[ball2].child] {
        if links[link_between].mass_kg != 0.0 {
            return Err(src.invalid(
                "link",
                &links[link_between].name,
                "lies inside a spherical joint and must be massless (no <inertial>)",
            ));
        }
    }
    if home
        .axis(ball1)
        .dot(&home.axis(ball2).cross(&home.axis(ball3)))
        .abs()
        < 1e-3
    {
        return Err(src.invalid(
            "joint",
            &joints[ball1].name,
            "the spherical joint's three axes are coplanar at home (gimbal lock)",
        ));
    }
    Ok(TreeBall {
        tree_leg,
        plate_link: joints[ball3].child,
        centre_m,
    })
}

/// The declared closures of the two legs the tree leaves open, each met at home, and
/// the three top joints T_i in the world (m).
fn closures(
    src: &Source,
    links: &[Link],
    home: &Home,
    leg_trees: &[LegTree],
    ball: &TreeBall,
) -> Result<(Vec<BallClosure>, [Vector3<f64>; 3]), ModelError> {
    let world_from_plate = home.world_from_link[ball.plate_link];
    let mut plate_joints_world = [Vector3::zeros(); 3];
    plate_joints_world[ball.tree_leg] = ball.centre_m;
    let mut closures = Vec::new();
    let declared = declared_closures(src)?;
    for (i, leg) in leg_trees.iter().enumerate() {
        if i == ball.tree_leg {
            continue;
        }
        let rod_name = &links[leg.rod].name;
        let plate_name = &links[ball.plate_link].name;
        let matching: Vec<&DeclaredClosure> = declared
            .iter()
            .filter(|c| &c.body_a.0 == rod_name)
            .collect();
        let c = match matching.as_slice() {
            [c] => *c,
            [] => {
                return Err(src.invalid("link", rod_name, format!(
                    "leg {}'s rod is not closed to the plate: expected a <twin:ball_constraint> (xmlns:twin=\"{TWIN_URDF_NS}\") with body_a link=\"{rod_name}\" and body_b link=\"{plate_name}\"",
                    i + 1
                )));
            }
            _ => {
                return Err(src.invalid(
                    "link",
                    rod_name,
                    "has more than one <twin:ball_constraint>",
                ));
            }
        };
        let element = format!("twin:ball_constraint `{}`", c.name);
        if &c.body_b.0 != plate_name {
            return Err(src.invalid_at(
                c.node,
                element,
                format!(
                    "body_b is `{}`; expected the plate `{plate_name}`",
                    c.body_b.0
                ),
            ));
        }
        let on_rod = home.world_from_link[leg.rod] * Point3::from(c.body_a.1);
        let on_plate = world_from_plate * Point3::from(c.body_b.1);
        let gap = (on_rod - on_plate).norm();
        if gap > COINCIDENT_M {
            return Err(src.invalid_at(c.node, element, format!(
                "the rod's point {:?} and the plate's point {:?} are {:.3} mm apart at home; the closure point must meet the plate",
                on_rod.coords.as_slice(), on_plate.coords.as_slice(), gap * 1e3
            )));
        }
        plate_joints_world[i] = on_rod.coords;
        closures.push(BallClosure {
            name: c.name.clone(),
            rod_link: leg.rod,
            point_on_rod_m: c.body_a.1,
            point_on_plate_m: c.body_b.1,
        });
    }
    for c in &declared {
        if !closures.iter().any(|k| k.name == c.name) {
            return Err(src.invalid_at(
                c.node,
                format!("twin:ball_constraint `{}`", c.name),
                format!(
                    "body_a `{}` is not the rod of a leg that the tree leaves open",
                    c.body_a.0
                ),
            ));
        }
    }
    Ok((closures, plate_joints_world))
}

/// The leg geometry in the thesis's terms: base joints B_i where the active and passive
/// axes meet, prismatic axes along B_i → T_i, top joints in the plate frame, and the
/// home pose.
fn geometry(
    src: &Source,
    robot_name: &str,
    home: &Home,
    leg_trees: &[LegTree],
    ball: &TreeBall,
    plate_joints_world: [Vector3<f64>; 3],
) -> Result<Geometry, ModelError> {
    let joints = home.joints;
    let mut base_joints = [Vector3::zeros(); 3];
    let mut active_axes = [Vector3::z_axis(); 3];
    let mut passive_axes = [Vector3::z_axis(); 3];
    for (i, leg) in leg_trees.iter().enumerate() {
        base_joints[i] = home.origin(leg.active);
        active_axes[i] = home.axis(leg.active);
        passive_axes[i] = home.axis(leg.passive);
        let miss = (home.origin(leg.passive) - base_joints[i]).norm();
        if miss > COINCIDENT_M {
            return Err(src.invalid("joint", &joints[leg.passive].name, format!(
                "sits {:.3} mm from the active revolute's origin; the passive and active axes must meet at B_{}", miss * 1e3, i + 1
            )));
        }
        let along = Unit::new_normalize(plate_joints_world[i] - base_joints[i]);
        let off_leg = home.axis(leg.prismatic).cross(&along).norm();
        if off_leg > 1e-6 {
            return Err(src.invalid("joint", &joints[leg.prismatic].name, format!(
                "axis is {:.4}° off the leg B_{1} → T_{1}; the prismatic joint must run along the leg", off_leg.asin().to_degrees(), i + 1
            )));
        }
    }
    let world_from_plate = home.world_from_link[ball.plate_link];
    let plate_from_world = world_from_plate.inverse();
    let plate_joints = plate_joints_world
        .map(|t| plate_from_world * Point3::from(t))
        .map(|p| p.coords);
    let (roll, pitch, yaw) = world_from_plate.rotation.euler_angles();
    let home_pose = Pose {
        position_m: world_from_plate.translation.vector,
        roll_rad: roll,
        pitch_rad: pitch,
        yaw_rad: yaw,
    };
    Geometry::new(
        base_joints,
        plate_joints,
        active_axes,
        passive_axes,
        home_pose,
    )
    .map_err(|e| src.invalid("robot", robot_name, e.to_string()))
}

/// Each leg's joint limits and indices; refuses a massless rod or plate.
fn leg_joints(
    src: &Source,
    links: &[Link],
    joints: &[Joint],
    leg_trees: &[LegTree],
    plate_link: usize,
) -> Result<[LegJoints; 3], ModelError> {
    let limit_of = |k: usize| {
        joints[k]
            .limit
            .clone()
            .expect("revolute and prismatic joints have limits")
    };
    let legs = [0, 1, 2].map(|i| {
        let leg = &leg_trees[i];
        LegJoints {
            active: limit_of(leg.active),
            passive: limit_of(leg.passive),
            prismatic: limit_of(leg.prismatic),
            rod_link: leg.rod,
            joint_indices: [leg.active, leg.passive, leg.prismatic],
        }
    });
    for leg in &legs {
        // The actuated joints must be able to move the rig: a zero effort or speed
        // limit would make every profile "break a limit" or the servos inert.
        for limit in [&leg.active, &leg.prismatic] {
            for (attribute, value) in [("effort", limit.effort), ("velocity", limit.velocity)] {
                if value.is_nan() || value <= 0.0 {
                    return Err(src.invalid(
                        "joint",
                        &limit.joint,
                        format!(
                            "<limit {attribute}=\"{value}\">: expected > 0 for an actuated joint"
                        ),
                    ));
                }
            }
        }
    }
    for (i, leg) in legs.iter().enumerate() {
        let mass = links[leg.rod_link].mass_kg;
        if mass <= 0.0 {
            return Err(src.invalid(
                "link",
                &links[leg.rod_link].name,
                format!(
                    "leg {}'s rod has mass {mass} kg; expected a real <inertial>",
                    i + 1
                ),
            ));
        }
    }
    if links[plate_link].mass_kg <= 0.0 {
        return Err(src.invalid(
            "link",
            &links[plate_link].name,
            "the plate has no mass; expected a real <inertial>",
        ));
    }
    Ok(legs)
}

/// `<twin:interference clearance_m>`: links closer than this interfere (m; 0 when absent).
fn interference_clearance(src: &Source) -> Result<f64, ModelError> {
    let clearance = src
        .doc
        .descendants()
        .find(|n| n.has_tag_name((TWIN_URDF_NS, "interference")));
    match clearance {
        None => Ok(0.0),
        Some(node) => {
            let text = node.attribute("clearance_m").unwrap_or("");
            match text.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
                _ => Err(src.invalid_at(
                    node,
                    "twin:interference".into(),
                    format!("clearance_m=\"{text}\" must be a finite distance ≥ 0 in metres"),
                )),
            }
        }
    }
}
