//! The plate's pose: centre position and 3-2-1 Euler angles (thesis eq. 2.1, DIGEST §3).

use nalgebra::{Rotation3, Vector3, Vector6};

/// Pose of the top plate: centre position in the base frame and 3-2-1 Euler angles
/// (DIGEST §3). Metres and radians.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Plate centre P, measured from the base centre, in base axes (m).
    pub position_m: Vector3<f64>,
    /// Roll α about the plate's x'' axis (rad).
    pub roll_rad: f64,
    /// Pitch β about y' (rad).
    pub pitch_rad: f64,
    /// Yaw γ about Z (rad).
    pub yaw_rad: f64,
}

impl Pose {
    /// The pose vector X = [Px Py Pz α β γ] (eq. 2.5).
    pub fn to_vector(&self) -> Vector6<f64> {
        let p = self.position_m;
        Vector6::new(p.x, p.y, p.z, self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// Inverse of [`Pose::to_vector`].
    pub fn from_vector(x: &Vector6<f64>) -> Self {
        Self {
            position_m: Vector3::new(x[0], x[1], x[2]),
            roll_rad: x[3],
            pitch_rad: x[4],
            yaw_rad: x[5],
        }
    }

    /// `base_from_plate` rotation R = Rz(γ) Ry(β) Rx(α) (eq. 2.1).
    pub fn rotation(&self) -> Rotation3<f64> {
        Rotation3::from_euler_angles(self.roll_rad, self.pitch_rad, self.yaw_rad)
    }

    /// A pose change written in millimetres and degrees, [ΔPx ΔPy ΔPz (mm), Δα Δβ Δγ
    /// (deg)], in SI: metres and radians.
    pub fn change_from_mm_deg(v: [f64; 6]) -> Vector6<f64> {
        Vector6::new(
            v[0] * 1e-3,
            v[1] * 1e-3,
            v[2] * 1e-3,
            v[3].to_radians(),
            v[4].to_radians(),
            v[5].to_radians(),
        )
    }

    /// This pose displaced by `delta` = [ΔPx ΔPy ΔPz Δα Δβ Δγ] (m, rad).
    pub fn offset_by(&self, delta: &Vector6<f64>) -> Self {
        Self::from_vector(&(self.to_vector() + delta))
    }
}
