//! `twin regress --plots DIR`: the chapter-2 figures (Fig. 2.5's IK cases) and the
//! chapter-3 figures (Fig. 3.3's forward dynamics).

use super::figure::{Figure, Series};
use crate::model::RigModel;
use crate::regress;

/// The chapter-2 figures: Fig. 2.5(b), (c) (the IK cases, the thesis's values beside the
/// twin's) and Fig. 2.5(d–i) (Case 3's six actuators over two periods).
pub fn chapter2_figures(model: &RigModel) -> Vec<Figure> {
    let cases = crate::model::calibrate::parse_cases(
        regress::THESIS_IK_CASES,
        "assets/thesis/ik_cases.toml",
    )
    .expect("the embedded thesis cases are valid (tested)");
    let mut out = Vec::new();
    for case in &cases {
        let change = crate::model::calibrate::joint_change(&model.geometry, &case.pose_change);
        let points = |twin: bool| -> Vec<(f64, f64)> {
            case.values
                .iter()
                .enumerate()
                .map(|(k, (quantity, published))| {
                    (
                        k as f64 + 1.0,
                        if twin {
                            quantity.of(&change)
                        } else {
                            published.value
                        },
                    )
                })
                .collect()
        };
        let symbols: Vec<String> = case.values.iter().map(|(q, _)| q.symbol()).collect();
        let letter = case.figure.chars().rev().nth(1).unwrap_or('b');
        out.push(Figure {
            file: format!(
                "fig2_5{letter}_{}.png",
                case.name.to_lowercase().replace(' ', "")
            ),
            title: format!("{} {}: joint changes", case.figure, case.name),
            x_label: "joint".into(),
            y_label: "change (mm for d, ° for θ)".into(),
            series: vec![
                Series::line("thesis", points(false), 0),
                Series::line("twin", points(true), 0),
            ],
            x_names: symbols,
            ..Default::default()
        });
    }
    let samples = regress::case3_samples(model, 257);
    let labels = ["d1", "d2", "d3", "θ1", "θ2", "θ3"];
    for (k, label) in labels.iter().enumerate() {
        let letter = (b'd' + k as u8) as char;
        let (scale, unit) = if k < 3 {
            (1e3, "mm")
        } else {
            (1f64.to_degrees(), "°")
        };
        out.push(Figure {
            file: format!(
                "fig2_5{letter}_case3_{}.png",
                if k < 3 {
                    format!("d{}", k + 1)
                } else {
                    format!("theta{}", k - 2)
                }
            ),
            title: format!("Fig. 2.5({letter}) Case 3 (Pz = 100 sin 10t mm): {label}"),
            x_label: "time (s)".into(),
            y_label: format!("{label} change ({unit})"),
            series: vec![Series::line(
                format!("twin {label}"),
                samples
                    .iter()
                    .map(|(t, c)| {
                        let v = if k < 3 {
                            c.leg_length_m[k]
                        } else {
                            c.theta_rad[k - 3]
                        };
                        (*t, scale * v)
                    })
                    .collect(),
                2,
            )],
            x_names: Vec::new(),
            ..Default::default()
        });
    }
    out
}

/// The chapter-3 figures, Fig. 3.3(c–r): per case the plate centre's change, all three
/// coordinates, then Px, Py and Pz alone.
pub fn chapter3_figures(cases: &[regress::Chapter3Case]) -> Vec<Figure> {
    let mut out = Vec::new();
    for case in cases {
        let number = case.name.trim_start_matches("Case ");
        let coordinate = |axis: usize| {
            Series::line(
                format!(
                    "{} (thesis: {})",
                    ["Px", "Py", "Pz"][axis],
                    case.thesis[axis]
                ),
                case.samples
                    .iter()
                    .map(|(t, p)| (*t, 1e3 * p[axis]))
                    .collect(),
                2,
            )
        };
        out.push(Figure {
            file: format!("fig3_3{}_case{number}.png", case.letters[0]),
            title: format!(
                "Fig. 3.3({}) {}: {}",
                case.letters[0], case.name, case.input
            ),
            x_label: "time (s)".into(),
            y_label: "plate-centre change (mm)".into(),
            series: (0..3).map(coordinate).collect(),
            x_names: Vec::new(),
            ..Default::default()
        });
        for axis in 0..3 {
            let label = ["px", "py", "pz"][axis];
            out.push(Figure {
                file: format!("fig3_3{}_case{number}_{label}.png", case.letters[axis + 1]),
                title: format!(
                    "Fig. 3.3({}) {} {} response",
                    case.letters[axis + 1],
                    case.name,
                    ["Px", "Py", "Pz"][axis]
                ),
                x_label: "time (s)".into(),
                y_label: format!("{} change (mm)", ["Px", "Py", "Pz"][axis]),
                series: vec![coordinate(axis)],
                x_names: Vec::new(),
                ..Default::default()
            });
        }
    }
    out
}
