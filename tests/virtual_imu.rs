//! The virtual AR10 (module `twin::sensor::imu`, DIGEST §6): a static record's Allan deviation
//! recovers the configured white-noise density and Gauss–Markov bias; a pure rotation at
//! constant rate read off-centre shows the centripetal term; saturation and
//! quantisation behave at their edges; the same seed gives the same record.

mod common;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use twin::physics::PlateMotion;
use twin::sensor::imu::{self, ImuSpec, ImuState};
use twin::units::STANDARD_GRAVITY;

const DT: f64 = 1e-3;

fn preset(mount: Isometry3<f64>) -> ImuSpec {
    ImuSpec::load(common::repo_path("assets/sensors/ar10.toml"), mount).unwrap()
}

/// An ideal triad apart from the noise terms under test.
fn noise_only(mut spec: ImuSpec) -> ImuSpec {
    for t in [&mut spec.accel, &mut spec.gyro] {
        t.scale_factor_error = Vector3::zeros();
        t.bias = Vector3::zeros();
        t.cross_axis = nalgebra::Matrix3::zeros();
    }
    spec
}

/// Overlapping Allan deviation of `x` sampled every `dt` at averaging time `m · dt`.
fn allan(x: &[f64], dt: f64, m: usize) -> f64 {
    let mut cumulative = vec![0.0; x.len() + 1];
    for (k, v) in x.iter().enumerate() {
        cumulative[k + 1] = cumulative[k] + v * dt;
    }
    let tau = m as f64 * dt;
    let n = x.len() + 1;
    let mut sum = 0.0;
    let mut count = 0usize;
    for k in 0..n - 2 * m {
        let d = cumulative[k + 2 * m] - 2.0 * cumulative[k + m] + cumulative[k];
        sum += d * d;
        count += 1;
    }
    (sum / (2.0 * tau * tau * count as f64)).sqrt()
}

#[test]
fn the_preset_holds_the_thesis_numbers() {
    let s = preset(Isometry3::identity());
    assert!((s.accel.range - 10.0 * STANDARD_GRAVITY).abs() < 1e-12);
    assert!((s.gyro.range - 1200f64.to_radians()).abs() < 1e-12);
    assert_eq!((s.accel.bandwidth_hz, s.gyro.bandwidth_hz), (50.0, 50.0));
    assert_eq!(
        (s.supply_v, s.daq.bits, s.daq.range_v, s.daq.sample_rate_hz),
        (5.0, 16, 10.0, 1000.0)
    );
}

#[test]
fn allan_deviation_recovers_white_noise_and_gauss_markov_bias() {
    let mut spec = noise_only(preset(Isometry3::identity()));
    // A short correlation time so that 600 s of record shows the bias walk.
    let (q, t_c) = (0.02, 0.5);
    spec.accel.bias_instability = q;
    spec.accel.bias_correlation_time_s = t_c;
    let n_white = spec.accel.noise_density;
    let mut state = ImuState::new(&spec, 42);
    let f = Vector3::new(0.0, 0.0, 0.0);
    let x: Vec<f64> = (0..600_000)
        .map(|_| {
            imu::sample(&spec, &mut state, &f, &Vector3::zeros(), DT)
                .accel_m_s2
                .x
        })
        .collect();
    let lsb = 2.0 * spec.daq.range_v / 65536.0 / spec.accel.sensitivity_v;
    for m in [50usize, 200, 1000, 3000] {
        let tau = m as f64 * DT;
        let white = n_white * n_white / (2.0 * tau);
        let r = tau / t_c;
        let markov = q * q / (r * r) * (2.0 * r - 3.0 + 4.0 * (-r).exp() - (-2.0 * r).exp());
        let quantisation = lsb * lsb / 12.0 * DT / tau;
        let expected = (white + markov + quantisation).sqrt();
        let got = allan(&x, DT, m);
        assert!(
            (got / expected - 1.0).abs() < 0.15,
            "τ = {tau} s: Allan deviation {got:.4e}, expected {expected:.4e}"
        );
    }
    // White noise alone: σ_A(τ) √(2τ) is the configured density.
    spec.accel.bias_instability = 0.0;
    let mut state = ImuState::new(&spec, 7);
    let x: Vec<f64> = (0..200_000)
        .map(|_| {
            imu::sample(&spec, &mut state, &f, &Vector3::zeros(), DT)
                .accel_m_s2
                .x
        })
        .collect();
    let density = allan(&x, DT, 100) * (2.0 * 0.1f64).sqrt();
    assert!(
        (density / n_white - 1.0).abs() < 0.1,
        "density {density:.4e} vs {n_white:.4e}"
    );
}

#[test]
fn an_offset_sensor_on_a_spinning_plate_reads_the_centripetal_term() {
    let omega = 2.0;
    let r = 0.1;
    let plate = PlateMotion {
        com_m: Vector3::zeros(),
        com_accel_m_s2: Vector3::zeros(),
        angvel_rad_s: Vector3::new(0.0, 0.0, omega),
        ang_accel_rad_s2: Vector3::zeros(),
        world_from_plate: Isometry3::identity(),
        jump: None,
        part: [0.0, 1.0],
    };
    let mount = Isometry3::from_parts(Translation3::new(r, 0.0, 0.0), UnitQuaternion::identity());
    let spec = preset(mount);
    let g = Vector3::new(0.0, 0.0, -9.81);
    let (f, w) = spec.sensed(&plate, &g);
    assert!(
        (f - Vector3::new(-omega * omega * r, 0.0, 9.81)).norm() < 1e-12,
        "{f}"
    );
    assert!((w - Vector3::new(0.0, 0.0, omega)).norm() < 1e-12);
    // Mounted turned 90° about z, the same force appears on the sensor's y axis.
    let turned = Isometry3::from_parts(
        Translation3::new(r, 0.0, 0.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::FRAC_PI_2),
    );
    let (f, _) = preset(turned).sensed(&plate, &g);
    assert!(
        (f - Vector3::new(0.0, omega * omega * r, 9.81)).norm() < 1e-12,
        "{f}"
    );
}

#[test]
fn saturation_and_quantisation_at_their_edges() {
    let spec = noise_only(preset(Isometry3::identity()));
    let mut quiet = spec.clone();
    for t in [&mut quiet.accel, &mut quiet.gyro] {
        t.noise_density = 0.0;
        t.bias_instability = 0.0;
    }
    let range = quiet.accel.range;
    let lsb = 2.0 * quiet.daq.range_v / 65536.0 / quiet.accel.sensitivity_v;
    let mut state = ImuState::new(&quiet, 1);
    // 15 g in: the output holds at +10 g (to the DAQ step), 12 g below: −10 g.
    let read = |state: &mut ImuState, f: f64| {
        imu::sample(
            &quiet,
            state,
            &Vector3::new(f, -1.2 * range, 0.0),
            &Vector3::zeros(),
            DT,
        )
    };
    let s = read(&mut state, 1.5 * range);
    assert!(
        (s.accel_m_s2.x - range).abs() <= lsb,
        "{} vs {range}",
        s.accel_m_s2.x
    );
    assert!((s.accel_m_s2.y + range).abs() <= lsb);
    // Every recorded voltage is a whole DAQ code.
    let code = 20.0 / 65536.0;
    for v in s.volts {
        assert!(((v / code) - (v / code).round()).abs() < 1e-9, "{v}");
    }
    // Inputs within half a step of each other record the same code; a full step apart, the next.
    let mut state = ImuState::new(&quiet, 1);
    let a = read(&mut state, 0.0).accel_m_s2.x;
    let mut state = ImuState::new(&quiet, 1);
    let b = read(&mut state, 0.3 * lsb).accel_m_s2.x;
    let mut state = ImuState::new(&quiet, 1);
    let c = read(&mut state, 1.0 * lsb).accel_m_s2.x;
    assert_eq!(a, b);
    assert!((c - a - lsb).abs() < 1e-9, "{a} {c} {lsb}");
}

#[test]
fn the_same_seed_gives_the_same_record() {
    let spec = preset(Isometry3::identity());
    let record = |seed: u64| {
        let mut state = ImuState::new(&spec, seed);
        (0..1000)
            .map(|_| {
                imu::sample(
                    &spec,
                    &mut state,
                    &Vector3::new(0.0, 0.0, 9.81),
                    &Vector3::zeros(),
                    DT,
                )
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(record(3), record(3));
    assert_ne!(record(3), record(4));
}

/// The 50 Hz bandwidth (DIGEST §6) is one RC pole: a sine at the corner frequency comes
/// out at 1/√2 of its amplitude and 45° behind, on both triads (each discretised with
/// a first-order hold of its end-of-step samples).
#[test]
fn the_bandwidth_is_one_pole_at_50_hz() {
    // Read at the thesis's rounding: 1/√2 to 0.5 %, 45° to half a degree.
    const GAIN_TOLERANCE: f64 = 0.005;
    const PHASE_TOLERANCE_DEG: f64 = 0.5;
    let spec = noise_only(preset(Isometry3::identity()))
        .without_noise()
        .without_scale_alignment();
    let f_c = spec.accel.bandwidth_hz;
    assert_eq!((f_c, spec.gyro.bandwidth_hz), (50.0, 50.0));
    let omega = 2.0 * std::f64::consts::PI * f_c;
    let dt = 1e-4;
    let (amp_a, amp_w) = (2.0, 1.0);
    let mut state = ImuState::new(&spec, 1);
    let (mut t, mut y_a, mut y_w) = (Vec::new(), Vec::new(), Vec::new());
    for k in 1..=20_000 {
        let end = k as f64 * dt;
        // Each input is its value at the step's end.
        let f = Vector3::new(amp_a * (omega * end).cos(), 0.0, STANDARD_GRAVITY);
        let w = Vector3::new(amp_w * (omega * end).cos(), 0.0, 0.0);
        let s = imu::sample(&spec, &mut state, &f, &w, dt);
        if end >= 0.1 {
            t.push(end);
            y_a.push(s.accel_m_s2.x);
            y_w.push(s.gyro_rad_s.x);
        }
    }
    // Both inputs are cos ωt; the fit gives the output as A cos(ωt − φ), φ the lag.
    let (ga, pa) = twin::study::fit_sinusoid(&t, &y_a, omega);
    let (gw, pw) = twin::study::fit_sinusoid(&t, &y_w, omega);
    let (lag_a, lag_w) = (pa.to_degrees(), pw.to_degrees());
    for (name, gain, lag) in [("accel", ga / amp_a, lag_a), ("gyro", gw / amp_w, lag_w)] {
        assert!(
            (gain - std::f64::consts::FRAC_1_SQRT_2).abs() <= GAIN_TOLERANCE
                && (lag - 45.0).abs() <= PHASE_TOLERANCE_DEG,
            "{name}: gain {gain:.4}, lag {lag:.2}°"
        );
    }
}
