//! The rig model and what is computed from it alone: the immutable [`RigModel`] read
//! from a URDF (its types in `rig.rs`, its loader in `urdf.rs`), the plate [`Pose`], the
//! [`kinematics`] (IK, Jacobian, FK, limit checks) and the geometry [`calibrate`]ion
//! against reference IK cases. Nothing here holds changing state.

pub mod calibrate;
pub mod kinematics;
mod pose;
mod rig;
mod urdf;

pub use pose::Pose;
pub use rig::*;
pub use urdf::TWIN_URDF_NS;
