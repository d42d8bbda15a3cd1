//! The record against an expectation, axis by axis: RMS and largest error,
//! correlation, and amplitude and phase at the profile's frequency (a least-squares
//! sinusoid). Reads the DAQ's samples and the expectations at their times; gives the
//! rows and the per-axis studies.

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::daq::channels;
use super::expectation::expected;
use super::results::{AxisStudy, Row};
use crate::pipeline::profile::Trajectory;
use crate::scenario::Scenario;
use crate::sensor::imu::{ImuSample, ImuSpec};

/// Least-squares a cos ωt + b sin ωt + c over samples (t, y); returns the amplitude and
/// phase of y ≈ A cos(ωt − φ) + c.
pub fn fit_sinusoid(t: &[f64], y: &[f64], omega: f64) -> (f64, f64) {
    let mut ata = nalgebra::Matrix3::zeros();
    let mut atb = Vector3::zeros();
    for (&tt, &yy) in t.iter().zip(y) {
        let row = Vector3::new((omega * tt).cos(), (omega * tt).sin(), 1.0);
        ata += row * row.transpose();
        atb += row * yy;
    }
    let x = ata.lu().solve(&atb).unwrap_or_else(Vector3::zeros);
    (x[0].hypot(x[1]), x[1].atan2(x[0]))
}

pub(crate) fn compare_signals(
    t: &[f64],
    got: &[f64],
    want: &[f64],
    omega: f64,
) -> (f64, f64, f64, f64, f64) {
    let n = got.len() as f64;
    let errors: Vec<f64> = got.iter().zip(want).map(|(g, w)| g - w).collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    let max = errors.iter().fold(0.0f64, |m, e| m.max(e.abs()));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
    let (mg, mw) = (mean(got), mean(want));
    let cov: f64 = got.iter().zip(want).map(|(g, w)| (g - mg) * (w - mw)).sum();
    let var_g: f64 = got.iter().map(|g| (g - mg).powi(2)).sum();
    let var_w: f64 = want.iter().map(|w| (w - mw).powi(2)).sum();
    let correlation = cov / (var_g * var_w).sqrt();
    let (amp_g, ph_g) = fit_sinusoid(t, got, omega);
    let (amp_w, ph_w) = fit_sinusoid(t, want, omega);
    let lag = ((ph_g - ph_w + PI).rem_euclid(2.0 * PI) - PI).to_degrees();
    (rms, max, correlation, amp_g / amp_w, lag)
}

pub(crate) fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    (sum / n.max(1) as f64).sqrt()
}

/// One row per DAQ sample of `record`: the reading beside the thesis's and the full
/// physics's expectations from the command at that time.
pub(super) fn compared_rows(
    spec: &ImuSpec,
    trajectory: &Trajectory,
    record: &[ImuSample],
    scenario: &Scenario,
    gravity: &Vector3<f64>,
    every: usize,
) -> Vec<Row> {
    let dt = scenario.simulation.dt_s;
    record
        .iter()
        .enumerate()
        .map(|(n, sample)| {
            let time_s = (n * every + 1) as f64 * dt;
            let (thesis, physics) = expected(
                spec,
                trajectory,
                time_s.min(scenario.profile.duration_s),
                gravity,
                None,
            );
            Row {
                time_s,
                recorded: channels(sample),
                volts: sample.volts,
                thesis,
                physics,
            }
        })
        .collect()
}

/// Per axis, the record against the thesis (less the static reading `minus_g`) and
/// against the full physics: errors, correlation, amplitude and phase at `omega_rad_s`.
pub(super) fn axis_studies(
    rows: &[Row],
    minus_g: &dyn Fn(usize) -> f64,
    omega_rad_s: f64,
) -> Vec<AxisStudy> {
    let t: Vec<f64> = rows.iter().map(|r| r.time_s).collect();
    (0..6)
        .map(|c| {
            let recorded: Vec<f64> = rows.iter().map(|r| r.recorded[c]).collect();
            let without_g: Vec<f64> = recorded.iter().map(|v| v - minus_g(c)).collect();
            let thesis: Vec<f64> = rows.iter().map(|r| r.thesis[c]).collect();
            let physics: Vec<f64> = rows.iter().map(|r| r.physics[c]).collect();
            let (rms_t, max_t, corr, amp_t, lag_t) =
                compare_signals(&t, &without_g, &thesis, omega_rad_s);
            let (rms_p, max_p, _, amp_p, lag_p) =
                compare_signals(&t, &recorded, &physics, omega_rad_s);
            AxisStudy {
                rms_error_vs_thesis: rms_t,
                max_error_vs_thesis: max_t,
                rms_error_vs_physics: rms_p,
                max_error_vs_physics: max_p,
                rms_thesis: rms(thesis.iter().copied()),
                correlation_vs_thesis: corr,
                amplitude_ratio: amp_t,
                phase_lag_deg: lag_t,
                amplitude_ratio_vs_physics: amp_p,
                phase_lag_deg_vs_physics: lag_p,
            }
        })
        .collect()
}
