//! The URDF checked before it is read: every numeric attribute a number and finite, the
//! structure the rig needs (one root, one parent per link, limits on every moving
//! joint), no element of the `twin:` namespace it does not read, and the interference
//! clearance.

use super::source::{Source, TWIN_URDF_NS};
use crate::model::rig::ModelError;

/// URDF's numeric attributes and how many numbers each holds.
pub(super) const NUMERIC_ATTRIBUTES: [(&str, &str, usize); 20] = [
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
pub(super) fn check_structure(src: &Source) -> Result<(), ModelError> {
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
pub(super) const TWIN_ELEMENTS: [&str; 4] = ["ball_constraint", "body_a", "body_b", "interference"];

/// Refuses an element in `twin`'s namespace that the loader does not read (a misspelt
/// `<twin:ball_constrant>` was skipped silently, and the leg left open), naming its
/// line and the element it most likely meant.
pub(super) fn check_extension_elements(src: &Source) -> Result<(), ModelError> {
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

/// `<twin:interference clearance_m>`: links closer than this interfere (m; 0 when absent).
pub(super) fn interference_clearance(src: &Source) -> Result<f64, ModelError> {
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
