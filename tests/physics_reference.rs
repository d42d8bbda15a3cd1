//! The physics twin against an independent engine: MuJoCo, built from
//! `models/sp100d.urdf`'s own numbers by `tests/reference/mujoco/make_reference.py`
//! (the two closures as stiff `connect` constraints, the same PD law with velocity
//! feed-forward, the same 0.5 s settle), integrated with RK4 at 0.05 ms (converged: it
//! agrees with 0.025 ms to 3e-8 m/s²) through the mixed six-axis test's 1 ms
//! set-points. The twin must reproduce that record with an ideal sensor (specific
//! force at the mounted point, body rates) within [`ACCURACY_OF_SIGNAL`] of each
//! channel's signal, and with no delay of its own beyond [`DELAY_TOLERANCE_S`]: a twin
//! whose subject is a timing error (the card's 0.12 ms a point) must not add one.
//!
//! At the default 1 ms step every channel does (measured: encoders and pose within
//! 0.03 % and 0.01 ms, the accelerometer 0.05–0.10 % and 0.015 ms, the gyros 0.05 %),
//! better than MuJoCo's own Euler at that step, and a shorter step converges on the
//! reference ([`the_twin_converges_to_the_reference_as_its_step_shrinks`]). Before
//! issue #12 the twin read 0.75–2.1 ms late and 0.75–3.6 % off.
//!
//! Where the card has corners (10 ms points at 10.12 ms, Catmull–Rom, linear and C²
//! cards, soft and stiff servos: `tests/reference/mujoco/make_cards.py`), the twin's
//! noiseless sensor record is held to the reference's in every 20 ms window
//! ([`CORNER_ACCEL_RMS_M_S2`], issue #25).

use std::path::Path;

use nalgebra::Vector3;
use twin::model::RigModel;
use twin::physics::{self, SimOptions, SimRig, SimRun};
use twin::pipeline::card::Card;
use twin::pipeline::{profile, setpoints};
use twin::scenario::Scenario;

/// Largest RMS difference from the reference, as a fraction of the channel's signal
/// RMS about its mean (issue #12: 0.3 %).
const ACCURACY_OF_SIGNAL: f64 = 0.003;
/// Largest delay against the reference (s) fitted to any channel (issue #12: 0.05 ms).
const DELAY_TOLERANCE_S: f64 = 0.05e-3;
/// At a quarter of the default step, the largest RMS difference from the reference,
/// as a fraction of the channel's signal: the step's error is second order, so a
/// quarter of the step leaves a sixteenth of it (measured at most 0.03 %).
const ACCURACY_AT_QUARTER_STEP_OF_SIGNAL: f64 = ACCURACY_OF_SIGNAL / 10.0;
/// Largest numerical share of `twin scenario --convergence` on the mixed test, as a
/// fraction of each axis's signal. It is more than the engine's [`ACCURACY_OF_SIGNAL`]:
/// the sensor's first-order hold ramps the command's start, where the velocity
/// feed-forward jumps at t = 0, over the first step, which a quarter step does over a
/// quarter (measured 0.19 / 0.39 / 0.28 % on ax, ay, az before issue #25 integrated the
/// jump; 0.05–0.08 % after the first 40 ms, as the whole record now is).
const NUMERICAL_SHARE_OF_SIGNAL: f64 = 0.005;
/// What README.md states the default twin measures against the reference, per group
/// of channels (indices into [`CHANNELS`]): the largest RMS difference (% of the
/// signal) and the largest delay (ms), each to the precision printed (half a unit of
/// its last digit): encoders and plate pose 0.0008–0.030 %, ≤ 0.01 ms; accelerometer
/// 0.053 / 0.097 / 0.084 %, ≤ 0.015 ms; gyros 0.009–0.053 %, ≤ 0.002 ms.
const STATED_BY_THE_README: [(std::ops::Range<usize>, f64, f64); 5] = [
    (0..12, 0.030, 0.01),
    (12..13, 0.053, 0.015),
    (13..14, 0.097, 0.015),
    (14..15, 0.084, 0.015),
    (15..18, 0.053, 0.002),
];
/// Half a unit of the README's last digit of a percentage (0.001 %) and of a delay.
const STATED_HALF_UNIT_PCT: f64 = 0.0005;
const STATED_HALF_UNIT_MS: f64 = 0.0005;
/// `fidelity.numerical_rms` on `mixed6` as README.md states it: 0.00037 / 0.00053 /
/// 0.00053 m/s² (to 0.000005), and 0.00002–0.0001 rad/s on the rates.
const STATED_NUMERICAL_ACCEL_M_S2: [f64; 3] = [0.00037, 0.00053, 0.00053];
const STATED_NUMERICAL_HALF_UNIT_M_S2: f64 = 0.000005;
const STATED_NUMERICAL_RATES_RAD_S: std::ops::RangeInclusive<f64> = 0.000015..=0.00015;
/// The reference's step (s) between rows.
const ROW_S: f64 = 1e-3;

const CHANNELS: [&str; 18] = [
    "leg1_prismatic_m",
    "leg2_prismatic_m",
    "leg3_prismatic_m",
    "leg1_active_rad",
    "leg2_active_rad",
    "leg3_active_rad",
    "px_m",
    "py_m",
    "pz_m",
    "roll_rad",
    "pitch_rad",
    "yaw_rad",
    "ax_m_s2",
    "ay_m_s2",
    "az_m_s2",
    "wx_rad_s",
    "wy_rad_s",
    "wz_rad_s",
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The reference record: per row, time and the 18 channels.
fn reference(file: &str) -> Vec<(f64, [f64; 18])> {
    let mut reader = csv::Reader::from_path(root().join("tests/reference/mujoco").join(file))
        .expect("reference file");
    let headers = reader.headers().unwrap().clone();
    let index: Vec<usize> = CHANNELS
        .iter()
        .map(|c| headers.iter().position(|h| h == *c).expect(c))
        .collect();
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let t: f64 = r[0].parse().unwrap();
            (t, std::array::from_fn(|k| r[index[k]].parse().unwrap()))
        })
        .collect()
}

/// The twin's run of the reference scenario with `options`, as the reference's channels.
fn twin_record(options: impl FnOnce(SimOptions) -> SimOptions) -> Vec<(f64, [f64; 18])> {
    let model = RigModel::load(root().join("models/sp100d.urdf")).unwrap();
    let scenario = Scenario::load(root().join("tests/reference/mujoco/mixed6_1ms.toml")).unwrap();
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(&model, &trajectory, scenario.controller.contour_interval_s);
    let card = Card::new(&plan.setpoints, &scenario.controller);
    let options = options(scenario.simulation);
    let mut rig = SimRig::new(&model, &trajectory.samples[0].pose, options).unwrap();
    let run: SimRun = physics::simulate(&mut rig, &card, scenario.profile.duration_s);
    assert!(run.error.is_none(), "{:?}", run.error);
    let sensor = scenario.sensor.as_ref().unwrap();
    let gravity = Vector3::new(0.0, 0.0, options.gravity_m_s2);
    let every = (ROW_S / options.dt_s).round() as usize;
    run.samples
        .iter()
        .skip(every - 1)
        .step_by(every)
        .map(|s| {
            let (f, w) = sensor.sensed(&s.report.plate, &gravity);
            let q = s.report.position;
            let p = s.plate.position_m;
            let pose = [s.plate.roll_rad, s.plate.pitch_rad, s.plate.yaw_rad];
            let row = [
                q[0], q[1], q[2], q[3], q[4], q[5], p.x, p.y, p.z, pose[0], pose[1], pose[2], f.x,
                f.y, f.z, w.x, w.y, w.z,
            ];
            (s.time_s, row)
        })
        .collect()
}

/// Per channel: the RMS difference as a fraction of the reference's RMS about its mean,
/// and the delay τ (s) of `got` behind `want` that best explains the difference
/// (got(t) ≈ want(t − τ), linearised: τ = Σ (want − got) ẇ / Σ ẇ²).
fn compare(got: &[(f64, [f64; 18])], want: &[(f64, [f64; 18])]) -> Vec<(f64, f64)> {
    assert_eq!(got.len(), want.len());
    for (g, w) in got.iter().zip(want) {
        assert!((g.0 - w.0).abs() < 1e-9, "rows at {} and {} s", g.0, w.0);
    }
    (0..18)
        .map(|c| {
            let n = want.len();
            let mean = want.iter().map(|r| r.1[c]).sum::<f64>() / n as f64;
            let signal =
                (want.iter().map(|r| (r.1[c] - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
            let diff = (got
                .iter()
                .zip(want)
                .map(|(g, w)| (g.1[c] - w.1[c]).powi(2))
                .sum::<f64>()
                / n as f64)
                .sqrt();
            let (mut num, mut den) = (0.0, 0.0);
            for k in 1..n - 1 {
                let rate = (want[k + 1].1[c] - want[k - 1].1[c]) / (2.0 * ROW_S);
                num += (want[k].1[c] - got[k].1[c]) * rate;
                den += rate * rate;
            }
            (diff / signal, num / den)
        })
        .collect()
}

fn table(label: &str, result: &[(f64, f64)]) -> String {
    let mut out = format!(
        "{label}\n{:<18} {:>12} {:>12}\n",
        "channel", "rms % sig", "delay ms"
    );
    for (name, (fraction, delay)) in CHANNELS.iter().zip(result) {
        out += &format!(
            "{name:<18} {:>12.4} {:>12.4}\n",
            100.0 * fraction,
            delay * 1e3
        );
    }
    out
}

#[test]
fn the_default_twin_matches_the_converged_reference_without_delay() {
    let want = reference("mixed6_reference.csv");
    let result = compare(&twin_record(|o| o), &want);
    let report = table("twin (defaults) vs MuJoCo RK4 0.05 ms", &result);
    eprintln!("{report}");
    for (channels, percent, delay_ms) in STATED_BY_THE_README {
        let worst = |f: &dyn Fn(&(f64, f64)) -> f64| {
            result[channels.clone()].iter().map(f).fold(0.0, f64::max)
        };
        let (off, late) = (worst(&|r| 100.0 * r.0), worst(&|r| 1e3 * r.1.abs()));
        assert!(
            off <= percent + STATED_HALF_UNIT_PCT && late <= delay_ms + STATED_HALF_UNIT_MS,
            "{}…: {off:.4} %, {late:.4} ms; the README states {percent} %, ≤ {delay_ms} ms\n{report}",
            CHANNELS[channels.start]
        );
    }
    for (c, (fraction, delay)) in result.iter().enumerate() {
        assert!(
            *fraction <= ACCURACY_OF_SIGNAL,
            "{}: {:.3} % of the signal off the reference\n{report}",
            CHANNELS[c],
            100.0 * fraction
        );
        assert!(
            delay.abs() <= DELAY_TOLERANCE_S,
            "{}: {:.4} ms behind the reference\n{report}",
            CHANNELS[c],
            delay * 1e3
        );
    }
}

#[test]
fn the_default_twin_beats_mujocos_own_euler_at_the_same_step() {
    // MuJoCo's Euler reads the rates half a step late (0.49 % of the signal) and its
    // accelerometer 0.27–0.42 % off; the twin reads every channel at the step's end.
    let want = reference("mixed6_reference.csv");
    let twin = compare(&twin_record(|o| o), &want);
    let euler = compare(&reference("mixed6_mujoco_euler_1ms.csv"), &want);
    let report = format!(
        "{}\n{}",
        table("twin (defaults)", &twin),
        table("MuJoCo Euler 1 ms", &euler)
    );
    eprintln!("{report}");
    for c in 0..CHANNELS.len() {
        assert!(
            twin[c].0 < euler[c].0,
            "{}: twin {:.3} % vs Euler {:.3} %\n{report}",
            CHANNELS[c],
            100.0 * twin[c].0,
            100.0 * euler[c].0
        );
    }
}

#[test]
fn the_twin_converges_to_the_reference_as_its_step_shrinks() {
    // A quarter of the default step: every channel within a tenth of the target.
    let want = reference("mixed6_reference.csv");
    let fine = compare(
        &twin_record(|o| SimOptions {
            dt_s: o.dt_s / 4.0,
            ..o
        }),
        &want,
    );
    let report = table("twin at dt / 4", &fine);
    eprintln!("{report}");
    for (c, (fraction, delay)) in fine.iter().enumerate() {
        assert!(
            *fraction <= ACCURACY_AT_QUARTER_STEP_OF_SIGNAL && delay.abs() <= DELAY_TOLERANCE_S,
            "{}: {:.4} % off, {:.4} ms behind\n{report}",
            CHANNELS[c],
            100.0 * fraction,
            delay * 1e3
        );
    }
}

#[test]
fn the_study_reports_the_engines_own_error() {
    // `twin scenario --convergence`: the record's change at a quarter of the step is
    // the twin's numerical share, the engine's and the sensor filter's discretisation
    // together, and it is small beside the signal.
    let model = RigModel::load(root().join("models/sp100d.urdf")).unwrap();
    let scenario = Scenario::load(root().join("scenarios/mixed6.toml")).unwrap();
    let options = twin::study::Options {
        budget: false,
        convergence: true,
        ..Default::default()
    };
    let study = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let above = study.numerical_above_noise(scenario.sensor.as_ref().unwrap());
    assert!(
        above.is_empty(),
        "the default step warns on {above:?}: {:?}",
        study.numerical_rms
    );
    let numerical = study.numerical_rms.expect("asked for");
    for c in 0..3 {
        assert!(
            (numerical[c] - STATED_NUMERICAL_ACCEL_M_S2[c]).abs()
                <= STATED_NUMERICAL_HALF_UNIT_M_S2,
            "{}: numerical share {:.6} m/s², the README states {}",
            twin::study::AXES[c],
            numerical[c],
            STATED_NUMERICAL_ACCEL_M_S2[c]
        );
    }
    for (value, axis) in numerical.iter().zip(twin::study::AXES).skip(3) {
        assert!(
            STATED_NUMERICAL_RATES_RAD_S.contains(value),
            "{axis}: numerical share {value:e} rad/s, the README states 0.00002–0.0001",
        );
    }
    for (c, (value, axis)) in numerical.iter().zip(&study.axes).enumerate() {
        let signal = axis.rms_thesis;
        assert!(
            *value > 0.0 && *value <= NUMERICAL_SHARE_OF_SIGNAL * signal,
            "{}: {value:.3e} against a signal of {signal:.3e}",
            twin::study::AXES[c],
        );
    }
}

/// Largest RMS difference of the twin's noiseless accelerometer record from the
/// reference's in any window of [`WINDOW_S`] (m/s²): a tenth of the AR10's noise per
/// sample (300 µg/√Hz through its 50 Hz pole, 26 mm/s²), so that the twin's own error
/// is nothing a fit could take for a parameter (issue #25).
const CORNER_ACCEL_RMS_M_S2: f64 = 2.5e-3;
/// The same for the gyros (rad/s): a tenth of the AR10's 0.56 °/s.
const CORNER_GYRO_RMS_RAD_S: f64 = 1.0e-3;
/// The windows the record is judged in (s), from the card's start; the first 50 ms
/// and the 50 ms about the card's last point are judged apart as well.
const WINDOW_S: f64 = 0.020;

/// One case of `tests/reference/mujoco/make_cards.py`: the reference's file, the
/// scenario, and the card and servos the reference played.
struct CardCase {
    file: &'static str,
    /// The rig's URDF, from the repository's root.
    urdf: &'static str,
    /// The accelerometer's bound: the target, or the shortfall still reached.
    accel_rms_m_s2: f64,
    scenario: &'static str,
    interpolation: twin::pipeline::card::Interpolation,
    actual_interval_s: f64,
    gain_scale: f64,
}

/// The scenario of `case`: its card and its servos as the reference played them.
fn case_scenario(case: &CardCase) -> Scenario {
    let mut scenario = Scenario::load(root().join(case.scenario)).unwrap();
    scenario.controller.interpolation = case.interpolation;
    scenario.controller.actual_interval_s = case.actual_interval_s;
    let gains = &mut scenario.simulation.gains;
    for g in [
        &mut gains.prismatic_kp_n_m,
        &mut gains.prismatic_kd_n_s_m,
        &mut gains.revolute_kp_nm_rad,
        &mut gains.revolute_kd_nm_s_rad,
    ] {
        *g *= case.gain_scale;
    }
    scenario
}

/// The twin's noiseless record of `case` (the AR10's pole alone: no noise, bias,
/// scale, cross-axis or codes), one row per 1 ms tick from the card's start, and the
/// card's last point (s).
fn twin_sensor_record(case: &CardCase, dt_s: f64) -> (Vec<(f64, [f64; 6])>, f64) {
    let model = RigModel::load(root().join(case.urdf)).unwrap();
    let mut scenario = case_scenario(case);
    scenario.simulation.dt_s = dt_s;
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(&model, &trajectory, scenario.controller.contour_interval_s);
    let card = Card::new(&plan.setpoints, &scenario.controller);
    let options = scenario.simulation;
    let mut rig = SimRig::new(&model, &trajectory.samples[0].pose, options).unwrap();
    let last_point_s = card.duration_s();
    let run = physics::simulate(&mut rig, &card, last_point_s + 0.1);
    assert!(run.error.is_none(), "{:?}", run.error);
    let spec = scenario
        .sensor
        .as_ref()
        .unwrap()
        .without_noise()
        .without_scale_alignment();
    let gravity = Vector3::new(0.0, 0.0, options.gravity_m_s2);
    let mut state = twin::sensor::imu::ImuState::new(&spec, 0);
    let first = run.samples[0].report.plate.at_rest();
    let (f, w) = spec.sensed(&first, &gravity);
    state.settle(&spec, &f, &w, dt_s);
    let every = (ROW_S / dt_s).round() as usize;
    let mut rows = Vec::new();
    for (k, s) in run.samples.iter().enumerate() {
        // A step taken in halves is read at the end of each.
        let mut r = None;
        for plate in s.report.within.iter().chain([&s.report.plate]) {
            let (f, w) = spec.sensed(plate, &gravity);
            let jump = spec.sensed_jump(plate);
            let span = (plate.part[1] - plate.part[0]) * dt_s;
            r = Some(twin::sensor::imu::sample_across(
                &spec, &mut state, &f, &w, jump, span,
            ));
        }
        let r = r.expect("a step's reading");
        if (k + 1) % every == 0 {
            let (a, g) = (r.accel_m_s2, r.gyro_rad_s);
            rows.push((s.time_s, [a.x, a.y, a.z, g.x, g.y, g.z]));
        }
    }
    (rows, last_point_s)
}

/// The reference's rows: time and the six filtered channels.
fn reference_sensor(file: &str) -> Vec<(f64, [f64; 6])> {
    let mut reader = csv::Reader::from_path(root().join("tests/reference/mujoco").join(file))
        .expect("reference file");
    reader
        .records()
        .map(|r| {
            let r = r.unwrap();
            let v: Vec<f64> = r.iter().map(|x| x.parse().unwrap()).collect();
            (v[0], std::array::from_fn(|c| v[c + 1]))
        })
        .collect()
}

/// Per channel, the largest RMS difference in any window (the 20 ms windows, the first
/// 50 ms, the 50 ms about `last_point_s`), and where it was (s).
fn worst_windows(
    got: &[(f64, [f64; 6])],
    want: &[(f64, [f64; 6])],
    last_point_s: f64,
) -> [(f64, f64); 6] {
    let n = got.len().min(want.len());
    for (g, w) in got.iter().zip(want).take(n) {
        assert!((g.0 - w.0).abs() < 1e-9, "rows at {} and {} s", g.0, w.0);
    }
    let end = want[n - 1].0;
    let mut windows: Vec<(f64, f64)> = (0..)
        .map(|k| k as f64 * WINDOW_S)
        .take_while(|&t| t + WINDOW_S <= end + 1e-9)
        .map(|t| (t, t + WINDOW_S))
        .collect();
    windows.push((0.0, 0.050));
    windows.push((last_point_s - 0.025, last_point_s + 0.025));
    std::array::from_fn(|c| {
        windows
            .iter()
            .map(|&(from, to)| {
                let inside: Vec<f64> = (0..n)
                    .filter(|&k| want[k].0 > from + 1e-9 && want[k].0 <= to + 1e-9)
                    .map(|k| got[k].1[c] - want[k].1[c])
                    .collect();
                let rms = (inside.iter().map(|d| d * d).sum::<f64>() / inside.len() as f64).sqrt();
                (rms, from)
            })
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    })
}

const CARD_CASES: [CardCase; 5] = [
    CardCase {
        urdf: "models/sp100d.urdf",
        file: "cards_mixed6_cubic_soft.csv",
        accel_rms_m_s2: CORNER_ACCEL_RMS_M_S2,
        scenario: "scenarios/mixed6.toml",
        interpolation: twin::pipeline::card::Interpolation::Cubic,
        actual_interval_s: 10.12e-3,
        gain_scale: 0.8,
    },
    CardCase {
        urdf: "models/sp100d.urdf",
        file: "cards_mixed6_linear_stiff.csv",
        accel_rms_m_s2: CORNER_ACCEL_RMS_M_S2,
        scenario: "scenarios/mixed6.toml",
        interpolation: twin::pipeline::card::Interpolation::Linear,
        actual_interval_s: 10.12e-3,
        gain_scale: 1.1,
    },
    CardCase {
        urdf: "models/sp100d.urdf",
        file: "cards_mixed6_c2_soft.csv",
        accel_rms_m_s2: CORNER_ACCEL_RMS_M_S2,
        scenario: "scenarios/mixed6.toml",
        interpolation: twin::pipeline::card::Interpolation::C2Cubic,
        actual_interval_s: 10.09e-3,
        gain_scale: 0.8,
    },
    CardCase {
        urdf: "models/sp100d.urdf",
        file: "cards_identify_cubic_stiff.csv",
        accel_rms_m_s2: CORNER_ACCEL_RMS_M_S2,
        scenario: "scenarios/identify_mixed6.toml",
        interpolation: twin::pipeline::card::Interpolation::Cubic,
        actual_interval_s: 10.12e-3,
        gain_scale: 1.1,
    },
    FRICTION_CASE,
];

/// The rig with joint friction (`make_cards.py`'s `sp100d_friction.urdf`: Coulomb and
/// viscous friction on the six actuated joints, about 3 % of the test's peak efforts),
/// against MuJoCo's frictionloss and joint damping (issue #25 item 5).
const FRICTION_CASE: CardCase = CardCase {
    urdf: "tests/reference/mujoco/sp100d_friction.urdf",
    file: "cards_mixed6_cubic_friction.csv",
    accel_rms_m_s2: FRICTION_ACCEL_SHORTFALL_M_S2,
    scenario: "scenarios/mixed6.toml",
    interpolation: twin::pipeline::card::Interpolation::Cubic,
    actual_interval_s: 10.12e-3,
    gain_scale: 0.8,
};

/// The shortfall on the rig with friction at the default step, still to be closed
/// (issue #25 item 5): a joint sticks or slips at the end of the twin's step, where
/// MuJoCo's fall within it, so that the plate's acceleration jumps up to half a step
/// early or late. Measured 7.3 / 6.7 / 23 mm/s² (az at 1.30 s, a reversal of leg 2's);
/// 7.3 / 5.4 / 31 before the steps about the card's corners were halved
/// (`physics::refine`; az as the card stops at 1.91 s, where the friction moves the
/// reading by 199 mm/s²), and 7.4 / 7.0 / 31 with the joints' damping backward Euler,
/// against [`CORNER_ACCEL_RMS_M_S2`].
const FRICTION_ACCEL_SHORTFALL_M_S2: f64 = 2.4e-2;

/// `simulation.joint_friction_scale` (the fitted `joint_friction_scale`) is each
/// actuated joint's URDF Coulomb friction times it, and nothing else: the rig with
/// friction at half the scale runs as its URDF written with half the friction, to the
/// last bit, and not as at the full scale.
#[test]
fn the_friction_scale_is_the_urdfs_friction_times_it() {
    let urdf = std::fs::read_to_string(root().join(FRICTION_CASE.urdf)).unwrap();
    let halved = urdf
        .replace(r#"friction="1.5""#, r#"friction="0.75""#)
        .replace(r#"friction="0.15""#, r#"friction="0.075""#);
    assert_ne!(urdf, halved);
    let scenario = Scenario::load(root().join("scenarios/mixed6.toml")).unwrap();
    let joints = |urdf: &str, scale: f64| -> Vec<[f64; 6]> {
        let model = RigModel::from_urdf_str(urdf, FRICTION_CASE.urdf).unwrap();
        let trajectory = profile::integrate(&scenario.profile, &model.geometry.home).unwrap();
        let plan = setpoints::plan(&model, &trajectory, scenario.controller.contour_interval_s);
        let card = Card::new(&plan.setpoints, &scenario.controller);
        let options = SimOptions {
            joint_friction_scale: scale,
            ..scenario.simulation
        };
        let mut rig = SimRig::new(&model, &trajectory.samples[0].pose, options).unwrap();
        let run: SimRun = physics::simulate(&mut rig, &card, 0.5);
        assert!(run.error.is_none(), "{:?}", run.error);
        run.samples.iter().map(|s| s.report.position).collect()
    };
    let half = joints(&halved, 1.0);
    assert_eq!(joints(&urdf, 0.5), half);
    assert_ne!(joints(&urdf, 1.0), half);
}

/// The rig with friction at an eighth of the default step: the friction's model is
/// MuJoCo's, and what is left at the default step is when its events fall. Measured
/// 1.3 / 1.6 / 6.2 mm/s².
const FRICTION_CONVERGED_ACCEL_M_S2: f64 = 6.5e-3;

/// What the friction moves the reading by, against what the twin with friction leaves:
/// at least this many times, per accelerometer axis (measured 8.6 / 8.5 / 5.1).
const FRICTION_EFFECT_OVER_SHORTFALL: f64 = 4.0;

#[test]
fn the_twin_with_friction_converges_to_the_reference_and_without_it_misses() {
    // Issue #25 item 5: the URDF's `<dynamics friction damping>` on the actuated joints,
    // simulated by rapier's velocity motors (Coulomb) and the joints' damping (viscous).
    // At an eighth of the step the twin's record is within a few mm/s² of MuJoCo's
    // frictionloss; the twin that leaves the friction out misses it many times further
    // than the twin with it does at the default step.
    let want = reference_sensor(FRICTION_CASE.file);
    let dt = SimOptions::default().dt_s;
    let (fine, last) = twin_sensor_record(&FRICTION_CASE, dt / 8.0);
    let converged = worst_windows(&fine, &want, last);
    let (with, _) = twin_sensor_record(&FRICTION_CASE, dt);
    let left = worst_windows(&with, &want, last);
    let frictionless = CardCase {
        urdf: "models/sp100d.urdf",
        ..FRICTION_CASE
    };
    let (without, _) = twin_sensor_record(&frictionless, dt);
    let effect = worst_windows(&without, &want, last);
    for c in 0..3 {
        let ((fine, at), (left, _), (effect, _)) = (converged[c], left[c], effect[c]);
        eprintln!(
            "axis {c}: an eighth step {fine:.2e} at {at:.3} s, the step {left:.2e}, no friction {effect:.2e}"
        );
        assert!(
            fine <= FRICTION_CONVERGED_ACCEL_M_S2,
            "axis {c}: {fine:.2e} at {at:.3} s"
        );
        assert!(
            effect >= FRICTION_EFFECT_OVER_SHORTFALL * left,
            "axis {c}: without friction {effect:.2e}, with {left:.2e}"
        );
    }
}

/// How far the budget's joint-friction share may be from MuJoCo's, per accelerometer
/// axis, as a fraction of MuJoCo's (measured 3.4 / 2.7 / 1.8 %: 17.3 / 11.3 / 50.2 mm/s²
/// against 17.9 / 11.0 / 51.1).
const FRICTION_SHARE_OF_REFERENCE: f64 = 0.05;

#[test]
fn the_budgets_joint_friction_is_what_the_friction_moves_the_reference_by() {
    // Issue #25 item 5: friction is a source of the error budget. On the rig with
    // friction and the reference's soft servos, the budget's `joint_friction` (the
    // noiseless record with the joints' friction less the record without it, RMS over
    // the compared rows) against MuJoCo's own: its record with frictionloss less its
    // record without (`cards_mixed6_cubic_friction.csv` less `cards_mixed6_cubic_soft.csv`,
    // the AR10's pole alone) at the same rows. On the shipped rig, which declares no
    // friction, the share is nil and no run is made for it.
    let scenario = case_scenario(&FRICTION_CASE);
    let options = twin::study::Options::default();
    let friction = twin::study::Source::ALL
        .iter()
        .position(|s| *s == twin::study::Source::JointFriction)
        .unwrap();
    let model = RigModel::load(root().join(FRICTION_CASE.urdf)).unwrap();
    let study = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let budget = study.budget.as_ref().unwrap();
    let share = budget.contributions[friction];
    for c in 0..6 {
        eprintln!(
            "{}: total {:.3e}, remainder {:.3e}",
            twin::study::AXES[c],
            budget.total[c],
            budget.remainder[c]
        );
    }
    let (with, without) = (
        reference_sensor(FRICTION_CASE.file),
        reference_sensor("cards_mixed6_cubic_soft.csv"),
    );
    let at = |rows: &[(f64, [f64; 6])], t: f64| rows[((t / ROW_S).round() as usize).max(1) - 1].1;
    for (c, share) in share.iter().enumerate().take(3) {
        let moved: Vec<f64> = study
            .rows
            .iter()
            .map(|r| at(&with, r.time_s)[c] - at(&without, r.time_s)[c])
            .collect();
        let reference = (moved.iter().map(|d| d * d).sum::<f64>() / moved.len() as f64).sqrt();
        eprintln!("axis {c}: the budget's joint friction {share:.2e}, MuJoCo's {reference:.2e}");
        assert!(
            (share - reference).abs() <= FRICTION_SHARE_OF_REFERENCE * reference,
            "axis {c}: {share:.2e} against MuJoCo's {reference:.2e}"
        );
    }
    let shipped = RigModel::load(root().join("models/sp100d.urdf")).unwrap();
    let cost =
        twin::study::cost::estimate(&shipped, &scenario, scenario.profile.duration_s, options);
    let with_friction =
        twin::study::cost::estimate(&model, &scenario, scenario.profile.duration_s, options);
    let per_run = (scenario.profile.duration_s / scenario.simulation.dt_s).round();
    let settle = (physics::SETTLE_S / scenario.simulation.dt_s).round();
    // Two runs more: the rig frictionless, on the card and on the every-sample card that
    // servo tracking is measured on (so that the friction is not counted twice), both
    // from one settle of the frictionless rig.
    assert_eq!(
        with_friction.physics_steps,
        cost.physics_steps + (2.0 * per_run + settle) as u64
    );
    let study = twin::study::run(&shipped, &scenario, 10.0, options).unwrap();
    assert!(
        study.budget.unwrap().contributions[friction]
            .iter()
            .all(|&x| x == 0.0)
    );
}

#[test]
fn the_twins_sensor_record_matches_the_reference_at_every_corner_of_the_card() {
    // Issue #25: where the card has a corner (its start, its last point, every point of
    // a linear card) the servos' velocity feed-forward steps and the plate's
    // acceleration jumps; there a record says most about the card's clock. The twin at
    // its default step, against MuJoCo RK4 on a grid through every corner. Before the
    // corners were integrated (the sensor's hold ramping each jump across its step, the
    // mobility of the start pose), the worst windows were 13 / 27 / 19 mm/s² (the
    // Catmull–Rom's start and the C² spline's end) and 47 / 98 / 88 mm/s² (the linear
    // card). Before the steps about the corners were halved (`physics::refine`) they
    // were 1.0 / 2.2 / 1.5 (Catmull–Rom), 1.3 / 4.7 / 2.5 (linear) and 2.5 / 5.4 / 3.5
    // (the designed test's stop); now 0.8 / 1.1 / 1.1, 0.4 / 1.1 / 0.7 and 1.7 / 2.3 /
    // 2.0 mm/s² (the designed test's worst now mid-test), the C² spline's 0.8 / 0.8 /
    // 1.1 as before.
    let mut report = String::new();
    let mut failures = Vec::new();
    for case in &CARD_CASES {
        let want = reference_sensor(case.file);
        let (got, last) = twin_sensor_record(case, SimOptions::default().dt_s);
        let worst = worst_windows(&got, &want, last);
        report += &format!("{}:", case.file);
        for (c, (rms, at)) in worst.iter().enumerate() {
            let limit = if c < 3 {
                case.accel_rms_m_s2
            } else {
                CORNER_GYRO_RMS_RAD_S
            };
            report += &format!(" {:.2e}@{:.3}", rms, at);
            if *rms > limit {
                failures.push(format!("{} channel {c}: {rms:.2e} at {at:.3} s", case.file));
            }
        }
        report += "\n";
    }
    eprintln!("{report}");
    assert!(failures.is_empty(), "{failures:?}\n{report}");
}

#[test]
fn the_convergence_check_warns_where_the_engines_error_nears_the_sensors_noise() {
    // Issue #25: `twin scenario --convergence` names the axes whose numerical share is
    // more than a tenth of the sensor's noise per sample. The rig with joint friction
    // at the default step is past it on az, 0.0091 m/s² as the README states (where a
    // joint sticks or slips within a step). The linear card is not since its corners'
    // steps are halved (`physics::refine`): ay 0.00055 m/s² as the README states
    // (0.0027 before, 0.0035 before the corner's effort was shaped).
    let options = twin::study::Options {
        budget: false,
        convergence: true,
        ..Default::default()
    };
    let model = RigModel::load(root().join("models/sp100d.urdf")).unwrap();
    let mut scenario = Scenario::load(root().join("scenarios/mixed6.toml")).unwrap();
    scenario.controller.interpolation = twin::pipeline::card::Interpolation::Linear;
    let linear = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let numerical = linear.numerical_rms.expect("asked for");
    assert!(
        (numerical[1] - 0.00055).abs() <= 0.000005,
        "ay: {numerical:?}"
    );
    assert!(
        linear
            .numerical_above_noise(scenario.sensor.as_ref().unwrap())
            .is_empty(),
        "{numerical:?}"
    );
    let model = RigModel::load(root().join(FRICTION_CASE.urdf)).unwrap();
    let scenario = Scenario::load(root().join("scenarios/mixed6.toml")).unwrap();
    let study = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let numerical = study.numerical_rms.expect("asked for");
    assert!(
        (numerical[2] - 0.0091).abs() <= 0.00005,
        "az: {numerical:?}"
    );
    let noise = scenario.sensor.as_ref().unwrap().noise_rms();
    // The AR10's noise per sample, N √(π f_c/2), as the README states it: 0.026 m/s²
    // and 0.0097 rad/s.
    for (c, n) in noise.iter().enumerate() {
        let (stated, half_unit) = if c < 3 {
            (0.026, 0.0005)
        } else {
            (0.0097, 0.00005)
        };
        assert!((n - stated).abs() <= half_unit, "{c}: {n:e}");
    }
    let flagged = study.numerical_above_noise(scenario.sensor.as_ref().unwrap());
    for c in 0..6 {
        let above = numerical[c] > twin::study::NUMERICAL_SHARE_OF_NOISE * noise[c];
        assert_eq!(
            flagged.contains(&c),
            above,
            "{}: {:.2e} against noise {:.2e}",
            twin::study::AXES[c],
            numerical[c],
            noise[c]
        );
    }
    assert!(
        flagged.contains(&2),
        "{flagged:?}: {numerical:?} against {noise:?}"
    );
}
