//! Pre-flight rehearsal (issue "Pre-flight rehearsal of rocket profiles"): flight files
//! in each format and unit choice, the classical washout's filters against their
//! transfer functions (Nahon & Reid 1990), tilt coordination holding a sustained
//! specific force within its rate limit, and a rehearsal that never commands the rig
//! past a limit.

mod common;

use std::f64::consts::PI;

use nalgebra::{Rotation3, Vector3};
use proptest::prelude::*;
use twin::flight::cueing::{self, Filter, HighPass1, Params};
use twin::flight::{Flight, Format};
use twin::pipeline::setpoints;
use twin::units::STANDARD_GRAVITY;

const FS_HZ: f64 = 1000.0;
/// The bilinear transform at 1 kHz against the analog response of a 0.5 Hz filter:
/// errors of order (ωT)² ≈ 1e-5; read at the thesis's three decimals.
const RESPONSE_TOLERANCE: f64 = 1e-3;

/// The discrete step response, each sample paired with the time it answers: the
/// bilinear transform integrates by trapezoids, so a step applied at sample 0 acts as
/// the analog step half a sample earlier.
fn step_response(filter: &mut dyn FnMut(f64) -> f64, seconds: f64) -> Vec<(f64, f64)> {
    (0..(seconds * FS_HZ) as usize)
        .map(|k| ((k as f64 + 0.5) / FS_HZ, filter(1.0)))
        .collect()
}

#[test]
fn washout_high_pass_step_responses_match_their_transfer_functions() {
    let (f0, w) = (0.5, 2.0 * PI * 0.5);
    // Second order, critically damped: s²/(s + ω)² → e^{−ωt}(1 − ωt).
    let mut hp = Filter::high_pass_2(FS_HZ, f0, 1.0);
    for (t, y) in step_response(&mut |x| hp.run(x), 4.0) {
        let want = (-w * t).exp() * (1.0 - w * t);
        assert!(
            (y - want).abs() <= RESPONSE_TOLERANCE,
            "t {t}: {y} vs {want}"
        );
    }
    // Second order, ζ = 0.7: e^{−ζωt}(cos ω_d t − ζ/√(1−ζ²) sin ω_d t).
    let zeta: f64 = 0.7;
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let mut hp = Filter::high_pass_2(FS_HZ, f0, zeta);
    for (t, y) in step_response(&mut |x| hp.run(x), 4.0) {
        let want = (-zeta * w * t).exp()
            * ((wd * t).cos() - zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin());
        assert!(
            (y - want).abs() <= RESPONSE_TOLERANCE,
            "t {t}: {y} vs {want}"
        );
    }
    // First order: s/(s + ω) → e^{−ωt}.
    let mut hp1 = HighPass1::new(FS_HZ, f0);
    for (t, y) in step_response(&mut |x| hp1.run(x), 4.0) {
        let want = (-w * t).exp();
        assert!(
            (y - want).abs() <= RESPONSE_TOLERANCE,
            "t {t}: {y} vs {want}"
        );
    }
    // The tilt's low-pass, ζ = 1: ω²/(s + ω)² → 1 − e^{−ωt}(1 + ωt).
    let mut lp = Filter::low_pass_2(FS_HZ, f0, 1.0);
    for (t, y) in step_response(&mut |x| lp.run(x), 4.0) {
        let want = 1.0 - (-w * t).exp() * (1.0 + w * t);
        assert!(
            (y - want).abs() <= RESPONSE_TOLERANCE,
            "t {t}: {y} vs {want}"
        );
    }
}

#[test]
fn washout_sine_responses_match_their_transfer_functions() {
    let (f0, zeta) = (0.5, 0.7);
    let w0 = 2.0 * PI * f0;
    for ratio in [0.5, 1.0, 2.0] {
        let w = ratio * w0;
        let s = nalgebra::Complex::new(0.0, w);
        let h = s * s / (s * s + 2.0 * zeta * w0 * s + w0 * w0);
        let mut hp = Filter::high_pass_2(FS_HZ, f0, zeta);
        let (mut t, mut y) = (Vec::new(), Vec::new());
        for k in 0..(40.0 * FS_HZ) as usize {
            let tt = k as f64 / FS_HZ;
            let out = hp.run((w * tt).cos());
            if tt >= 20.0 {
                t.push(tt);
                y.push(out);
            }
        }
        let (amplitude, lag) = twin::study::fit_sinusoid(&t, &y, w);
        assert!(
            (amplitude - h.norm()).abs() <= RESPONSE_TOLERANCE,
            "{ratio}: |H| {amplitude} vs {}",
            h.norm()
        );
        // y = A cos(ωt − φ): φ = −arg H.
        let phase_error = ((lag + h.arg() + PI).rem_euclid(2.0 * PI) - PI).abs();
        assert!(
            phase_error <= RESPONSE_TOLERANCE,
            "{ratio}: phase {lag} vs {}",
            -h.arg()
        );
    }
}

fn plain_flight(rows: &[(f64, [f64; 6])]) -> Flight {
    let mut text =
        String::from("time (s),fx (m/s²),fy (m/s²),fz (m/s²),wx (rad/s),wy (rad/s),wz (rad/s)\n");
    for (t, v) in rows {
        text += &format!(
            "{t},{},{},{},{},{},{}\n",
            v[0], v[1], v[2], v[3], v[4], v[5]
        );
    }
    Flight::parse(&text, "test.csv", Default::default()).unwrap()
}

/// A sustained sideways specific force (rocket y, the plate's x) is held by tilting the
/// plate, so that gravity supplies it, and the tilt never turns faster than its limit.
#[test]
fn tilt_coordination_holds_a_sustained_specific_force_within_the_tilt_rate_limit() {
    let g = STANDARD_GRAVITY;
    let lateral = 0.8;
    let flight = plain_flight(&[
        (0.0, [g, lateral, 0.0, 0.0, 0.0, 0.0]),
        (20.0, [g, lateral, 0.0, 0.0, 0.0, 0.0]),
    ]);
    let mut params = Params::preset("classical").unwrap();
    params.specific_force_scale = Vector3::repeat(1.0);
    let model = common::sp100d();
    let cue = cueing::cue(&model, &flight, &params, 1e-3, 0.01, &Rotation3::identity()).unwrap();
    assert_eq!(cue.scale, 1.0, "{:?}", cue.bound_by);
    let limit = params.tilt_rate_limit_rad_s * 1e-3 * (1.0 + 1e-9);
    for w in cue.samples.windows(2) {
        for j in 0..2 {
            assert!(
                (w[1].tilt_rad[j] - w[0].tilt_rad[j]).abs() <= limit,
                "t {}",
                w[1].time_s
            );
        }
    }
    assert!(
        cue.samples.iter().any(|s| s.tilt_rate_limited),
        "the limit bound on the way"
    );
    // Settled: gravity along the tilted plate's x is the commanded specific force, up to
    // where the taper fades the cue out at the window's end.
    let whole = cue.profile.duration_s - cue.taper_rig_s;
    let last = cue.samples.iter().rfind(|s| s.time_s <= whole).unwrap();
    let seen = Rotation3::from_euler_angles(last.tilt_rad[0], last.tilt_rad[1], 0.0).transpose()
        * Vector3::new(0.0, 0.0, g);
    assert!((seen.x - lateral).abs() < 1e-3, "{seen}");
    assert!(seen.y.abs() < 1e-3);
}

/// The same flight written with each of OpenRocket's unit choices parses to the same SI
/// values.
#[test]
fn an_openrocket_file_in_any_units_parses_to_the_same_si_values() {
    let rows = [
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 90.0),
        (0.5, 120.0, 6.0, 10.0, 2.0, 1.0, 87.0),
        (1.0, 110.0, 5.0, 360.0, 3.0, -1.0, 86.0),
        (3.0, -12.0, 0.5, 720.0, 1.0, 0.0, 85.0),
    ];
    let write = |accel: (&str, f64), rate: (&str, f64), angle: (&str, f64)| {
        let mut text = format!(
            "# A rocket (Up to date)\n# 4 data points written for 7 variables.\n#\n# Time (s),Vertical acceleration ({a}),Lateral acceleration ({a}),Roll rate ({r}),Pitch rate ({r}),Yaw rate ({r}),Vertical orientation (zenith) ({z})\n# Event LAUNCH occurred at t=0 seconds\n",
            a = accel.0,
            r = rate.0,
            z = angle.0
        );
        for (k, row) in rows.iter().enumerate() {
            if k == 3 {
                text += "# Event BURNOUT occurred at t=2.53 seconds\n";
            }
            text += &format!(
                "{},{},{},{},{},{},{}\n",
                row.0,
                row.1 / accel.1,
                row.2 / accel.1,
                row.3 / rate.1,
                row.4 / rate.1,
                row.5 / rate.1,
                row.6 / angle.1
            );
        }
        Flight::parse(&text, "flight.csv", Default::default()).unwrap()
    };
    let deg = PI / 180.0;
    let reference = write(("m/s²", 1.0), ("°/s", 1.0), ("°", 1.0));
    assert_eq!(reference.format, Format::OpenRocket);
    assert_eq!(
        reference.events,
        vec![("LAUNCH".to_string(), 0.0), ("BURNOUT".to_string(), 2.53)]
    );
    // On the pad, vertical: 1 g along the axis.
    assert!(
        (reference.specific_force_m_s2[0] - Vector3::new(STANDARD_GRAVITY, 0.0, 0.0)).norm()
            < 1e-12
    );
    assert!((reference.rate_rad_s[2].x - 360.0 * deg).abs() < 1e-12);
    for (accel, rate, angle) in [
        (("ft/s²", 0.3048), ("rad/s", 1.0 / deg), ("rad", 1.0 / deg)),
        (("G", STANDARD_GRAVITY), ("r/s", 360.0), ("°", 1.0)),
        (("m/s²", 1.0), ("rpm", 6.0), ("°", 1.0)),
    ] {
        let other = write(accel, rate, angle);
        for k in 0..rows.len() {
            assert!(
                (other.specific_force_m_s2[k] - reference.specific_force_m_s2[k]).norm() < 1e-9,
                "{accel:?} row {k}"
            );
            assert!(
                (other.rate_rad_s[k] - reference.rate_rad_s[k]).norm() < 1e-12,
                "{rate:?} row {k}"
            );
        }
    }
}

#[test]
fn bad_flight_files_name_the_file_the_line_and_the_column() {
    let header = "# Time (s),Vertical acceleration (m/s²),Lateral acceleration (m/s²),Roll rate (°/s),Pitch rate (°/s),Yaw rate (°/s),Vertical orientation (zenith) (°)\n";
    let cases = [
        (
            format!("{header}0,0,0,0,0,0,90\n1,0,0,fast,0,0,90\n"),
            "f.csv:3: column `Roll rate`: `fast` is not a number",
        ),
        (
            // A time that repeats is merged (tests/rocketpy_files.rs); one that goes back
            // is refused.
            format!("{header}0,0,0,0,0,0,90\n1,0,0,0,0,0,90\n0.5,0,0,0,0,0,90\n"),
            "f.csv:4: column `Time`: time 0.5 s after 1 s; expected times that do not go back",
        ),
        (
            header.replace("(°/s),Pitch", "(deg/min),Pitch") + "0,0,0,0,0,0,90\n1,0,0,0,0,0,90\n",
            "f.csv:1: column `Roll rate`: unit `deg/min`; expected rad/s, °/s, r/s or rpm",
        ),
        (
            header.replace(",Yaw rate (°/s)", "") + "0,0,0,0,0,90\n1,0,0,0,0,90\n",
            "f.csv:1: no column `Yaw rate`",
        ),
    ];
    for (text, want) in cases {
        let err = Flight::parse(&text, "f.csv", Default::default())
            .unwrap_err()
            .to_string();
        assert!(err.starts_with(want), "got  {err}\nwant {want}");
    }
}

/// The RocketPy export: `# `-prefixed header, cells joined by ", " in older versions,
/// and more data columns than the header names.
#[test]
fn a_rocketpy_export_reads_the_body_frame_specific_force() {
    let text = "# Time (s), Ax (m/s²), Ay (m/s²), Az (m/s²), ω1 (rad/s), ω2 (rad/s), ω3 (rad/s), e0, e1, e2, e3\n\
                0.000000,0.000000,0.000000,0.000000,0.000000,0.000000,0.000000,1.000000,0.000000,0.000000,0.000000,7.0\n\
                1.000000,0.000000,0.000000,100.000000,0.100000,0.200000,3.000000,1.000000,0.000000,0.000000,0.000000,7.0\n";
    let f = Flight::parse(text, "rocketpy.csv", Default::default()).unwrap();
    assert_eq!(f.format, Format::RocketPy);
    // Upright (identity attitude): the axial specific force is a_z + g; ω3 is the roll.
    assert!(
        (f.specific_force_m_s2[1] - Vector3::new(100.0 + STANDARD_GRAVITY, 0.0, 0.0)).norm() < 1e-9
    );
    assert!((f.rate_rad_s[1] - Vector3::new(3.0, 0.1, 0.2)).norm() < 1e-12);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]
    /// Whatever the flight (up to 20 g along the axis, 5 g sideways, 2000 °/s of spin,
    /// 200 °/s of pitch and yaw), the cued profile passes the pipeline's limit check.
    #[test]
    fn a_rehearsal_never_commands_the_rig_past_a_limit(
        knots in proptest::collection::vec(
            (0.0f64..20.0, -5.0f64..5.0, -5.0f64..5.0, -2000.0f64..2000.0, -200.0f64..200.0, -200.0f64..200.0),
            3..8,
        )
    ) {
        let g = STANDARD_GRAVITY;
        let step = 0.3;
        // On the pad first (a plain flight must show its 1 g there), then the knots.
        let rows: Vec<(f64, [f64; 6])> = std::iter::once((0.0, [g, 0.0, 0.0, 0.0, 0.0, 0.0]))
            .chain(knots.iter().enumerate().map(|(k, v)| {
                ((k + 1) as f64 * step, [g * (1.0 + v.0), g * v.1, g * v.2, v.3.to_radians(), v.4.to_radians(), v.5.to_radians()])
            }))
            .collect();
        let flight = plain_flight(&rows);
        let model = common::sp100d();
        let params = Params::preset("classical").unwrap();
        let cue = cueing::cue(&model, &flight, &params, 1e-3, 0.01, &Rotation3::identity()).unwrap();
        let trajectory = twin::pipeline::profile::integrate(&cue.profile, &model.geometry.home).unwrap();
        let plan = setpoints::plan(&model, &trajectory, 0.01);
        prop_assert!(plan.violations.is_empty(), "{}", plan.violations[0]);
        prop_assert!(plan.clashes.is_empty(), "{}", plan.clashes[0]);
    }
}

/// A window the flight does not cover, or shorter than one card interval, is refused
/// naming the key, the value and what was expected, before anything runs (issue #15:
/// the short one panicked, the one outside was rehearsed on the held last row).
#[test]
fn a_cueing_window_outside_the_flight_or_too_short_is_refused() {
    let g = STANDARD_GRAVITY;
    let flight = plain_flight(&[
        (0.0, [g, 0.0, 0.0, 0.0, 0.0, 0.0]),
        (5.0, [g, 0.0, 0.0, 0.0, 0.0, 0.0]),
    ]);
    let model = common::sp100d();
    let mut params = Params::preset("classical").unwrap();
    for (window, expected) in [
        ([4.0, 6.0], "inside the flight, which runs from 0 s to 5 s"),
        (
            [1.0, 1.005],
            "at least 10.000 ms, one of the card's intervals",
        ),
    ] {
        params.window_s = Some(window);
        let err = cueing::cue(&model, &flight, &params, 1e-3, 0.01, &Rotation3::identity())
            .map(|_| ())
            .unwrap_err();
        assert!(err.starts_with("cueing.window_s = ["), "{err}");
        assert!(err.contains(expected), "{err}");
    }
}

/// Without `cueing.window_s` the window is chosen from the flight (issue #27): a plain
/// flight without events, from 0.5 s before lift-off (the specific force first past
/// 1.5 g) to 1 s after burnout (first down to zero after it); and the cue fades in and
/// out over `cueing.taper_s`, so that a window opening mid-boost does not step.
#[test]
fn the_window_is_chosen_from_the_flight_and_the_cue_fades_in_and_out() {
    let g = STANDARD_GRAVITY;
    let mut rows = Vec::new();
    for k in 0..=800 {
        let t = k as f64 * 0.01;
        // On the pad to 2 s, a 5 g boost to 4.5 s, then a 2 g drag.
        let fx = if t < 2.0 {
            g
        } else if t < 4.5 {
            5.0 * g
        } else {
            -2.0 * g
        };
        rows.push((t, [fx, 0.0, 0.0, 0.0, 0.0, 0.0]));
    }
    let flight = plain_flight(&rows);
    let params = Params::preset("classical").unwrap();
    let w = cueing::window(&flight, &params);
    assert!((w.start_s - 1.5).abs() < 1e-9, "{w:?}");
    assert!((w.end_s - 5.5).abs() < 1e-9, "{w:?}");
    assert!(w.chosen.contains("first past 1.5 g"), "{}", w.chosen);
    assert!(!w.from_key);
    // A window opening mid-boost: the cue starts from rest and fades in.
    let mut mid = params.clone();
    mid.window_s = Some([3.0, 5.0]);
    let model = common::sp100d();
    let cue = cueing::cue(&model, &flight, &mid, 1e-3, 0.01, &Rotation3::identity()).unwrap();
    let at = |t: f64| cueing::taper_weight(t, cue.profile.duration_s, cue.taper_rig_s);
    assert_eq!(at(0.0), 0.0);
    assert!((at(0.125) - 0.5).abs() < 1e-12);
    assert_eq!(at(1.0), 1.0);
    let trajectory =
        twin::pipeline::profile::integrate(&cue.profile, &model.geometry.home).unwrap();
    let first = trajectory.samples[0].accel_m_s2;
    assert!(first.norm() < 1e-9, "the cue opens at rest: {first:?}");
    // Without the taper the same window opens with the boost's step.
    mid.taper_s = 0.0;
    let stepped = cueing::cue(&model, &flight, &mid, 1e-3, 0.01, &Rotation3::identity()).unwrap();
    let trajectory =
        twin::pipeline::profile::integrate(&stepped.profile, &model.geometry.home).unwrap();
    assert!(trajectory.samples[0].accel_m_s2.norm() > 0.1);
}
