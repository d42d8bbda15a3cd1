//! Figures like the thesis's, as PNG files drawn with `plotters`: `twin scenario
//! --plots` writes Fig. 6.2(a)–(f) for a study (expected, recorded, full physics per
//! sensor axis) or, for the single-axis tests, Fig. 6.1(a)–(f) and the encoder figures
//! 6.1(g)–(i); `twin regress --plots DIR` writes the chapter-2 and chapter-3 figures.
//! Axes are in the thesis's units (mm, mm/s², °, °/s) and every figure has a legend.
//!
//! The text is set in DejaVu Sans, embedded from `assets/fonts/` (no system font lookup).

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::thesis_unit;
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
    /// Bars from 0 to each point instead (side by side with the panel's other bars).
    pub bars: bool,
}

impl Series {
    /// A line of `width` pixels.
    pub fn line(name: impl Into<String>, points: Vec<(f64, f64)>, width: u32) -> Self {
        Self {
            name: name.into(),
            points,
            width,
            bars: false,
        }
    }

    /// Bars at integer x positions (named by [`Figure::x_names`]).
    pub fn bars(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            width: 1,
            bars: true,
        }
    }
}

/// A second panel of a figure, stacked below the first on the same x axis: for signals
/// whose scales differ too much to share one y axis.
#[derive(Clone, Debug, Default)]
pub struct Panel {
    /// y-axis label with unit.
    pub y_label: String,
    /// The lines, coloured after the first panel's.
    pub series: Vec<Series>,
}

/// A labelled vertical line across every panel (an event).
#[derive(Clone, Debug)]
pub struct Mark {
    /// Where (x units).
    pub x: f64,
    /// Its label, written at the top of the first panel.
    pub label: String,
}

/// A shaded stretch of x across every panel (a bound that was active), named in the
/// legend; stretches with one name share a colour.
#[derive(Clone, Debug)]
pub struct Span {
    /// From and to (x units).
    pub from: f64,
    /// See `from`.
    pub to: f64,
    /// Its name.
    pub name: String,
}

/// A figure: title, axis labels with units, and its lines.
#[derive(Clone, Debug, Default)]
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
    /// A second panel below the first, if any.
    pub below: Option<Panel>,
    /// Labelled vertical lines.
    pub marks: Vec<Mark>,
    /// Shaded, named stretches.
    pub spans: Vec<Span>,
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
/// The shades of [`Span`]s, by name in order of appearance.
const SPAN_PALETTE: [RGBColor; 5] = [
    RGBColor(255, 187, 120),
    RGBColor(174, 199, 232),
    RGBColor(152, 223, 138),
    RGBColor(255, 152, 150),
    RGBColor(197, 176, 213),
];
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
    // A flat line (a flight that never moves on this axis) gets a range of ±1 unit
    // or ±5 %, not one of 1e-9 whose labels are rounding noise.
    let pad = if hi - lo <= 1e-9 * lo.abs().max(hi.abs()).max(1.0) {
        (0.05 * lo.abs()).max(1.0)
    } else {
        (hi - lo) * 0.05
    };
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
        let body = root
            .titled(&figure.title, ("sans-serif", 26))
            .map_err(|e| fail(e.to_string()))?;
        let first = Panel {
            y_label: figure.y_label.clone(),
            series: figure.series.clone(),
        };
        match &figure.below {
            None => draw_panel(&body, figure, &first, 0, true).map_err(fail)?,
            Some(below) => {
                let (top, bottom) = body.split_vertically(HEIGHT * 11 / 24);
                draw_panel(&top, figure, &first, 0, false).map_err(fail)?;
                draw_panel(&bottom, figure, below, first.series.len(), true).map_err(fail)?;
            }
        }
        root.present().map_err(|e| fail(e.to_string()))?;
    }
    std::fs::rename(&partial, &path).map_err(|e| fail(e.to_string()))?;
    Ok(path)
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Height of a row of mark labels (pixels).
const MARK_ROW_PX: u32 = 17;
/// The plot's width inside its axes (pixels, about).
const PLOT_PX: f64 = 1080.0;

/// The row of each mark's label, and whether it is written to the left of its line
/// (near the right edge): the first row on which it does not overlap a label already
/// placed (labels about 8.5 px a character wide on a plot about 1080 px wide).
fn label_rows(marks: &[Mark], xs: &std::ops::Range<f64>) -> Vec<(usize, bool)> {
    let per_px = (xs.end - xs.start) / PLOT_PX;
    let mut placed: Vec<(usize, f64, f64)> = Vec::new();
    marks
        .iter()
        .map(|m| {
            let width = (8.5 * m.label.chars().count() as f64 + 6.0) * per_px;
            let left = m.x + width > xs.end;
            let (from, to) = if left {
                (m.x - width, m.x)
            } else {
                (m.x, m.x + width)
            };
            let row = (0..)
                .find(|row| {
                    !placed
                        .iter()
                        .any(|(r, a, b)| r == row && from < *b && to > *a)
                })
                .unwrap_or(0);
            placed.push((row, from, to));
            (row, left)
        })
        .collect()
}

type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// The x range of every panel of `figure`: its lines, marks and spans, or the named
/// positions 1…n with half a position of room on either side.
fn x_range(figure: &Figure) -> std::ops::Range<f64> {
    if !figure.x_names.is_empty() {
        return 0.5..figure.x_names.len() as f64 + 0.5;
    }
    range(
        figure
            .series
            .iter()
            .chain(figure.below.iter().flat_map(|b| &b.series))
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(figure.marks.iter().map(|m| m.x))
            .chain(figure.spans.iter().flat_map(|s| [s.from, s.to])),
    )
}

/// One panel of `figure`: its lines (coloured from `first_colour` on), the figure's
/// spans and marks, the marks' labels on the top panel, the x label on the bottom one.
fn draw_panel(
    area: &Area,
    figure: &Figure,
    panel: &Panel,
    first_colour: usize,
    bottom: bool,
) -> Result<(), String> {
    let xs = x_range(figure);
    let bars = panel.series.iter().any(|s| s.bars);
    let ys = range(
        panel
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(bars.then_some(0.0)),
    );
    let (y_lo, y_hi) = (ys.start, ys.end);
    // The marks' labels go in a strip above the top panel, on as many rows as keep
    // them apart.
    let label_top = !figure.marks.is_empty() && (figure.below.is_none() || !bottom);
    let rows = if label_top {
        label_rows(&figure.marks, &xs)
    } else {
        Vec::new()
    };
    let strip = rows
        .iter()
        .map(|(r, _)| r)
        .max()
        .map_or(0, |r| (r + 1) as u32 * MARK_ROW_PX);
    let mut chart = ChartBuilder::on(area)
        .margin(16)
        .margin_top(16 + strip)
        .x_label_area_size(if bottom { 56 } else { 24 })
        .y_label_area_size(90)
        .build_cartesian_2d(xs.clone(), ys)
        .map_err(|e| err(&e))?;
    let mut mesh = chart.configure_mesh();
    if !figure.x_names.is_empty() {
        // Named positions: the names are written below the axis at each position
        // (after the mesh), not at plotters' tick positions.
        mesh.x_labels(0).disable_x_mesh();
    }
    if bottom {
        mesh.x_desc(&figure.x_label);
    }
    // As many decimals as the range needs: no "120000.0", no "0.30000000000000004".
    let decimals = (2.0 - (y_hi - y_lo).log10().floor()).clamp(0.0, 6.0) as usize;
    let y_format = |y: &f64| format!("{y:.decimals$}");
    mesh.y_label_formatter(&y_format);
    mesh.y_desc(&panel.y_label)
        .label_style(("sans-serif", 17))
        .axis_desc_style(("sans-serif", 19))
        .light_line_style(RGBColor(235, 235, 235));
    mesh.draw().map_err(|e| err(&e))?;
    if bottom {
        draw_names(area, &chart, &figure.x_names, y_lo)?;
    }
    draw_spans(&mut chart, &figure.spans, &xs, (y_lo, y_hi))?;
    draw_marks(area, &mut chart, &figure.marks, &rows, strip, (y_lo, y_hi))?;
    for k in 0..panel.series.len() {
        draw_series(&mut chart, panel, k, first_colour)?;
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 17))
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

/// The names of positions 1…n, centred below the axis.
fn draw_names(area: &Area, chart: &Chart, names: &[String], y_lo: f64) -> Result<(), String> {
    let (base_x, base_y) = area.get_base_pixel();
    for (k, name) in names.iter().enumerate() {
        let (px, py) = chart.backend_coord(&((k + 1) as f64, y_lo));
        let width = (8.0 * name.chars().count() as f64) as i32;
        area.draw(&Text::new(
            name.clone(),
            (px - base_x - width / 2, py - base_y + 8),
            ("sans-serif", 17).into_font(),
        ))
        .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// Spans behind everything, one colour and one legend entry per name.
fn draw_spans(
    chart: &mut Chart,
    spans: &[Span],
    xs: &std::ops::Range<f64>,
    (y_lo, y_hi): (f64, f64),
) -> Result<(), String> {
    let min_width = 0.003 * (xs.end - xs.start);
    let mut span_names: Vec<&str> = Vec::new();
    for span in spans {
        let seen = span_names.iter().position(|n| *n == span.name);
        let k = seen.unwrap_or(span_names.len());
        if seen.is_none() {
            span_names.push(&span.name);
        }
        let colour = SPAN_PALETTE[k % SPAN_PALETTE.len()].mix(0.45);
        let half = 0.5 * (min_width - (span.to - span.from)).max(0.0);
        let rect = Rectangle::new(
            [(span.from - half, y_lo), (span.to + half, y_hi)],
            colour.filled(),
        );
        let drawn = chart
            .draw_series(std::iter::once(rect))
            .map_err(|e| err(&e))?;
        if seen.is_none() {
            drawn.label(&span.name).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 24, y + 6)], colour.filled())
            });
        }
    }
    Ok(())
}

/// The marks' lines, and their labels in the strip above the panel at `rows`.
fn draw_marks(
    area: &Area,
    chart: &mut Chart,
    marks: &[Mark],
    rows: &[(usize, bool)],
    strip: u32,
    (y_lo, y_hi): (f64, f64),
) -> Result<(), String> {
    let grey = RGBColor(110, 110, 110);
    for mark in marks {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(mark.x, y_lo), (mark.x, y_hi)],
                grey.stroke_width(1),
            )))
            .map_err(|e| err(&e))?;
    }
    // The chart's pixels are the backend's; the area draws from its own corner.
    let (base_x, base_y) = area.get_base_pixel();
    for (mark, (row, left)) in marks.iter().zip(rows) {
        let (px, top) = chart.backend_coord(&(mark.x, y_hi));
        let (px, top) = (px - base_x, top - base_y);
        let y = top - strip as i32 + *row as i32 * MARK_ROW_PX as i32;
        let width = (8.5 * mark.label.chars().count() as f64) as i32;
        let x = if *left { px - width - 3 } else { px + 2 };
        area.draw(&Text::new(
            mark.label.clone(),
            (x, y),
            ("sans-serif", 15).into_font().color(&grey),
        ))
        .map_err(|e| err(&e))?;
    }
    Ok(())
}

/// The `k`-th series of `panel`, in the palette's colour `k + first_colour`: bars side
/// by side with the panel's other bars, markers, or a line.
fn draw_series(
    chart: &mut Chart,
    panel: &Panel,
    k: usize,
    first_colour: usize,
) -> Result<(), String> {
    let s = &panel.series[k];
    let colour_index = k + first_colour;
    let color = PALETTE[colour_index % PALETTE.len()];
    let legend = move |(x, y): (i32, i32)| {
        PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
    };
    if s.bars {
        let n = panel.series.iter().filter(|s| s.bars).count().max(1) as f64;
        let j = panel.series[..k].iter().filter(|s| s.bars).count() as f64;
        let w = 0.8 / n;
        let offset = (j - 0.5 * (n - 1.0)) * w;
        chart
            .draw_series(s.points.iter().map(|&(x, y)| {
                Rectangle::new(
                    [(x + offset - 0.5 * w, 0.0), (x + offset + 0.5 * w, y)],
                    color.mix(0.85).filled(),
                )
            }))
            .map_err(|e| err(&e))?
            .label(&s.name)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 24, y + 6)], color.filled()));
    } else if s.width == 0 {
        // Hollow and large first, filled and small after: both stay visible where
        // they coincide.
        let style = if colour_index == 0 {
            color.stroke_width(2)
        } else {
            color.filled()
        };
        let size = if colour_index == 0 { 10 } else { 5 };
        chart
            .draw_series(s.points.iter().map(|&p| Circle::new(p, size, style)))
            .map_err(|e| err(&e))?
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
            .map_err(|e| err(&e))?
            .label(&s.name)
            .legend(legend);
    }
    Ok(())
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
        ..Default::default()
    }
}

/// The figures of `twin compare`: per sensor axis `compare_<axis>.png`, the hardware
/// record beside the twin's prediction and eq. 6.x (the record's reading at rest
/// removed from both as the thesis does) on the command's time, and the record less the
/// twin on a panel below.
pub fn compare_figures(
    c: &crate::study::compare::Comparison,
    fitted: &[Vec<f64>; 6],
    scenario: &str,
) -> Vec<Figure> {
    (0..6)
        .map(|axis| {
            let (scale, unit) = thesis_unit(axis);
            let rest = c.rows.first().map_or(0.0, |r| r.2[axis]);
            let line =
                |name: &str,
                 width: u32,
                 f: &dyn Fn(&crate::study::compare::AlignedSample) -> f64| {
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
                ..Default::default()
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

/// Draws every figure into `dir` (created if missing) and returns the files written.
pub fn render_all(figures: &[Figure], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    figures.iter().map(|f| render(f, dir)).collect()
}

/// A rehearsal's figures. One per sensor axis (`rehearsal_<axis>.png`): above, the
/// flight's signal on its own scale; below, what the rig is commanded to produce at the
/// sensor (full physics of the cue) and the rig's record, each less the rig's reading at
/// rest (the pad's 1 g), in the thesis's units; the flight's events as labelled lines,
/// the stretches in which a bound held the cue shaded and named. And the whole flight
/// (`rehearsal_flight.png`): the specific force along the rocket and the spin rate, the
/// window played shaded.
pub fn rehearsal_figures(r: &crate::study::rehearse::Rehearsal) -> Vec<Figure> {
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
fn flight_overview(r: &crate::study::rehearse::Rehearsal, source: &str) -> Figure {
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

/// A sweep's figures: per sensor axis a histogram of the runs' RMS error against the
/// thesis's expectation (`sweep_<axis>.png`, 5, 50 and 95 % marked), and the rank
/// correlation of each axis's error with each parameter (`sweep_sensitivity.png`).
/// `errors` holds per axis the runs' errors (SI; failed runs NaN).
pub fn sweep_figures(
    name: &str,
    summary: &crate::study::sweep::Summary,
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
