//! A pose whose joints exceed the URDF's limits is reported with the leg, the joint,
//! the value and the limit it breaks.

mod common;

use nalgebra::Vector6;
use twin::model::kinematics::{self, KinematicsError};

#[test]
fn home_is_within_limits() {
    let model = common::sp100d();
    let g = &model.geometry;
    kinematics::check_limits(&model, &kinematics::inverse(g, &g.home)).unwrap();
}

#[test]
fn a_deep_drop_breaks_the_prismatic_stroke_of_leg_1_first() {
    let model = common::sp100d();
    let g = &model.geometry;
    let pose = g
        .home
        .offset_by(&Vector6::new(0.0, 0.0, -0.2, 0.0, 0.0, 0.0));
    let q = kinematics::inverse(g, &pose);
    match kinematics::check_limits(&model, &q).unwrap_err() {
        KinematicsError::JointLimit {
            leg,
            joint,
            value,
            lower,
            upper,
            unit,
        } => {
            assert_eq!((leg, joint.as_str(), unit), (1, "leg1_prismatic", "m"));
            assert!((value - (q.leg_length_m[0] - g.legs[0].home_length_m)).abs() < 1e-15);
            assert!(value < lower, "{value} < {lower}");
            assert_eq!((lower, upper), (-0.125, 0.125));
        }
        other => panic!("expected a joint-limit error, got {other}"),
    }
}

#[test]
fn a_large_sideways_move_breaks_an_active_revolute() {
    let model = common::sp100d();
    let g = &model.geometry;
    // 280 mm along −Y, 50 mm down swings leg 2 by atan(280/410) ≈ 34° > 30°, while
    // every stroke stays within ±125 mm.
    let q = kinematics::inverse(
        g,
        &g.home
            .offset_by(&Vector6::new(0.0, -0.28, -0.05, 0.0, 0.0, 0.0)),
    );
    let err = kinematics::check_limits(&model, &q).unwrap_err();
    let KinematicsError::JointLimit {
        joint,
        value,
        upper,
        ..
    } = &err
    else {
        panic!("{err}")
    };
    assert!(joint.ends_with("_active") && value > upper, "{err}");
    assert!(err.to_string().contains("leg "), "{err}");
}
