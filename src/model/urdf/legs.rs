//! The tree read as the rig: links in tree order, the declared ball closures, the home
//! pose, the three legs with their joints, each leg's closure to the top plate and the
//! geometry the kinematics uses (base and plate joints, home height).

use nalgebra::{Isometry3, Point3, Unit, Vector3};

use super::source::{COINCIDENT_M, Source, TWIN_URDF_NS};
use crate::model::pose::Pose;
use crate::model::rig::{BallClosure, Geometry, Joint, JointKind, LegJoints, Link, ModelError};

/// Orders links and joints breadth-first from the single root, refusing forests and
/// links with two parents.
pub(super) fn order_tree(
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
pub(super) struct DeclaredClosure<'a> {
    pub(super) node: roxmltree::Node<'a, 'a>,
    pub(super) name: String,
    pub(super) body_a: (String, Vector3<f64>),
    pub(super) body_b: (String, Vector3<f64>),
}

pub(super) fn declared_closures<'a>(
    src: &'a Source<'a>,
) -> Result<Vec<DeclaredClosure<'a>>, ModelError> {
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

/// The tree at its home configuration, every joint at zero.
pub(super) struct Home<'a> {
    pub(super) joints: &'a [Joint],
    pub(super) world_from_link: Vec<Isometry3<f64>>,
    pub(super) world_from_joint: Vec<Isometry3<f64>>,
}

impl<'a> Home<'a> {
    pub(super) fn of(links: &[Link], joints: &'a [Joint]) -> Self {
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
    pub(super) fn axis(&self, k: usize) -> Unit<Vector3<f64>> {
        Unit::new_normalize(self.world_from_joint[k].rotation * self.joints[k].axis.into_inner())
    }

    /// Joint `k`'s origin in the world (m).
    pub(super) fn origin(&self, k: usize) -> Vector3<f64> {
        self.world_from_joint[k].translation.vector
    }

    /// The joints whose parent is `link`.
    pub(super) fn children(&self, link: usize) -> impl Iterator<Item = usize> + '_ {
        self.joints
            .iter()
            .enumerate()
            .filter(move |(_, j)| j.parent == link)
            .map(|(k, _)| k)
    }

    /// The one child joint of `link`, of `kind`, or an error naming the leg's `role`.
    pub(super) fn single_child(
        &self,
        src: &Source,
        links: &[Link],
        link: usize,
        kind: JointKind,
        role: &str,
    ) -> Result<usize, ModelError> {
        let found: Vec<usize> = self.children(link).collect();
        let message = match found.as_slice() {
            [k] if self.joints[*k].kind == kind => return Ok(*k),
            [k] => format!(
                "expected one child joint, the leg's {role} ({kind:?}); found joint `{}` of type {:?}",
                self.joints[*k].name, self.joints[*k].kind
            ),
            _ => format!(
                "expected exactly one child joint, the leg's {role} ({kind:?}); found {}",
                found.len()
            ),
        };
        Err(src.invalid("link", &links[link].name, message))
    }
}

/// One leg's joints in the tree, and its rod link.
pub(super) struct LegTree {
    pub(super) active: usize,
    pub(super) passive: usize,
    pub(super) prismatic: usize,
    pub(super) rod: usize,
}

/// The legs: the base's three revolute children, ordered by name, each followed by a
/// passive revolute and a prismatic joint.
pub(super) fn leg_trees(
    src: &Source,
    links: &[Link],
    home: &Home,
) -> Result<Vec<LegTree>, ModelError> {
    let joints = home.joints;
    let mut actives: Vec<usize> = home.children(0).collect();
    actives.sort_by(|&a, &b| joints[a].name.cmp(&joints[b].name));
    if let Some(&k) = actives
        .iter()
        .find(|&&k| joints[k].kind != JointKind::Revolute)
    {
        return Err(src.invalid(
            "joint",
            &joints[k].name,
            format!(
                "a child of the base `{}` must be a leg's active revolute; found type {:?}",
                links[0].name, joints[k].kind
            ),
        ));
    }
    if actives.len() != 3 {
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
pub(super) struct TreeBall {
    pub(super) tree_leg: usize,
    pub(super) plate_link: usize,
    pub(super) centre_m: Vector3<f64>,
}

/// The tree leg: its rod carries the plate through three revolutes meeting in a point,
/// with massless links between them and axes not coplanar.
pub(super) fn tree_ball(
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
pub(super) fn closures(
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
pub(super) fn geometry(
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
pub(super) fn leg_joints(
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
    // The simulation drives friction through the actuated joints only: a passive
    // joint's would be silently lost.
    let actuated: Vec<usize> = leg_trees
        .iter()
        .flat_map(|l| [l.active, l.prismatic])
        .collect();
    if let Some(j) = joints
        .iter()
        .enumerate()
        .find(|(k, j)| j.dynamics.any() && !actuated.contains(k))
        .map(|(_, j)| j)
    {
        return Err(src.invalid(
            "joint",
            &j.name,
            format!(
                "<dynamics friction=\"{}\" damping=\"{}\"> on a passive joint: the twin simulates the friction of the six actuated joints only; expected 0 or no <dynamics>",
                j.dynamics.friction, j.dynamics.damping
            ),
        ));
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
