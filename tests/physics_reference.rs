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
/// quarter (measured 0.19 / 0.39 / 0.28 % on ax, ay, az; 0.05–0.08 % after the first
/// 40 ms).
const NUMERICAL_SHARE_OF_SIGNAL: f64 = 0.005;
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
    let numerical = study.numerical_rms.expect("asked for");
    for (c, (value, axis)) in numerical.iter().zip(&study.axes).enumerate() {
        let signal = axis.rms_thesis;
        assert!(
            *value > 0.0 && *value <= NUMERICAL_SHARE_OF_SIGNAL * signal,
            "{}: {value:.3e} against a signal of {signal:.3e}",
            twin::study::AXES[c],
        );
    }
}
