//! `twin compare RECORD --scenario S.toml`: a hardware record of a test against the
//! twin's prediction of it (issue #13, steps 1 and 2).
//!
//! 1. **Units.** The record's six sensor channels ([`crate::record`]) in physical
//!    units: volts through the sensor preset's zero and sensitivity,
//!    x = (V − V₀)/k; °/s to rad/s; g to m/s².
//! 2. **The prediction.** The twin runs the scenario with its sensor noiseless (the
//!    record's noise is the record's): the reading at every twin DAQ sample of the
//!    command's time, held at its first value before the command starts (the rig at
//!    rest on its first point) and at its last after it ends.
//! 3. **Align.** The DAQ is started by hand, so the record's time zero is not the
//!    command's: the offset τ (the record's time of the command's start) minimises the
//!    residual's variance, record(t) − prediction(t − τ) with each channel's mean
//!    removed (a bias does not pull it) and weighed by its prediction's spread, summed
//!    over the six channels, searched over every record sample where the two overlap
//!    and refined below one sample by the parabola through the best three. The
//!    prediction is resampled onto the record's times (linear between the twin's
//!    samples), so the record keeps its own rate; the overlap is the record within the
//!    command's span.
//! 4. **Compare.** Per axis over the overlap: RMS and largest error, correlation,
//!    amplitude ratio and phase at the command's frequency, against the prediction and
//!    against eq. 6.2 / 6.1 as the thesis compared (the record less its own reading at
//!    rest before the move, or the twin's static reading without one).

use super::search::Signal;
use crate::model::RigModel;
use crate::record::{SensorChannels, Units};
use crate::scenario::Scenario;
use crate::study::{Options, Row, StudyError, compare_signals, run};
use crate::units::STANDARD_GRAVITY;

/// How one axis of the record compares with a reference.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AxisComparison {
    /// RMS of record − reference (m/s² or rad/s).
    pub rms_error: f64,
    /// Largest |record − reference|.
    pub max_error: f64,
    /// Correlation coefficient.
    pub correlation: f64,
    /// Amplitude of the record over the reference's at the command's frequency.
    pub amplitude_ratio: f64,
    /// Phase of the record behind the reference's at that frequency (deg).
    pub phase_lag_deg: f64,
}

/// How one joint's log in the record compares with the twin.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct JointComparison {
    /// The joint ([`crate::record::JOINTS`]).
    pub joint: &'static str,
    /// What the record logs of it.
    pub kind: crate::record::JointKind,
    /// The record's channel.
    pub channel: String,
    /// RMS of the log less the twin's same quantity (its encoder, or the card's
    /// set-point) (m or rad).
    pub rms_vs_twin: f64,
    /// Largest |log − twin|.
    pub max_vs_twin: f64,
    /// Correlation with the twin's.
    pub correlation: f64,
    /// RMS of the log less the card's set-point in the twin (m or rad): for an encoder,
    /// how far the real servo trails the card.
    pub rms_vs_setpoint: f64,
}

/// One sample of the overlap: command time (s), then the record, the twin and eq. 6.x
/// (m/s², rad/s).
pub type AlignedSample = (f64, [f64; 6], [f64; 6], [f64; 6]);

/// The record aligned with the twin and compared.
#[derive(Clone, Debug)]
pub struct Comparison {
    /// The record's sample rate (Hz).
    pub record_rate_hz: f64,
    /// The twin's DAQ rate (Hz).
    pub twin_rate_hz: f64,
    /// Record samples.
    pub record_samples: usize,
    /// The record's time of the command's start, in its own time base (s).
    pub offset_s: f64,
    /// The overlap in the command's time: first and last sample (s) and their number.
    pub overlap_s: (f64, f64),
    /// Samples in the overlap.
    pub overlap_samples: usize,
    /// Samples before the move from which the record's reading at rest is taken (0:
    /// the twin's static reading is used).
    pub rest_samples: usize,
    /// Per axis, the record against the twin's prediction.
    pub vs_twin: Vec<AxisComparison>,
    /// Per axis, the record (less its reading at rest) against eq. 6.2 / 6.1.
    pub vs_thesis: Vec<AxisComparison>,
    /// Per overlap sample: command time (s), record, twin, thesis (m/s², rad/s).
    pub rows: Vec<AlignedSample>,
    /// The joints' logs the record has, against the twin's.
    pub joints: Vec<JointComparison>,
    /// The card's clock and the record's start searched over, where the fit starts.
    pub search: super::search::ClockSearch,
}

/// The record's channels in physical units, per axis in [`AXES`] order.
pub fn physical(record: &SensorChannels, scenario: &Scenario) -> Result<Vec<Vec<f64>>, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    Ok(record
        .axes
        .iter()
        .enumerate()
        .map(|(c, (_, units, values))| {
            let triad = if c < 3 { &spec.accel } else { &spec.gyro };
            let to_si = |v: f64| match (units, c < 3) {
                (Units::Volts, _) => (v - triad.zero_v) / triad.sensitivity_v,
                (Units::Physical, _) | (Units::PhysicalDegrees, true) => v,
                (Units::PhysicalDegrees | Units::GDegrees, false) => v.to_radians(),
                (Units::GDegrees, true) => v * STANDARD_GRAVITY,
            };
            values.iter().map(|&v| to_si(v)).collect()
        })
        .collect())
}

fn spec_of(scenario: &Scenario) -> Result<&crate::sensor::imu::ImuSpec, StudyError> {
    scenario.sensor.as_ref().ok_or(StudyError::NoSensor)
}

/// The whole of `record` in physical units ([`physical`]), on its own times, for the
/// identification: the sensor's channels, then each encoder log that moves (its count
/// the smallest step it makes).
pub fn record_data(
    record: &SensorChannels,
    scenario: &Scenario,
) -> Result<super::Data, StudyError> {
    let mut values = physical(record, scenario)?;
    let n = values.first().map_or(0, Vec::len);
    let mut encoders = Vec::new();
    for log in &record.joints {
        if log.kind != crate::record::JointKind::Encoder {
            continue;
        }
        if let Some(resolution) = count_of(&log.values) {
            encoders.push(super::Encoder {
                joint: log.joint,
                resolution,
            });
            values.push(log.values.clone());
        }
    }
    Ok(super::Data {
        times_s: (0..n)
            .map(|k| record.start_s + k as f64 * record.interval_s)
            .collect(),
        values,
        encoders,
    })
}

/// An encoder log's count: the smallest step between neighbouring samples (less than a
/// billionth of the log's largest value is its decimals' rounding, not a step); None
/// where it never moves.
fn count_of(values: &[f64]) -> Option<f64> {
    let scale = values.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    values
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .filter(|&d| d > 1e-9 * scale)
        .min_by(f64::total_cmp)
}

/// Aligns and compares `record` with the twin's prediction of `scenario` (the
/// command's frequency `omega_rad_s` for amplitude and phase).
pub fn compare(
    model: &RigModel,
    scenario: &Scenario,
    record: &SensorChannels,
    omega_rad_s: f64,
) -> Result<Comparison, StudyError> {
    let values = physical(record, scenario)?;
    let mut quiet = scenario.clone();
    let spec = quiet.sensor.as_mut().ok_or(StudyError::NoSensor)?;
    *spec = spec.without_noise();
    let options = Options {
        budget: false,
        frames_per_s: 0.0,
        convergence: false,
    };
    let study = run(model, &quiet, omega_rad_s, options)?;
    let rows = &study.rows;
    if rows.len() < 2 {
        return Err(StudyError::Failed(
            "the twin's prediction has fewer than 2 samples".into(),
        ));
    }
    let twin = Signal::new(rows);
    let offset_s = offset_of(record, scenario, rows)?;
    let n = values[0].len();
    let dt = record.interval_s;
    let times: Vec<f64> = (0..n).map(|k| record.start_s + k as f64 * dt).collect();
    let duration = scenario.profile.duration_s;

    // The overlap, the reading at rest before the move, and the comparisons.
    let command_time: Vec<f64> = times.iter().map(|t| t - offset_s).collect();
    let inside: Vec<usize> = (0..n)
        .filter(|&k| command_time[k] >= 0.0 && command_time[k] <= duration)
        .collect();
    if inside.len() < 3 {
        return Err(StudyError::Failed(format!(
            "the record overlaps the command in {} sample(s); expected the whole move recorded",
            inside.len()
        )));
    }
    let before: Vec<usize> = (0..n).filter(|&k| command_time[k] < -0.01).collect();
    let rest: [f64; 6] = std::array::from_fn(|c| {
        if before.len() >= 10 {
            before.iter().map(|&k| values[c][k]).sum::<f64>() / before.len() as f64
        } else {
            study.static_reading[c]
        }
    });
    let out_rows: Vec<AlignedSample> = inside
        .iter()
        .map(|&k| {
            let t = command_time[k];
            (
                t,
                std::array::from_fn(|c| values[c][k]),
                std::array::from_fn(|c| twin.at(t, |r| r.recorded[c])),
                std::array::from_fn(|c| twin.at(t, |r| r.thesis[c])),
            )
        })
        .collect();
    let t: Vec<f64> = out_rows.iter().map(|r| r.0).collect();
    let axis = |c: usize, reference: &dyn Fn(&AlignedSample) -> f64, less: f64| {
        let got: Vec<f64> = out_rows.iter().map(|r| r.1[c] - less).collect();
        let want: Vec<f64> = out_rows.iter().map(reference).collect();
        let (rms_error, max_error, correlation, amplitude_ratio, phase_lag_deg) =
            compare_signals(&t, &got, &want, omega_rad_s);
        AxisComparison {
            rms_error,
            max_error,
            correlation,
            amplitude_ratio,
            phase_lag_deg,
        }
    };
    let joints = compare_joints(record, &study.trace, &inside, &command_time);
    let search = super::search::clock(scenario, &values, &times, rows, offset_s)?;
    Ok(Comparison {
        joints,
        search,
        record_rate_hz: 1.0 / dt,
        twin_rate_hz: 1.0 / twin.interval_s,
        record_samples: n,
        offset_s,
        overlap_s: (t[0], t[t.len() - 1]),
        overlap_samples: t.len(),
        rest_samples: if before.len() >= 10 { before.len() } else { 0 },
        vs_twin: (0..6).map(|c| axis(c, &|r| r.2[c], 0.0)).collect(),
        vs_thesis: (0..6).map(|c| axis(c, &|r| r.3[c], rest[c])).collect(),
        rows: out_rows,
    })
}

/// Each joint log of `record` over the overlap samples `inside` (at `command_time`)
/// against the twin's `trace`: its encoder or the card's set-point, linear between
/// steps and held at the ends.
fn compare_joints(
    record: &SensorChannels,
    trace: &[crate::study::StepTrace],
    inside: &[usize],
    command_time: &[f64],
) -> Vec<JointComparison> {
    if trace.len() < 2 {
        return Vec::new();
    }
    let at = |t: f64, pick: &dyn Fn(&crate::study::StepTrace) -> f64| {
        let (first, step) = (trace[0].time_s, trace[1].time_s - trace[0].time_s);
        let x = ((t - first) / step).clamp(0.0, (trace.len() - 1) as f64);
        let k = (x.floor() as usize).min(trace.len() - 2);
        let u = x - k as f64;
        pick(&trace[k]) + u * (pick(&trace[k + 1]) - pick(&trace[k]))
    };
    record
        .joints
        .iter()
        .map(|j| {
            let c = j.joint;
            let log: Vec<f64> = inside.iter().map(|&k| j.values[k]).collect();
            let setpoint: Vec<f64> = inside
                .iter()
                .map(|&k| at(command_time[k], &|s| s.setpoint[c]))
                .collect();
            let twin: Vec<f64> = match j.kind {
                crate::record::JointKind::Setpoint => setpoint.clone(),
                crate::record::JointKind::Encoder => inside
                    .iter()
                    .map(|&k| at(command_time[k], &|s| s.report.position[c]))
                    .collect(),
            };
            let diff =
                |other: &[f64]| -> Vec<f64> { log.iter().zip(other).map(|(a, b)| a - b).collect() };
            let d = diff(&twin);
            JointComparison {
                joint: crate::record::JOINTS[c],
                kind: j.kind,
                channel: j.channel.clone(),
                rms_vs_twin: crate::study::rms(d.iter().copied()),
                max_vs_twin: d.iter().fold(0.0, |m, x| m.max(x.abs())),
                correlation: correlation(&log, &twin),
                rms_vs_setpoint: crate::study::rms(diff(&setpoint).into_iter()),
            }
        })
        .collect()
}

/// Pearson's correlation of `a` and `b` (0 where either is constant).
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().max(1) as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma).powi(2);
        sbb += (y - mb).powi(2);
    }
    if saa > 0.0 && sbb > 0.0 {
        sab / (saa * sbb).sqrt()
    } else {
        0.0
    }
}

/// The record's time of the command's start (s, its own time base): where `record`
/// best matches the twin's prediction `rows` (every channel weighed by the inverse of
/// the prediction's spread plus the sensor's noise), as [`compare`] aligns it; for a
/// prediction of another table than the scenario's own (`twin iterate`).
pub fn offset_of(
    record: &SensorChannels,
    scenario: &Scenario,
    rows: &[Row],
) -> Result<f64, StudyError> {
    let values = physical(record, scenario)?;
    let n = values.first().map_or(0, Vec::len);
    if n < 3 || rows.len() < 2 {
        return Err(StudyError::Failed(format!(
            "the record has {n} sample(s); expected the whole move recorded"
        )));
    }
    let twin = Signal::new(rows);
    let dt = record.interval_s;
    let times: Vec<f64> = (0..n).map(|k| record.start_s + k as f64 * dt).collect();
    // A channel whose prediction hardly moves (a gyro in a pure translation) weighs
    // as its noise: its residual is the noise at every offset.
    let stated = super::predicted_noise(spec_of(scenario)?, 1.0 / dt, scenario.simulation.dt_s);
    let spread = |c: usize| {
        let v: Vec<f64> = rows.iter().map(|r| r.recorded[c]).collect();
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64 + stated[c].sigma.powi(2)
    };
    let weights: [f64; 6] = std::array::from_fn(|c| 1.0 / spread(c));
    super::search::align(
        &values,
        &times,
        &twin,
        &weights,
        scenario.profile.duration_s,
    )
}

/// The largest peak of `x`'s amplitude spectrum above 0 Hz (`rustfft`, mean removed,
/// Hann window): its frequency (Hz) for a signal sampled at `rate_hz`, and the
/// amplitude of a sinusoid that would make it.
pub fn spectral_peak(x: &[f64], rate_hz: f64) -> (f64, f64) {
    use rustfft::num_complex::Complex;
    let n = x.len();
    if n < 4 {
        return (0.0, 0.0);
    }
    let mean = x.iter().sum::<f64>() / n as f64;
    let window = |k: usize| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * k as f64 / n as f64).cos();
    let mut buffer: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(k, v)| Complex::new((v - mean) * window(k), 0.0))
        .collect();
    rustfft::FftPlanner::new()
        .plan_fft_forward(n)
        .process(&mut buffer);
    let (k, peak) = buffer[1..n / 2]
        .iter()
        .enumerate()
        .map(|(k, c)| (k + 1, c.norm()))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap_or((0, 0.0));
    // The Hann window's coherent gain is 1/2: a sinusoid of amplitude A peaks at A n/4.
    (k as f64 * rate_hz / n as f64, 4.0 * peak / n as f64)
}

/// What the record says on one axis once the twin is fitted to it (issue #13, step 4).
#[derive(Clone, Debug, serde::Serialize)]
pub struct AxisExplanation {
    /// The record against eq. 6.2 / 6.1, as the thesis compared (RMS).
    pub vs_thesis_rms: f64,
    /// The record against the twin before the fit (RMS).
    pub vs_twin_before_rms: f64,
    /// The record against the fitted twin (RMS): what the model does not explain.
    pub residual_rms: f64,
    /// The sensor's own noise as its preset states it (RMS).
    pub sensor_noise_rms: f64,
    /// The residual's largest spectral peak (Hz) and its amplitude.
    pub residual_peak_hz: f64,
    /// Amplitude of that peak (m/s² or rad/s).
    pub residual_peak_amplitude: f64,
    /// Per budget source ([`crate::study::Source::key`]), its contribution with the fitted
    /// parameters (RMS).
    pub budget: Vec<(&'static str, f64)>,
    /// Where in time the residual is largest: the record time (s) at which its worst
    /// [`WINDOW_S`] window starts, that window's RMS and the median window's.
    pub residual_worst_window_s: f64,
    /// The worst window's RMS (m/s² or rad/s).
    pub residual_worst_window_rms: f64,
    /// The median window's RMS (m/s² or rad/s).
    pub residual_median_window_rms: f64,
    /// In one sentence.
    pub sentence: String,
}

/// The windows the residual's concentration in time is judged in (s).
pub const WINDOW_S: f64 = 0.1;
/// A residual whose worst window's RMS is more than this many times the median
/// window's is concentrated there: a transient of the record the twin does not model
/// (a start, a stop, a reversal), named rather than fitted.
pub const CONCENTRATED: f64 = 3.0;

/// Per [`WINDOW_S`] window of `residual` (samples at `times_s`), its start and RMS;
/// the worst and the median: (start of the worst, its RMS, the median RMS).
fn concentration(residual: &[f64], times_s: &[f64]) -> (f64, f64, f64) {
    let Some(&first) = times_s.first() else {
        return (0.0, 0.0, 0.0);
    };
    let mut windows: Vec<(f64, f64, usize)> = Vec::new();
    for (r, t) in residual.iter().zip(times_s) {
        let k = ((t - first) / WINDOW_S).floor() as usize;
        if windows.len() <= k {
            windows.resize(k + 1, (0.0, 0.0, 0));
        }
        let w = &mut windows[k];
        w.0 = first + k as f64 * WINDOW_S;
        w.1 += r * r;
        w.2 += 1;
    }
    let mut rms: Vec<(f64, f64)> = windows
        .iter()
        .filter(|w| w.2 > 0)
        .map(|w| (w.0, (w.1 / w.2 as f64).sqrt()))
        .collect();
    let worst = rms
        .iter()
        .copied()
        .fold((first, 0.0), |a, b| if b.1 > a.1 { b } else { a });
    rms.sort_by(|a, b| a.1.total_cmp(&b.1));
    let median = rms.get(rms.len() / 2).map_or(0.0, |w| w.1);
    (worst.0, worst.1, median)
}

/// Per axis, the record explained: its error against eq. 6.x, what the fitted twin's
/// budget (`fitted`, a study of the fitted scenario with its budget) attributes it to,
/// and what remains after the fit (`ident`'s residual, at `rate_hz`) against the
/// sensor's stated noise `noise_rms`, and where in time it is concentrated.
pub fn explain(
    comparison: &Comparison,
    fitted: &crate::study::Budget,
    ident: &super::Identification,
    noise_rms: &[f64; 6],
    rate_hz: f64,
) -> Vec<AxisExplanation> {
    let (residual, times_s) = (&ident.residual, &ident.times_s);
    (0..6)
        .map(|c| {
            let amount = |v: f64| {
                if c < 3 {
                    format!("{v:.4} m/s²")
                } else {
                    format!("{v:.5} rad/s ({:.3} °/s)", v.to_degrees())
                }
            };
            let residual_rms = crate::study::rms(residual[c].iter().copied());
            let (peak_hz, peak) = spectral_peak(&residual[c], rate_hz);
            let mut ranked: Vec<(crate::study::Source, f64)> = crate::study::Source::ALL
                .into_iter()
                .zip(&fitted.contributions)
                .map(|(s, v)| (s, v[c]))
                .collect();
            ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
            let ratio = residual_rms / noise_rms[c].max(1e-300);
            let rest = if ratio <= NOISE_LEVEL {
                "no more than the sensor's own noise".to_string()
            } else {
                format!("{ratio:.1} times the sensor's own noise: the model lacks something")
            };
            let (worst_s, worst, median) = concentration(&residual[c], times_s);
            let rest = if ratio > NOISE_LEVEL && worst > CONCENTRATED * median {
                format!(
                    "{rest}, most of it in {worst_s:.1}–{:.1} s of the record ({} RMS, {:.1} times the median {:.1} s window): the twin does not model that part of the record",
                    worst_s + WINDOW_S,
                    amount(worst),
                    worst / median.max(1e-300),
                    WINDOW_S
                )
            } else {
                rest
            };
            let formula = if c < 3 { "eq. 6.2" } else { "eq. 6.1" };
            let sentence = format!(
                "{}: the record differs from {formula} by {} RMS, which the fitted twin puts down first to {} ({}) with {}, then {} with {}; the fitted twin follows the record to {} RMS, {rest}; what remains peaks at {peak_hz:.2} Hz with {}.",
                crate::study::AXES[c],
                amount(comparison.vs_thesis[c].rms_error),
                ranked[0].0.key(),
                ranked[0].0.cause(),
                amount(ranked[0].1),
                ranked[1].0.key(),
                amount(ranked[1].1),
                amount(residual_rms),
                amount(peak),
            );
            AxisExplanation {
                vs_thesis_rms: comparison.vs_thesis[c].rms_error,
                vs_twin_before_rms: comparison.vs_twin[c].rms_error,
                residual_rms,
                sensor_noise_rms: noise_rms[c],
                residual_peak_hz: peak_hz,
                residual_peak_amplitude: peak,
                budget: ranked.iter().map(|(s, v)| (s.key(), *v)).collect(),
                residual_worst_window_s: worst_s,
                residual_worst_window_rms: worst,
                residual_median_window_rms: median,
                sentence,
            }
        })
        .collect()
}

/// A residual within this many times the sensor's stated noise is the noise.
pub const NOISE_LEVEL: f64 = 1.2;
