//! The motion card (DIGEST §6, §7): it plays point k of the set-point table at
//! k · actual interval, through every point, with a cubic spline (Catmull–Rom or C²) or
//! straight lines between them; played at 10.12 ms instead of 10 ms, a 10 rad/s
//! set-point sine falls behind its command by 2π(10.12/10 − 1) per played period, and a
//! table re-timed for 10.12 ms does not (the corrected procedure, issue #14).

use twin::pipeline::card::Card;
use twin::pipeline::card::{Controller, Interpolation};
use twin::pipeline::setpoints::SetpointTable;

fn table(f: impl Fn(f64) -> f64, interval_s: f64, n: usize) -> SetpointTable {
    SetpointTable {
        interval_s,
        points: (0..n)
            .map(|k| [f(k as f64 * interval_s), 0.0, 0.0, 0.0, 0.0, 0.0])
            .collect(),
        joints: ["a", "b", "c", "d", "e", "f"].map(String::from),
    }
}

fn controller(actual_interval_s: f64, interpolation: Interpolation) -> Controller {
    Controller {
        contour_interval_s: 0.01,
        actual_interval_s,
        interpolation,
        retime: false,
        model_feedforward: false,
    }
}

#[test]
fn plays_every_point_at_its_actual_time() {
    let t = table(|t| (10.0 * t).sin(), 0.01, 101);
    for interpolation in [
        Interpolation::Cubic,
        Interpolation::C2Cubic,
        Interpolation::Linear,
    ] {
        let card = Card::new(&t, &controller(0.01012, interpolation));
        for (k, row) in t.points.iter().enumerate() {
            assert!(
                (card.setpoint(k as f64 * 0.01012)[0] - row[0]).abs() < 1e-12,
                "point {k}"
            );
        }
        assert_eq!(
            card.setpoint(100.0)[0],
            t.points[100][0],
            "holds the last point"
        );
    }
}

#[test]
fn the_cubic_reproduces_a_quadratic_and_the_linear_a_line() {
    let quadratic = |t: f64| 3.0 * t * t - t + 0.5;
    let card = Card::new(
        &table(quadratic, 0.01, 50),
        &controller(0.01, Interpolation::Cubic),
    );
    // Between the second and the second-last point (the end segments take the chord's slope).
    for k in 100..4800 {
        let t = k as f64 * 1e-4;
        assert!(
            (card.setpoint(t)[0] - quadratic(t)).abs() < 1e-12,
            "t = {t}"
        );
    }
    let line = |t: f64| 2.0 * t - 1.0;
    let card = Card::new(
        &table(line, 0.01, 50),
        &controller(0.01, Interpolation::Linear),
    );
    assert!((card.setpoint(0.123)[0] - line(0.123)).abs() < 1e-12);
}

#[test]
fn a_slow_card_stretches_the_period() {
    // Set-points of sin(10t) at 10 ms, played at 10.12 ms: the played signal is
    // sin(10 t · 10/10.12); after one played period it has fallen 2π(10.12/10 − 1)
    // behind the command, 4.32°.
    let t = table(|t| (10.0 * t).sin(), 0.01, 1001);
    let card = Card::new(&t, &controller(0.01012, Interpolation::Cubic));
    // The card's own upward zero crossing at the end of its first period, by bisection
    // between a quarter before and after the command's (2π/10 s)...
    let (mut below, mut above) = (0.5, 0.75);
    assert!(card.setpoint(below)[0] < 0.0 && card.setpoint(above)[0] > 0.0);
    while above - below > 1e-9 {
        let mid = 0.5 * (below + above);
        if card.setpoint(mid)[0] < 0.0 {
            below = mid;
        } else {
            above = mid;
        }
    }
    // ...is where the command is 2π(1.012 − 1) rad into its second period.
    let lag_deg = (10.0 * below - 2.0 * std::f64::consts::PI).to_degrees();
    assert!((lag_deg - 4.32).abs() < 0.005, "{lag_deg}");
}

/// Second derivative of the card's output at `t` by central differences (1/s²).
fn curvature(card: &Card, t: f64, h: f64) -> f64 {
    (card.setpoint(t + h)[0] - 2.0 * card.setpoint(t)[0] + card.setpoint(t - h)[0]) / (h * h)
}

#[test]
fn the_c2_spline_reproduces_a_cubic_from_rest_and_its_acceleration_does_not_jump() {
    // A cubic that starts at rest (zero slope, the card's clamped start) is reproduced
    // exactly, the not-a-knot end included.
    let cubic = |t: f64| 4.0 * t * t * t - 2.0 * t * t + 0.5;
    let card = Card::new(
        &table(cubic, 0.01, 50),
        &controller(0.01, Interpolation::C2Cubic),
    );
    for k in 0..4900 {
        let t = k as f64 * 1e-4;
        assert!((card.setpoint(t)[0] - cubic(t)).abs() < 1e-10, "t = {t}");
    }
    // Through a sine's points, the acceleration across a point: continuous for the C²
    // spline, a jump for the Catmull–Rom (the budget's `contour_interpolation`).
    let sine = table(|t| (10.0 * t).sin(), 0.01, 200);
    let jump = |interpolation| {
        let card = Card::new(&sine, &controller(0.01, interpolation));
        // Across point 50.
        let (h, at) = (1e-4, 0.5);
        (curvature(&card, at + 2.0 * h, h) - curvature(&card, at - 2.0 * h, h)).abs()
    };
    // Acceleration amplitude 100 /s²; across 0.4 ms a smooth one changes by 0.4 at most.
    const SMOOTH_CHANGE: f64 = 0.5;
    assert!(
        jump(Interpolation::C2Cubic) < SMOOTH_CHANGE,
        "{}",
        jump(Interpolation::C2Cubic)
    );
    assert!(
        jump(Interpolation::Cubic) > 10.0 * SMOOTH_CHANGE,
        "{}",
        jump(Interpolation::Cubic)
    );
}

#[test]
fn a_table_retimed_for_the_slow_card_plays_the_command_on_time() {
    // Point k is the command at k × 10.12 ms; the card plays it at k × 10.12 ms, so at
    // every played time its output is the command at that time, within the spline's
    // error (5 ω⁴h⁴/384 of the amplitude, 1.4e-6, away from the ends). The command
    // starts from rest, as every profile does.
    let command = |t: f64| 1.0 - (10.0 * t).cos();
    let retimed = table(command, 0.01012, 600);
    let card = Card::new(&retimed, &controller(0.01012, Interpolation::C2Cubic));
    let worst = (0..60000)
        .map(|k| {
            let t = k as f64 * 1e-4;
            (card.setpoint(t)[0] - command(t)).abs()
        })
        .fold(0.0, f64::max);
    const SPLINE_ERROR: f64 = 1e-5;
    assert!(worst < SPLINE_ERROR, "{worst}");
}
