//! The URDF document as the loader holds it: its text parsed twice (urdf-rs for the
//! standard elements, roxmltree for the `twin:` extension and the line numbers), the
//! errors located at their element's line, and the conversions every part of the
//! loader shares.

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::model::rig::ModelError;

/// XML namespace of `twin`'s URDF extension elements.
pub const TWIN_URDF_NS: &str = "urn:twin:urdf";

/// Points closer than this coincide (m): closures, axis intersections.
pub(super) const COINCIDENT_M: f64 = 1e-6;

/// Where errors point: the file and its XML tree.
pub(super) struct Source<'a> {
    pub(super) name: &'a str,
    pub(super) doc: roxmltree::Document<'a>,
}

impl Source<'_> {
    /// Line of `<tag name="name">`, 0 when absent.
    pub(super) fn line_of(&self, tag: &str, name: &str) -> u32 {
        self.doc
            .descendants()
            .find(|n| n.tag_name().name() == tag && n.attribute("name") == Some(name))
            .map_or(0, |n| self.doc.text_pos_at(n.range().start).row)
    }

    pub(super) fn invalid(&self, tag: &str, name: &str, reason: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            source_name: self.name.to_string(),
            line: self.line_of(tag, name),
            element: format!("{tag} `{name}`"),
            reason: reason.into(),
        }
    }

    pub(super) fn invalid_at(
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
    pub(super) fn finite(
        &self,
        tag: &str,
        name: &str,
        field: &str,
        values: &[f64],
    ) -> Result<(), ModelError> {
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

pub(super) fn isometry(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [roll, pitch, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(roll, pitch, yaw),
    )
}
