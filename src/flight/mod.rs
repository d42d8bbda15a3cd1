//! Flight input for a rehearsal (`twin rehearse FLIGHT`): a rocket flight read from an
//! OpenRocket CSV export, a RocketPy export, or a plain CSV, turned into what an IMU in
//! the rocket would read: specific force and angular rate in the rocket's body axes
//! (x along the rocket's axis, toward the nose), SI units, plus the flight's events.
//!
//! All three are tables whose columns are named `Name (unit)`, their cells separated by
//! `,`, `;`, a tab or spaces (the header's separator is the file's), with comment lines
//! starting `#`, `%`, `//` or `;`, in UTF-8 (a byte-order mark or not) or Windows-1252,
//! LF or CRLF:
//! - OpenRocket: the header is the last comment line before the data
//!   (`# Time (s),Altitude (m),…`); event lines (`# Event BURNOUT occurred at t=2.53
//!   seconds`) are interleaved. OpenRocket writes `NaN` for what it does not compute
//!   (the rates once a recovery device is out, the CP before the rod is cleared): only
//!   the columns a rehearsal reads are checked, and only inside the window played
//!   ([`Flight::check_window`]). Units are whatever the user chose. OpenRocket's
//!   vertical acceleration a_v is the rocket's kinematic acceleration upward and its
//!   lateral acceleration a_l the magnitude of the horizontal one (both world frame,
//!   gravity not included: 0 on the pad); its "vertical orientation (zenith)" is the
//!   axis's elevation above the horizon (90° when vertical), so the axis leans
//!   θ = 90° − zenith from vertical. The specific force f = a − g in body axes is then
//!   f_x = (a_v + g) cos θ + a_h sin θ, f_z = a_h cos θ − (a_v + g) sin θ, f_y = 0,
//!   with a_h = ±a_l the horizontal acceleration toward the lean; its sign is the one
//!   that makes the normal force |f_z| smaller (a stable rocket's aerodynamic normal
//!   force is small against thrust and drag along its axis). Roll, pitch and yaw rates
//!   are the body rates about x, y and z.
//! - RocketPy (`Flight.export_data`): a `# `-prefixed header naming the columns, which
//!   may be fewer than the data's (the extra columns are ignored); `Ax`, `Ay`, `Az` are
//!   the inertial accelerations and `e0`…`e3` the attitude quaternion (body to
//!   inertial), `ω1`, `ω2`, `ω3` the body rates.
//! - Plain: a header line `time (s),fx (m/s²),fy (…),fz (…),wx (rad/s),wy (…),wz (…)`
//!   (any order) of body-frame specific force and rates, x along the rocket unless the
//!   reader declares another axis ([`RocketAxis`]: RocketPy and many flight computers
//!   put z along it). The first [`PAD_S`] must read the pad's 1 g along that axis.
//!
//! Units are converted from the header: time s or ms; acceleration m/s², ft/s² or G;
//! rates rad/s, °/s, r/s (revolutions per second) or rpm; angles ° or rad; a decimal
//! comma is read where the comma does not separate cells. Missing columns, unknown
//! units, non-monotonic time and text that is no number in a column read are refused
//! naming the file, the line and the column.

pub mod cueing;

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};

use crate::units::STANDARD_GRAVITY;

/// Where a flight came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// An OpenRocket CSV export.
    OpenRocket,
    /// A RocketPy `Flight.export_data` file.
    RocketPy,
    /// A plain CSV of body-frame specific force and rates.
    Plain,
}

/// A flight as an IMU in the rocket would read it.
#[derive(Clone, Debug)]
pub struct Flight {
    /// The file.
    pub source: String,
    /// Its format.
    pub format: Format,
    /// Sample times, strictly increasing (s).
    pub time_s: Vec<f64>,
    /// Specific force in body axes (m/s²): on the pad, (g, 0, 0).
    pub specific_force_m_s2: Vec<Vector3<f64>>,
    /// Body rates about x (roll), y (pitch), z (yaw) (rad/s).
    pub rate_rad_s: Vec<Vector3<f64>>,
    /// The flight's events, (name, time in s), in time order.
    pub events: Vec<(String, f64)>,
    /// Where a column read has no value (NaN in the samples above), in time order.
    pub gaps: Vec<Gap>,
}

/// The axis of a plain file's `fx, fy, fz` (and `wx, wy, wz`) that runs along the
/// rocket, toward the nose: `x` (twin's own), `z` (RocketPy's and many flight
/// computers'), with a sign where the sensor is mounted the other way round.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RocketAxis {
    /// 0, 1, 2 for x, y, z.
    pub index: usize,
    /// +1 or −1.
    pub sign: f64,
}

impl Default for RocketAxis {
    fn default() -> Self {
        Self {
            index: 0,
            sign: 1.0,
        }
    }
}

impl std::str::FromStr for RocketAxis {
    type Err = String;
    fn from_str(text: &str) -> Result<Self, String> {
        let (sign, axis) = match text.trim().strip_prefix('-') {
            Some(rest) => (-1.0, rest),
            None => (1.0, text.trim().trim_start_matches('+')),
        };
        let index = ["x", "y", "z"]
            .iter()
            .position(|a| a.eq_ignore_ascii_case(axis))
            .ok_or_else(|| format!("`{text}`: expected x, y or z, with a sign if need be (-z)"))?;
        Ok(Self { index, sign })
    }
}

impl std::fmt::Display for RocketAxis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let sign = if self.sign < 0.0 { "-" } else { "+" };
        write!(f, "{sign}{}", ["x", "y", "z"][self.index])
    }
}

impl RocketAxis {
    /// A file vector in twin's body axes: x the declared axis, y and z the next two
    /// in cyclic order (the rocket is roll-symmetric, so which lateral axis comes first
    /// only names them), two signs flipped for a negative axis so that the frame stays
    /// right-handed.
    pub fn to_body(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let (i, j, k) = (self.index, (self.index + 1) % 3, (self.index + 2) % 3);
        Vector3::new(self.sign * v[i], v[j], self.sign * v[k])
    }
}

/// How long the pad reading of a plain file is averaged (s).
pub const PAD_S: f64 = 0.5;
/// How far the pad reading may be from 1 g, relative, to count as at rest.
pub const PAD_TOLERANCE: f64 = 0.1;

/// Why a flight file was refused.
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// File.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// A problem at a line (and column).
    #[error("{path}:{line}: {message}")]
    At {
        /// File.
        path: String,
        /// 1-based line number.
        line: usize,
        /// What is wrong, naming the column.
        message: String,
    },
    /// A problem with the header as a whole.
    #[error("{path}: {message}")]
    Header {
        /// File.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// What a column measures, for its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    Time,
    Acceleration,
    Rate,
    Angle,
    Plain,
}

/// The factor from `unit` to SI for `quantity`, or what was expected.
fn si_factor(quantity: Quantity, unit: &str) -> Result<f64, &'static str> {
    let u = unit.trim();
    match quantity {
        Quantity::Time => match u {
            "s" => Ok(1.0),
            "ms" => Ok(1e-3),
            _ => Err("s or ms"),
        },
        Quantity::Acceleration => match u {
            "m/s²" | "m/s^2" | "m/s2" => Ok(1.0),
            "ft/s²" | "ft/s^2" | "ft/s2" => Ok(0.3048),
            "G" | "g" => Ok(STANDARD_GRAVITY),
            _ => Err("m/s², ft/s² or G"),
        },
        Quantity::Rate => match u {
            "rad/s" => Ok(1.0),
            "°/s" | "deg/s" => Ok(PI / 180.0),
            "r/s" | "rps" => Ok(2.0 * PI),
            "rpm" => Ok(2.0 * PI / 60.0),
            _ => Err("rad/s, °/s, r/s or rpm"),
        },
        Quantity::Angle => match u {
            "rad" => Ok(1.0),
            "°" | "deg" => Ok(PI / 180.0),
            _ => Err("° or rad"),
        },
        Quantity::Plain => Ok(1.0),
    }
}

/// `Name (unit)` → (name, unit); the unit is the last parenthesised part.
fn split_header(cell: &str) -> (String, String) {
    let cell = cell.trim();
    match (cell.rfind('('), cell.ends_with(')')) {
        (Some(open), true) => (
            cell[..open].trim().to_string(),
            cell[open + 1..cell.len() - 1].trim().to_string(),
        ),
        _ => (cell.to_string(), String::new()),
    }
}

/// How a flight file separates its cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Separator {
    /// One character: `,`, `;` or a tab.
    Char(char),
    /// Runs of spaces; header cells end at their unit's `)`.
    Spaces,
}

impl Separator {
    /// The separator of a header line: a tab, `;` or `,` if it has one, else spaces.
    fn of_header(header: &str) -> Self {
        ['\t', ';', ',']
            .into_iter()
            .find(|&c| header.contains(c))
            .map_or(Self::Spaces, Self::Char)
    }

    fn split<'a>(&self, line: &'a str) -> Vec<&'a str> {
        match self {
            Self::Char(c) => line.split(*c).map(str::trim).collect(),
            Self::Spaces => line.split_whitespace().collect(),
        }
    }

    /// Header cells `Name (unit)`; with spaces between cells a cell ends at a `)`
    /// followed by a space and not by another `(` (`Vertical orientation (zenith) (°)`),
    /// or at the line's end.
    fn split_header(&self, line: &str) -> Vec<(String, String)> {
        match self {
            Self::Char(_) => self.split(line).into_iter().map(split_header).collect(),
            Self::Spaces => {
                let mut cells = Vec::new();
                let mut rest = line.trim();
                while !rest.is_empty() {
                    let end = rest
                        .match_indices(')')
                        .map(|(i, _)| i + 1)
                        .find(|&i| {
                            let after = &rest[i..];
                            after.is_empty()
                                || (after.starts_with(char::is_whitespace)
                                    && !after.trim_start().starts_with('('))
                        })
                        .unwrap_or(rest.len());
                    cells.push(split_header(&rest[..end]));
                    rest = rest[end..].trim_start();
                }
                cells
            }
        }
    }
}

/// The comment prefixes OpenRocket's export offers (`#` by default) and RocketPy's `#`.
const COMMENT_PREFIXES: [&str; 4] = ["#", "%", "//", ";"];

/// The text after a comment prefix, if `line` is a comment.
fn comment(line: &str) -> Option<&str> {
    COMMENT_PREFIXES
        .iter()
        .find_map(|p| line.strip_prefix(p))
        .map(str::trim)
}

/// A cell's number: non-finite cells (`NaN`, `Infinity`) are NaN, what the program did
/// not compute; a decimal comma is read where `,` does not separate cells. `None` for
/// text that is no number.
fn number(cell: &str, separator: Separator) -> Option<f64> {
    let parsed = cell.parse::<f64>().ok().or_else(|| {
        (separator != Separator::Char(',') && cell.contains(','))
            .then(|| cell.replace(',', ".").parse::<f64>().ok())
            .flatten()
    })?;
    Some(if parsed.is_finite() { parsed } else { f64::NAN })
}

/// A row of a flight table: its line, its numbers (NaN where the file has a non-finite
/// value) and the cells that are not numbers at all, by column.
struct Row {
    line: usize,
    values: Vec<f64>,
    bad: Vec<(usize, String)>,
}

/// A header's cells: (name, unit).
type Columns = Vec<(String, String)>;

/// The table in a flight file.
struct Table {
    path: String,
    header_line: usize,
    columns: Vec<(String, String)>,
    rows: Vec<Row>,
    events: Vec<(String, f64)>,
}

/// `Event NAME occurred at t=2.53 seconds` → (NAME, 2.53).
fn event(text: &str) -> Option<Result<(String, f64), ()>> {
    let rest = text.strip_prefix("Event ")?;
    let name = rest.split_whitespace().next().unwrap_or("").to_string();
    let time = rest
        .split("t=")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse::<f64>().ok());
    Some(time.map(|t| (name, t)).ok_or(()))
}

impl Table {
    /// Reads the table: comment lines (any of [`COMMENT_PREFIXES`]) with OpenRocket's
    /// events among them; the header is the last comment line before the first data line
    /// (OpenRocket, RocketPy) or the first line that is not a comment (plain); the
    /// separator is the header's. A UTF-8 byte-order mark and CRLF line ends are read.
    fn parse(text: &str, path: &str) -> Result<Self, FlightError> {
        let at = |line: usize, message: String| FlightError::At {
            path: path.to_string(),
            line,
            message,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut last_comment: Option<(usize, &str)> = None;
        let mut header: Option<(usize, Separator, Columns)> = None;
        let mut rows = Vec::new();
        let mut events = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() {
                continue;
            }
            if let Some(comment) = comment(trimmed) {
                match event(comment) {
                    Some(Ok(e)) => events.push(e),
                    Some(Err(())) => {
                        return Err(at(
                            line,
                            format!(
                                "event line `{trimmed}`: expected `Event NAME occurred at t=T seconds`"
                            ),
                        ));
                    }
                    None if header.is_none() && !comment.is_empty() => {
                        last_comment = Some((line, comment));
                    }
                    None => {}
                }
                continue;
            }
            let Some((_, separator, _)) = &header else {
                let is_data = Separator::of_header(trimmed)
                    .split(trimmed)
                    .first()
                    .is_some_and(|c| c.parse::<f64>().is_ok());
                let (line, text) = match (is_data, last_comment) {
                    (true, Some(comment)) => comment,
                    (true, None) => {
                        return Err(at(
                            line,
                            "no header line `Name (unit),…` before the data".into(),
                        ));
                    }
                    (false, _) => (line, trimmed),
                };
                let separator = Separator::of_header(text);
                header = Some((line, separator, separator.split_header(text)));
                if is_data {
                    rows.push(Self::row(line, trimmed, separator));
                }
                continue;
            };
            rows.push(Self::row(line, trimmed, *separator));
        }
        let (header_line, _, columns) = header.ok_or_else(|| FlightError::Header {
            path: path.to_string(),
            message: "no header line `Name (unit),…`".into(),
        })?;
        Ok(Self {
            path: path.to_string(),
            header_line,
            columns,
            rows,
            events,
        })
    }

    fn row(line: usize, text: &str, separator: Separator) -> Row {
        let mut bad = Vec::new();
        let values = separator
            .split(text)
            .into_iter()
            .enumerate()
            .map(|(c, cell)| {
                number(cell, separator).unwrap_or_else(|| {
                    bad.push((c, cell.to_string()));
                    f64::NAN
                })
            })
            .collect();
        Row { line, values, bad }
    }

    fn has(&self, name: &str) -> bool {
        self.columns
            .iter()
            .any(|(n, _)| n.eq_ignore_ascii_case(name))
    }

    /// The column `name` in SI units; NaN where the file has a non-finite value.
    fn column(&self, name: &str, quantity: Quantity) -> Result<Vec<f64>, FlightError> {
        let at = |line: usize, message: String| FlightError::At {
            path: self.path.clone(),
            line,
            message,
        };
        let c = self
            .columns
            .iter()
            .position(|(n, _)| n.eq_ignore_ascii_case(name))
            .ok_or_else(|| {
                at(
                    self.header_line,
                    format!(
                        "no column `{name}`; the header has {}",
                        self.columns
                            .iter()
                            .map(|(n, u)| format!("`{n} ({u})`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        let unit = &self.columns[c].1;
        let factor = si_factor(quantity, unit).map_err(|expected| {
            at(
                self.header_line,
                format!("column `{name}`: unit `{unit}`; expected {expected}"),
            )
        })?;
        self.rows
            .iter()
            .map(|row| {
                if let Some((_, cell)) = row.bad.iter().find(|(b, _)| *b == c) {
                    return Err(at(
                        row.line,
                        format!("column `{name}`: `{cell}` is not a number"),
                    ));
                }
                row.values.get(c).map(|v| v * factor).ok_or_else(|| {
                    at(
                        row.line,
                        format!(
                            "column `{name}`: missing (the row has {} values)",
                            row.values.len()
                        ),
                    )
                })
            })
            .collect()
    }

    /// The time column, checked to be finite and to increase strictly.
    fn time(&self, name: &str) -> Result<Vec<f64>, FlightError> {
        let t = self.column(name, Quantity::Time)?;
        let at = |k: usize, message: String| FlightError::At {
            path: self.path.clone(),
            line: self.rows[k].line,
            message,
        };
        if let Some(k) = t.iter().position(|x| x.is_nan()) {
            return Err(at(k, format!("column `{name}`: not a finite time")));
        }
        for (k, w) in t.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(at(
                    k + 1,
                    format!(
                        "column `{name}`: time {} s after {} s; expected increasing times",
                        w[1], w[0]
                    ),
                ));
            }
        }
        if t.len() < 2 {
            return Err(FlightError::Header {
                path: self.path.clone(),
                message: format!("{} data rows; expected at least 2", t.len()),
            });
        }
        Ok(t)
    }

    /// The stretches in which a column the rehearsal reads has no value.
    fn gaps(&self, t: &[f64], name: &str, values: &[f64], quantity: Quantity) -> Vec<Gap> {
        let mut gaps = Vec::new();
        let mut k = 0;
        while k < values.len() {
            if !values[k].is_nan() {
                k += 1;
                continue;
            }
            let first = k;
            while k < values.len() && values[k].is_nan() {
                k += 1;
            }
            gaps.push(Gap {
                column: name.to_string(),
                rate: quantity == Quantity::Rate,
                from_s: t[first],
                to_s: t[k - 1],
                line: self.rows[first].line,
                reach_s: [t[first.saturating_sub(1)], t[k.min(values.len() - 1)]],
            });
        }
        gaps
    }
}

/// A stretch of a flight in which a column the rehearsal reads is not a number
/// (OpenRocket writes `NaN` for what it does not compute).
#[derive(Clone, Debug, PartialEq)]
pub struct Gap {
    /// The column.
    pub column: String,
    /// Whether the column is a body rate (which [`cueing`] may read as zero).
    pub rate: bool,
    /// The first and last time without a value (s).
    pub from_s: f64,
    /// See `from_s`.
    pub to_s: f64,
    /// The line of the first row without a value.
    pub line: usize,
    /// The samples around the gap; a reading between them interpolates into it (s).
    pub reach_s: [f64; 2],
}

/// A plain file must begin with the rocket at rest on the pad (its first rows, up to
/// [`PAD_S`], at 1 g within [`PAD_TOLERANCE`]), their mean 1 g along the declared axis:
/// otherwise the file is refused saying where the 1 g is.
fn check_pad(
    table: &Table,
    t: &[f64],
    f: &[Vector3<f64>],
    axis: RocketAxis,
) -> Result<(), FlightError> {
    let g = STANDARD_GRAVITY;
    let at_rest = |k: usize| ((f[k].norm() - g) / g).abs() <= PAD_TOLERANCE;
    let n = (0..t.len())
        .take_while(|&k| t[k] <= t[0] + PAD_S && at_rest(k))
        .count();
    let fail = |message: String| FlightError::At {
        path: table.path.clone(),
        line: table.rows[0].line,
        message,
    };
    if n == 0 {
        return Err(fail(format!(
            "the first row reads |f| = {:.3} g, not the 1 g of a rocket at rest on the pad; a plain flight must begin on the pad, where its 1 g shows which axis runs along the rocket",
            f[0].norm() / g
        )));
    }
    let mean = f[..n].iter().sum::<Vector3<f64>>() / n as f64;
    let rest = format!("the first {n} rows, {:.2} s at rest", t[n - 1] - t[0]);
    let along = axis.sign * mean[axis.index];
    if along >= (1.0 - PAD_TOLERANCE) * mean.norm() {
        return Ok(());
    }
    let (index, value) = mean
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
        .map(|(i, v)| (i, *v))
        .unwrap_or((0, 0.0));
    let found = RocketAxis {
        index,
        sign: value.signum(),
    };
    Err(fail(format!(
        "the pad reading ({rest}) is {:.3} g on {found}, {:.3} g on the axis declared along the rocket ({axis}); declare the rocket's axis with --rocket-axis {}",
        value.abs() / g,
        along / g,
        found.to_string().trim_start_matches('+')
    )))
}

/// A flight table read in body axes.
struct Read {
    format: Format,
    time_s: Vec<f64>,
    force: Vec<Vector3<f64>>,
    rate: Vec<Vector3<f64>>,
    gaps: Vec<Gap>,
}

impl Table {
    /// The columns `names` in SI units, their gaps added to `gaps`.
    fn read<const N: usize>(
        &self,
        t: &[f64],
        names: [&str; N],
        quantity: Quantity,
        gaps: &mut Vec<Gap>,
    ) -> Result<[Vec<f64>; N], FlightError> {
        let mut columns: [Vec<f64>; N] = std::array::from_fn(|_| Vec::new());
        for (column, name) in columns.iter_mut().zip(names) {
            *column = self.column(name, quantity)?;
            gaps.extend(self.gaps(t, name, column, quantity));
        }
        Ok(columns)
    }
}

/// OpenRocket: the body-frame specific force from the vertical and lateral
/// accelerations and the zenith angle (see the module's notes).
fn openrocket(table: &Table) -> Result<Read, FlightError> {
    let g = STANDARD_GRAVITY;
    let mut gaps = Vec::new();
    let t = table.time("Time")?;
    let [a_v, a_l] = table.read(
        &t,
        ["Vertical acceleration", "Lateral acceleration"],
        Quantity::Acceleration,
        &mut gaps,
    )?;
    let [zenith] = table.read(
        &t,
        ["Vertical orientation (zenith)"],
        Quantity::Angle,
        &mut gaps,
    )?;
    let [roll, pitch, yaw] = table.read(
        &t,
        ["Roll rate", "Pitch rate", "Yaw rate"],
        Quantity::Rate,
        &mut gaps,
    )?;
    let force = (0..t.len())
        .map(|k| {
            let (s, c) = (PI / 2.0 - zenith[k]).sin_cos();
            let up = a_v[k] + g;
            let normal = |a_h: f64| a_h * c - up * s;
            let a_h = if normal(a_l[k]).abs() <= normal(-a_l[k]).abs() {
                a_l[k]
            } else {
                -a_l[k]
            };
            Vector3::new(up * c + a_h * s, 0.0, normal(a_h))
        })
        .collect();
    let rate = (0..t.len())
        .map(|k| Vector3::new(roll[k], pitch[k], yaw[k]))
        .collect();
    Ok(Read {
        format: Format::OpenRocket,
        time_s: t,
        force,
        rate,
        gaps,
    })
}

/// RocketPy: inertial accelerations turned into the body by the attitude quaternion.
fn rocketpy(table: &Table) -> Result<Read, FlightError> {
    let g = STANDARD_GRAVITY;
    let mut gaps = Vec::new();
    let t = table.time("Time")?;
    let a = table.read(&t, ["Ax", "Ay", "Az"], Quantity::Acceleration, &mut gaps)?;
    let e = table.read(&t, ["e0", "e1", "e2", "e3"], Quantity::Plain, &mut gaps)?;
    let w = table.read(&t, ["ω1", "ω2", "ω3"], Quantity::Rate, &mut gaps)?;
    // RocketPy's body z is the rocket's axis; ours is x: (x, y, z)_ours = (z, x, y)_rocketpy.
    let force = (0..t.len())
        .map(|k| {
            let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                e[0][k], e[1][k], e[2][k], e[3][k],
            ));
            let body = q.inverse() * Vector3::new(a[0][k], a[1][k], a[2][k] + g);
            Vector3::new(body.z, body.x, body.y)
        })
        .collect();
    let rate = (0..t.len())
        .map(|k| Vector3::new(w[2][k], w[0][k], w[1][k]))
        .collect();
    Ok(Read {
        format: Format::RocketPy,
        time_s: t,
        force,
        rate,
        gaps,
    })
}

/// Plain: body-frame columns with `rocket_axis` along the rocket, checked on the pad.
fn plain(table: &Table, rocket_axis: RocketAxis) -> Result<Read, FlightError> {
    let mut gaps = Vec::new();
    let t = table.time("time")?;
    let f = table.read(&t, ["fx", "fy", "fz"], Quantity::Acceleration, &mut gaps)?;
    let w = table.read(&t, ["wx", "wy", "wz"], Quantity::Rate, &mut gaps)?;
    let file_f: Vec<Vector3<f64>> = (0..t.len())
        .map(|k| Vector3::new(f[0][k], f[1][k], f[2][k]))
        .collect();
    check_pad(table, &t, &file_f, rocket_axis)?;
    let force = file_f.iter().map(|v| rocket_axis.to_body(v)).collect();
    let rate = (0..t.len())
        .map(|k| rocket_axis.to_body(&Vector3::new(w[0][k], w[1][k], w[2][k])))
        .collect();
    Ok(Read {
        format: Format::Plain,
        time_s: t,
        force,
        rate,
        gaps,
    })
}

impl Flight {
    /// Reads a flight file, recognising its format from its columns; a plain file is
    /// read with `rocket_axis` along the rocket.
    pub fn load(path: impl AsRef<Path>, rocket_axis: RocketAxis) -> Result<Self, FlightError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|error| FlightError::Io {
            path: p.clone(),
            error,
        })?;
        // UTF-8 (with or without a byte-order mark), or the Windows code page that
        // OpenRocket up to 15.03 wrote on Windows (`°`, `²` as single bytes).
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => std::borrow::Cow::Borrowed(text),
            Err(_) => encoding_rs::WINDOWS_1252.decode(&bytes).0,
        };
        Self::parse(&text, &p, rocket_axis)
    }

    /// Parses flight text; `path` names it in errors.
    pub fn parse(text: &str, path: &str, rocket_axis: RocketAxis) -> Result<Self, FlightError> {
        let table = Table::parse(text, path)?;
        let read = if table.has("Vertical acceleration") {
            openrocket(&table)?
        } else if table.has("ω1") {
            rocketpy(&table)?
        } else if table.has("fx") {
            plain(&table, rocket_axis)?
        } else {
            return Err(FlightError::At {
                path: path.to_string(),
                line: table.header_line,
                message: "not a flight table: expected OpenRocket's `Vertical acceleration`, RocketPy's `ω1` (export Ax, Ay, Az, e0…e3 and ω1…ω3) or a plain `fx` column".into(),
            });
        };
        let mut events = table.events;
        events.sort_by(|a, b| a.1.total_cmp(&b.1));
        Ok(Self {
            source: path.to_string(),
            format: read.format,
            time_s: read.time_s,
            specific_force_m_s2: read.force,
            rate_rad_s: read.rate,
            events,
            gaps: read.gaps,
        })
    }

    /// Refuses to play `[start, end]` (s) where a column read has no value: every
    /// column, or every column but the rates if `zero_rates` reads missing rates as 0.
    pub fn check_window(&self, start: f64, end: f64, zero_rates: bool) -> Result<(), String> {
        let Some(gap) = self
            .gaps
            .iter()
            .find(|g| !(g.rate && zero_rates) && start < g.reach_s[1] && end > g.reach_s[0])
        else {
            return Ok(());
        };
        let after = self
            .events
            .iter()
            .rev()
            .find(|(_, t)| *t <= gap.from_s)
            .map_or(String::new(), |(name, t)| {
                format!(", after {name} at {t} s")
            });
        let mut text = format!(
            "{}:{}: column `{}` has no value (NaN) from {} s to {} s{after}, inside the window played ({start} s to {end} s); play a window without it (cueing.window_s)",
            self.source, gap.line, gap.column, gap.from_s, gap.to_s
        );
        if gap.rate {
            text += ", or read the missing rates as zero (cueing.missing_rates = \"zero\")";
        }
        Err(text)
    }

    /// The body-frame reading at `t_s`, linearly interpolated (held beyond the ends).
    pub fn at(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let t = &self.time_s;
        let k = t.partition_point(|&x| x <= t_s);
        if k == 0 {
            return (self.specific_force_m_s2[0], self.rate_rad_s[0]);
        }
        if k >= t.len() {
            return (
                self.specific_force_m_s2[t.len() - 1],
                self.rate_rad_s[t.len() - 1],
            );
        }
        let u = (t_s - t[k - 1]) / (t[k] - t[k - 1]);
        (
            self.specific_force_m_s2[k - 1].lerp(&self.specific_force_m_s2[k], u),
            self.rate_rad_s[k - 1].lerp(&self.rate_rad_s[k], u),
        )
    }
}
