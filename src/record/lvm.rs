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

use super::{RecordError, Table, number, uniform_interval};

const END: &str = "***End_of_Header***";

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
    let field = |key: &str, block: &[&str]| -> Option<String> {
        block.iter().find_map(|l| {
            let mut cells = l.split(separator);
            (cells.next()?.trim() == key).then(|| cells.next().unwrap_or("").trim().to_string())
        })
    };
    let header_end = lines
        .iter()
        .position(|l| l.trim().starts_with(END))
        .ok_or_else(|| RecordError::new(file, format!("no `{END}` closing the file header")))?;
    let header = &lines[..header_end];
    let decimal_comma = field("Decimal_Separator", header).is_some_and(|v| v == ",");
    let x_columns = field("X_Columns", header).unwrap_or_else(|| "One".into());
    if !["One", "Multi", "No"].contains(&x_columns.as_str()) {
        return Err(RecordError::new(
            file,
            format!("X_Columns = `{x_columns}`; expected One, Multi or No"),
        ));
    }
    let mut names: Vec<String> = Vec::new();
    let mut columns: Vec<Vec<f64>> = Vec::new();
    let mut times: Vec<f64> = Vec::new();
    let mut line_of: Vec<usize> = Vec::new();
    let mut i = header_end + 1;
    while i < lines.len() {
        if lines[i].trim().is_empty() {
            i += 1;
            continue;
        }
        // A segment: its header, the column names, the rows.
        let end = (i..lines.len())
            .find(|&j| lines[j].trim().starts_with(END))
            .ok_or_else(|| {
                RecordError::new(
                    file,
                    format!("line {}: a segment header without `{END}`", i + 1),
                )
            })?;
        let segment = &lines[i..end];
        let per_channel = |key: &str| -> Vec<f64> {
            segment
                .iter()
                .find(|l| l.split(separator).next().map(str::trim) == Some(key))
                .map(|l| {
                    l.split(separator)
                        .skip(1)
                        .filter_map(|c| number(c, decimal_comma))
                        .collect()
                })
                .unwrap_or_default()
        };
        let (x0, delta) = (per_channel("X0"), per_channel("Delta_X"));
        let delta_x = *delta.first().ok_or_else(|| {
            RecordError::new(
                file,
                format!("line {}: a segment header without `Delta_X`", i + 1),
            )
        })?;
        let x0 = x0.first().copied().unwrap_or(0.0);
        i = end + 1;
        // The column names.
        let cells_of = |line: &str| -> Vec<String> {
            let mut c: Vec<String> = line
                .split(separator)
                .map(|s| s.trim().to_string())
                .collect();
            if c.last().is_some_and(|s| s == "Comment" || s.is_empty()) {
                c.pop();
            }
            c
        };
        let title = lines.get(i).map(|l| cells_of(l)).unwrap_or_default();
        let has_titles = title
            .first()
            .is_some_and(|c| number(c, decimal_comma).is_none());
        let titles = if has_titles {
            i += 1;
            title
        } else {
            Vec::new()
        };
        // Time columns: named `X_Value` (LabVIEW writes that title, and leaves the
        // cells empty, even with `X_Columns No`), or as `X_Columns` says.
        let is_x = |c: usize| {
            if !titles.is_empty() {
                return titles.get(c).is_some_and(|t| t == "X_Value");
            }
            match x_columns.as_str() {
                "One" => c == 0,
                "Multi" => c % 2 == 0,
                _ => false,
            }
        };
        let mut k = 0usize;
        while i < lines.len() && !lines[i].trim().is_empty() {
            let cells = cells_of(lines[i]);
            if cells
                .first()
                .is_some_and(|c| !c.is_empty() && number(c, decimal_comma).is_none())
            {
                break; // the next segment's header
            }
            let y: Vec<usize> = (0..cells.len()).filter(|&c| !is_x(c)).collect();
            if names.is_empty() {
                names = y
                    .iter()
                    .enumerate()
                    .map(|(n, &c)| {
                        titles
                            .get(c)
                            .cloned()
                            .unwrap_or_else(|| format!("channel {}", n + 1))
                    })
                    .collect();
                columns = vec![Vec::new(); names.len()];
            }
            if y.len() != names.len() {
                return Err(RecordError::new(
                    file,
                    format!(
                        "line {}: {} channels; expected {}",
                        i + 1,
                        y.len(),
                        names.len()
                    ),
                ));
            }
            for (n, &c) in y.iter().enumerate() {
                let v = number(&cells[c], decimal_comma).ok_or_else(|| {
                    RecordError::new(
                        file,
                        format!(
                            "line {}, channel `{}`: `{}` is not a finite number",
                            i + 1,
                            names[n],
                            cells[c]
                        ),
                    )
                })?;
                columns[n].push(v);
            }
            let x = (0..cells.len())
                .find(|&c| is_x(c))
                .and_then(|c| number(&cells[c], decimal_comma));
            times.push(x.unwrap_or(x0 + k as f64 * delta_x));
            line_of.push(i + 1);
            k += 1;
            i += 1;
        }
    }
    if names.is_empty() {
        return Err(RecordError::new(file, "no data rows"));
    }
    let interval_s = uniform_interval(file, &times, &|k| format!("line {}", line_of[k]))?;
    Ok(Table {
        start_s: times[0],
        interval_s,
        channels: names.into_iter().zip(columns).collect(),
    })
}
