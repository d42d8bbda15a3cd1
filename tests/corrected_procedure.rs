//! The corrected test procedure (issue #14; the thesis's future work, "a better,
//! dynamics-based controller"): the set-point table re-timed for the card's measured
//! 10.12 ms, a C² spline between the card's points, the servos' model feed-forward, and
//! the record compared with the corrected expectation (`twin expected`) instead of
//! eq. 6.2. With every fix on, each rig-side source of the error budget stays below
//! what a sensor test can notice, and what is left of the error is the sensor's own.

mod common;

use twin::model::kinematics;
use twin::pipeline::feedforward::model_efforts;
use twin::pipeline::{profile, setpoints};
use twin::scenario::Scenario;
use twin::study::{self, AXES, Source};

/// The rig's share a corrected test may leave in the record, per source (RMS): the
/// accelerometer's (m/s²)...
const RIG_SHARE_ACCEL_M_S2: f64 = 0.01;
/// ...and the gyro's (rad/s).
const RIG_SHARE_GYRO_RAD_S: f64 = 0.001;
/// The error against the corrected expectation is the sensor's own within this fraction.
const SENSOR_OWN_WITHIN: f64 = 0.10;

/// The budget sources that are the rig's, not the sensor's.
const RIG_SOURCES: [Source; 6] = [
    Source::ContourClock,
    Source::ContourInterpolation,
    Source::ServoTracking,
    Source::JointFriction,
    Source::GravityProjection,
    Source::LeverArm,
];

fn study_of(name: &str) -> study::Study {
    let model = common::sp100d();
    let path = common::repo_path(&format!("scenarios/{name}.toml"));
    let scenario = Scenario::load(std::path::Path::new(&path)).expect("the scenario loads");
    study::run(&model, &scenario, 10.0, study::Options::default()).expect("the study runs")
}

/// Each rig-side source against the corrected expectation within its share, and the
/// error the sensor's own within 10 %; returns the table for the message.
fn assert_corrected(name: &str) {
    let s = study_of(name);
    let budget = s
        .budget_vs_expected
        .expect("a budget against the expectation");
    for source in RIG_SOURCES {
        let c = &budget.contributions[source as usize];
        for axis in 0..6 {
            let limit = if axis < 3 {
                RIG_SHARE_ACCEL_M_S2
            } else {
                RIG_SHARE_GYRO_RAD_S
            };
            assert!(
                c[axis] <= limit,
                "{name}: {} on {} is {:.2e} RMS against the corrected expectation; expected ≤ {limit}",
                source.key(),
                AXES[axis],
                c[axis]
            );
        }
    }
    for (axis, name_of_axis) in AXES.iter().enumerate() {
        let (total, own) = (budget.total[axis], budget.sensor_own[axis]);
        assert!(
            (total / own - 1.0).abs() <= SENSOR_OWN_WITHIN,
            "{name}: {name_of_axis} error against the corrected expectation {total:.3e} RMS, the sensor's own {own:.3e}"
        );
    }
    // No fix drove an actuator to its limit: the played run saturated nowhere.
    let saturated = s
        .trace
        .iter()
        .filter(|t| {
            t.report.effort_saturated.iter().any(|&b| b)
                || t.report.velocity_saturated.iter().any(|&b| b)
        })
        .count();
    assert_eq!(saturated, 0, "{name}: steps at an actuator limit");
}

#[test]
fn the_mixed_test_by_the_corrected_procedure_measures_the_sensor() {
    assert_corrected("mixed6_corrected");
}

#[test]
fn the_single_axis_test_by_the_corrected_procedure_measures_the_sensor() {
    assert_corrected("fig6_1a_px_corrected");
}

#[test]
fn as_the_thesis_ran_it_the_rig_dominates_the_error() {
    // The control: the same test as run in 2013; the card's clock alone is ten times
    // the corrected test's rig share on every accelerometer axis.
    let s = study_of("mixed6");
    let budget = s
        .budget_vs_expected
        .expect("a budget against the expectation");
    let clock = &budget.contributions[Source::ContourClock as usize];
    for axis in 0..3 {
        assert!(clock[axis] > 5.0 * RIG_SHARE_ACCEL_M_S2, "{:?}", clock);
    }
}

/// The model feed-forward's inverse dynamics against the rig at rest: virtual work of
/// the links' weight (`kinematics::static_actuator_forces`), within its differences.
const AT_REST_N: f64 = 1e-6;

#[test]
fn the_model_feedforward_at_rest_is_the_rigs_weight_by_virtual_work() {
    let model = common::sp100d();
    let home = model.geometry.home;
    let mut tilted = home;
    tilted.roll_rad = 0.05;
    tilted.position_m.x += 0.01;
    for pose in [home, tilted] {
        let x = pose.to_vector();
        let efforts = model_efforts(&model, &|_| x, &[0.0], -9.81)[0].expect("not singular");
        let weight =
            kinematics::static_actuator_forces(&model, &pose, -9.81).expect("not singular");
        for c in 0..6 {
            assert!(
                (efforts[c] - weight[c]).abs() < AT_REST_N,
                "{c}: {efforts:?} {weight:?}"
            );
        }
    }
}

/// How much of the servos' effort beyond the rig's weight the model feed-forward leaves
/// to the PD loops while the rig plays the mixed test on the physics twin.
const PD_SHARE: f64 = 0.05;

#[test]
fn the_model_feedforward_is_the_force_the_physics_needs() {
    // rapier's multibody dynamics are independent of the virtual-work model: where the
    // model is right, the PD loops add almost nothing to the feed-forward.
    let model = common::sp100d();
    let path = common::repo_path("scenarios/mixed6_corrected.toml");
    let s = Scenario::load(std::path::Path::new(&path)).expect("the scenario loads");
    let trajectory = profile::integrate(&s.profile, &model.geometry.home).expect("integrates");
    let plan = setpoints::plan(&model, &trajectory, s.controller.planning_interval_s());
    let card = s.card(&model, &trajectory, &plan.setpoints);
    let mut rig = twin::physics::SimRig::new(&model, &trajectory.samples[0].pose, s.simulation)
        .expect("the rig builds");
    let run = twin::physics::simulate(&mut rig, &card, s.profile.duration_s);
    assert!(run.error.is_none());
    for (c, holding) in card.holding().into_iter().enumerate() {
        let (mut pd, mut dynamic) = (0.0, 0.0);
        // After the first 50 ms, the servos' start.
        for sample in run.samples.iter().filter(|x| x.time_s > 0.05) {
            let t = sample.time_s - s.simulation.dt_s * 0.5;
            let ff = card.feedforward(t)[c];
            pd += (sample.report.effort[c] - ff).powi(2);
            dynamic += (ff - holding).powi(2);
        }
        assert!(
            pd.sqrt() <= PD_SHARE * dynamic.sqrt(),
            "actuator {c}: PD {:.3e} against the feed-forward's dynamic part {:.3e} (sums of squares' roots)",
            pd.sqrt(),
            dynamic.sqrt()
        );
    }
}

#[test]
fn regress_shows_each_fix_in_turn_and_the_last_leaves_the_sensors_own_error() {
    let rows = twin::regress::corrected_mixed(
        &common::sp100d(),
        std::path::Path::new(&common::repo_path("scenarios")),
    )
    .expect("the rows");
    // As run against eq. 6.2, then against the expectation with each fix added: each
    // row can fail (a fix making an axis worse than the row before beyond
    // FIX_NOT_WORSE), and each is the README's table row to the digit it states.
    assert_eq!(rows.len(), 1 + twin::regress::CORRECTIONS.len());
    let labels =
        std::iter::once("against eq. 6.2, as the thesis ran it").chain(twin::regress::CORRECTIONS);
    for (row, label) in rows.iter().zip(labels) {
        println!("{label}: {} ({})", row.twin, row.deviation);
        assert_eq!(row.verdict, twin::regress::Verdict::Pass, "{row:#?}");
        let measured: Vec<f64> = row
            .twin
            .split_whitespace()
            .filter_map(|w| w.parse().ok())
            .collect();
        common::assert_as_the_readme_states(label, &measured);
    }
}

#[test]
fn a_retimed_table_is_still_checked_against_the_limits() {
    // The fixes never push a joint past a limit: the check runs on what is played. Ten
    // times the corrected mixed test's command is refused, leg, time and amount named.
    let text = std::fs::read_to_string(common::repo_path("scenarios/mixed6_corrected.toml"))
        .expect("the scenario reads")
        .replace("1000*cos(10*t)", "10000*cos(10*t)")
        .replace(
            "\"../assets/",
            &format!("\"{}/", common::repo_path("assets")),
        );
    let dir = std::env::temp_dir().join(format!("twin-corrected-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let path = dir.join("too_far.toml");
    std::fs::write(&path, text).expect("the scenario writes");
    let out_dir = dir.join("out");
    let err = common::one_line_error(&common::twin(&[
        "scenario",
        path.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
    ]));
    assert!(err.contains("refused") && err.contains("leg"), "{err}");
    assert!(err.contains(" s"), "the time: {err}");
    assert!(!out_dir.exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}

/// The README's table of what each interpolation costs the corrected test (every other
/// fix on): its `contour_interpolation` against the corrected expectation, ax ay az and
/// the gyros, and the total error, each to the digit printed.
#[test]
fn each_interpolation_costs_what_the_readme_states() {
    use twin::pipeline::card::Interpolation;
    let model = common::sp100d();
    let path = common::repo_path("scenarios/mixed6_corrected.toml");
    let base = Scenario::load(std::path::Path::new(&path)).expect("the scenario loads");
    // The row's label, and the gyros' contour_interpolation as the README gives it.
    let rows: [(&str, Interpolation, std::ops::RangeInclusive<f64>); 3] = [
        ("`\"c2_cubic\"`", Interpolation::C2Cubic, 0.0..=0.00001),
        (
            "`\"cubic\"` (Catmull–Rom)",
            Interpolation::Cubic,
            0.00015..=0.00025,
        ),
        ("`\"linear\"`", Interpolation::Linear, 0.00075..=0.00125),
    ];
    for (label, interpolation, gyros) in rows {
        let mut scenario = base.clone();
        scenario.controller.interpolation = interpolation;
        let s = study::run(&model, &scenario, 10.0, study::Options::default()).expect("runs");
        let budget = s
            .budget_vs_expected
            .expect("a budget against the expectation");
        let interp = &budget.contributions[Source::ContourInterpolation as usize];
        let stated = common::readme_row(label);
        // The cells: three accelerometer numbers, the gyros' (not parsed when a range
        // or a bound), then the three totals.
        let accel: Vec<f64> = (0..3).map(|c| interp[c]).collect();
        let totals: Vec<f64> = (0..3).map(|c| budget.total[c]).collect();
        let wrong: Vec<String> = accel
            .iter()
            .chain(&totals)
            .zip(stated[..3].iter().chain(&stated[stated.len() - 3..]))
            .enumerate()
            .filter(|(_, (m, (v, half)))| (*m - v).abs() > half * (1.0 + 1e-9))
            .map(|(k, (m, (v, _)))| format!("number {}: {m} against the README's {v}", k + 1))
            .collect();
        assert!(wrong.is_empty(), "{label}: {}", wrong.join("; "));
        for (c, axis) in AXES.iter().enumerate().skip(3) {
            assert!(
                gyros.contains(&interp[c]),
                "{label} {axis}: {:e}",
                interp[c]
            );
        }
    }
}

/// The README's table of the corrected mixed test's budget against the corrected
/// expectation, row by row to the digits printed: each rig-side source, the total and
/// the sensor's own.
#[test]
fn the_corrected_budget_is_the_readmes_table() {
    let s = study_of("mixed6_corrected");
    let budget = s
        .budget_vs_expected
        .expect("a budget against the expectation");
    for source in RIG_SOURCES {
        let label = source.key();
        common::assert_as_the_readme_states(label, &budget.contributions[source as usize]);
    }
    common::assert_as_the_readme_states("total error", &budget.total);
    common::assert_as_the_readme_states("the sensor's own", &budget.sensor_own);
}
