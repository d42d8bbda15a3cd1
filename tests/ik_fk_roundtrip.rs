//! Identity: a pose within the rig's limits survives inverse kinematics (eqs. 2.6,
//! 2.7) followed by Newton–Raphson forward kinematics, to 1e-9 in metres and radians.

mod common;

use nalgebra::Vector6;
use proptest::prelude::*;
use twin::model::kinematics;

const ROUND_TRIP: f64 = 1e-9;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    #[test]
    fn ik_then_fk_returns_the_pose_from_home(
        px in -0.06..0.06f64, py in -0.06..0.06f64, pz in -0.09..0.09f64,
        roll in -0.15..0.15f64, pitch in -0.15..0.15f64, yaw in -0.3..0.3f64,
    ) {
        let model = common::sp100d();
        let g = &model.geometry;
        let pose = g.home.offset_by(&Vector6::new(px, py, pz, roll, pitch, yaw));
        let q = kinematics::inverse(g, &pose);
        prop_assert_eq!(kinematics::actuated(g, &pose), q.q());
        prop_assume!(kinematics::check_limits(&model, &q).is_ok());
        let solution = kinematics::forward(g, &q.q(), &g.home).unwrap();
        let error = (solution.pose.to_vector() - pose.to_vector()).amax();
        prop_assert!(error <= ROUND_TRIP, "pose error {error:e} after {} iterations", solution.iterations);
        prop_assert!(solution.residual <= kinematics::FK_TOLERANCE);
    }

    #[test]
    fn fk_from_a_nearby_pose_converges_in_few_iterations(
        px in -0.05..0.05f64, py in -0.05..0.05f64, pz in -0.05..0.05f64,
        roll in -0.1..0.1f64, pitch in -0.1..0.1f64, yaw in -0.1..0.1f64,
    ) {
        let model = common::sp100d();
        let g = &model.geometry;
        let pose = g.home.offset_by(&Vector6::new(px, py, pz, roll, pitch, yaw));
        // A previous sample 10 ms earlier at 0.1 m/s and 0.35 rad/s.
        let guess = pose.offset_by(&Vector6::new(1e-3, -1e-3, 1e-3, 3.5e-3, -3.5e-3, 3.5e-3));
        let solution = kinematics::forward(g, &kinematics::inverse(g, &pose).q(), &guess).unwrap();
        prop_assert!((solution.pose.to_vector() - pose.to_vector()).amax() <= ROUND_TRIP);
        prop_assert!(solution.iterations <= 4, "{} iterations", solution.iterations);
    }
}
