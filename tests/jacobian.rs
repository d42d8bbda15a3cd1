//! The velocity Jacobian J = ∂q/∂X (thesis eqs. 2.9, 2.10) in closed form equals the
//! central finite difference of the inverse kinematics (eqs. 2.6, 2.7), and its
//! condition number flags singular poses.

mod common;

use nalgebra::{Matrix6, Vector3, Vector6};
use proptest::prelude::*;
use twin::model::Geometry;
use twin::model::kinematics::{self, KinematicsError, Pose};

/// Central differences with this step in m and rad have truncation error ~h² and
/// round-off ~ε/h: about 1e-9 relative.
const STEP: f64 = 1e-6;
const AGREEMENT: f64 = 1e-7;

fn finite_difference(geometry: &Geometry, pose: &Pose) -> Matrix6<f64> {
    let mut j = Matrix6::zeros();
    for col in 0..6 {
        let mut dx = Vector6::zeros();
        dx[col] = STEP;
        let plus = kinematics::inverse(geometry, &pose.offset_by(&dx)).q();
        let minus = kinematics::inverse(geometry, &pose.offset_by(&-dx)).q();
        j.set_column(col, &((plus - minus) / (2.0 * STEP)));
    }
    j
}

proptest! {
    #[test]
    fn closed_form_matches_finite_differences(
        px in -0.08..0.08f64, py in -0.08..0.08f64, pz in -0.08..0.08f64,
        roll in -0.2..0.2f64, pitch in -0.2..0.2f64, yaw in -0.2..0.2f64,
    ) {
        for model in [common::sp100d(), common::thesis_ch3()] {
            let g = &model.geometry;
            let pose = g.home.offset_by(&Vector6::new(px, py, pz, roll, pitch, yaw));
            let closed = kinematics::jacobian(g, &pose);
            let numeric = finite_difference(g, &pose);
            let error = (closed - numeric).amax();
            prop_assert!(error <= AGREEMENT * closed.amax().max(1.0), "max |J − J_fd| = {error:e}\n{closed}\n{numeric}");
        }
    }
}

#[test]
fn home_is_well_conditioned() {
    for model in [common::sp100d(), common::thesis_ch3()] {
        let g = &model.geometry;
        let c = kinematics::condition_number(g, &kinematics::jacobian(g, &g.home));
        assert!(c.is_finite() && c < 10.0, "condition number at home {c}");
    }
}

/// A plate shrunk to a point cannot be turned by its legs: the rotation columns of J
/// vanish and forward kinematics must refuse rather than return a pose.
#[test]
fn forward_kinematics_refuses_a_singular_pose() {
    let model = common::sp100d();
    let g = &model.geometry;
    let point_plate = Geometry::new(
        g.legs.each_ref().map(|l| l.base_joint_m),
        [Vector3::zeros(); 3],
        g.legs.each_ref().map(|l| l.active_axis),
        g.legs
            .each_ref()
            .map(|l| nalgebra::Unit::new_normalize(Vector3::z().cross(&l.active_axis))),
        g.home,
    )
    .unwrap();
    let j = kinematics::jacobian(&point_plate, &point_plate.home);
    assert!(kinematics::condition_number(&point_plate, &j) > kinematics::MAX_CONDITION_NUMBER);
    let q = kinematics::inverse(&point_plate, &point_plate.home).q();
    let err = kinematics::forward(
        &point_plate,
        &(q + Vector6::repeat(1e-3)),
        &point_plate.home,
    )
    .unwrap_err();
    assert!(matches!(err, KinematicsError::Singular { .. }), "{err}");
}

/// Legs of 50 mm cannot reach a plate whose joints sit 100 mm inside the base joints:
/// Newton has no solution to find and must say so instead of returning a pose.
#[test]
fn forward_kinematics_refuses_joint_values_no_pose_has() {
    let model = common::sp100d();
    let g = &model.geometry;
    let target = Vector6::new(0.05, 0.05, 0.05, 0.0, 0.0, 0.0);
    let err = kinematics::forward(g, &target, &g.home).unwrap_err();
    assert!(
        matches!(
            err,
            KinematicsError::FkNotConverged { .. } | KinematicsError::Singular { .. }
        ),
        "{err}"
    );
}
