//! LabVIEW Measurement Files (`.lvm`), the text format of LabVIEW's "Write To
//! Measurement File": a file header (`LabVIEW Measurement`, then `key<sep>value` lines
//! up to `***End_of_Header***`) whose `Separator` (`Tab` or `Comma`),
//! `Decimal_Separator` (`.` or `,`) and `X_Columns` (`One`: one time column first,
//! `Multi`: a time column before each channel, `No`: none) say how the data is written;
//! then one or more segments, each a header (`Channels`, `Samples`, `X0`, `Delta_X`, …
//! one value per channel, up to `***End_of_Header***`), a row of column names
//! (`X_Value`, the channels, maybe `Comment`) and rows of numbers.
//!
//! Without time columns, sample k of a segment is at `X0 + k · Delta_X`.

use super::table::{RecordError, Table, number, uniform_interval};

const END: &str = "***End_of_Header***";

/// How the file header says the data is written.
struct Layout {
    separator: char,
    decimal_comma: bool,
    /// `One`, `Multi` or `No`.
    x_columns: String,
}

impl Layout {
    /// The cells of a line, a trailing `Comment` title or empty cell dropped.
    fn cells(&self, line: &str) -> Vec<String> {
        let mut c: Vec<String> = line
            .split(self.separator)
            .map(|s| s.trim().to_string())
            .collect();
        if c.last().is_some_and(|s| s == "Comment" || s.is_empty()) {
            c.pop();
        }
        c
    }

    /// The first value after `key` in a header block.
    fn field(&self, key: &str, block: &[&str]) -> Option<String> {
        block.iter().find_map(|l| {
            let mut cells = l.split(self.separator);
            (cells.next()?.trim() == key).then(|| cells.next().unwrap_or("").trim().to_string())
        })
    }

    /// The numbers after `key` in a header block, one per channel.
    fn per_channel(&self, key: &str, block: &[&str]) -> Vec<f64> {
        block
            .iter()
            .find(|l| l.split(self.separator).next().map(str::trim) == Some(key))
            .map(|l| {
                l.split(self.separator)
                    .skip(1)
                    .filter_map(|c| number(c, self.decimal_comma))
                    .collect()
            })
            .unwrap_or_default()
    }
}

/// What the segments read so far hold.
#[derive(Default)]
struct Data {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    times: Vec<f64>,
    line_of: Vec<usize>,
}

/// Parses an `.lvm` file's text (`file` names it in errors).
pub fn parse(text: &str, file: &str) -> Result<Table, RecordError> {
    let lines: Vec<&str> = text.lines().collect();
    if !lines
        .first()
        .is_some_and(|l| l.trim_start().starts_with("LabVIEW Measurement"))
    {
        return Err(RecordError::new(
            file,
            "line 1: expected `LabVIEW Measurement`, the first line of a LabVIEW Measurement File",
        ));
    }
    let separator = lines
        .iter()
        .find_map(|l| l.strip_prefix("Separator"))
        .map_or('\t', |rest| if rest.trim() == "Comma" { ',' } else { '\t' });
    let header_end = lines
        .iter()
        .position(|l| l.trim().starts_with(END))
        .ok_or_else(|| RecordError::new(file, format!("no `{END}` closing the file header")))?;
    let mut layout = Layout {
        separator,
        decimal_comma: false,
        x_columns: String::new(),
    };
    let header = &lines[..header_end];
    layout.decimal_comma = layout
        .field("Decimal_Separator", header)
        .is_some_and(|v| v == ",");
    layout.x_columns = layout
        .field("X_Columns", header)
        .unwrap_or_else(|| "One".into());
    if !["One", "Multi", "No"].contains(&layout.x_columns.as_str()) {
        return Err(RecordError::new(
            file,
            format!(
                "X_Columns = `{}`; expected One, Multi or No",
                layout.x_columns
            ),
        ));
    }
    let mut data = Data::default();
    let mut i = header_end + 1;
    while i < lines.len() {
        if lines[i].trim().is_empty() {
            i += 1;
            continue;
        }
        i = segment(&lines, i, &layout, &mut data, file)?;
    }
    if data.names.is_empty() {
        return Err(RecordError::new(file, "no data rows"));
    }
    let line_of = &data.line_of;
    let interval_s = uniform_interval(file, &data.times, &|k| format!("line {}", line_of[k]))?;
    Ok(Table {
        start_s: data.times[0],
        interval_s,
        channels: data.names.into_iter().zip(data.columns).collect(),
    })
}

/// Reads the segment whose header starts at line index `i` into `data`; returns the
/// index of the line after it.
fn segment(
    lines: &[&str],
    mut i: usize,
    layout: &Layout,
    data: &mut Data,
    file: &str,
) -> Result<usize, RecordError> {
    let end = (i..lines.len())
        .find(|&j| lines[j].trim().starts_with(END))
        .ok_or_else(|| {
            RecordError::new(
                file,
                format!("line {}: a segment header without `{END}`", i + 1),
            )
        })?;
    let header = &lines[i..end];
    let delta_x = *layout
        .per_channel("Delta_X", header)
        .first()
        .ok_or_else(|| {
            RecordError::new(
                file,
                format!("line {}: a segment header without `Delta_X`", i + 1),
            )
        })?;
    let x0 = layout
        .per_channel("X0", header)
        .first()
        .copied()
        .unwrap_or(0.0);
    i = end + 1;
    let title = lines.get(i).map(|l| layout.cells(l)).unwrap_or_default();
    let titles = if title
        .first()
        .is_some_and(|c| number(c, layout.decimal_comma).is_none())
    {
        i += 1;
        title
    } else {
        Vec::new()
    };
    // Time columns: named `X_Value` (LabVIEW writes that title, and leaves the cells
    // empty, even with `X_Columns No`), or as `X_Columns` says.
    let is_x = |c: usize| {
        if !titles.is_empty() {
            return titles.get(c).is_some_and(|t| t == "X_Value");
        }
        match layout.x_columns.as_str() {
            "One" => c == 0,
            "Multi" => c.is_multiple_of(2),
            _ => false,
        }
    };
    let mut k = 0usize;
    while i < lines.len() && !lines[i].trim().is_empty() {
        let cells = layout.cells(lines[i]);
        if cells
            .first()
            .is_some_and(|c| !c.is_empty() && number(c, layout.decimal_comma).is_none())
        {
            break; // the next segment's header
        }
        let y: Vec<usize> = (0..cells.len()).filter(|&c| !is_x(c)).collect();
        if data.names.is_empty() {
            data.names = y
                .iter()
                .enumerate()
                .map(|(n, &c)| {
                    titles
                        .get(c)
                        .cloned()
                        .unwrap_or_else(|| format!("channel {}", n + 1))
                })
                .collect();
            data.columns = vec![Vec::new(); data.names.len()];
        }
        if y.len() != data.names.len() {
            return Err(RecordError::new(
                file,
                format!(
                    "line {}: {} channels; expected {}",
                    i + 1,
                    y.len(),
                    data.names.len()
                ),
            ));
        }
        for (n, &c) in y.iter().enumerate() {
            let v = number(&cells[c], layout.decimal_comma).ok_or_else(|| {
                RecordError::new(
                    file,
                    format!(
                        "line {}, channel `{}`: `{}` is not a finite number",
                        i + 1,
                        data.names[n],
                        cells[c]
                    ),
                )
            })?;
            data.columns[n].push(v);
        }
        let x = (0..cells.len())
            .find(|&c| is_x(c))
            .and_then(|c| number(&cells[c], layout.decimal_comma));
        data.times.push(x.unwrap_or(x0 + k as f64 * delta_x));
        data.line_of.push(i + 1);
        k += 1;
        i += 1;
    }
    Ok(i)
}
