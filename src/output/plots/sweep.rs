//! `twin sweep --plots`: per axis the histogram of the runs' errors and the bar chart
//! of each parameter's rank correlation with them.

use super::figure::{Figure, Mark, Series};
use crate::output::thesis_unit;
use crate::study::AXES;

/// A sweep's figures: per sensor axis a histogram of the runs' RMS error against the
/// thesis's expectation (`sweep_<axis>.png`, 5, 50 and 95 % marked), and the rank
/// correlation of each axis's error with each parameter (`sweep_sensitivity.png`).
/// `errors` holds per axis the runs' errors (SI; failed runs NaN).
pub fn sweep_figures(
    name: &str,
    summary: &crate::sweep::Summary,
    errors: &[Vec<f64>; 6],
) -> Vec<Figure> {
    const BINS: usize = 24;
    let mut figures: Vec<Figure> = (0..6)
        .map(|c| {
            let (scale, unit) = thesis_unit(c);
            let v: Vec<f64> = errors[c]
                .iter()
                .filter(|x| x.is_finite())
                .map(|x| x * scale)
                .collect();
            let (lo, hi) = v
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                    (a.min(x), b.max(x))
                });
            let width = if hi > lo {
                (hi - lo) / BINS as f64
            } else {
                1.0
            };
            let mut counts = [0usize; BINS];
            for x in &v {
                counts[(((x - lo) / width) as usize).min(BINS - 1)] += 1;
            }
            // A step outline of the bins.
            let mut points = vec![(lo, 0.0)];
            for (k, &n) in counts.iter().enumerate() {
                let x0 = lo + k as f64 * width;
                points.extend([(x0, n as f64), (x0 + width, n as f64)]);
            }
            points.push((lo + BINS as f64 * width, 0.0));
            let a = &summary.axes[c];
            Figure {
                file: format!("sweep_{}.png", AXES[c]),
                title: format!(
                    "sweep {name}, {}: RMS error against the thesis, {} runs (driver: {})",
                    AXES[c],
                    v.len(),
                    a.driver.as_deref().unwrap_or("none")
                ),
                x_label: format!(
                    "RMS error of {} against eq. {} ({unit})",
                    AXES[c],
                    if c < 3 { "6.2" } else { "6.1" }
                ),
                y_label: "runs".into(),
                series: vec![Series::line("runs per bin", points, 2)],
                marks: [("5 %", a.p5), ("median", a.p50), ("95 %", a.p95)]
                    .into_iter()
                    .filter(|(_, x)| x.is_finite())
                    .map(|(label, x)| Mark {
                        x: x * scale,
                        label: format!("{label} {:.3}", x * scale),
                    })
                    .collect(),
                ..Default::default()
            }
        })
        .collect();
    figures.push(Figure {
        file: "sweep_sensitivity.png".into(),
        title: format!("sweep {name}: what drives each axis's error"),
        x_label: "parameter".into(),
        y_label: "rank correlation with the error".into(),
        series: (0..6)
            .map(|c| {
                Series::bars(
                    AXES[c],
                    summary.axes[c]
                        .rank_correlation
                        .iter()
                        .enumerate()
                        .map(|(k, r)| ((k + 1) as f64, if r.is_finite() { *r } else { 0.0 }))
                        .collect(),
                )
            })
            .collect(),
        // Numbers below the axis, the parameters' names above their groups (in rows
        // that keep them apart).
        x_names: (1..=summary.parameters.len())
            .map(|k| k.to_string())
            .collect(),
        marks: summary
            .parameters
            .iter()
            .enumerate()
            .map(|(k, p)| Mark {
                x: k as f64 + 0.55,
                label: format!("{}: {p}", k + 1),
            })
            .collect(),
        ..Default::default()
    });
    figures
}
