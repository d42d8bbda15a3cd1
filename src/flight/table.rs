//! The table every flight format is: a header of `Name (unit)` columns, cells split
//! by the file's separator, comment and event lines, decoding (UTF-8 with or without a
//! byte-order mark, Windows-1252), units to SI, and columns read with their gaps.

use std::f64::consts::PI;

use super::reading::{FlightError, Gap, RepeatedTimes};
use crate::units::STANDARD_GRAVITY;

/// What a column measures, for its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Quantity {
    Time,
    Acceleration,
    Rate,
    Angle,
    Plain,
}

/// The factor from `unit` to SI for `quantity`, or what was expected.
pub(super) fn si_factor(quantity: Quantity, unit: &str) -> Result<f64, &'static str> {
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
pub(super) fn split_header(cell: &str) -> (String, String) {
    let cell = cell.trim();
    match (cell.rfind('('), cell.ends_with(')')) {
        (Some(open), true) => (
            cell[..open].trim().to_string(),
            cell[open + 1..cell.len() - 1].trim().to_string(),
        ),
        _ => (cell.to_string(), String::new()),
    }
}

/// The largest magnitude a rocket's IMU can meet, per quantity, and what a value past it
/// is: 1000 g of specific force, 100 000 °/s of rate (a motor's impulse and a spinning
/// rocket stay far below both).
pub(super) fn physical_limit(quantity: Quantity) -> Option<(f64, &'static str)> {
    match quantity {
        Quantity::Acceleration => Some((1000.0 * STANDARD_GRAVITY, "beyond 1000 g")),
        Quantity::Rate => Some((100_000f64.to_radians(), "beyond 100 000 °/s")),
        _ => None,
    }
}

/// How a flight file separates its cells.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Separator {
    /// One character: `,`, `;` or a tab.
    Char(char),
    /// Runs of spaces; header cells end at their unit's `)`.
    Spaces,
}

impl Separator {
    /// The separator of a header line: a tab, `;` or `,` if it has one, else spaces.
    pub(super) fn of_header(header: &str) -> Self {
        ['\t', ';', ',']
            .into_iter()
            .find(|&c| header.contains(c))
            .map_or(Self::Spaces, Self::Char)
    }

    pub(super) fn split<'a>(&self, line: &'a str) -> Vec<&'a str> {
        match self {
            Self::Char(c) => line.split(*c).map(str::trim).collect(),
            Self::Spaces => line.split_whitespace().collect(),
        }
    }

    /// Header cells `Name (unit)`; with spaces between cells a cell ends at a `)`
    /// followed by a space and not by another `(` (`Vertical orientation (zenith) (°)`),
    /// or at the line's end.
    pub(super) fn split_header(&self, line: &str) -> Vec<(String, String)> {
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
pub(super) const COMMENT_PREFIXES: [&str; 4] = ["#", "%", "//", ";"];

/// The text after a comment prefix, if `line` is a comment.
pub(super) fn comment(line: &str) -> Option<&str> {
    COMMENT_PREFIXES
        .iter()
        .find_map(|p| line.strip_prefix(p))
        .map(str::trim)
}

/// A cell's number: `NaN` is what the program did not compute, `Infinity` is kept (a
/// column read refuses it); a decimal comma is read where `,` does not separate cells.
/// `None` for text that is no number.
pub(super) fn number(cell: &str, separator: Separator) -> Option<f64> {
    let parsed = cell.parse::<f64>().ok().or_else(|| {
        (separator != Separator::Char(',') && cell.contains(','))
            .then(|| cell.replace(',', ".").parse::<f64>().ok())
            .flatten()
    })?;
    Some(parsed)
}

/// A row of a flight table: its line, its numbers (NaN where the file has a non-finite
/// value) and the cells that are not numbers at all, by column.
pub(super) struct Row {
    pub(super) line: usize,
    pub(super) values: Vec<f64>,
    pub(super) bad: Vec<(usize, String)>,
}

/// A header's cells: (name, unit).
pub(super) type Columns = Vec<(String, String)>;

/// The table in a flight file.
pub(super) struct Table {
    pub(super) path: String,
    pub(super) header_line: usize,
    pub(super) columns: Vec<(String, String)>,
    pub(super) rows: Vec<Row>,
    pub(super) events: Vec<(String, f64)>,
}

/// `Event NAME occurred at t=2.53 seconds` → (NAME, 2.53).
pub(super) fn event(text: &str) -> Option<Result<(String, f64), ()>> {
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
    pub(super) fn parse(text: &str, path: &str) -> Result<Self, FlightError> {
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

    pub(super) fn row(line: usize, text: &str, separator: Separator) -> Row {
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

    pub(super) fn has(&self, name: &str) -> bool {
        self.columns
            .iter()
            .any(|(n, _)| n.eq_ignore_ascii_case(name))
    }

    /// The column `name` in SI units; NaN where the file has a non-finite value.
    pub(super) fn column(&self, name: &str, quantity: Quantity) -> Result<Vec<f64>, FlightError> {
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
                let v = row.values.get(c).map(|v| v * factor).ok_or_else(|| {
                    at(
                        row.line,
                        format!(
                            "column `{name}`: missing (the row has {} values)",
                            row.values.len()
                        ),
                    )
                })?;
                match physical_limit(quantity) {
                    _ if v.is_infinite() => Err(at(
                        row.line,
                        format!("column `{name}`: {v} is not finite; expected a number"),
                    )),
                    Some((limit, what)) if v.abs() > limit => Err(at(
                        row.line,
                        format!(
                            "column `{name}`: {} {unit} is {what}; expected a value a rocket can have",
                            row.values[c]
                        ),
                    )),
                    _ => Ok(v),
                }
            })
            .collect()
    }

    /// Merges the rows that repeat the time stamp (column `name`, any unit) of the row
    /// after them: the last row under a stamp is kept. Both programs that repeat stamps
    /// write the state after the step last: OpenRocket a row per event when two events
    /// fall in one time step, RocketPy the last of a burst of solver steps shorter than
    /// its export's six decimals; averaging would put a value that never existed at a
    /// jump. A time that goes back is left for [`Table::time`] to refuse. Returns what
    /// was merged; nothing where the table has no such column.
    pub(super) fn merge_repeated_times(&mut self, name: &str) -> RepeatedTimes {
        let Some(c) = self
            .columns
            .iter()
            .position(|(n, _)| n.eq_ignore_ascii_case(name))
        else {
            return RepeatedTimes::default();
        };
        let stamp = |row: &Row| row.values.get(c).copied().filter(|t| !t.is_nan());
        let mut merged = RepeatedTimes::default();
        let mut last_repeated = None;
        let mut kept: Vec<Row> = Vec::with_capacity(self.rows.len());
        for row in std::mem::take(&mut self.rows) {
            let this = stamp(&row);
            if this.is_some() && kept.last().and_then(stamp) == this {
                let dropped = kept.pop().expect("a previous row");
                merged.first_line.get_or_insert(dropped.line);
                merged.rows_merged += 1;
                if last_repeated != this {
                    merged.stamps += 1;
                    last_repeated = this;
                }
            }
            kept.push(row);
        }
        self.rows = kept;
        merged
    }

    /// The time column, checked to be finite and to increase strictly.
    pub(super) fn time(&self, name: &str) -> Result<Vec<f64>, FlightError> {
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
                        "column `{name}`: time {} s after {} s; expected times that do not go back",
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
    pub(super) fn gaps(
        &self,
        t: &[f64],
        name: &str,
        values: &[f64],
        quantity: Quantity,
    ) -> Vec<Gap> {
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

impl Table {
    /// The columns `names` in SI units, their gaps added to `gaps`.
    pub(super) fn read<const N: usize>(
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
