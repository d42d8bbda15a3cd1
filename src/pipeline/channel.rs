//! A profile channel: an expression in `t` (seconds), compiled once with exmex, or a
//! column of a CSV table, interpolated linearly between its rows.

use std::path::Path;

use exmex::{Express, FlatEx, FloatOpsFactory, MatchLiteral, literal_matcher_from_pattern};

use crate::config::Invalid;

// Numbers as users type them, scientific notation included ("1e3", "2.5E-2"): exmex's
// own matcher, `^(\.?[0-9]+(\.[0-9]+)?)`, stops at the exponent, so "1e3" was refused.
literal_matcher_from_pattern!(Number, r"^(\.?[0-9]+(\.[0-9]+)?([eE][+-]?[0-9]+)?)");

/// An expression in `t` with [`Number`] literals.
type Expr = FlatEx<f64, FloatOpsFactory<f64>, Number>;

/// The longest expression read (characters): any formula a user types fits; beyond it
/// lies generated data (which belongs in a `[profile.table]`), whose compilation and
/// evaluation at every sample would take minutes and gigabytes.
pub const MAX_EXPRESSION_CHARS: usize = 2000;

/// A profile channel, giving SI values at any time.
#[derive(Clone, Debug)]
pub struct Channel {
    /// Where it comes from: the expression as written ("1000*cos(10*t)") or
    /// "file.csv, column `ax`".
    pub text: String,
    source: Source,
    /// Factor from the key's unit to SI (e.g. 1e-3 for mm/s²).
    to_si: f64,
}

#[derive(Clone, Debug)]
enum Source {
    Constant(f64),
    Expression(Box<Expr>),
    Table { times_s: Vec<f64>, values: Vec<f64> },
}

impl Channel {
    /// A channel of SI values at `times_s` (increasing), interpolated linearly between
    /// them; `text` says where they come from.
    pub fn table(text: String, times_s: Vec<f64>, values: Vec<f64>) -> Self {
        Self {
            text,
            source: Source::Table { times_s, values },
            to_si: 1.0,
        }
    }

    /// The expression `text` in `t`, its values times `to_si`; `key` names it in errors.
    pub fn expression(key: &str, text: &str, to_si: f64) -> Result<Self, Invalid> {
        if text.chars().count() > MAX_EXPRESSION_CHARS {
            let head: String = text.chars().take(24).collect();
            return Err(Invalid::new(
                key,
                format!("\"{head}…\" ({} characters)", text.chars().count()),
                format!(
                    "an expression of at most {MAX_EXPRESSION_CHARS} characters; sampled data belongs in a [profile.table] CSV"
                ),
            ));
        }
        let refused = |expected: String| Invalid::new(key, format!("\"{text}\""), expected);
        let expr = Expr::parse(text).map_err(|e| {
            refused(format!(
                "an expression in t, such as \"1000*cos(10*t)\" ({e})"
            ))
        })?;
        let source = match expr.var_names() {
            [] => Source::Constant(expr.eval(&[]).map_err(|e| refused(e.to_string()))?),
            [t] if t == "t" => Source::Expression(Box::new(expr)),
            names => {
                return Err(refused(format!(
                    "an expression in t alone, not in {names:?}"
                )));
            }
        };
        Ok(Self {
            text: text.to_string(),
            source,
            to_si,
        })
    }

    /// The channel's value at `t_s`, in SI units.
    pub fn at(&self, t_s: f64) -> f64 {
        match &self.source {
            Source::Constant(c) => *c * self.to_si,
            Source::Expression(e) => e.eval(&[t_s]).map_or(f64::NAN, |v| v * self.to_si),
            Source::Table { times_s, values } => {
                let k = times_s
                    .partition_point(|&t| t <= t_s)
                    .clamp(1, times_s.len() - 1);
                let (t0, t1) = (times_s[k - 1], times_s[k]);
                let u = ((t_s - t0) / (t1 - t0)).clamp(0.0, 1.0);
                (values[k - 1] + u * (values[k] - values[k - 1])) * self.to_si
            }
        }
    }

    /// Whether `other` gives the same values: the same expression or table column in
    /// the same unit.
    pub fn same_source(&self, other: &Channel) -> bool {
        self.text == other.text && self.to_si == other.to_si
    }

    /// Whether the channel is identically zero.
    pub fn is_zero(&self) -> bool {
        matches!(self.source, Source::Constant(c) if c == 0.0)
    }
}

/// A CSV table could not be read as a profile's channels.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct TableError {
    /// The CSV file.
    pub path: String,
    /// What is wrong, with the line and column.
    pub message: String,
}

/// The columns of a CSV table: its times (s) and, per declared column, the values in
/// the column's own unit.
#[derive(Clone, Debug)]
pub struct Table {
    /// The file as the scenario names it.
    pub file: String,
    /// The times (s), increasing.
    pub times_s: Vec<f64>,
    /// Each declared column's name and values.
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Table {
    /// Reads `file` (resolved in `dir`): the time column `time_column` and every column
    /// in `declared`. Refuses a missing column, a value that is not a finite number,
    /// times that do not increase, or a table that does not cover 0 to `duration_s`
    /// (naming the file, line and column).
    pub fn read(
        dir: &Path,
        file: &str,
        time_column: &str,
        declared: &[&String],
        duration_s: f64,
    ) -> Result<Self, TableError> {
        let path = dir.join(file);
        let name = path.display().to_string();
        let bad = |message: String| TableError {
            path: name.clone(),
            message,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(&path)
            .map_err(|e| bad(format!("cannot read: {e}")))?;
        let headers = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
        let index = |column: &str| {
            headers.iter().position(|h| h == column).ok_or_else(|| {
                bad(format!(
                    "no column `{column}`; the header has {:?}",
                    headers.iter().collect::<Vec<_>>()
                ))
            })
        };
        let time_index = index(time_column)?;
        let indices: Vec<usize> = declared
            .iter()
            .map(|c| index(c))
            .collect::<Result<_, _>>()?;
        let mut times: Vec<f64> = Vec::new();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); declared.len()];
        for (row, record) in reader.records().enumerate() {
            let line = row + 2;
            let record = record.map_err(|e| bad(format!("line {line}: {e}")))?;
            let number = |i: usize, column: &str| -> Result<f64, TableError> {
                let text = record.get(i).unwrap_or("");
                match text.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(bad(format!(
                        "line {line}, column `{column}`: \"{text}\" is not a finite number"
                    ))),
                }
            };
            let time = number(time_index, time_column)?;
            if let Some(&last) = times.last()
                && time <= last
            {
                return Err(bad(format!(
                    "line {line}, column `{time_column}`: time {time} s does not increase (after {last} s)"
                )));
            }
            times.push(time);
            for (k, &i) in indices.iter().enumerate() {
                columns[k].push(number(i, declared[k])?);
            }
        }
        match (times.first(), times.last()) {
            (Some(&first), Some(&last))
                if times.len() >= 2 && first <= 0.0 && last >= duration_s => {}
            _ => {
                return Err(bad(format!(
                    "the table's times must cover the profile, 0 to {duration_s} s, with at least two rows; they run from {:?} to {:?} s",
                    times.first(),
                    times.last()
                )));
            }
        }
        let columns = declared
            .iter()
            .map(|c| c.to_string())
            .zip(columns)
            .collect();
        Ok(Self {
            file: file.to_string(),
            times_s: times,
            columns,
        })
    }

    /// The channel of `column` (one this table read), its values times `to_si`.
    pub fn channel(&self, column: &str, to_si: f64) -> Channel {
        let values = self
            .columns
            .iter()
            .find(|(name, _)| name == column)
            .map(|(_, v)| v.clone())
            .expect("Table::read reads every declared column");
        Channel {
            text: format!("{}, column `{column}`", self.file),
            source: Source::Table {
                times_s: self.times_s.clone(),
                values,
            },
            to_si,
        }
    }
}
