//! Stage 1 (DIGEST §6, Fig. 4.2(a)): the commanded acceleration and Euler-angle-rate
//! profiles integrate to the plate's motion within 1e-9 of the closed-form integrals
//! for the thesis's cosine and sine profiles (Fig. 6.1, 6.2), and a profile whose
//! integral runs away is flagged.

mod common;

use twin::pipeline::profile::{self, drift};
use twin::scenario::Scenario;

/// The accuracy target, relative to each motion's amplitude.
const RELATIVE: f64 = 1e-9;

fn scenario(profile: &str) -> Scenario {
    let text = format!("schema = 1\nname = \"t\"\n[profile]\nduration_s = 10.0\n{profile}\n");
    Scenario::parse(&text, "test.toml").unwrap()
}

#[test]
fn mixed6_motion_matches_the_closed_form_integrals() {
    // Fig. 6.2: P̈ = A cos ωt from rest: Ṗ = (A/ω) sin ωt, P = (A/ω²)(1 − cos ωt);
    // α̇ = B sin ωt: α = (B/ω)(1 − cos ωt).
    let s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let model = common::sp100d();
    let home = model.geometry.home;
    let t = profile::integrate(&s.profile, &home).unwrap();
    let (a, b, w) = (1.0, 20f64.to_radians(), 10.0);
    let (p_amp, v_amp, angle_amp) = (a / (w * w), a / w, b / w);
    let mut worst = [0.0f64; 3];
    for sample in &t.samples {
        let tt = sample.time_s;
        let x = sample.pose.to_vector() - home.to_vector();
        for axis in 0..3 {
            worst[0] = worst[0].max((x[axis] - p_amp * (1.0 - (w * tt).cos())).abs() / p_amp);
            worst[1] = worst[1].max((sample.velocity[axis] - v_amp * (w * tt).sin()).abs() / v_amp);
            worst[2] =
                worst[2].max((x[axis + 3] - angle_amp * (1.0 - (w * tt).cos())).abs() / angle_amp);
        }
    }
    assert!(
        worst.iter().all(|&e| e <= RELATIVE),
        "relative errors position, velocity, angle: {worst:?}"
    );
    assert_eq!(t.samples.len(), 1_891, "three periods at 1 ms");
}

#[test]
fn the_single_axis_motions_match_the_closed_form_integrals() {
    // Fig. 6.1(a–f): each one coordinate, P̈ = A cos ωt (mm/s²) or α̇ = B sin ωt (°/s),
    // from rest: P = (A/ω²)(1 − cos ωt), α = (B/ω)(1 − cos ωt); the others stay home.
    let home = common::sp100d().geometry.home;
    let w = 10.0;
    for (file, coordinate, amplitude) in [
        ("fig6_1a_px", 0, 0.5 / (w * w)),
        ("fig6_1b_py", 1, 2.5 / (w * w)),
        ("fig6_1c_pz", 2, 1.0 / (w * w)),
        ("fig6_1d_roll", 3, 30f64.to_radians() / w),
        ("fig6_1e_pitch", 4, 20f64.to_radians() / w),
        ("fig6_1f_yaw", 5, 25f64.to_radians() / w),
    ] {
        let s = Scenario::load(common::repo_path(&format!("scenarios/{file}.toml"))).unwrap();
        let t = profile::integrate(&s.profile, &home).unwrap();
        let mut worst = 0.0f64;
        for sample in &t.samples {
            let x = sample.pose.to_vector() - home.to_vector();
            for c in 0..6 {
                let want = if c == coordinate {
                    amplitude * (1.0 - (w * sample.time_s).cos())
                } else {
                    0.0
                };
                worst = worst.max((x[c] - want).abs() / amplitude);
            }
        }
        assert!(
            worst <= RELATIVE,
            "{file}: {worst:e} of the amplitude off the closed form"
        );
    }
}

#[test]
fn initial_conditions_are_honoured() {
    let s = scenario(
        "[profile.initial]\nposition_mm = [1, 2, 3]\nattitude_deg = [1, 0, -1]\nvelocity_mm_s = [10, 0, 0]",
    );
    let home = common::sp100d().geometry.home;
    let t = profile::integrate(&s.profile, &home).unwrap();
    let last = t.samples.last().unwrap();
    let x = last.pose.to_vector() - home.to_vector();
    // Uniform motion at 10 mm/s for 10 s from 1 mm.
    assert!(
        (x[0] - 0.101).abs() < 1e-12
            && (x[1] - 0.002).abs() < 1e-12
            && (x[2] - 0.003).abs() < 1e-12
    );
    assert!((x[3] - 1f64.to_radians()).abs() < 1e-12 && (x[5] + 1f64.to_radians()).abs() < 1e-12);
}

#[test]
fn a_sine_acceleration_from_rest_drifts_and_a_cosine_does_not() {
    let home = common::sp100d().geometry.home;
    let sine = profile::integrate(
        &scenario("[profile.accel_mm_s2]\nx = \"100*sin(10*t)\"").profile,
        &home,
    )
    .unwrap();
    let d = drift(&sine);
    assert_eq!(d.len(), 1, "{d:?}");
    assert_eq!(d[0].coordinate, "Px");
    // Mean velocity A/ω = 10 mm/s over 10 s.
    assert!((d[0].drift - 0.1).abs() < 2e-3, "{d:?}");
    let cosine = profile::integrate(
        &scenario("[profile.accel_mm_s2]\nx = \"100*cos(10*t)\"").profile,
        &home,
    )
    .unwrap();
    assert!(drift(&cosine).is_empty());
}

#[test]
fn a_profile_that_is_not_finite_names_key_and_time() {
    let home = common::sp100d().geometry.home;
    let err = profile::integrate(
        &scenario("[profile.rate_deg_s]\npitch = \"1/t\"").profile,
        &home,
    )
    .unwrap_err();
    assert_eq!(err.key, "rate_deg_s.pitch");
    assert_eq!(err.time_s, 0.0);
    assert!(
        err.to_string().contains("\"1/t\" is inf at t = 0 s"),
        "{err}"
    );
}
