//! A record as CSV: a header of channel names (a time column, in s or ms, among them),
//! `,` or `;` between cells, a decimal comma where `;` separates them.

use super::table::{RecordError, Table, number, uniform_interval};

/// Whether a header names a time column, and its unit's factor to seconds.
fn time_column(name: &str) -> Option<f64> {
    let lower = name.trim().to_ascii_lowercase();
    let word: String = lower.chars().take_while(|c| c.is_alphabetic()).collect();
    if !(word == "t" || word.starts_with("time")) {
        return None;
    }
    Some(if lower.contains("(ms)") || lower.ends_with("_ms") {
        1e-3
    } else {
        1.0
    })
}

/// A CSV record: a header row of names, then rows of numbers.
pub fn parse_csv(
    text: &str,
    file: &str,
    declared_rate_hz: Option<f64>,
) -> Result<Table, RecordError> {
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .ok_or_else(|| RecordError::new(file, "empty; expected a header row of channel names"))?;
    let separator = [',', ';', '\t']
        .into_iter()
        .max_by_key(|s| header.matches(*s).count())
        .unwrap_or(',');
    let names: Vec<String> = header
        .split(separator)
        .map(|n| n.trim().to_string())
        .collect();
    let decimal_comma = separator != ',';
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    let mut line_of = Vec::new();
    for (i, line) in lines {
        let cells: Vec<&str> = line.split(separator).collect();
        if cells.len() != names.len() {
            return Err(RecordError::new(
                file,
                format!(
                    "line {}: {} cells; expected {}, one per header column",
                    i + 1,
                    cells.len(),
                    names.len()
                ),
            ));
        }
        for (c, cell) in cells.iter().enumerate() {
            let v = number(cell, decimal_comma).ok_or_else(|| {
                RecordError::new(
                    file,
                    format!(
                        "line {}, channel `{}`: `{}` is not a finite number",
                        i + 1,
                        names[c],
                        cell.trim()
                    ),
                )
            })?;
            columns[c].push(v);
        }
        line_of.push(i + 1);
    }
    let time = names.iter().position(|n| time_column(n).is_some());
    let line = |k: usize| format!("line {}", line_of[k]);
    let (start_s, interval_s) = match (time, declared_rate_hz) {
        (Some(c), _) => {
            let scale = time_column(&names[c]).unwrap_or(1.0);
            let times: Vec<f64> = columns[c].iter().map(|t| t * scale).collect();
            let interval = uniform_interval(file, &times, &line)?;
            (times[0], interval)
        }
        (None, Some(rate)) => (0.0, 1.0 / rate),
        (None, None) => {
            return Err(RecordError::new(
                file,
                "no time column (a header starting `time` or `t`); expected one, or capture.sample_rate_hz in the map",
            ));
        }
    };
    let channels = names
        .into_iter()
        .zip(columns)
        .enumerate()
        .filter(|(c, _)| Some(*c) != time)
        .map(|(_, nc)| nc)
        .collect();
    Ok(Table {
        start_s,
        interval_s,
        channels,
    })
}
