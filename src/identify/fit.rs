//! The fit: the identification in the directions the record determines (its descent
//! in `descent.rs`), the split of the Fisher information into determined and held
//! directions, the correlations and degenerate pairs, and the Cramér–Rao bound of a
//! test not yet run ([`bound`]).

use nalgebra::{DMatrix, SymmetricEigen};

use super::descent::minimise;
use super::estimate::*;
use super::noise::*;
use super::parameters::*;
use super::problem::*;
use crate::study::StudyError;

pub(super) fn rms_of(r: &Channels) -> Vec<f64> {
    r.iter()
        .map(|c| crate::study::rms(c.iter().copied()))
        .collect()
}

/// The eigen-split of `info` over the parameters `free` (the others held): the
/// directions determined (σ within [`NOT_IDENTIFIABLE_BEYOND`] tolerances), those
/// not, and the latter as vectors.
pub(super) fn split(
    info: &DMatrix<f64>,
    free: &[bool; COUNT],
) -> (Vec<[f64; COUNT]>, Vec<Unidentified>, Vec<[f64; COUNT]>) {
    let index: Vec<usize> = (0..COUNT).filter(|&i| free[i]).collect();
    let sub = DMatrix::from_fn(index.len(), index.len(), |a, b| info[(index[a], index[b])]);
    let eigen = SymmetricEigen::new(sub);
    let mut kept = Vec::new();
    let mut dropped = Vec::new();
    let mut dropped_dirs = Vec::new();
    for (k, &lambda) in eigen.eigenvalues.iter().enumerate() {
        let mut v = [0.0; COUNT];
        for (a, &i) in index.iter().enumerate() {
            v[i] = eigen.eigenvectors[(a, k)];
        }
        let sigma = 1.0 / lambda.max(1e-300).sqrt();
        if sigma <= NOT_IDENTIFIABLE_BEYOND {
            kept.push(v);
        } else {
            let largest = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let mut along: Vec<(&'static str, f64)> = (0..COUNT)
                .filter(|&i| v[i].abs() >= 0.1 * largest)
                .map(|i| (PARAMETERS[i].key, v[i]))
                .collect();
            along.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            dropped.push(Unidentified {
                sigma_tolerances: sigma,
                along,
            });
            dropped_dirs.push(v);
        }
    }
    dropped.sort_by(|a, b| b.sigma_tolerances.total_cmp(&a.sigma_tolerances));
    (kept, dropped, dropped_dirs)
}

/// What `info` determines of the parameters that act (`acts`): the directions the fit
/// moves in, the directions of all parameters it does not determine (for the report),
/// and the parameters held at their assumed values (those that do not act, and every
/// parameter with at least half its weight in the
/// undetermined directions, taken out until none is left (the directions among the
/// rest then recomputed), so that a parameter reported as not identifiable keeps its
/// assumed value exactly.
pub(super) fn determined(
    info: &DMatrix<f64>,
    acts: &[bool; COUNT],
) -> (Vec<[f64; COUNT]>, Vec<Unidentified>, [bool; COUNT]) {
    let (_, unidentified, _) = split(info, acts);
    let mut free = *acts;
    loop {
        let (kept, _, dropped) = split(info, &free);
        let held = |i: usize| dropped.iter().map(|d| d[i] * d[i]).sum::<f64>();
        let newly: Vec<usize> = (0..COUNT).filter(|&i| free[i] && held(i) >= 0.5).collect();
        if newly.is_empty() {
            return (kept, unidentified, free.map(|f| !f));
        }
        for i in newly {
            free[i] = false;
        }
    }
}

/// Identifies the parameters from `data`, starting from the scenario's assumptions
/// but for the card's clock and the record's start, which start where the search before
/// the fit found them (`start`, [`search::clock`](super::search::clock)): a first fit in the directions the
/// record determines with the sensor's stated noise ([`predicted_noise`]), the noise
/// measured on its residual, the identifiable directions from the information there
/// with that noise, and the final fit in those directions from the assumed values.
pub fn identify(
    problem: &Problem,
    record: &Data,
    start: &super::search::Minimum,
) -> Result<Identification, StudyError> {
    let time_offset_s = start.offset_s;
    let wall = std::time::Instant::now();
    let duration = problem.scenario.profile.duration_s;
    let data = &record.during(time_offset_s, duration);
    if data.times_s.len() < 2 * COUNT {
        return Err(StudyError::Failed(format!(
            "the record holds {} samples of the move; the identification needs at least {}",
            data.times_s.len(),
            2 * COUNT
        )));
    }
    let assumed = problem.assumed(time_offset_s);
    let before = problem.residual(&assumed, data)?;
    // First in the directions the record would determine with the sensor's stated noise.
    let spec = problem
        .scenario
        .sensor
        .as_ref()
        .ok_or(StudyError::NoSensor)?;
    let interval = data.times_s.get(1).map_or(1.0, |t| t - data.times_s[0]);
    let mut stated = predicted_noise(spec, 1.0 / interval, problem.scenario.simulation.dt_s);
    stated.extend(record.encoders.iter().map(|e| quantisation(e.resolution)));
    let mut searched = assumed;
    searched[INTERVAL] = start.interval_s;
    let local = problem.local(&searched, &data.times_s)?;
    let d = problem.sensitivities_near(&searched, &local, &data.times_s);
    let acts = problem.acts();
    let (kept, _, _) = determined(&information(&d, &stated), &acts);
    let zeros = vec![0.0; kept.len()];
    let (first, evaluations_a, near) =
        minimise(problem, data, stated, searched, kept, zeros, local)?;
    // The move as the first fit times it: the pre-fit alignment is off where the
    // card's clock is (18 ms over a 12 s test at 0.3 %). The twin near the fit's
    // last physics point read at those times (its runs are made).
    let data = &record.during(first[TIME_OFFSET], duration);
    let local = problem.local(&near.theta, &data.times_s)?;
    let noise = measured_noise(&problem.residual_near(&first, &local, data));
    let noise = at_least_counts(noise, record);
    let d = problem.sensitivities_near(&first, &local, &data.times_s);
    let (kept, unidentified, fixed) = determined(&information(&d, &noise), &acts);
    // Start the final fit at the first fit's place within the determined directions.
    let u_first: [f64; COUNT] =
        std::array::from_fn(|i| (first[i] - assumed[i]) / PARAMETERS[i].tolerance_si);
    let z0: Vec<f64> = kept
        .iter()
        .map(|b| b.iter().zip(&u_first).map(|(x, y)| x * y).sum())
        .collect();
    let (theta, evaluations_b, local) = minimise(
        problem,
        data,
        noise.clone(),
        assumed,
        kept.clone(),
        z0,
        local,
    )?;

    // The covariance of the final fit, in tolerance units: V (J_zᵀ J_z)⁻¹ Vᵀ · χ²/dof.
    let residual = problem.residual(&theta, data)?;
    let m: usize = residual.iter().map(Vec::len).sum();
    let chi2 = chi2(&residual, &noise);
    let dof = (m - kept.len()).max(1) as f64;
    let chi2_per_dof = chi2 / dof;
    let (rest_noise, chi2_per_dof_at_rest) = at_rest(record, &theta, &residual, dof);
    let d = problem.sensitivities_near(&theta, &local, &data.times_s);
    let info = information(&d, &noise);
    let v = DMatrix::from_fn(COUNT, kept.len(), |i, k| kept[k][i]);
    let reduced = v.transpose() * &info * &v;
    let cov_z = reduced
        .try_inverse()
        .ok_or_else(|| StudyError::Failed("the identification's information is singular".into()))?;
    let cov = &v * cov_z * v.transpose() * chi2_per_dof;
    let full = inverse_over(&(info.clone() * chi2_per_dof.recip()), &acts);
    let (engine, steady) = model_error(problem, &theta, data, &d, &noise, &v, &residual)?;
    let estimates: Vec<Estimate> = (0..COUNT)
        .map(|i| {
            let variance = (full[(i, i)], cov[(i, i)]);
            let values = (assumed[i], theta[i]);
            estimate(
                i,
                values,
                variance,
                !fixed[i],
                acts[i],
                (engine[i], steady[i]),
            )
        })
        .collect();
    let (correlation, degenerate) = correlations(&full);
    let fitted = problem.predict(&theta, &data.times_s)?;
    Ok(Identification {
        times_s: data.times_s.clone(),
        estimates,
        theta,
        assumed,
        unidentified,
        degenerate,
        correlation,
        noise,
        rms_before: rms_of(&before),
        rms_after: rms_of(&residual),
        chi2_per_dof,
        rest_noise,
        chi2_per_dof_at_rest,
        residual,
        fitted,
        encoders: record.encoders.clone(),
        evaluations: (evaluations_a, evaluations_b),
        physics: problem.physics_runs(),
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// Parameter `i`'s estimate in display units, from its assumed and fitted `values`
/// (SI), its `variance` with every parameter fitted and given the held directions, and
/// the engine's and the transients' `shares` (tolerance units).
fn estimate(
    i: usize,
    values: (f64, f64),
    variance: (f64, f64),
    identifiable: bool,
    applies: bool,
    shares: (f64, f64),
) -> Estimate {
    let p = PARAMETERS[i];
    let shown = |x: f64| x * p.per_si;
    let in_tolerances = |x: f64| shown(x * p.tolerance_si);
    let sigma = in_tolerances(variance.0.max(0.0).sqrt());
    let sigma_model = in_tolerances(shares.0.hypot(shares.1));
    Estimate {
        key: p.key,
        unit: p.unit,
        assumed: shown(values.0),
        fitted: shown(values.1),
        sigma,
        sigma_held: in_tolerances(variance.1.max(0.0).sqrt()),
        tolerance: in_tolerances(1.0),
        identifiable,
        applies,
        engine_shift: in_tolerances(shares.0),
        transient_shift: in_tolerances(shares.1),
        sigma_model,
        sigma_total: sigma.hypot(sigma_model),
    }
}

/// The inverse of `info` over the parameters that act (`acts`): infinite on the
/// diagonal of the others (and everywhere where that part is singular), so that their
/// σ is infinite and nothing correlates with them.
fn inverse_over(info: &DMatrix<f64>, acts: &[bool; COUNT]) -> DMatrix<f64> {
    let index: Vec<usize> = (0..COUNT).filter(|&i| acts[i]).collect();
    let sub = DMatrix::from_fn(index.len(), index.len(), |a, b| info[(index[a], index[b])]);
    let Some(inverse) = sub.try_inverse() else {
        return DMatrix::from_element(COUNT, COUNT, f64::INFINITY);
    };
    let mut full = DMatrix::from_fn(COUNT, COUNT, |i, j| {
        if i == j && !acts[i] {
            f64::INFINITY
        } else {
            0.0
        }
    });
    for (a, &i) in index.iter().enumerate() {
        for (b, &j) in index.iter().enumerate() {
            full[(i, j)] = inverse[(a, b)];
        }
    }
    full
}

/// The correlation matrix of the covariance `full` (0 where a variance is not finite)
/// and the pairs correlated beyond [`DEGENERATE_CORRELATION`].
pub(super) fn correlations(full: &DMatrix<f64>) -> (Vec<Vec<f64>>, Vec<Degenerate>) {
    let correlation: Vec<Vec<f64>> = (0..COUNT)
        .map(|i| {
            (0..COUNT)
                .map(|j| {
                    let s = (full[(i, i)] * full[(j, j)]).sqrt();
                    if s > 0.0 && s.is_finite() {
                        full[(i, j)] / s
                    } else {
                        0.0
                    }
                })
                .collect()
        })
        .collect();
    let mut degenerate = Vec::new();
    for i in 0..COUNT {
        for j in i + 1..COUNT {
            if correlation[i][j].abs() > DEGENERATE_CORRELATION {
                degenerate.push(Degenerate {
                    pair: (PARAMETERS[i].key, PARAMETERS[j].key),
                    correlation: correlation[i][j],
                });
            }
        }
    }
    (correlation, degenerate)
}

/// The Cramér–Rao bound of a record of `problem`'s test at `rate_hz` over the
/// command's `duration_s`, with the sensor's own noise ([`predicted_noise`]) at the
/// assumed parameters: per parameter its σ (display units) with every parameter
/// fitted together, and the directions beyond [`NOT_IDENTIFIABLE_BEYOND`].
pub fn bound(
    problem: &Problem,
    rate_hz: f64,
    duration_s: f64,
) -> Result<(Vec<f64>, Vec<Unidentified>), StudyError> {
    let spec = problem
        .scenario
        .sensor
        .as_ref()
        .ok_or(StudyError::NoSensor)?;
    let n = (duration_s * rate_hz).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| k as f64 / rate_hz).collect();
    let theta = problem.assumed(0.0);
    let noise = predicted_noise(spec, rate_hz, problem.scenario.simulation.dt_s);
    let d = problem.sensitivities(&theta, &times)?;
    let info = information(&d, &noise);
    let acts = problem.acts();
    let (_, unidentified, _) = split(&info, &acts);
    let cov = inverse_over(&info, &acts);
    let sigma = (0..COUNT)
        .map(|i| cov[(i, i)].max(0.0).sqrt() * PARAMETERS[i].tolerance_si * PARAMETERS[i].per_si)
        .collect();
    Ok((sigma, unidentified))
}

/// The step (tolerance units, every parameter) a Gauss–Newton iteration of the fit in
/// the directions `v` (COUNT × kept) takes from where the sensitivities are `d` toward
/// the change `toward` of the twin's residual, over the samples `inside`:
/// V (Vᵀ Dᵀ W D V)⁻¹ Vᵀ Dᵀ W r, each channel whitened by `noise` as its own series.
/// Zero where the information there is singular.
fn step_toward(
    d: &[Channels],
    toward: &Channels,
    noise: &Noise,
    v: &DMatrix<f64>,
    inside: std::ops::Range<usize>,
) -> Vec<f64> {
    let white = |x: &Channels| -> Vec<f64> {
        let inner: Channels = x.iter().map(|c| c[inside.clone()].to_vec()).collect();
        whitened(&inner, noise)
    };
    let columns: Vec<Vec<f64>> = d.iter().map(white).collect();
    let r = white(toward);
    let n = columns.len();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let info = DMatrix::from_fn(n, n, |i, j| dot(&columns[i], &columns[j]));
    let g = nalgebra::DVector::from_fn(n, |i, _| dot(&columns[i], &r));
    let reduced = v.transpose() * info * v;
    match reduced.try_inverse() {
        Some(inverse) => (v * inverse * v.transpose() * g).iter().copied().collect(),
        None => vec![0.0; n],
    }
}

/// `noise` with each encoder log's spread at least its count's rounding: a joint at
/// rest reads one count, and a log whose residual sits within a count is no surer
/// than its count.
fn at_least_counts(mut noise: Noise, record: &Data) -> Noise {
    for (n, e) in noise[6..].iter_mut().zip(&record.encoders) {
        let counted = quantisation(e.resolution);
        if n.sigma < counted.sigma {
            *n = counted;
        }
    }
    noise
}

/// The noise of `record` at rest before the move, up to [`REST_GUARD_S`] before the
/// command's start at `theta` (None with fewer than [`REST_SAMPLES`] samples; an
/// encoder's at least its count's, [`at_least_counts`]), and the χ² per degree of
/// freedom (`dof`) of `residual` against it.
fn at_rest(
    record: &Data,
    theta: &[f64; COUNT],
    residual: &Channels,
    dof: f64,
) -> (Option<Noise>, Option<f64>) {
    let samples: Vec<usize> = (0..record.times_s.len())
        .filter(|&k| record.times_s[k] < theta[TIME_OFFSET] - REST_GUARD_S)
        .collect();
    let noise = (samples.len() >= REST_SAMPLES).then(|| {
        let at_rest: Channels = record
            .values
            .iter()
            .map(|v| samples.iter().map(|&k| v[k]).collect())
            .collect();
        at_least_counts(measured_noise(&at_rest), record)
    });
    let chi2 = noise.as_ref().map(|rest| chi2(residual, rest) / dof);
    (noise, chi2)
}

/// The model's error at the fit `theta` (sensitivities `d`, kept directions `v`), as
/// the final fit's Gauss–Newton step would move it (tolerance units): to the twin at a
/// quarter of the physics step (one run there), and to the move without its first and
/// last [`TRANSIENT_S`] (the same sensitivities, fewer samples).
fn model_error(
    problem: &Problem,
    theta: &[f64; COUNT],
    data: &Data,
    d: &[Channels],
    noise: &Noise,
    v: &DMatrix<f64>,
    residual: &Channels,
) -> Result<(Vec<f64>, Vec<f64>), StudyError> {
    let mut fine = problem.scenario.clone();
    fine.simulation.dt_s /= crate::study::CONVERGENCE_REFINEMENT as f64;
    let fine_problem = Problem::new(problem.model, &fine, problem.simulate_s)?
        .reading_encoders(problem.encoders().to_vec());
    let (coarse, finer) = (
        problem.predict(theta, &data.times_s)?,
        fine_problem.predict(theta, &data.times_s)?,
    );
    // The record less the finer twin is the residual less this; the residual's own
    // part the final fit has already taken up.
    let engine = step_toward(d, &less(&coarse, &finer), noise, v, 0..data.times_s.len());
    let duration = problem.scenario.profile.duration_s;
    let first = theta[TIME_OFFSET] + TRANSIENT_S;
    let last = theta[TIME_OFFSET] + duration - TRANSIENT_S;
    let inner =
        data.times_s.partition_point(|&t| t < first)..data.times_s.partition_point(|&t| t <= last);
    Ok((engine, step_toward(d, residual, noise, v, inner)))
}
