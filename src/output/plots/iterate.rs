//! `twin iterate --plots`: the error against iteration.

use super::figure::{Figure, Panel, Series};
use crate::iterate::Simulated;
use crate::output::thesis_unit;
use crate::study::AXES;

/// Drive iteration's figure (`iteration_error.png`): per axis the rig's motion's share of
/// the error against iteration, with the sensor's own beside it (thin);
/// the accelerometers above (mm/s²), the gyros below (°/s).
pub fn iteration_figures(name: &str, s: &Simulated) -> Vec<Figure> {
    let lines = |axes: std::ops::Range<usize>| -> Vec<Series> {
        let mut series = Vec::new();
        for c in axes {
            let (scale, _) = thesis_unit(c);
            let points = |pick: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
                s.rows
                    .iter()
                    .enumerate()
                    .map(|(k, _)| (s.rows[k].iteration as f64, pick(k) * scale))
                    .collect()
            };
            series.push(Series::line(
                format!("{} rig's motion", AXES[c]),
                points(&|k| s.rows[k].motion_error_rms[c]),
                3,
            ));
            series.push(Series::line(
                format!("{} sensor's own", AXES[c]),
                points(&|k| s.rows[k].sensor_own_rms[c]),
                1,
            ));
        }
        series
    };
    vec![Figure {
        file: "iteration_error.png".into(),
        title: format!(
            "drive iteration of {name}: the error at the sensor against iteration (RMS, the record without its ends)"
        ),
        x_label: "iteration (0: the scenario's own table)".into(),
        y_label: format!("accelerometers ({})", thesis_unit(0).1),
        series: lines(0..3),
        below: Some(Panel {
            y_label: format!("gyros ({})", thesis_unit(3).1),
            series: lines(3..6),
        }),
        ..Figure::default()
    }]
}
