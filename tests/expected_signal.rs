//! `twin expected` (issue #14, fix 1): what the sensor should read of the command on
//! the DAQ's time base, the expectation the team's LabVIEW comparison uses instead of
//! eq. 6.2. Checked against closed forms, not against the code that computes it.

mod common;

use std::f64::consts::PI;

use common::twin;

/// The closed form of a one-pole filter's steady response to A cos ωt is
/// A/√(1 + (ωτ)²) cos(ωt − atan ωτ); the first-order hold at 1 ms is exact for a linear
/// input, so for a 10 rad/s cosine it is within (ω Δt)²/12 ≈ 1e-5 of it, relative.
const FILTERED_COSINE: f64 = 1e-4;

/// Fig. 6.1(a)'s Px profile, 500 cos 10t mm/s², with no rotation: the sensor reads the
/// plate's acceleration (the lever arm adds nothing without rotation) through its 50 Hz
/// pole, plus the static 1 g on z, and the volts are V₀ + k x of the preset.
#[test]
fn the_expectation_is_the_command_through_the_known_pole_in_units_and_volts() {
    let out = std::env::temp_dir().join(format!("twin-expected-{}.csv", std::process::id()));
    let o = twin(&[
        "expected",
        "scenarios/fig6_1a_px.toml",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,ax_m_s2,ay_m_s2,az_m_s2,wx_rad_s,wy_rad_s,wz_rad_s,ax_v,ay_v,az_v,wx_v,wy_v,wz_v"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    // 10 s at the AR10 preset's 1 kHz, both ends.
    assert_eq!(rows.len(), 10_001);
    let (a, w) = (0.5, 10.0);
    let tau = 1.0 / (2.0 * PI * 50.0);
    let gain = 1.0 / (1.0 + (w * tau) * (w * tau)).sqrt();
    let lag = (w * tau).atan();
    // The scenario's own gravity (9.81), the preset's 2.5 V zero and 0.2 V/g.
    let (g, zero_v, v_per_m_s2) = (9.81, 2.5, 0.2 / twin::units::STANDARD_GRAVITY);
    for r in rows.iter().filter(|r| r[0] >= 0.1) {
        let want = a * gain * (w * r[0] - lag).cos();
        assert!(
            (r[1] - want).abs() <= FILTERED_COSINE * a,
            "t = {}: {} vs {want}",
            r[0],
            r[1]
        );
        assert!(r[2].abs() < 1e-12 && (r[3] - g).abs() < 1e-12);
        assert!(r[4..7].iter().all(|x| x.abs() < 1e-12));
        assert!((r[7] - (zero_v + v_per_m_s2 * r[1])).abs() < 1e-9);
        assert!((r[9] - (zero_v + v_per_m_s2 * g)).abs() < 1e-9);
    }
}

/// Without a sensor there is nothing to expect: refused in one line.
#[test]
fn a_scenario_without_a_sensor_is_refused() {
    let path = std::env::temp_dir().join(format!("twin-expected-bare-{}.toml", std::process::id()));
    std::fs::write(
        &path,
        "schema = 1\nname = \"bare\"\n[profile]\nduration_s = 1.0\n",
    )
    .unwrap();
    let err = common::one_line_error(&twin(&[
        "expected",
        path.to_str().unwrap(),
        "--out",
        "/tmp/x.csv",
    ]));
    assert!(err.contains("no [sensor] table"), "{err}");
}

/// The specific force and rates of a sensor at `r` (plate frame, m) on a plate turning
/// about one of its axes from level, by the closed form of rigid-body kinematics:
/// f = α̇ω×r + ω×(ω×r) + Rᵀ(0, 0, g), ω along the axis, θ(t) = Ω/ω (1 − cos ωt) for the
/// rate Ω sin ωt. `axis` 0 is roll about x (gravity through the tilt), 2 yaw about z.
fn turning_sensor(axis: usize, rate: f64, omega: f64, r: [f64; 3], g: f64, t: f64) -> [f64; 6] {
    let theta = rate / omega * (1.0 - (omega * t).cos());
    let (w, dw) = (rate * (omega * t).sin(), rate * omega * (omega * t).cos());
    let [rx, ry, rz] = r;
    match axis {
        // Rx(θ): gravity reads g (0, sin θ, cos θ) in the plate's frame.
        0 => [
            0.0,
            -dw * rz - w * w * ry + g * theta.sin(),
            dw * ry - w * w * rz + g * theta.cos(),
            w,
            0.0,
            0.0,
        ],
        _ => [-dw * ry - w * w * rx, dw * rx - w * w * ry, g, 0.0, 0.0, w],
    }
}

/// What a test with rotation expects: Fig. 6.1(d)'s roll 30 sin 10t °/s and (f)'s yaw
/// 25 sin 10t °/s, with the AR10 at (80, 50, 30) mm on the plate. The lever arm
/// (tangential and centripetal) and gravity through the tilt are the closed form of
/// rigid-body kinematics, put through the 50 Hz pole by its exact one-step solution at a
/// step of 10 µs (independent of the twin's first-order hold at the 1 ms step, which
/// agrees with it to (ω Δt)² of the signal).
#[test]
fn with_rotation_the_expectation_is_the_lever_arm_and_gravity_through_the_tilt() {
    /// The closed form filtered at 10 µs against the twin's hold at 1 ms: a part in 10⁴
    /// of the largest signal, as for the cosine above.
    const OF_THE_SIGNAL: f64 = 1e-4;
    /// At the command's last sample α can only be the last 1 ms piece's slope, half a
    /// sample late: first order there (measured 3.8e-4 of the signal on yaw's y).
    const AT_THE_END_OF_THE_SIGNAL: f64 = 5e-4;
    for (file, axis, rate_deg_s) in [("fig6_1d_roll", 0, 30.0), ("fig6_1f_yaw", 2, 25.0)] {
        let out =
            std::env::temp_dir().join(format!("twin-expected-{file}-{}.csv", std::process::id()));
        let o = twin(&[
            "expected",
            &format!("scenarios/{file}.toml"),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(&out).unwrap();
        std::fs::remove_file(&out).ok();
        let rows: Vec<Vec<f64>> = text
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let (rate, omega, r, g) = (rate_deg_s * PI / 180.0, 10.0, [0.08, 0.05, 0.03], 9.81);
        let tau = 1.0 / (2.0 * PI * 50.0);
        // The pole from rest (the sensor at rest before t = 0 reads f(0⁻) = (0, 0, g)).
        let h = 1e-5;
        let decay = (-h / tau).exp();
        let mut y = turning_sensor(axis, 0.0, omega, r, g, 0.0);
        let mut t = 0.0;
        let mut worst = [0.0f64; 6];
        let mut signal = [0.0f64; 6];
        for row in &rows {
            while t < row[0] - 0.5 * h {
                // Exact for a linear input over the step: the input at its midpoint.
                let x = turning_sensor(axis, rate, omega, r, g, t + 0.5 * h);
                for c in 0..6 {
                    y[c] = decay * y[c] + (1.0 - decay) * x[c];
                }
                t += h;
            }
            let allowed = if row[0] >= 10.0 - 1e-9 {
                AT_THE_END_OF_THE_SIGNAL / OF_THE_SIGNAL
            } else {
                1.0
            };
            for c in 0..6 {
                worst[c] = worst[c].max((row[1 + c] - y[c]).abs() / allowed);
                signal[c] = signal[c].max((y[c] - if c == 2 { g } else { 0.0 }).abs());
            }
        }
        let largest = [
            signal[..3].iter().copied().fold(0.0, f64::max),
            signal[3..].iter().copied().fold(0.0, f64::max),
        ];
        for c in 0..6 {
            let scale = largest[c / 3];
            assert!(
                worst[c] <= OF_THE_SIGNAL * scale,
                "{file} channel {c}: {:.3e} off the closed form (largest signal {scale:.3e}; the last sample's counted at a fifth)",
                worst[c]
            );
        }
    }
}
