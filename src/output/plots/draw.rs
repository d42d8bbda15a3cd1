//! Drawing a [`Figure`] with `plotters`: the canvas and font, each panel's axes and
//! ranges, its series (lines, points, bars), the spans shaded behind them, the marks
//! and their labels set in rows that do not overlap, and the names drawn at their
//! positions.

use std::path::{Path, PathBuf};

use plotters::prelude::*;

use super::figure::{Figure, Mark, Panel, PlotError, Span};

pub(super) const WIDTH: u32 = 1200;
pub(super) const HEIGHT: u32 = 700;
/// The shades of [`Span`]s, by name in order of appearance.
pub(super) const SPAN_PALETTE: [RGBColor; 5] = [
    RGBColor(255, 187, 120),
    RGBColor(174, 199, 232),
    RGBColor(152, 223, 138),
    RGBColor(255, 152, 150),
    RGBColor(197, 176, 213),
];
/// Expected, recorded, full physics, then more.
pub(super) const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(214, 39, 40),
    RGBColor(31, 119, 180),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
];

pub(super) fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let bytes = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");
        // The embedded font is valid (a failure would show as missing text, not a crash).
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

/// The range of `values`, padded by 5 % (and widened when flat).
pub(super) fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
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

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// Height of a row of mark labels (pixels).
pub(super) const MARK_ROW_PX: u32 = 17;
/// The plot's width inside its axes (pixels, about).
pub(super) const PLOT_PX: f64 = 1080.0;

/// The row of each mark's label, and whether it is written to the left of its line
/// (near the right edge): the first row on which it does not overlap a label already
/// placed (labels about 8.5 px a character wide on a plot about 1080 px wide).
pub(super) fn label_rows(marks: &[Mark], xs: &std::ops::Range<f64>) -> Vec<(usize, bool)> {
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

pub(super) type Chart<'a, 'b> = ChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

pub(super) fn err(e: &dyn std::fmt::Display) -> String {
    e.to_string()
}

/// The x range of every panel of `figure`: its lines, marks and spans, or the named
/// positions 1…n with half a position of room on either side.
pub(super) fn x_range(figure: &Figure) -> std::ops::Range<f64> {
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
pub(super) fn draw_panel(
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
pub(super) fn draw_names(
    area: &Area,
    chart: &Chart,
    names: &[String],
    y_lo: f64,
) -> Result<(), String> {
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
pub(super) fn draw_spans(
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
pub(super) fn draw_marks(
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
pub(super) fn draw_series(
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

/// Draws every figure into `dir` (created if missing) and returns the files written.
pub fn render_all(figures: &[Figure], dir: &Path) -> Result<Vec<PathBuf>, PlotError> {
    std::fs::create_dir_all(dir).map_err(|e| PlotError {
        path: dir.display().to_string(),
        message: e.to_string(),
    })?;
    figures.iter().map(|f| render(f, dir)).collect()
}
