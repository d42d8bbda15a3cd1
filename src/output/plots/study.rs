//! `twin scenario --plots`: Fig. 6.2(a)–(f) for a study (expected, recorded, full
//! physics per sensor axis) or, for the single-axis tests, Fig. 6.1(a)–(f) and the
//! encoder figures 6.1(g)–(i).

use super::figure::{Figure, Series};
use crate::model::RigModel;
use crate::output::thesis_unit;
use crate::regress;
use crate::scenario::Scenario;
use crate::study::{AXES, Study};

/// One sensor axis of a study: the thesis's expectation, the record (static 1 g
/// removed, as the thesis compares) and full physics (the same 1 g removed).
pub(super) fn axis_figure(study: &Study, axis: usize, file: String, title: String) -> Figure {
    let (scale, unit) = thesis_unit(axis);
    let static_g = study.static_reading[axis];
    let line = |name: &str, width: u32, f: &dyn Fn(&crate::study::Row) -> f64| {
        let points = study
            .rows
            .iter()
            .map(|r| (r.time_s, scale * f(r)))
            .collect();
        Series::line(name, points, width)
    };
    let formula = if axis < 3 { "eq. 6.2" } else { "eq. 6.1" };
    Figure {
        file,
        title,
        x_label: "time (s)".into(),
        y_label: format!("{} ({unit})", AXES[axis]),
        series: vec![
            line(&format!("expected from the command ({formula})"), 2, &|r| {
                r.thesis[axis]
            }),
            line("recorded by the virtual AR10", 1, &|r| {
                r.recorded[axis] - static_g
            }),
            line("full physics of the command at the sensor", 5, &|r| {
                r.physics[axis] - static_g
            }),
        ],
        x_names: Vec::new(),
        ..Default::default()
    }
}

/// The figures of a study: Fig. 6.1(a–f) and (g–i) for the thesis's single-axis
/// scenarios, Fig. 6.2(a–f) for the mixed test and any other scenario.
pub fn study_figures(model: &RigModel, scenario: &Scenario, study: &Study) -> Vec<Figure> {
    let single = regress::FIG_6_1_SCENARIOS
        .iter()
        .find(|(_, name)| *name == scenario.name);
    match single {
        None => (0..6)
            .map(|c| {
                let letter = (b'a' + c as u8) as char;
                axis_figure(
                    study,
                    c,
                    format!("fig6_2{letter}_{}.png", AXES[c]),
                    format!("Fig. 6.2({letter}) {}: {}", AXES[c], scenario.name),
                )
            })
            .collect(),
        Some((figure, name)) => {
            // The axis the test moves: the largest expected signal, rates scaled to the
            // plate's radius as accelerations are not.
            let axis = (0..6)
                .max_by(|&a, &b| {
                    let weight = |c: usize| {
                        let scale = if c < 3 {
                            1.0
                        } else {
                            model.geometry.characteristic_length_m * 10.0
                        };
                        study.axes[c].rms_thesis * scale
                    };
                    weight(a).total_cmp(&weight(b))
                })
                .unwrap_or(0);
            let mut out = vec![axis_figure(
                study,
                axis,
                format!("{name}.png"),
                format!("{figure} {}: {name}", AXES[axis]),
            )];
            out.extend(encoder_figures(model, study));
            out
        }
    }
}

/// Fig. 6.1(g–i): per leg, the card's set-point and the simulated encoder of the leg's
/// busier actuator (the prismatic in mm or the active revolute in °).
pub(super) fn encoder_figures(model: &RigModel, study: &Study) -> Vec<Figure> {
    (0..3)
        .map(|leg| {
            let travel = |c: usize| {
                let scale = if c < 3 {
                    1.0
                } else {
                    model.geometry.characteristic_length_m
                };
                study
                    .trace
                    .iter()
                    .map(|s| s.setpoint[c].abs() * scale)
                    .fold(0.0, f64::max)
            };
            let joint = if travel(leg) >= travel(leg + 3) {
                leg
            } else {
                leg + 3
            };
            let (scale, unit, what) = if joint < 3 {
                (1e3, "mm", "leg-length change")
            } else {
                (1f64.to_degrees(), "°", "θ")
            };
            let line = |name: &str, width: u32, f: &dyn Fn(&crate::study::StepTrace) -> f64| {
                let points = study
                    .trace
                    .iter()
                    .map(|s| (s.time_s, scale * f(s)))
                    .collect();
                Series::line(name, points, width)
            };
            let letter = (b'g' + leg as u8) as char;
            let name = &model.legs[leg];
            let joint_name = if joint < 3 {
                &name.prismatic.joint
            } else {
                &name.active.joint
            };
            Figure {
                file: format!("fig6_1{letter}_leg{}_encoder.png", leg + 1),
                title: format!("Fig. 6.1({letter}) Leg{} encoder: {joint_name}", leg + 1),
                x_label: "time (s)".into(),
                y_label: format!("{what} ({unit})"),
                series: vec![
                    line("card set-point", 2, &|s| s.setpoint[joint]),
                    line("simulated encoder", 2, &|s| s.report.position[joint]),
                ],
                x_names: Vec::new(),
                ..Default::default()
            }
        })
        .collect()
}
