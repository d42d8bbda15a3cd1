//! The card's clock and the record's start searched over before the fit (issue #25,
//! item 4): Levenberg–Marquardt descends from where it starts, and a record of a card
//! whose feed-forward jumps at every point (the linear card) has a cost rippled at the
//! card's point rate in the start and the clock, so that from the assumed clock the
//! alignment lands a quarter of a point early and the fit settles in the wrong ripple.
//!
//! The search plays the twin once, at the assumed clock c₀, and reads it stretched: the
//! card at clock c plays its point k at k·c, so its prediction at command time t is, to
//! first order in c/c₀ − 1, the one at c₀ at t·c₀/c (the servos' lag is not stretched,
//! a second-order change over the ±[`SPAN`] searched). Over a grid of clocks whose
//! neighbours move the last point by [`END_SHIFT_S`], each clock's best start is found
//! on the record's grid, and its χ² (each channel's residual, mean removed, over the
//! sensor's stated noise σ²) kept; the best clock is refined by a parabola through its
//! neighbours. Every local minimum of χ² over the clocks is kept, and two are *close*
//! where their χ² differ by less than χ²'s own spread, √(2 m) for m residual samples:
//! the record cannot tell them apart, and the fit is started from the best.
//!
//! Before it, the alignment ([`align`]): the record's time of the command's start at
//! the assumed clock, over every offset at which the command overlaps the record by
//! half, all offsets at once by one FFT cross-correlation per channel.

use rayon::prelude::*;

use super::noise::predicted_noise;
use crate::scenario::Scenario;
use crate::study::{Row, StudyError};

/// The clocks searched: the assumed one ± this fraction (the thesis's card ran 1.2 %
/// slow).
pub const SPAN: f64 = 0.02;

/// Neighbouring clocks of the grid move the card's last point by this (s).
pub const END_SHIFT_S: f64 = 0.002;

/// The samples the grid's costs are taken over, at most (every k-th of the record);
/// the refinement takes them all.
const COARSE_SAMPLES: usize = 1500;

/// One clock and its best start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Minimum {
    /// The card's interval (s).
    pub interval_s: f64,
    /// The record's time of the command's start (s, its own time base).
    pub offset_s: f64,
    /// χ² of the residual with the sensor's stated noise, every record sample.
    pub chi2: f64,
}

/// What the search found.
#[derive(Clone, Debug, PartialEq)]
pub struct ClockSearch {
    /// Every local minimum over the grid of clocks, the least first (refined: where
    /// the fit starts).
    pub minima: Vec<Minimum>,
    /// χ²'s own spread, √(2 m): minima closer than this are not told apart.
    pub chi2_spread: f64,
    /// Clocks tried.
    pub clocks: usize,
}

impl ClockSearch {
    /// Where the fit starts: the least χ², refined (the first of the minima).
    pub fn best(&self) -> Minimum {
        self.minima[0]
    }

    /// The minima other than the best whose χ² is within [`ClockSearch::chi2_spread`]
    /// of it.
    pub fn close(&self) -> Vec<Minimum> {
        self.minima
            .iter()
            .skip(1)
            .filter(|m| m.chi2 - self.minima[0].chi2 < self.chi2_spread)
            .copied()
            .collect()
    }

    /// What the search says: where the fit starts, and the minima it cannot tell apart.
    pub fn sentence(&self) -> String {
        let at = |m: &Minimum| {
            format!(
                "{:.4} ms with the start at {:.4} s (χ² {:.0})",
                m.interval_s * 1e3,
                m.offset_s,
                m.chi2
            )
        };
        let mut text = format!(
            "the card's clock searched over {} clocks (±{} %): the fit starts at {}",
            self.clocks,
            SPAN * 100.0,
            at(&self.best())
        );
        let close = self.close();
        if !close.is_empty() {
            text += &format!(
                "; {} other minimum(s) within χ²'s own spread ({:.0}) of it, which this record cannot tell apart: {}",
                close.len(),
                self.chi2_spread,
                close.iter().map(at).collect::<Vec<_>>().join(", ")
            );
        }
        text
    }
}

/// The record and the twin's prediction at the assumed clock, read stretched.
struct Stretched<'a> {
    values: &'a [Vec<f64>],
    times: &'a [f64],
    twin: Signal<'a>,
    sigma: [f64; 6],
    assumed_s: f64,
}

impl Stretched<'_> {
    /// χ² at clock `interval_s` and start `offset_s` over every `every`-th sample,
    /// scaled to the whole record.
    fn chi2(&self, interval_s: f64, offset_s: f64, every: usize) -> f64 {
        let stretch = self.assumed_s / interval_s;
        (0..6)
            .map(|c| {
                let r: Vec<f64> = (0..self.times.len())
                    .step_by(every)
                    .map(|k| {
                        let t = (self.times[k] - offset_s) * stretch;
                        self.values[c][k] - self.twin.at(t, |row| row.recorded[c])
                    })
                    .collect();
                let mean = r.iter().sum::<f64>() / r.len() as f64;
                r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / self.sigma[c].powi(2)
            })
            .sum::<f64>()
            * every as f64
    }

    /// The best start at `interval_s` within `offset_s` ± `window_s` on the record's
    /// grid, then the parabola through it and its neighbours.
    fn best_start(&self, interval_s: f64, offset_s: f64, window_s: f64, every: usize) -> Minimum {
        let dt = self.times[1] - self.times[0];
        let steps = (window_s / dt).ceil() as i64;
        let at = |k: i64| offset_s + k as f64 * dt;
        let costs = self.costs(interval_s, offset_s, steps + 1, every);
        let cost = |k: i64| costs[(k + steps + 1) as usize];
        let (k, c1) = (-steps..=steps)
            .map(|k| (k, cost(k)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a window of at least one start");
        let (c0, c2) = (cost(k - 1), cost(k + 1));
        let curvature = c0 - 2.0 * c1 + c2;
        let shift = if curvature > 0.0 {
            (0.5 * (c0 - c2) / curvature).clamp(-0.5, 0.5)
        } else {
            0.0
        };
        let offset_s = at(k) + shift * dt;
        Minimum {
            interval_s,
            offset_s,
            chi2: self.chi2(interval_s, offset_s, every),
        }
    }

    /// χ² at clock `interval_s` of every start `offset_s` + j·dt on the record's grid,
    /// j = −`steps`…`steps`, over every `every`-th sample, scaled to the whole record,
    /// as [`Stretched::chi2`] gives each. The start moving by a sample moves the
    /// stretched twin by one sample of the record's grid, so the twin is read there
    /// once and each start's residual is the record less it shifted.
    fn costs(&self, interval_s: f64, offset_s: f64, steps: i64, every: usize) -> Vec<f64> {
        let stretch = self.assumed_s / interval_s;
        let (t0, dt) = (self.times[0], self.times[1] - self.times[0]);
        let n = self.times.len();
        let lags = 2 * steps as usize + 1;
        let mut costs = vec![0.0; lags];
        let kept: Vec<usize> = (0..n).step_by(every).collect();
        for c in 0..6 {
            // twin[m + steps] is the twin at the record's sample m − j of start j.
            let twin: Vec<f64> = (-steps..n as i64 + steps)
                .map(|m| {
                    let t = (t0 + m as f64 * dt - offset_s) * stretch;
                    self.twin.at(t, |row| row.recorded[c])
                })
                .collect();
            let weight = every as f64 / self.sigma[c].powi(2);
            for (lag, cost) in costs.iter_mut().enumerate() {
                // Start j = lag − steps: the record's sample k against twin[k − j + steps].
                let shift = 2 * steps as usize - lag;
                let (mut sum, mut squares) = (0.0, 0.0);
                for &k in &kept {
                    let r = self.values[c][k] - twin[k + shift];
                    sum += r;
                    squares += r * r;
                }
                *cost += (squares - sum * sum / kept.len() as f64) * weight;
            }
        }
        costs
    }
}

/// Searches the card's clock and the record's start: `values` per channel at `times`
/// (the record, physical units, uniform), `rows` the twin's noiseless prediction of
/// `scenario` (its clock the assumed one) on the command's time, `offset_s` the
/// alignment there; the noise is the scenario's sensor's stated noise.
pub fn clock(
    scenario: &Scenario,
    values: &[Vec<f64>],
    times: &[f64],
    rows: &[Row],
    offset_s: f64,
) -> Result<ClockSearch, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    if times.len() < 3 || rows.len() < 2 {
        return Err(StudyError::Failed(format!(
            "the record has {} sample(s) and the twin {}; expected the whole move recorded",
            times.len(),
            rows.len()
        )));
    }
    let stated = predicted_noise(spec, 1.0 / (times[1] - times[0]), scenario.simulation.dt_s);
    let sigma: [f64; 6] = std::array::from_fn(|c| stated[c].sigma);
    let assumed_interval_s = scenario.controller.actual_interval_s;
    let duration_s = scenario.profile.duration_s;
    let s = Stretched {
        values,
        times,
        twin: Signal::new(rows),
        sigma,
        assumed_s: assumed_interval_s,
    };
    let every = times.len().div_ceil(COARSE_SAMPLES).max(1);
    // The last point moves by duration·(c/c₀ − 1); the start the assumed clock aligned
    // is off by up to half of it.
    let step = assumed_interval_s * END_SHIFT_S / duration_s.max(END_SHIFT_S);
    let half = (assumed_interval_s * SPAN / step).ceil() as i64;
    let window = 0.5 * duration_s * SPAN + 0.01;
    let grid: Vec<Minimum> = (-half..=half)
        .into_par_iter()
        .map(|k| {
            s.best_start(
                assumed_interval_s + k as f64 * step,
                offset_s,
                window,
                every,
            )
        })
        .collect();
    let mut minima: Vec<usize> = (0..grid.len())
        .filter(|&k| {
            (k == 0 || grid[k].chi2 <= grid[k - 1].chi2)
                && (k + 1 == grid.len() || grid[k].chi2 <= grid[k + 1].chi2)
        })
        .collect();
    minima.sort_by(|&a, &b| grid[a].chi2.total_cmp(&grid[b].chi2));
    // Refined on every sample: each minimum's start near its own, the best's clock by
    // the parabola through its neighbours.
    let fine = |m: &Minimum| s.best_start(m.interval_s, m.offset_s, 3.0 * (times[1] - times[0]), 1);
    let mut found: Vec<Minimum> = minima.iter().map(|&k| fine(&grid[k])).collect();
    if let Some(&k) = minima.first()
        && k > 0
        && k + 1 < grid.len()
    {
        let (a, b, c) = (fine(&grid[k - 1]), found[0], fine(&grid[k + 1]));
        let curvature = a.chi2 - 2.0 * b.chi2 + c.chi2;
        if curvature > 0.0 {
            let shift = (0.5 * (a.chi2 - c.chi2) / curvature).clamp(-0.5, 0.5);
            let refined = fine(&Minimum {
                interval_s: b.interval_s + shift * step,
                ..b
            });
            if refined.chi2 <= b.chi2 {
                found[0] = refined;
            }
        }
    }
    found.sort_by(|a, b| a.chi2.total_cmp(&b.chi2));
    let samples = 6 * times.len();
    Ok(ClockSearch {
        minima: found,
        chi2_spread: (2.0 * samples as f64).sqrt(),
        clocks: grid.len(),
    })
}

/// A twin channel at any command time: linear between its samples, held at its ends.
pub(super) struct Signal<'a> {
    pub(super) rows: &'a [Row],
    pub(super) first_s: f64,
    pub(super) interval_s: f64,
}

impl<'a> Signal<'a> {
    /// The prediction `rows` (uniform in time, at least two).
    pub(super) fn new(rows: &'a [Row]) -> Self {
        Self {
            rows,
            first_s: rows[0].time_s,
            interval_s: rows[1].time_s - rows[0].time_s,
        }
    }

    pub(super) fn at(&self, t: f64, pick: impl Fn(&Row) -> f64) -> f64 {
        let n = self.rows.len();
        let x = ((t - self.first_s) / self.interval_s).clamp(0.0, (n - 1) as f64);
        let k = (x.floor() as usize).min(n.saturating_sub(2));
        let u = x - k as f64;
        let a = pick(&self.rows[k]);
        let b = pick(&self.rows[(k + 1).min(n - 1)]);
        a + u * (b - a)
    }
}

/// The alignment's cost at offset `tau`: per channel the variance of the residual over
/// the record, weighed by the prediction's.
fn misfit(record: &[Vec<f64>], times: &[f64], twin: &Signal, weights: &[f64; 6], tau: f64) -> f64 {
    (0..6)
        .map(|c| {
            let r: Vec<f64> = times
                .iter()
                .zip(&record[c])
                .map(|(&t, &v)| v - twin.at(t - tau, |row| row.recorded[c]))
                .collect();
            let mean = r.iter().sum::<f64>() / r.len() as f64;
            r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() * weights[c]
        })
        .sum()
}

/// The record's time of the command's start: [`misfit`] least over every offset at which
/// the command of `duration` s overlaps the record by at least half of itself, on the
/// record's grid, then the parabola through the best and its neighbours.
pub(super) fn align(
    values: &[Vec<f64>],
    times: &[f64],
    twin: &Signal,
    weights: &[f64; 6],
    duration: f64,
) -> Result<f64, StudyError> {
    let (n, start) = (times.len(), times[0]);
    let dt = times[1] - times[0];
    let half = 0.5 * duration.min(times[n - 1] - start);
    let first = ((start - duration + half - start) / dt).floor() as i64;
    let last = ((times[n - 1] - half - start) / dt).ceil() as i64;
    let tau_of = |k: i64| start + k as f64 * dt;
    let cost = |tau: f64| misfit(values, times, twin, weights, tau);
    let costs = misfits(values, twin, weights, dt, first, last);
    let best = (first..=last)
        .zip(costs)
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(k, _)| k)
        .ok_or_else(|| StudyError::Failed("the record does not overlap the command".into()))?;
    let (c0, c1, c2) = (
        cost(tau_of(best - 1)),
        cost(tau_of(best)),
        cost(tau_of(best + 1)),
    );
    let curvature = c0 - 2.0 * c1 + c2;
    let shift = if curvature > 0.0 {
        (0.5 * (c0 - c2) / curvature).clamp(-0.5, 0.5)
    } else {
        0.0
    };
    Ok(tau_of(best) + shift * dt)
}

/// [`misfit`] at every offset `tau` = t₀ + j·dt, j = `first`…`last`, the record
/// starting at t₀ on a grid of `dt`: the twin at the record's sample k is then the
/// twin at (k − j)·dt, so per channel the residual's sum of squares is Σv² − 2 Σ vₖ
/// u₍ₖ₋ⱼ₎ + Σ u²₍ₖ₋ⱼ₎ and its sum Σv − Σu₍ₖ₋ⱼ₎, the cross-correlation by FFT
/// (`rustfft`) and the sums of u by prefix sums: O(n log n) for every offset where
/// misfit each costs O(n).
fn misfits(
    record: &[Vec<f64>],
    twin: &Signal,
    weights: &[f64; 6],
    dt: f64,
    first: i64,
    last: i64,
) -> Vec<f64> {
    use rustfft::num_complex::Complex;
    let n = record[0].len();
    let lags = (last - first + 1) as usize;
    // u[i] is the twin at (i − last)·dt: offset j reads u[k + last − j].
    let len = n + lags - 1;
    let size = len.next_power_of_two();
    let mut planner = rustfft::FftPlanner::new();
    let (forward, inverse) = (
        planner.plan_fft_forward(size),
        planner.plan_fft_inverse(size),
    );
    let mut costs = vec![0.0; lags];
    for c in 0..6 {
        let u: Vec<f64> = (0..len)
            .map(|i| twin.at((i as f64 - last as f64) * dt, |row| row.recorded[c]))
            .collect();
        let padded = |x: &[f64]| -> Vec<Complex<f64>> {
            let mut b: Vec<Complex<f64>> = x.iter().map(|&v| Complex::new(v, 0.0)).collect();
            b.resize(size, Complex::new(0.0, 0.0));
            b
        };
        let (mut fv, mut fu) = (padded(&record[c]), padded(&u));
        forward.process(&mut fv);
        forward.process(&mut fu);
        // corr[s] = Σₖ vₖ u₍ₖ₊ₛ₎: the inverse transform of conj(V)·U, over `size`.
        let mut corr: Vec<Complex<f64>> = fv.iter().zip(&fu).map(|(a, b)| a.conj() * b).collect();
        inverse.process(&mut corr);
        let prefix = |f: &dyn Fn(f64) -> f64| -> Vec<f64> {
            std::iter::once(0.0)
                .chain(u.iter().scan(0.0, |acc, &x| {
                    *acc += f(x);
                    Some(*acc)
                }))
                .collect()
        };
        let (p1, p2) = (prefix(&|x| x), prefix(&|x| x * x));
        let sum_v: f64 = record[c].iter().sum();
        let sum_vv: f64 = record[c].iter().map(|v| v * v).sum();
        for (lag, cost) in costs.iter_mut().enumerate() {
            let s = lags - 1 - lag;
            let cross = corr[s].re / size as f64;
            let (su, suu) = (p1[s + n] - p1[s], p2[s + n] - p2[s]);
            let residual_sum = sum_v - su;
            let squares = sum_vv - 2.0 * cross + suu;
            *cost += (squares - residual_sum * residual_sum / n as f64) * weights[c];
        }
    }
    costs
}
