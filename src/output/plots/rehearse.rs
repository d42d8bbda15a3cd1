//! `twin rehearse --plots`: per sensor axis the flight's signal beside the rig's record,
//! and the flight's overview with its events and the window played.

use super::figure::{Figure, Mark, Panel, Series, Span};
use crate::output::thesis_unit;
use crate::study::AXES;

/// A rehearsal's figures. One per sensor axis (`rehearsal_<axis>.png`): above, the
/// flight's signal on its own scale; below, what the rig is commanded to produce at the
/// sensor (full physics of the cue) and the rig's record, each less the rig's reading at
/// rest (the pad's 1 g), in the thesis's units; the flight's events as labelled lines,
/// the stretches in which a bound held the cue shaded and named. And the whole flight
/// (`rehearsal_flight.png`): the specific force along the rocket and the spin rate, the
/// window played shaded.
pub fn rehearsal_figures(r: &crate::rehearse::Rehearsal) -> Vec<Figure> {
    let s = &r.study;
    let marks: Vec<Mark> = r
        .events
        .iter()
        .map(|(name, _, rig_s)| Mark {
            x: *rig_s,
            label: name.clone(),
        })
        .collect();
    let spans: Vec<Span> = r
        .bounds
        .iter()
        .flat_map(|b| {
            b.stretches.iter().map(|[from, to]| Span {
                from: *from,
                to: *to,
                name: b.name.to_string(),
            })
        })
        .collect();
    let source = r.flight.source.rsplit('/').next().unwrap_or("").to_string();
    let mut figures: Vec<Figure> = (0..6)
        .map(|c| {
            let (scale, unit) = thesis_unit(c);
            let g = s.static_reading[c];
            let times = s.rows.iter().map(|row| row.time_s);
            Figure {
                file: format!("rehearsal_{}.png", AXES[c]),
                title: format!(
                    "rehearsal of {source}, {}: the flight above, the rig below",
                    AXES[c]
                ),
                x_label: "rig time (s)".into(),
                y_label: format!("in flight ({unit})"),
                series: vec![Series::line(
                    format!("{} in flight, less the pad's reading", AXES[c]),
                    times
                        .zip(&r.flight_signal)
                        .map(|(t, v)| (t, scale * (v[c] - g)))
                        .collect(),
                    2,
                )],
                below: Some(Panel {
                    y_label: format!("on the rig ({unit})"),
                    series: vec![
                        Series::line(
                            "recorded on the rig, less rest",
                            s.rows
                                .iter()
                                .map(|row| (row.time_s, scale * (row.recorded[c] - g)))
                                .collect(),
                            1,
                        ),
                        Series::line(
                            format!("the cue at the sensor (scaled by {:.3})", r.cue.scale),
                            s.rows
                                .iter()
                                .map(|row| (row.time_s, scale * (row.physics[c] - g)))
                                .collect(),
                            4,
                        ),
                    ],
                }),
                marks: marks.clone(),
                spans: spans.clone(),
                ..Default::default()
            }
        })
        .collect();
    figures.push(flight_overview(r, &source));
    figures
}

/// The whole flight: specific force along the rocket (g) and spin rate (°/s) against
/// flight time, its events, the window played shaded.
pub(super) fn flight_overview(r: &crate::rehearse::Rehearsal, source: &str) -> Figure {
    let f = &r.flight;
    let g = crate::units::STANDARD_GRAVITY;
    let points = |value: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        (0..f.time_s.len())
            .map(|k| (f.time_s[k], value(k)))
            .filter(|p| p.1.is_finite())
            .collect()
    };
    let start = r.cue.samples.first().map_or(0.0, |s| s.flight_time_s);
    let end = r.cue.samples.last().map_or(start, |s| s.flight_time_s);
    Figure {
        file: "rehearsal_flight.png".into(),
        title: format!("{source}: the whole flight, the window played shaded"),
        x_label: "flight time (s)".into(),
        y_label: "along the rocket (g)".into(),
        series: vec![Series::line(
            "specific force along the rocket",
            points(&|k| f.specific_force_m_s2[k].x / g),
            2,
        )],
        below: Some(Panel {
            y_label: "spin (°/s)".into(),
            series: vec![Series::line(
                "roll rate (spin)",
                points(&|k| f.rate_rad_s[k].x.to_degrees()),
                2,
            )],
        }),
        marks: f
            .events
            .iter()
            .map(|(name, t)| Mark {
                x: *t,
                label: name.clone(),
            })
            .collect(),
        spans: vec![Span {
            from: start,
            to: end,
            name: format!("played: {start:.2}–{end:.2} s"),
        }],
        ..Default::default()
    }
}
