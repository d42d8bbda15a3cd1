//! The physics twin (module `twin::physics`): the closed-chain rig as a rapier
//! multibody built from the URDF. It assembles at any reachable pose with every
//! closure met; held still under gravity its settled actuator forces equal an
//! independent virtual-work analysis of the whole mechanism (DIGEST §5's
//! Jᵀτ = generalized gravity, eqs. 3.36–3.41); the forward kinematics of its simulated
//! encoders reproduces its simulated plate; and bad options are refused before any step.

mod common;

use nalgebra::Vector6;
use twin::model::RigModel;
use twin::model::kinematics;
use twin::physics::{PhysicsError, SimOptions, SimRig};

/// The URDF writes its numbers to 1e-9, so closures meet to about that at assembly.
const ASSEMBLY_GAP_M: f64 = 1e-8;
/// The targets.
const CLOSURE_GAP_M: f64 = 1e-6;
const FK_CONSISTENCY_M: f64 = 1e-6;
const STATIC_RELATIVE: f64 = 0.01;

fn setpoint(model: &RigModel, pose: &kinematics::Pose) -> [f64; 6] {
    let g = &model.geometry;
    let (home, q) = (
        kinematics::inverse(g, &g.home),
        kinematics::inverse(g, pose),
    );
    let mut sp = [0.0; 6];
    for i in 0..3 {
        sp[i] = q.leg_length_m[i] - home.leg_length_m[i];
        sp[i + 3] = q.theta_rad[i];
    }
    sp
}

fn displaced(model: &RigModel) -> kinematics::Pose {
    model
        .geometry
        .home
        .offset_by(&Vector6::new(0.02, -0.01, 0.03, 0.05, -0.03, 0.04))
}

#[test]
fn assembles_with_every_closure_met() {
    let model = common::sp100d();
    for start in [model.geometry.home, displaced(&model)] {
        let rig = SimRig::new(&model, &start, SimOptions::default()).unwrap();
        let gaps = rig.closure_gaps();
        assert!(gaps.iter().all(|&g| g <= ASSEMBLY_GAP_M), "{gaps:?}");
        let error = (rig.plate_pose().to_vector() - start.to_vector()).amax();
        assert!(
            error < 1e-12,
            "plate assembled {error:e} from the start pose"
        );
    }
}

#[test]
fn static_equilibrium_matches_virtual_work() {
    let model = common::sp100d();
    for start in [model.geometry.home, displaced(&model)] {
        let mut rig = SimRig::new(&model, &start, SimOptions::default()).unwrap();
        let sp = setpoint(&model, &start);
        let mut last = None;
        for _ in 0..2000 {
            last = Some(rig.step(&sp, &[0.0; 6]).unwrap());
        }
        let report = last.unwrap();
        assert!(
            report.closure_gap_m.iter().all(|&g| g <= CLOSURE_GAP_M),
            "{:?}",
            report.closure_gap_m
        );
        let settled = rig.plate_pose();
        let error = twin::physics::static_error(&model, &settled, &report.effort, -9.81).unwrap();
        let expected = kinematics::static_actuator_forces(&model, &settled, -9.81).unwrap();
        assert!(
            error <= STATIC_RELATIVE,
            "sim {:?} vs virtual work {expected}",
            report.effort
        );
        // FK of the encoders gives the simulated plate.
        let g = &model.geometry;
        let home = kinematics::inverse(g, &g.home);
        let mut q = home.q();
        for c in 0..6 {
            q[c] = report.position[c] + if c < 3 { home.leg_length_m[c] } else { 0.0 };
        }
        let fk = kinematics::forward(g, &q, &settled).unwrap();
        let error = (fk.pose.position_m - settled.position_m).norm();
        assert!(
            error <= FK_CONSISTENCY_M,
            "FK of the encoders is {error:e} m from the plate"
        );
    }
}

#[test]
fn bad_options_and_unreachable_starts_are_refused() {
    let model = common::sp100d();
    let home = model.geometry.home;
    for dt in [0.0, -1e-3, f64::NAN] {
        let err = SimRig::new(
            &model,
            &home,
            SimOptions {
                dt_s: dt,
                ..Default::default()
            },
        )
        .err()
        .unwrap();
        assert!(
            matches!(err, PhysicsError::BadOption { option: "dt_s", .. }),
            "{err}"
        );
    }
    let far = home.offset_by(&Vector6::new(0.0, 0.0, -0.2, 0.0, 0.0, 0.0));
    let err = SimRig::new(&model, &far, SimOptions::default())
        .err()
        .unwrap();
    assert!(err.to_string().contains("leg1_prismatic"), "{err}");
}

/// The fidelity run of the issue: the thesis's mixed six-axis motion (Fig. 6.2: 1000 cos 10t
/// mm/s² on each axis, 20 sin 10t °/s on each Euler rate, from rest at home, 10 s)
/// through the set-point pipeline and the motion card, on the physics twin.
#[test]
fn mixed_six_axis_motion_keeps_the_closures_and_fk_consistent() {
    use twin::{
        physics,
        pipeline::{card::Card, profile, setpoints},
        scenario::Scenario,
    };
    let model = common::sp100d();
    let g = &model.geometry;
    let mut s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    // The fidelity run is 10 s long; the scenario file plays Fig. 6.2's 3 periods.
    s.profile.duration_s = 10.0;
    let trajectory = profile::integrate(&s.profile, &g.home).unwrap();
    let plan = setpoints::plan(&model, &trajectory, s.controller.contour_interval_s);
    let card = Card::new(&plan.setpoints, &s.controller);
    let mut rig = SimRig::new(&model, &g.home, SimOptions::default()).unwrap();
    let run = physics::simulate(&mut rig, &card, s.profile.duration_s);
    assert!(run.error.is_none(), "{:?}", run.error);
    assert_eq!(run.samples.len(), 10_000);
    assert!(
        run.max_closure_gap_m() <= CLOSURE_GAP_M,
        "closure gap {:e} m",
        run.max_closure_gap_m()
    );
    assert_eq!(
        run.saturated_steps(),
        [0; 6],
        "stiff servos within their limits"
    );
    let home = kinematics::inverse(g, &g.home);
    for sample in run.samples.iter().step_by(100) {
        let mut q = home.q();
        for c in 0..6 {
            q[c] = sample.report.position[c] + if c < 3 { home.leg_length_m[c] } else { 0.0 };
        }
        let fk = kinematics::forward(g, &q, &sample.plate).unwrap();
        let error = (fk.pose.position_m - sample.plate.position_m).norm();
        assert!(
            error <= FK_CONSISTENCY_M,
            "t = {}: FK of the encoders {error:e} m from the plate",
            sample.time_s
        );
    }
}

/// Noise floor of the plate-acceleration readout: held still, the plate's acceleration
/// at an offset point reads zero to well under the 1e-4 m/s² RMS.
#[test]
fn plate_acceleration_noise_floor_at_rest() {
    const NOISE_FLOOR_M_S2: f64 = 1e-4;
    let model = common::sp100d();
    let mut rig = SimRig::new(&model, &model.geometry.home, SimOptions::default()).unwrap();
    let sensor = nalgebra::Vector3::new(0.05, 0.02, 0.03);
    let (mut sum, mut n) = (0.0, 0);
    for k in 0..3000 {
        let r = rig.step(&[0.0; 6], &[0.0; 6]).unwrap();
        if k >= 1000 {
            sum += r.plate.accel_at(&sensor).norm_squared();
            n += 1;
        }
    }
    let rms = (sum / n as f64).sqrt();
    assert!(rms <= NOISE_FLOOR_M_S2, "rms {rms:e} m/s²");
}

#[test]
fn a_massless_link_is_refused_before_any_step() {
    let mut model = common::sp100d();
    let yoke = model.link_index("leg1_yoke").unwrap();
    model.links[yoke].mass_kg = 0.0;
    let err = SimRig::new(&model, &model.geometry.home, SimOptions::default())
        .err()
        .unwrap();
    assert!(
        matches!(&err, PhysicsError::Massless { link, .. } if link == "leg1_yoke"),
        "{err}"
    );
}

#[test]
fn a_non_finite_state_stops_the_run_naming_time_and_quantity() {
    let model = common::sp100d();
    let mut rig = SimRig::new(&model, &model.geometry.home, SimOptions::default()).unwrap();
    rig.step_with_efforts(&[0.0; 6]).unwrap();
    let err = rig.step_with_efforts(&[f64::NAN; 6]).unwrap_err();
    match err {
        PhysicsError::NonFinite { time_s, quantity } => {
            assert!(
                (time_s - 2e-3).abs() < 1e-12 && quantity.contains("leg1_prismatic"),
                "{time_s} {quantity}"
            );
        }
        other => panic!("{other}"),
    }
}

/// Deterministic: the same input gives bit-identical runs.
#[test]
fn the_same_input_gives_the_same_run() {
    use twin::{
        physics,
        pipeline::{card::Card, profile, setpoints},
        scenario::Scenario,
    };
    let model = common::sp100d();
    let g = &model.geometry;
    let s = Scenario::load(common::repo_path("scenarios/fig6_1d_roll.toml")).unwrap();
    let t = profile::integrate(&s.profile, &g.home).unwrap();
    let plan = setpoints::plan(&model, &t, s.controller.contour_interval_s);
    let card = Card::new(&plan.setpoints, &s.controller);
    let run = || {
        let mut rig = SimRig::new(&model, &g.home, SimOptions::default()).unwrap();
        physics::simulate(&mut rig, &card, 1.0).samples
    };
    assert_eq!(run(), run());
}

/// A study settles its runs once and copies the settled rig for each card
/// (`SimRig::clone`): the copy goes on as the rig itself would, to the last bit, on the
/// shipped rig and on one with joint friction (rapier's motors, whose impulses the
/// solver carries from step to step), through the mixed test's corners.
#[test]
fn a_settled_rig_copied_goes_on_as_the_rig_would() {
    use twin::{
        physics,
        pipeline::{card::Card, profile, setpoints},
        scenario::Scenario,
    };
    let s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    for urdf in [
        "models/sp100d.urdf",
        "tests/reference/mujoco/sp100d_friction.urdf",
    ] {
        let model = RigModel::load(common::repo_path(urdf)).unwrap();
        let g = &model.geometry;
        let t = profile::integrate(&s.profile, &g.home).unwrap();
        let plan = setpoints::plan(&model, &t, s.controller.contour_interval_s);
        let card = Card::new(&plan.setpoints, &s.controller);
        let mut rig = SimRig::new(&model, &g.home, SimOptions::default()).unwrap();
        rig.settle(&card, physics::SETTLE_S).unwrap();
        let mut copy = rig.clone();
        let half_a_second =
            |rig: &mut SimRig| -> Vec<_> { (0..500).map(|_| rig.follow(&card).unwrap()).collect() };
        let original = half_a_second(&mut rig);
        assert!(
            original == half_a_second(&mut copy),
            "{urdf}: the copy went its own way"
        );
    }
}

/// What README.md states `twin sim scenarios/mixed6.toml` measures, each as `twin sim`
/// prints it (its line's label), as the README writes it, and to the precision the
/// README states: half a unit of its last digit.
const STATED_BY_THE_README: [(&str, &str, f64, f64); 4] = [
    (
        "loop-closure gap, largest",
        "gap over the mixed six-axis run: 0.093 µm",
        0.093e-6,
        0.0005e-6,
    ),
    (
        "FK of encoders vs plate, largest",
        "simulated plate: 0.041 µm",
        0.041e-6,
        0.0005e-6,
    ),
    (
        "static efforts vs virtual work",
        "virtual-work analysis: 1.8e-9",
        1.8e-9,
        0.05e-9,
    ),
    (
        "plate-acceleration noise at rest",
        "at rest: 2.1e-12 m/s² RMS",
        2.1e-12,
        0.05e-12,
    ),
];

#[test]
fn twin_sim_measures_what_the_readme_states() {
    // The README's numbers for the physics twin (closures, FK, the settled efforts
    // against virtual work, the readout at rest) are `twin sim`'s on the mixed test;
    // the targets above are the issue's, these the twin's own, to the digit stated.
    let readme = std::fs::read_to_string(common::repo_path("README.md")).unwrap();
    let readme = readme.split_whitespace().collect::<Vec<_>>().join(" ");
    let out = common::twin(&["sim", &common::repo_path("scenarios/mixed6.toml")]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed =
        String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr);
    for (label, text, stated, half_unit) in STATED_BY_THE_README {
        assert!(readme.contains(text), "README.md no longer states `{text}`");
        let line = printed
            .lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("`twin sim` prints no `{label}`:\n{printed}"));
        let measured: f64 = line[line.find(label).unwrap() + label.len()..]
            .split_whitespace()
            .next()
            .and_then(|w| w.parse().ok())
            .unwrap_or_else(|| panic!("no number in `{line}`"));
        assert!(
            (measured - stated).abs() <= half_unit * (1.0 + 1e-9),
            "{label}: `twin sim` measures {measured:e}, the README states {stated:e}"
        );
    }
}
