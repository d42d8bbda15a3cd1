//! Thesis Fig. 6.2(a–f) (§6.2, DIGEST §7): the mixed six-axis test, 1000 cos 10t mm/s² on
//! each inertial axis and 20 sin 10t °/s on each Euler-angle rate, read by the AR10
//! mounted off-centre, the card at 10.12 ms. The thesis saw the rates agree with eq. 6.1
//! and Ax, Ay far from eq. 6.2, and could not say why. The twin reproduces the
//! observation from the simulation, and its error budget says why: the plate's roll and
//! pitch tilt the sensor, which then reads part of g (eq. 6.2 leaves g out).
#![allow(clippy::needless_range_loop)] // axes are indices into the study's arrays

mod common;

use std::sync::OnceLock;

use nalgebra::Vector3;
use twin::model::kinematics::Pose;
use twin::regress::{self, Verdict};
use twin::scenario::Scenario;
use twin::study::{self, AXES, Source, Study};

fn scenario() -> Scenario {
    Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap()
}

/// The mixed test with its budget, run once for all the tests here.
fn mixed6() -> &'static Study {
    static STUDY: OnceLock<Study> = OnceLock::new();
    STUDY.get_or_init(|| {
        study::run(
            &common::sp100d(),
            &scenario(),
            10.0,
            study::Options::default(),
        )
        .unwrap()
    })
}

fn contribution(s: &Study, source: Source, axis: usize) -> f64 {
    let b = s.budget.as_ref().expect("asked for");
    b.contributions[Source::ALL.iter().position(|x| *x == source).unwrap()][axis]
}

#[test]
fn fig_6_2_regress_rows_pass() {
    let rows = regress::mixed_rows(mixed6());
    assert_eq!(rows.len(), 3 + 2 + 1 + 3);
    assert!(rows.iter().all(|r| r.verdict == Verdict::Pass), "{rows:#?}");
}

#[test]
fn fig_6_2_d_f_rates_agree_with_eq_6_1() {
    for c in 3..6 {
        let a = &mixed6().axes[c];
        assert!(
            a.correlation_vs_thesis >= regress::RATE_CORRELATION
                && (a.amplitude_ratio - 1.0).abs() <= regress::RATE_AMPLITUDE,
            "{}: {a:?}",
            AXES[c]
        );
    }
}

#[test]
fn fig_6_2_a_c_ax_ay_err_largely_and_az_much_less() {
    let s = mixed6();
    let relative = |c: usize| s.axes[c].rms_error_vs_thesis / s.axes[c].rms_thesis;
    assert!(
        relative(0) >= regress::LARGE_ERROR_FRACTION,
        "ax {}",
        relative(0)
    );
    assert!(
        relative(1) >= regress::LARGE_ERROR_FRACTION,
        "ay {}",
        relative(1)
    );
    assert!(
        relative(2) <= regress::SMALLER_FRACTION * relative(0).min(relative(1)),
        "az {} against ax {}, ay {}",
        relative(2),
        relative(0),
        relative(1)
    );
}

/// The explanation, checked against the physics by hand: the commanded attitude
/// α = β = γ = 2(1 − cos 10t)° tilts the sensor, and its reading of g changes by
/// g (−sin β, cos β sin α, cos β cos α − 1) from the start (ZYX Euler angles, eq. 2.1).
/// The twin's `gravity_projection` contribution is that change's RMS, within the 1.2 %
/// that the slow card stretches the played attitude (10.12/10: the record covers a little
/// less of it), and it dominates Ax and Ay.
#[test]
fn fig_6_2_gravity_projection_explains_ax_and_ay() {
    const STRETCH_TOLERANCE: f64 = 0.012;
    let s = mixed6();
    let b = s.budget.as_ref().unwrap();
    assert_eq!(
        b.dominant(0),
        Source::GravityProjection,
        "{}",
        b.conclusion(0)
    );
    assert_eq!(
        b.dominant(1),
        Source::GravityProjection,
        "{}",
        b.conclusion(1)
    );
    let g = 9.81;
    let mut sum = Vector3::zeros();
    for r in &s.rows {
        let angle = (2.0 * (1.0 - (10.0 * r.time_s).cos())).to_radians();
        let p = Pose {
            position_m: Vector3::zeros(),
            roll_rad: angle,
            pitch_rad: angle,
            yaw_rad: angle,
        };
        let seen = p.rotation().transpose() * Vector3::new(0.0, 0.0, g);
        sum += (seen - Vector3::new(0.0, 0.0, g)).map(|v| v * v);
    }
    let analytic = (sum / s.rows.len() as f64).map(f64::sqrt);
    for c in 0..2 {
        let twin = contribution(s, Source::GravityProjection, c);
        assert!(
            (twin / analytic[c] - 1.0).abs() <= STRETCH_TOLERANCE,
            "{}: twin {twin:.4}, by hand {:.4} m/s²",
            AXES[c],
            analytic[c]
        );
    }
    // Az sees only g (cos β cos α − 1), second order in the tilt.
    assert!(contribution(s, Source::GravityProjection, 2) < 0.1 * analytic[0]);
}

/// A gyro reads neither gravity nor the lever arm: their contributions to the rates
/// are exactly zero.
#[test]
fn gyros_see_neither_gravity_nor_the_lever_arm() {
    let s = mixed6();
    for c in 3..6 {
        assert_eq!(contribution(s, Source::GravityProjection, c), 0.0);
        assert_eq!(contribution(s, Source::LeverArm, c), 0.0);
    }
}

/// The gyros' noise contribution is what the preset says: the constant bias and the
/// white noise through the one-pole band (σ = N √(π f_c / 2)), within the spread of an
/// RMS over 1890 samples correlated over the pole's 3.2 ms (about 300 independent
/// ones: ±4 % at 1σ, so 15 % is ample and still fails a noise off by a fifth).
#[test]
fn the_noise_contribution_is_the_presets() {
    const SAMPLING_TOLERANCE: f64 = 0.15;
    let s = mixed6();
    let spec = scenario().sensor.unwrap();
    let band = std::f64::consts::PI * spec.gyro.bandwidth_hz / 2.0;
    for c in 3..6 {
        let bias = spec.gyro.bias[c - 3];
        let expected = (bias * bias
            + spec.gyro.noise_density.powi(2) * band
            + spec.gyro.bias_instability.powi(2))
        .sqrt();
        let twin = contribution(s, Source::Noise, c);
        assert!(
            (twin / expected - 1.0).abs() <= SAMPLING_TOLERANCE,
            "{}: {twin:.5} against {expected:.5} rad/s",
            AXES[c]
        );
    }
}

/// The contributions, added as signals, explain the error: the remainder (the
/// interactions between sources) is a small part of it, and with every source removed
/// the record is the thesis's formula to within the interpolation of the 1 ms points
/// and the step's differences.
#[test]
fn the_budget_accounts_for_the_error() {
    // What one-at-a-time removal may leave unexplained, as a fraction of the error:
    // the README's "at most 20 %" (measured: az 0.198, ax 0.100, the rates 0.03).
    const REMAINDER_FRACTION: f64 = 0.20;
    // With nothing left to cause error, the README's 1.2e-5 m/s² and 8e-5 rad/s (the
    // card's interpolation of the 1 ms points and the step's differences), each to the
    // half unit of the digit it states.
    const ALL_REMOVED_ACCEL_M_S2: (f64, f64) = (1.2e-5, 0.05e-5);
    const ALL_REMOVED_RATE_RAD_S: (f64, f64) = (8e-5, 0.5e-5);
    let s = mixed6();
    let b = s.budget.as_ref().unwrap();
    for c in 0..6 {
        assert!((b.total[c] - s.axes[c].rms_error_vs_thesis).abs() < 1e-12);
        assert!(
            b.remainder[c] <= REMAINDER_FRACTION * b.total[c],
            "{}: remainder {:.4} of {:.4}",
            AXES[c],
            b.remainder[c],
            b.total[c]
        );
        let (stated, half_unit) = if c < 3 {
            ALL_REMOVED_ACCEL_M_S2
        } else {
            ALL_REMOVED_RATE_RAD_S
        };
        assert!(
            (b.all_removed[c] - stated).abs() <= half_unit,
            "{}: with every source removed {:e}, the README states {stated:e}",
            AXES[c],
            b.all_removed[c]
        );
    }
}

/// The README's table of what the twin finds on the mixed test: per acceleration axis
/// the error against eq. 6.2, its dominant source and the next, named and to the digit
/// printed; for the rates the ranges the README gives.
#[test]
fn the_budget_is_the_readmes_table() {
    let s = mixed6();
    let b = s.budget.as_ref().unwrap();
    let names = [
        ("ax", Source::GravityProjection, Source::ContourClock),
        ("ay", Source::GravityProjection, Source::LeverArm),
        ("az", Source::ContourClock, Source::LeverArm),
    ];
    for (c, (axis, first, second)) in names.into_iter().enumerate() {
        let ranked = b.ranked(c);
        assert_eq!(
            (ranked[0].0, ranked[1].0),
            (first, second),
            "{}",
            b.conclusion(c)
        );
        common::assert_as_the_readme_states(axis, &[b.total[c], ranked[0].1, ranked[1].1]);
    }
    // | wx, wy, wz | 0.039–0.041 rad/s | contour_clock 0.030–0.033 | noise 0.011–0.014 |
    let range = |v: &dyn Fn(usize) -> f64| {
        let r = (3..6).map(v).map(|x| (x * 1000.0).round() / 1000.0);
        r.clone().fold(f64::INFINITY, f64::min)..=r.fold(0.0, f64::max)
    };
    assert_eq!(range(&|c| b.total[c]), 0.039..=0.041);
    for c in 3..6 {
        let ranked = b.ranked(c);
        assert_eq!(
            (ranked[0].0, ranked[1].0),
            (Source::ContourClock, Source::Noise),
            "{}",
            b.conclusion(c)
        );
    }
    assert_eq!(range(&|c| b.ranked(c)[0].1), 0.030..=0.033);
    assert_eq!(range(&|c| b.ranked(c)[1].1), 0.011..=0.014);
}

/// Over three periods the card's 10.12 ms clock puts the motion 0.9 ms behind per
/// period; against the thesis's signal that is the largest error of every rate.
#[test]
fn the_contour_clock_dominates_the_rates() {
    let b = mixed6().budget.as_ref().unwrap();
    for c in 3..6 {
        assert_eq!(b.dominant(c), Source::ContourClock, "{}", b.conclusion(c));
    }
}
