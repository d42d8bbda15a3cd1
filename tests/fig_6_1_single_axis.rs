//! Thesis Fig. 6.1(a–i) (§6.1, DIGEST §7): the six single-axis tests on the physics
//! twin, the card commanded at 10 ms and running at 10.12 ms. The simulated encoders
//! fall behind the command by a further 2π(10.12/10 − 1) = 4.32° each period of their
//! motion, derived from the simulation by fitting the phase period by period, and by
//! nothing when the card runs at 10.00 ms. The thesis quotes 4.26° (it counts a 628 ms
//! period as 62 whole points); `twin regress` shows that as a documented deviation.

mod common;

use twin::regress::{self, AMPLITUDE_VS_LOOP, FIG_6_1_SCENARIOS, Verdict};
use twin::scenario::Scenario;

/// The README states the lags to the thousandth of a degree (4.320° in all six, 0.000°
/// with the card on time or the table re-timed); `twin regress`'s verdict allows
/// `regress::LAG_TOLERANCE_DEG`.
const STATED_DEG: f64 = 0.0005;

#[test]
fn fig_6_1_lag_per_period_is_the_cards_stretch() {
    let model = common::sp100d();
    for (figure, name) in FIG_6_1_SCENARIOS {
        let s = Scenario::load(common::repo_path(&format!("scenarios/{name}.toml"))).unwrap();
        let r = regress::single_axis(&model, &s).unwrap();
        // 2π(10.12/10 − 1) in degrees, the card's stretch per period, 4.3200°.
        let expected = 4.320;
        assert!(
            (r.lag_per_period_deg - expected).abs() <= STATED_DEG,
            "{figure}: {:.4}° per period, expected {expected:.4}°",
            r.lag_per_period_deg
        );
    }
}

#[test]
fn fig_6_1_no_lag_when_the_card_keeps_time() {
    let model = common::sp100d();
    let mut s = Scenario::load(common::repo_path("scenarios/fig6_1c_pz.toml")).unwrap();
    s.controller.actual_interval_s = s.controller.contour_interval_s;
    let r = regress::single_axis(&model, &s).unwrap();
    assert!(
        r.lag_per_period_deg.abs() <= STATED_DEG,
        "{}",
        r.lag_per_period_deg
    );
}

#[test]
fn fig_6_1_no_lag_when_the_table_is_retimed_for_the_slow_card() {
    // The corrected procedure (issue #14): the card still plays at 10.12 ms, but point k
    // is the command at k × 10.12 ms, so the 4.32° per period is gone.
    let model = common::sp100d();
    let s = Scenario::load(common::repo_path("scenarios/fig6_1a_px_corrected.toml")).unwrap();
    assert!((s.controller.actual_interval_s - 0.01012).abs() < 1e-12);
    let r = regress::single_axis(&model, &s).unwrap();
    assert!(
        r.lag_per_period_deg.abs() <= STATED_DEG,
        "{}",
        r.lag_per_period_deg
    );
}

#[test]
fn regress_rows_for_fig_6_1() {
    let rows = regress::chapter6_single_axis(
        &common::sp100d(),
        std::path::Path::new(&common::repo_path("scenarios")),
    )
    .unwrap();
    // Per figure: the lag and the amplitude; for (a) the card on time and the table
    // re-timed.
    assert_eq!(rows.len(), 6 * 2 + 2);
    assert!(rows.iter().all(|r| r.verdict != Verdict::Fail), "{rows:#?}");
    let lag_rows = rows
        .iter()
        .filter(|r| r.quantity.contains("lag per period, encoder"))
        .count();
    assert_eq!(lag_rows, 6);
}

#[test]
fn fig_6_1_the_plate_amplitude_is_the_servo_loops_own() {
    // The thesis saw the plate fall short of the command; the twin's ideal PD servos on
    // the rig's inertia amplify at 10 rad/s. The physics is asserted: the simulated
    // amplitude ratio is the closed loop's linearised response |G(jω)| (virtual work's
    // inertia, not rapier's), and the overshoot is what the README states, 0.4–1.1 %.
    let model = common::sp100d();
    let mut overshoot = Vec::new();
    for (figure, name) in FIG_6_1_SCENARIOS {
        let s = Scenario::load(common::repo_path(&format!("scenarios/{name}.toml"))).unwrap();
        let r = regress::single_axis(&model, &s).unwrap();
        assert!(
            (r.amplitude_ratio - r.predicted_amplitude_ratio).abs() <= AMPLITUDE_VS_LOOP,
            "{figure}: the plate's amplitude ratio {:.5}, the servo loop's {:.5}",
            r.amplitude_ratio,
            r.predicted_amplitude_ratio
        );
        println!(
            "{figure}: {:.5} against the loop {:.5}",
            r.amplitude_ratio, r.predicted_amplitude_ratio
        );
        overshoot.push(100.0 * (r.amplitude_ratio - 1.0));
    }
    let (least, most) = overshoot
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &o| {
            (a.min(o), b.max(o))
        });
    println!("overshoot {overshoot:?} %");
    assert!(
        (least - 0.4).abs() <= 0.05 && (most - 1.1).abs() <= 0.05,
        "the README states an overshoot of 0.4–1.1 %; measured {least:.3}–{most:.3} %"
    );
}
