//! `twin tune` (issue #14, fix 4): the servos' acceleration feed-forward chosen to make
//! the plate follow the card, within the actuators' limits. On the mixed test as the
//! thesis ran it (plain PD loops) an acceleration feed-forward roughly halves the
//! plate's tracking error; where the model feed-forward already carries the rig's
//! inertia, the tuning adds next to nothing.

mod common;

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
    assert!(t.after_rms_m <= t.before_rms_m);
    assert!(t.before_rms_m < 5e-6, "{} m", t.before_rms_m);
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
