//! `twin tune` (issue #14, fix 4): the servos' acceleration feed-forward chosen to make
//! the plate follow the card, within the actuators' limits. On the mixed test as the
//! thesis ran it (plain PD loops) an acceleration feed-forward roughly halves the
//! plate's tracking error; where the model feed-forward already carries the rig's
//! inertia, the tuning adds next to nothing.

mod common;

use twin::model::RigModel;
use twin::physics::{self, SimRig};
use twin::pipeline::card::ServoGains;
use twin::pipeline::{profile, setpoints};
use twin::scenario::Scenario;
use twin::study::tune;

fn tuned(name: &str) -> tune::Tuning {
    let model = common::sp100d();
    let s = Scenario::load(common::repo_path(&format!("scenarios/{name}.toml"))).unwrap();
    let trajectory = profile::integrate(&s.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(&model, &trajectory, s.controller.planning_interval_s());
    tune::tune(&model, &s, trajectory, &plan, false).expect("tuning runs")
}

/// The plain PD loops' tracking error must at least halve with the tuned feed-forward.
const PD_IMPROVEMENT: f64 = 0.5;

#[test]
fn acceleration_feedforward_halves_the_plain_servos_tracking_error() {
    let t = tuned("mixed6");
    assert_eq!(t.before.prismatic_ka_n_s2_m, 0.0);
    assert!(t.after.prismatic_ka_n_s2_m > 0.0 && t.after.revolute_ka_nm_s2_rad > 0.0);
    assert!(
        t.after_rms_m <= PD_IMPROVEMENT * t.before_rms_m,
        "{:.2} µm → {:.2} µm",
        t.before_rms_m * 1e6,
        t.after_rms_m * 1e6
    );
    // What the README states: 146 → 56 µm in 51 runs.
    assert!(
        (t.before_rms_m * 1e6 - 146.0).abs() <= 0.5,
        "{} m",
        t.before_rms_m
    );
    assert!(
        (t.after_rms_m * 1e6 - 56.0).abs() <= 0.5,
        "{} m",
        t.after_rms_m
    );
    assert_eq!(t.runs, 51);
    // The PD gains are left alone without --pd.
    assert_eq!(t.after.prismatic_kp_n_m, t.before.prismatic_kp_n_m);
    assert_eq!(t.after.revolute_kd_nm_s_rad, t.before.revolute_kd_nm_s_rad);
}

/// An effective mass or inertia this small is "next to nothing" beside the rig's links
/// (kg, kg·m²).
const NEXT_TO_NOTHING: f64 = 0.05;

#[test]
fn with_the_model_feedforward_there_is_little_left_to_tune() {
    let t = tuned("mixed6_corrected");
    // The model feed-forward tracks to the README's 1.12 µm before any tuning.
    assert!(
        (t.before_rms_m * 1e6 - 1.12).abs() <= 0.005,
        "{} m",
        t.before_rms_m
    );
    assert!(
        t.after.prismatic_ka_n_s2_m < NEXT_TO_NOTHING,
        "{:?}",
        t.after
    );
    assert!(
        t.after.revolute_ka_nm_s2_rad < NEXT_TO_NOTHING,
        "{:?}",
        t.after
    );
}

#[test]
fn twin_tune_prints_the_gains_to_load() {
    let out = common::twin(&["tune", "scenarios/mixed6_corrected.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("plate tracking RMS"), "{text}");
    assert!(text.contains("[controller.servo]"), "{text}");
    assert!(text.contains("prismatic_ka_n_s2_m = "), "{text}");
}

/// `twin tune --pd` moves the PD gains too, each within `PD_RANGE` of the scenario's with
/// the damping ratio at least `DAMPING_KEPT` of it, tracks far better (the README's
/// 146 → 20 µm in 249 runs), and prints lines that load into the scenario and keep every
/// actuator within its limits.
#[test]
fn twin_tune_pd_moves_the_pd_gains_within_their_range() {
    let out = common::twin(&["tune", "scenarios/mixed6.toml", "--pd"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        text.starts_with("tuned the servos of scenarios/mixed6.toml on its 1.89 s profile (249 runs of the physics twin,"),
        "{text}"
    );
    // The table's rows: key, before, after (rounded).
    let row = |key: &str| -> [f64; 2] {
        let line = text
            .lines()
            .find(|l| l.starts_with(key) && !l.contains(" = "))
            .unwrap_or_else(|| panic!("no row {key}: {text}"));
        let v: Vec<f64> = line[key.len()..]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        [v[0], v[1]]
    };
    // The lines to load, at full precision.
    let lines: Vec<&str> = text
        .lines()
        .skip_while(|l| *l != "[controller.servo]")
        .collect();
    assert_eq!(lines.len(), 7, "{text}");
    let after = |key: &str| -> f64 {
        lines
            .iter()
            .find_map(|l| l.strip_prefix(key).and_then(|r| r.strip_prefix(" = ")))
            .unwrap_or_else(|| panic!("no line {key}: {text}"))
            .parse()
            .unwrap()
    };
    let [before_rms, after_rms] = row("plate tracking RMS (µm)");
    assert!(
        (before_rms - 146.0).abs() <= 0.5 && (after_rms - 20.0).abs() <= 0.5,
        "{before_rms} → {after_rms} µm"
    );
    let slack = 1.0 + 1e-9;
    let mut moved = false;
    for key in [
        "prismatic_kp_n_m",
        "prismatic_kd_n_s_m",
        "revolute_kp_nm_rad",
        "revolute_kd_nm_s_rad",
    ] {
        let ratio = after(key) / row(key)[0];
        assert!(
            ratio <= tune::PD_RANGE * slack && ratio * tune::PD_RANGE * slack >= 1.0,
            "{key}: ×{ratio}"
        );
        moved |= (ratio - 1.0).abs() > 1e-6;
    }
    assert!(moved, "--pd left every PD gain as it was: {text}");
    for (kp, kd) in [
        ("prismatic_kp_n_m", "prismatic_kd_n_s_m"),
        ("revolute_kp_nm_rad", "revolute_kd_nm_s_rad"),
    ] {
        let damping = (after(kd) / row(kd)[0]) / (after(kp) / row(kp)[0]).sqrt();
        assert!(
            damping * slack >= tune::DAMPING_KEPT,
            "{kd}: damping ratio ×{damping}"
        );
    }
    // The lines, put into the scenario as printed, keep every actuator within its limits.
    let scenario = std::fs::read_to_string(common::repo_path("scenarios/mixed6.toml"))
        .unwrap()
        .replace(
            "\"../assets/",
            &format!("\"{}/", common::repo_path("assets")),
        )
        .replacen(
            "interpolation = \"cubic\"\n",
            &format!("interpolation = \"cubic\"\n\n{}\n", lines.join("\n")),
            1,
        );
    let path = std::env::temp_dir().join(format!("twin-tuned-pd-{}.toml", std::process::id()));
    std::fs::write(&path, scenario).unwrap();
    let sim = common::twin(&["sim", path.to_str().unwrap()]);
    std::fs::remove_file(&path).ok();
    assert!(
        sim.status.success(),
        "{}",
        String::from_utf8_lossy(&sim.stderr)
    );
    let sim = String::from_utf8_lossy(&sim.stdout);
    assert!(sim.contains("saturation: none"), "{sim}");
}

/// The SP-100D with the effort limit `effort="FROM"` of its three joints cut to `to`.
fn weakened(from: &str, to: &str) -> String {
    let text = std::fs::read_to_string(common::repo_path("models/sp100d.urdf")).unwrap();
    let from = format!("effort=\"{from}\"");
    assert_eq!(text.matches(&from).count(), 3);
    text.replace(&from, &format!("effort=\"{to}\""))
}

/// Steps of the mixed test at which each actuator of `model` is at a limit with `gains`.
fn saturated_steps(model: &RigModel, s: &Scenario, gains: ServoGains) -> [usize; 6] {
    let trajectory = profile::integrate(&s.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(model, &trajectory, s.controller.planning_interval_s());
    let card = s.card(model, &trajectory, &plan.setpoints);
    let mut options = s.simulation;
    options.gains = gains;
    let mut rig = SimRig::new(model, &trajectory.samples[0].pose, options).unwrap();
    let run = physics::simulate(&mut rig, &card, s.profile.duration_s);
    assert!(run.error.is_none(), "{:?}", run.error);
    run.saturated_steps()
}

/// With the revolute drives cut to 20 N·m the mixed test's own gains stay within the
/// limits, but the feed-forward tuned on the full rig does not. Tuning on the weak rig
/// refuses those candidates: it returns gains that stay within every limit, at a
/// tracking error the limit makes worse.
#[test]
fn a_candidate_that_drives_an_actuator_to_its_limit_is_refused() {
    let s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let weak = RigModel::from_urdf_str(&weakened("80", "20"), "sp100d_weak.urdf").unwrap();
    assert_eq!(saturated_steps(&weak, &s, s.simulation.gains), [0; 6]);
    let full = tuned("mixed6");
    assert!(
        saturated_steps(&weak, &s, full.after)
            .iter()
            .any(|&n| n > 0),
        "the full rig's gains fit the weak rig: the test proves nothing"
    );
    let trajectory = profile::integrate(&s.profile, &weak.geometry.home).unwrap();
    let plan = setpoints::plan(&weak, &trajectory, s.controller.planning_interval_s());
    let t = tune::tune(&weak, &s, trajectory, &plan, false).expect("tuning runs");
    assert_eq!(saturated_steps(&weak, &s, t.after), [0; 6], "{:?}", t.after);
    assert!(t.after_rms_m < t.before_rms_m);
    assert!(
        t.after_rms_m > full.after_rms_m,
        "{} m on the weak rig, {} m on the full one",
        t.after_rms_m,
        full.after_rms_m
    );
}

/// A scenario whose own gains already drive an actuator to its limit is refused, naming
/// the actuator's joint and the time.
#[test]
fn tune_refuses_a_scenario_whose_own_gains_saturate() {
    let path =
        std::env::temp_dir().join(format!("twin-weak-prismatic-{}.urdf", std::process::id()));
    std::fs::write(&path, weakened("600", "20")).unwrap();
    let err = common::one_line_error(&common::twin(&[
        "tune",
        "scenarios/mixed6.toml",
        "--model",
        path.to_str().unwrap(),
    ]));
    std::fs::remove_file(&path).ok();
    assert_eq!(
        err.trim_end(),
        "error: scenarios/mixed6.toml: with the scenario's own gains: leg1_prismatic at its limit at t = 0.001 s"
    );
}
