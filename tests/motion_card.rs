//! The motion card (DIGEST §6, §7): it plays point k of the set-point table at
//! k · actual interval, through every point, with a cubic spline or straight lines
//! between them; played at 10.12 ms instead of 10 ms, a 10 rad/s set-point sine falls
//! behind its command by 2π(10.12/10 − 1) per played period.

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
    }
}

#[test]
fn plays_every_point_at_its_actual_time() {
    let t = table(|t| (10.0 * t).sin(), 0.01, 101);
    for interpolation in [Interpolation::Cubic, Interpolation::Linear] {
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
    let played_period = 2.0 * std::f64::consts::PI / 10.0 * 1.012;
    // The played signal crosses zero upward at the end of its first period...
    let (a, b) = (
        card.setpoint(played_period - 1e-4)[0],
        card.setpoint(played_period + 1e-4)[0],
    );
    assert!(a < 0.0 && b > 0.0, "{a} {b}");
    // ...where the command is 2π(1.012 − 1) rad into its second period.
    let lag_deg = (10.0 * played_period - 2.0 * std::f64::consts::PI).to_degrees();
    assert!((lag_deg - 4.32).abs() < 0.005, "{lag_deg}");
}
