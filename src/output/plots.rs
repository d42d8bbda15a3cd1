//! Figures like the thesis's, as PNG files drawn with `plotters`: `twin scenario
//! --plots` writes Fig. 6.2(a)–(f) for a study (expected, recorded, full physics per
//! sensor axis) or, for the single-axis tests, Fig. 6.1(a)–(f) and the encoder figures
//! 6.1(g)–(i); `twin regress --plots DIR` writes the chapter-2 and chapter-3 figures.
//! Axes are in the thesis's units (mm, mm/s², °, °/s) and every figure has a legend.
//!
//! The text is set in DejaVu Sans, embedded from `assets/fonts/` (no system font lookup).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use crate::model::RigModel;
use crate::scenario::Scenario;
use crate::study::regress;
use crate::study::{AXES, Study};

/// One line of a figure.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y) in the figure's units.
    pub points: Vec<(f64, f64)>,
    /// Line width in pixels, or 0 to draw markers (for discrete values).
    pub width: u32,
}

impl Series {
    /// A line of `width` pixels.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, width: u32) -> Self {
        Self {
            name: name.into(),
            points,
            width,
        }
    }
}

/// A figure: title, axis labels with units, and its lines.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File name, e.g. `fig6_2a_ax.png`.
    pub file: String,
    /// Title, naming the thesis figure it mirrors.
    pub title: String,
    /// x-axis label with unit.
    pub x_label: String,
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines, drawn in order with the palette's colours.
    pub series: Vec<Series>,
    /// Names for the integer x positions 1, 2, … (discrete figures), if any.
    pub x_names: Vec<String>,
}

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: cannot draw the figure: {message}")]
pub struct PlotError {
    /// The file.
    pub path: String,
    /// What plotters or the file system said.
    pub message: String,
}

const WIDTH: u32 = 1200;
const HEIGHT: u32 = 700;
/// Expected, recorded, full physics, then more.
const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        // The embedded font is valid (a failure would show as missing text, not a crash).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// The range of `values`, padded by 5 % (and widened when flat).
fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.05).max(1e-9 * lo.abs().max(1.0));
    (lo - pad)..(hi + pad)
}

/// Draws `figure` into `dir/figure.file`, through a temporary file so that a failure
/// leaves no half-drawn PNG.
pub fn render(figure: &Figure, dir: &Path) -> Result<PathBuf, PlotError> {
    register_font();
    let path = dir.join(&figure.file);
    let partial = dir.join(format!(".partial.{}", figure.file));
    let fail = |message: String| PlotError {
        path: path.display().to_string(),
        message,
    };
    {
        let root = BitMapBackend::new(&partial, (WIDTH, HEIGHT)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
        let xs = range(
            figure
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let ys = range(
            figure
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.1)),
        );
        let mut chart = ChartBuilder::on(&root)
            .caption(&figure.title, ("sans-serif", 26))
            .margin(16)
            .x_label_area_size(56)
            .y_label_area_size(90)
            .build_cartesian_2d(xs, ys)
            .map_err(|e| fail(e.to_string()))?;
        let names = &figure.x_names;
        let name_of = |x: &f64| {
            let k = x.round();
            if names.is_empty() {
                format!("{x}")
            } else if (x - k).abs() < 1e-6 && k >= 1.0 && (k as usize) <= names.len() {
                names[k as usize - 1].clone()
            } else {
                String::new()
            }
        };
        let mut mesh = chart.configure_mesh();
        if !names.is_empty() {
            mesh.x_labels(4 * names.len() + 1)
                .x_label_formatter(&name_of);
        }
        mesh.x_desc(&figure.x_label)
            .y_desc(&figure.y_label)
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .light_line_style(RGBColor(235, 235, 235));
        mesh.draw().map_err(|e| fail(e.to_string()))?;
        for (k, s) in figure.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let legend = move |(x, y): (i32, i32)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            };
            if s.width == 0 {
                // Hollow and large first, filled and small after: both stay visible
                // where they coincide.
                let style = if k == 0 {
                    color.stroke_width(2)
                } else {
                    color.filled()
                };
                let size = if k == 0 { 10 } else { 5 };
                chart
                    .draw_series(s.points.iter().map(|&p| Circle::new(p, size, style)))
                    .map_err(|e| fail(e.to_string()))?
                    .label(&s.name)
                    .legend(legend);
            } else {
                chart
                    .draw_series(LineSeries::new(
                        s.points.iter().copied(),
                        color
                            .mix(if s.width > 2 { 0.45 } else { 1.0 })
                            .stroke_width(s.width),
                    ))
                    .map_err(|e| fail(e.to_string()))?
                    .label(&s.name)
                    .legend(legend);
            }
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 17))
            .draw()
            .map_err(|e| fail(e.to_string()))?;
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    std::fs::rename(&partial, &path).map_err(|e| fail(e.to_string()))?;
    Ok(path)
}

/// The thesis's units for a sensor axis: mm/s² for accelerations, °/s for rates.
fn thesis_unit(axis: usize) -> (f64, &'static str) {
    if axis < 3 {
        (1e3, "mm/s²")
    } else {
        (1f64.to_degrees(), "°/s")
    }
}

/// One sensor axis of a study: the thesis's expectation, the record (static 1 g
/// removed, as the thesis compares) and full physics (the same 1 g removed).
fn axis_figure(study: &Study, axis: usize, file: String, title: String) -> Figure {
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
fn encoder_figures(model: &RigModel, study: &Study) -> Vec<Figure> {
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
            }
        })
        .collect()
}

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
            });
        }
    }
    out
}

/// Draws every figure into `dir` (created if missing) and returns the files written.
pub fn render_all(figures: &[Figure], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    figures.iter().map(|f| render(f, dir)).collect()
}

/// A rehearsal's figures, one per sensor axis: the flight's signal, what the rig is
/// commanded to produce at the sensor (full physics of the cue), and the rig's record,
/// each less the rig's reading at rest (the pad's 1 g), in the thesis's units; events
/// marked in the title.
pub fn rehearsal_figures(r: &crate::study::rehearse::Rehearsal) -> Vec<Figure> {
    let s = &r.study;
    let events: Vec<String> = r
        .events
        .iter()
        .map(|(n, _, rig)| format!("{n} at {rig:.2} s"))
        .collect();
    (0..6)
        .map(|c| {
            let (scale, unit) = thesis_unit(c);
            let g = s.static_reading[c];
            let times = s.rows.iter().map(|row| row.time_s);
            Figure {
                file: format!("rehearsal_{}.png", AXES[c]),
                title: format!(
                    "rehearsal {}: {}{}",
                    AXES[c],
                    r.flight.source.rsplit('/').next().unwrap_or(""),
                    if events.is_empty() {
                        String::new()
                    } else {
                        format!(" ({})", events.join(", "))
                    }
                ),
                x_label: "rig time (s)".into(),
                y_label: format!("{} less rest ({unit})", AXES[c]),
                series: vec![
                    Series::line(
                        "in flight",
                        times
                            .clone()
                            .zip(&r.flight_signal)
                            .map(|(t, v)| (t, scale * (v[c] - g)))
                            .collect(),
                        2,
                    ),
                    Series::line(
                        "recorded on the rig",
                        s.rows
                            .iter()
                            .map(|row| (row.time_s, scale * (row.recorded[c] - g)))
                            .collect(),
                        1,
                    ),
                    Series::line(
                        "the cue at the sensor (full physics)",
                        s.rows
                            .iter()
                            .map(|row| (row.time_s, scale * (row.physics[c] - g)))
                            .collect(),
                        4,
                    ),
                ],
                x_names: Vec::new(),
            }
        })
        .collect()
}
