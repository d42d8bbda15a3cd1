//! `twin compare --plots`: per axis the record beside the twin as assumed, the fitted
//! twin and eq. 6.x, and below it the record less each twin.

use super::figure::{Figure, Panel, Series};
use crate::output::thesis_unit;
use crate::study::AXES;

/// The figures of `twin compare`: per sensor axis `compare_<axis>.png`, the hardware
/// record beside the twin's prediction and eq. 6.x (the record's reading at rest
/// removed from both as the thesis does) on the command's time, and the record less the
/// twin on a panel below.
pub fn compare_figures(
    c: &crate::identify::compare::Comparison,
    fitted: &[Vec<f64>],
    scenario: &str,
) -> Vec<Figure> {
    (0..6)
        .map(|axis| {
            let (scale, unit) = thesis_unit(axis);
            let rest = c.rows.first().map_or(0.0, |r| r.2[axis]);
            let line =
                |name: &str,
                 width: u32,
                 f: &dyn Fn(&crate::identify::compare::AlignedSample) -> f64| {
                    Series::line(
                        name,
                        c.rows.iter().map(|r| (r.0, scale * f(r))).collect(),
                        width,
                    )
                };
            let formula = if axis < 3 { "eq. 6.2" } else { "eq. 6.1" };
            Figure {
                file: format!("compare_{}.png", AXES[axis]),
                title: format!(
                    "{} of the hardware record against the twin: {scenario}",
                    AXES[axis]
                ),
                x_label: "time from the command's start (s)".into(),
                y_label: format!("{} ({unit})", AXES[axis]),
                series: vec![
                    line("the twin as assumed", 4, &|r| r.2[axis] - rest),
                    Series::line(
                        "the twin fitted to the record",
                        c.rows
                            .iter()
                            .zip(&fitted[axis])
                            .map(|(r, f)| (r.0, scale * (f - rest)))
                            .collect(),
                        2,
                    ),
                    line("the hardware record", 1, &|r| r.1[axis] - rest),
                    line(&format!("expected from the command ({formula})"), 2, &|r| {
                        r.3[axis]
                    }),
                ],
                below: Some(Panel {
                    y_label: format!("record − twin ({unit})"),
                    series: vec![
                        line("record − twin as assumed", 1, &|r| r.1[axis] - r.2[axis]),
                        Series::line(
                            "record − fitted twin",
                            c.rows
                                .iter()
                                .zip(&fitted[axis])
                                .map(|(r, f)| (r.0, scale * (r.1[axis] - f)))
                                .collect(),
                            1,
                        ),
                    ],
                }),
                ..Default::default()
            }
        })
        .collect()
}
