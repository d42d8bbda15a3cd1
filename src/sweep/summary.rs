//! A sweep's summary: per axis the quantiles of each run's error and each parameter's
//! Spearman rank correlation with it, the drivers of the spread.

/// Per axis, what a sweep found: the error's spread and what drives it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AxisSummary {
    /// Mean of the RMS error against the thesis's expectation (m/s², rad/s).
    pub mean: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95 % quantile.
    pub p95: f64,
    /// Spearman's rank correlation of the error with each parameter, in parameter order.
    pub rank_correlation: Vec<f64>,
    /// The parameter with the largest |rank correlation|, if any varies.
    pub driver: Option<String>,
}

/// The summary of a sweep's runs (or of merged shards).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// Runs summarised.
    pub runs: usize,
    /// Runs that failed (their errors are in the table).
    pub failed: usize,
    /// The parameters' paths.
    pub parameters: Vec<String>,
    /// Per axis, [`AXES`] order.
    pub axes: Vec<AxisSummary>,
}

/// The `q` quantile of sorted `v` (linear between order statistics).
pub(super) fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

/// Ranks of `v` (1-based, ties averaged).
pub(super) fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let rank = 0.5 * (i + j) as f64 + 1.0;
        for &k in &order[i..=j] {
            r[k] = rank;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: Pearson's of the ranks (NaN when either is constant).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The summary of runs given as columns: each parameter's values and each axis's RMS
/// error against the thesis, per run, failed runs (NaN errors) left out.
pub fn summarise(parameters: &[String], values: &[Vec<f64>], errors: &[Vec<f64>; 6]) -> Summary {
    let runs = errors[0].len();
    let ok: Vec<usize> = (0..runs)
        .filter(|&k| errors.iter().all(|e| e[k].is_finite()))
        .collect();
    let axes = errors
        .iter()
        .map(|e| {
            let mut sorted: Vec<f64> = ok.iter().map(|&k| e[k]).collect();
            sorted.sort_by(f64::total_cmp);
            let rank_correlation: Vec<f64> = values
                .iter()
                .map(|v| {
                    let x: Vec<f64> = ok.iter().map(|&k| v[k]).collect();
                    let y: Vec<f64> = ok.iter().map(|&k| e[k]).collect();
                    spearman(&x, &y)
                })
                .collect();
            let driver = rank_correlation
                .iter()
                .enumerate()
                .filter(|(_, r)| r.is_finite())
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(i, _)| parameters[i].clone());
            AxisSummary {
                mean: sorted.iter().sum::<f64>() / sorted.len().max(1) as f64,
                p5: quantile(&sorted, 0.05),
                p50: quantile(&sorted, 0.5),
                p95: quantile(&sorted, 0.95),
                rank_correlation,
                driver,
            }
        })
        .collect();
    Summary {
        runs,
        failed: runs - ok.len(),
        parameters: parameters.to_vec(),
        axes,
    }
}
