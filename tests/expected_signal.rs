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
