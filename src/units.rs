//! Small things every stage shares: units, gravity and the glam ↔ nalgebra edge.
//!
//! Inside `twin` everything is SI (metres, radians, seconds); millimetres and degrees
//! appear only in file keys and command-line flags whose names say so, converted on
//! load with the factors below. rapier's math is glam's, the rest of `twin` is
//! nalgebra's; the conversions between them live here and nowhere else.

use nalgebra::{Isometry3, Quaternion, UnitQuaternion, Vector3};
use rapier3d_f64::glamx::{DQuat, DVec3};

/// Metres per millimetre.
pub const M_PER_MM: f64 = 1e-3;

/// Standard gravity g₀ (m/s²), the unit of accelerometer ranges and "g" columns.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// Gravity along the base's Z axis that the physics twin applies (m/s²).
pub const GRAVITY_Z_M_S2: f64 = -9.81;

/// A nalgebra vector as glam's.
#[inline]
pub fn to_glam(v: &Vector3<f64>) -> DVec3 {
    DVec3::new(v.x, v.y, v.z)
}

/// A glam vector as nalgebra's.
#[inline]
pub fn to_na(v: DVec3) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// A nalgebra isometry as a rapier (glam) pose.
#[inline]
pub fn pose_to_glam(iso: &Isometry3<f64>) -> rapier3d_f64::math::Pose {
    let q = iso.rotation.quaternion();
    rapier3d_f64::math::Pose::from_parts(
        to_glam(&iso.translation.vector),
        DQuat::from_xyzw(q.i, q.j, q.k, q.w),
    )
}

/// A rapier (glam) pose as a nalgebra isometry.
#[inline]
pub fn pose_to_na(p: &rapier3d_f64::math::Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        to_na(p.translation).into(),
        UnitQuaternion::from_quaternion(Quaternion::new(q.w, q.x, q.y, q.z)),
    )
}
