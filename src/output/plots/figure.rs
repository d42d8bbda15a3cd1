//! The figure model: a [`Figure`] of [`Panel`]s, each with its [`Series`], [`Mark`]s and
//! [`Span`]s, in the thesis's units; what each command's figures build and
//! `draw.rs` draws.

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
