//! The learning law of drive iteration (iterative learning control, Bristow, Tharayil
//! and Alleyne, IEEE Control Systems 2006): from one run's error at the sensor, the
//! change of the drive (the commanded plate pose) that the model says removes it,
//! u⁺ = u + Q L e with L = γ P̂⁻¹, and the margin |Q (1 − L P)| that says whether the
//! loop converges on a plant P.
//!
//! P̂⁻¹ is the model's inverse in two parts, linearised along the command:
//! - the sensor's: a pose error (δp, δθ) of the plate reads, to first order,
//!   δω = (R R_s)ᵀ δθ̇ and δf = (R R_s)ᵀ (δp̈ + δθ̈ × r − δθ × (a − g)) (the reading of
//!   eq. 6.1's and 6.2's full physics, DIGEST §7, differentiated; a ≪ g is left out
//!   of the tilt term), solved for δθ from the gyros and then δp from the
//!   accelerometers, integrating in frequency;
//! - the servos': the plate follows its set-point as X = G(jω) X_sp
//!   ([`servo_response`], at the start pose), so the set-point moves by G⁻¹ δX.
//!
//! Where the record also logs the card's encoders ([`JointError`]), the plate's change
//! is the one that moves each logged joint by its error (δq = J δX, eqs. 2.9, 2.10,
//! the sensor's δq replaced on those joints): an encoder counts the joint to a fraction
//! of a micrometre where the accelerometer's noise, integrated twice, is tenths of a
//! millimetre at 1 Hz.
//!
//! Every frequency operation is zero-phase on the record padded with zeros to twice its
//! length (rustfft), and carries Q: 1 over `band_hz`, a raised-cosine taper to zero over
//! half an octave each side.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use rustfft::FftPlanner;

use crate::model::kinematics;
use crate::model::{Pose, RigModel};
use crate::pipeline::card::ServoGains;
use crate::pipeline::feedforward::servo_response;
use crate::pipeline::profile::Trajectory;
use crate::scenario::Iteration;
use crate::sensor::imu::ImuSpec;

/// The drive's change fades in over this from the card's start (s; a raised cosine):
/// the rig rests on the first point before it, and a change there would be a step.
pub const FADE_IN_S: f64 = 0.1;

/// 0 at `t_s` ≤ 0, a raised cosine to 1 at [`FADE_IN_S`].
fn fade(t_s: f64) -> f64 {
    (0.5 * PI * (t_s / FADE_IN_S).clamp(0.0, 1.0)).sin().powi(2)
}

/// Q(f): 1 over the band, a raised cosine to 0 over half an octave below and above.
pub fn q_filter(band_hz: [f64; 2], f_hz: f64) -> f64 {
    let [lo, hi] = band_hz;
    let f = f_hz.abs();
    let (lo_edge, hi_edge) = (lo / 2f64.sqrt(), hi * 2f64.sqrt());
    if f <= lo_edge || f >= hi_edge {
        0.0
    } else if f < lo {
        let x = (f / lo_edge).ln() / (lo / lo_edge).ln();
        (0.5 * PI * x).sin().powi(2)
    } else if f > hi {
        let x = (hi_edge / f).ln() / (hi_edge / hi).ln();
        (0.5 * PI * x).sin().powi(2)
    } else {
        1.0
    }
}

/// `columns` (each uniform at `dt`) through the zero-phase filter Q(f) H(ω), H a
/// matrix across the columns at each ω > 0 (conjugated at the negative frequencies,
/// where the result is real); padded with zeros to twice their length.
fn filtered(
    columns: &[Vec<f64>],
    dt: f64,
    band_hz: [f64; 2],
    h: &dyn Fn(f64) -> DMatrix<Complex<f64>>,
) -> Vec<Vec<f64>> {
    let n = columns[0].len();
    let size = 2 * n.max(1);
    let mut planner = FftPlanner::new();
    let (forward, inverse) = (
        planner.plan_fft_forward(size),
        planner.plan_fft_inverse(size),
    );
    let spectra: Vec<Vec<Complex<f64>>> = columns
        .iter()
        .map(|c| {
            let mut x: Vec<Complex<f64>> = c.iter().map(|&v| Complex::new(v, 0.0)).collect();
            x.resize(size, Complex::new(0.0, 0.0));
            forward.process(&mut x);
            x
        })
        .collect();
    let mut out = vec![vec![Complex::new(0.0, 0.0); size]; columns.len()];
    for k in 1..size {
        let bin = if k <= size / 2 {
            k as f64
        } else {
            k as f64 - size as f64
        };
        let f = bin / (size as f64 * dt);
        let q = q_filter(band_hz, f);
        if q == 0.0 {
            continue;
        }
        let m = h(2.0 * PI * f.abs());
        for (r, row) in out.iter_mut().enumerate() {
            let mut y = Complex::new(0.0, 0.0);
            for (c, spectrum) in spectra.iter().enumerate() {
                let hrc = if f > 0.0 { m[(r, c)] } else { m[(r, c)].conj() };
                y += hrc * spectrum[k];
            }
            row[k] = y * q;
        }
    }
    out.into_iter()
        .map(|mut y| {
            inverse.process(&mut y);
            y.iter().take(n).map(|v| v.re / size as f64).collect()
        })
        .collect()
}

/// Each column of `x` through H(ω) = `scalar`(ω), one column at a time.
fn each(x: &[Vec<f64>], dt: f64, band: [f64; 2], scalar: fn(f64) -> Complex<f64>) -> Vec<Vec<f64>> {
    let n = x.len();
    filtered(x, dt, band, &|w| {
        DMatrix::from_diagonal_element(n, n, scalar(w))
    })
}

/// ω = E(Θ) Θ̇ for R = Rz(γ) Ry(β) Rx(α) (eq. 2.1): the columns are the axes of α, β, γ
/// in base axes.
fn euler_rate_matrix(pose: &Pose) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), pose.yaw_rad);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), pose.pitch_rad);
    Matrix3::from_columns(&[rz * ry * Vector3::x(), rz * Vector3::y(), Vector3::z()])
}

/// One joint's error in a run's record: the set-point trajectory the scenario wants
/// less the card's encoder (m or rad), at each of the record's samples.
#[derive(Clone, Debug, PartialEq)]
pub struct JointError {
    /// The joint's index in [`JOINTS`](crate::record::JOINTS).
    pub joint: usize,
    /// Per sample (m or rad).
    pub error: Vec<f64>,
}

/// The change of the drive, as a pose change [δP δα δβ δγ] (m, rad) at each of the
/// record's samples (uniform at `dt` from `times_s[0]`, real time from the card's
/// start), that the model says turns the run's reading into the expected one:
/// `error` = expected − recorded (m/s², rad/s, sensor axes). `gains` are the model's
/// servos; `reference` the command the sensor's inverse is linearised along; `joints`
/// the encoders' errors where the record logs them (none: the sensor's alone).
#[allow(clippy::too_many_arguments)]
pub fn correction(
    model: &RigModel,
    spec: &ImuSpec,
    gains: &ServoGains,
    reference: &Trajectory,
    law: &Iteration,
    times_s: &[f64],
    error: &[[f64; 6]],
    joints: &[JointError],
) -> Vec<Vector6<f64>> {
    let n = error.len();
    let dt = if n > 1 { times_s[1] - times_s[0] } else { 1.0 };
    let band = law.band_hz;
    let end = reference.samples.last().map_or(0.0, |s| s.time_s);
    let poses: Vec<Pose> = times_s
        .iter()
        .map(|&t| Pose::from_vector(&reference.pose_at(t.min(end))))
        .collect();
    let mount = spec.plate_from_sensor.rotation.to_rotation_matrix();
    let lever = spec.plate_from_sensor.translation.vector;
    let to_world = |k: usize| poses[k].rotation() * mount;
    // The bias is constant, outside the band: take out each channel's mean. The error
    // is learned from within the record's ends faded (the start's step, which no
    // drive can follow, and the end, where the record stops).
    let last = times_s.last().copied().unwrap_or(0.0);
    let ends = |t: f64| fade(t - times_s[0]) * fade(last - t);
    let prepared = |x: Vec<f64>| -> Vec<f64> {
        let mean = x.iter().sum::<f64>() / n.max(1) as f64;
        x.iter()
            .zip(times_s)
            .map(|(v, &t)| (v - mean) * ends(t))
            .collect()
    };
    let columns: Vec<Vec<f64>> = (0..6)
        .map(|c| prepared(error.iter().map(|e| e[c]).collect()))
        .collect();
    let world = |first: usize| -> Vec<Vec<f64>> {
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|k| to_world(k) * Vector3::from_fn(|i, _| columns[first + i][k]))
            .collect();
        (0..3).map(|i| v.iter().map(|x| x[i]).collect()).collect()
    };
    // δθ̇ in base axes, then δθ and δθ̈.
    let rate = world(3);
    let angle = each(&rate, dt, band, |w| Complex::new(0.0, -1.0 / w));
    let angular_accel = each(&rate, dt, band, |w| Complex::new(0.0, w));
    let up = Vector3::new(0.0, 0.0, 9.80665);
    let force = world(0);
    let accel: Vec<Vec<f64>> = {
        let v: Vec<Vector3<f64>> = (0..n)
            .map(|k| {
                let at = |x: &[Vec<f64>]| Vector3::new(x[0][k], x[1][k], x[2][k]);
                let r = poses[k].rotation() * lever;
                at(&force) - at(&angular_accel).cross(&r) + at(&angle).cross(&up)
            })
            .collect();
        (0..3).map(|i| v.iter().map(|x| x[i]).collect()).collect()
    };
    let position = each(&accel, dt, band, |w| Complex::new(-1.0 / (w * w), 0.0));
    // The plate's pose change [δP δΘ], then the set-point's: G⁻¹ δX.
    let pose_change: Vec<Vec<f64>> = {
        let v: Vec<Vector6<f64>> = (0..n)
            .map(|k| {
                let theta = Vector3::new(angle[0][k], angle[1][k], angle[2][k]);
                let euler = euler_rate_matrix(&poses[k])
                    .try_inverse()
                    .map_or(Vector3::zeros(), |e| e * theta);
                Vector6::new(
                    position[0][k],
                    position[1][k],
                    position[2][k],
                    euler.x,
                    euler.y,
                    euler.z,
                )
            })
            .collect();
        (0..6).map(|i| v.iter().map(|x| x[i]).collect()).collect()
    };
    let pose_change = if joints.is_empty() {
        pose_change
    } else {
        let logged: Vec<Vec<f64>> = joints.iter().map(|j| prepared(j.error.clone())).collect();
        let logged = each(&logged, dt, band, |_| Complex::new(1.0, 0.0));
        let v: Vec<Vector6<f64>> = (0..n)
            .map(|k| {
                let x = Vector6::from_fn(|i, _| pose_change[i][k]);
                let jacobian = kinematics::jacobian(&model.geometry, &poses[k]);
                let mut dq = jacobian * x;
                for (j, e) in joints.iter().zip(&logged) {
                    dq[j.joint] = e[k];
                }
                jacobian.lu().solve(&dq).unwrap_or(x)
            })
            .collect();
        (0..6).map(|i| v.iter().map(|x| x[i]).collect()).collect()
    };
    let start = reference.samples[0].pose;
    let law_gains = gains.per_actuator();
    let inverse = |w: f64| -> DMatrix<Complex<f64>> {
        let g = servo_response(model, &start, &law_gains, w)
            .and_then(|g| g.try_inverse())
            .unwrap_or_else(Matrix6::zeros);
        DMatrix::from_fn(6, 6, |r, c| g[(r, c)] * law.learning_gain)
    };
    let setpoint = filtered(&pose_change, dt, band, &inverse);
    // The rig starts at rest on the first point: the change fades in from zero.
    (0..n)
        .map(|k| Vector6::from_fn(|i, _| setpoint[i][k]) * fade(times_s[k]))
        .collect()
}

/// One band of the margin: |Q (1 − L P)| at its worst within [from, to] (Hz).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Band {
    /// Lower edge (Hz).
    pub from_hz: f64,
    /// Upper edge (Hz).
    pub to_hz: f64,
    /// The largest singular value of Q (I − γ Ĝ⁻¹ G) over the band: below 1 the
    /// error there shrinks every iteration.
    pub margin: f64,
}

/// The margin per octave band across where Q passes anything: Q (I − γ Ĝ⁻¹ G) with Ĝ
/// the servos' loop of `model_gains` and G of `plant_gains` (the same on a rig the model
/// describes, leaving |1 − γ| in the band), at the start pose of `reference`.
pub fn margins(
    model: &RigModel,
    reference: &Trajectory,
    model_gains: &ServoGains,
    plant_gains: &ServoGains,
    law: &Iteration,
) -> Vec<Band> {
    let start = reference.samples[0].pose;
    let (m, p) = (model_gains.per_actuator(), plant_gains.per_actuator());
    let at = |f: f64| -> f64 {
        let w = 2.0 * PI * f;
        let (Some(gm), Some(gp)) = (
            servo_response(model, &start, &m, w),
            servo_response(model, &start, &p, w),
        ) else {
            return f64::INFINITY;
        };
        let Some(inverse) = gm.try_inverse() else {
            return f64::INFINITY;
        };
        let gain = Complex::new(law.learning_gain, 0.0);
        let loop_error = Matrix6::identity() - inverse * gp * gain;
        q_filter(law.band_hz, f) * loop_error.singular_values().max()
    };
    let [lo, hi] = law.band_hz;
    let (mut from, top) = (lo / 2f64.sqrt(), hi * 2f64.sqrt());
    let mut bands = Vec::new();
    while from < top {
        let to = (2.0 * from).min(top);
        let margin = (0..=16)
            .map(|i| at(from * (to / from).powf(i as f64 / 16.0)))
            .fold(0.0, f64::max);
        bands.push(Band {
            from_hz: from,
            to_hz: to,
            margin,
        });
        from = to;
    }
    bands
}
