//! Thesis Fig. 3.3(c–r) (§3, DIGEST §5): forward dynamics of the chapter-3 model
//! (Fig. 3.3(b) parameters) under a 10 N force on prismatic leg 1, leg 2, leg 3, and
//! 10 sin(t) N on all three, read as a perturbation about static equilibrium (the
//! actuators hold their virtual-work forces). The thesis reports trends of Px, Py, Pz;
//! the twin's physics agrees with every trend of cases 1–3, and disagrees with case 4's
//! "periodic" Px and Pz for reasons the regression states.

mod common;

use twin::model::kinematics;
use twin::physics::{SimOptions, SimRig};
use twin::regress::{self, Verdict};

#[test]
fn the_held_rig_stays_put() {
    // The reading's premise: with the static forces alone, nothing moves.
    let model = common::thesis_ch3();
    let home = model.geometry.home;
    let hold = kinematics::static_actuator_forces(&model, &home, -9.81).unwrap();
    let effort: [f64; 6] = std::array::from_fn(|c| hold[c]);
    let mut rig = SimRig::new(&model, &home, SimOptions::default()).unwrap();
    for _ in 0..300 {
        rig.step_with_efforts(&effort).unwrap();
    }
    let drift = (rig.plate_pose().position_m - home.position_m).norm();
    assert!(drift < 1e-6, "the held plate moved {drift:e} m in 0.3 s");
}

#[test]
fn fig_3_3_trends() {
    let rows = regress::chapter3(&common::thesis_ch3()).unwrap();
    assert_eq!(rows.len(), 12);
    let verdict = |case: &str, axis: &str| {
        rows.iter()
            .find(|r| r.quantity.starts_with(&format!("{case} {axis} ")))
            .map(|r| r.verdict.clone())
            .unwrap()
    };
    for case in ["Case 1", "Case 2", "Case 3"] {
        for axis in ["Px", "Py", "Pz"] {
            assert_eq!(
                verdict(case, axis),
                Verdict::Pass,
                "{case} {axis}: {rows:#?}"
            );
        }
    }
    assert_eq!(verdict("Case 4", "Py"), Verdict::Pass);
    assert_eq!(verdict("Case 4", "Px"), Verdict::DocumentedDeviation);
    assert_eq!(verdict("Case 4", "Pz"), Verdict::DocumentedDeviation);
}
