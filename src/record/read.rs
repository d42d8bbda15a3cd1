//! A record read in whatever format it came: CSV, LabVIEW `.lvm` or NI `.tdms`, by
//! its extension.

use std::path::Path;

use super::csv::parse_csv;
use super::lvm;
use super::table::{Format, RecordError, Table, UNIFORM_TOLERANCE};
use super::tdms;

/// Reads `path` as its extension says; without a time in the file, samples are
/// `declared_rate_hz` apart (which must agree with the file's where it has one). A TDMS
/// file's channels come from `group` (default: its one group with channels).
pub fn read(
    path: &Path,
    declared_rate_hz: Option<f64>,
    group: Option<&str>,
) -> Result<(Format, Table), RecordError> {
    let file = path.display().to_string();
    if let Some(rate) = declared_rate_hz.filter(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(RecordError::new(
            &file,
            format!("capture.sample_rate_hz = {rate}; expected a rate > 0 Hz"),
        ));
    }
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    let (format, table) = match ext.as_str() {
        "tdms" => (
            Format::Tdms,
            tdms::read_group(path, declared_rate_hz, group)?,
        ),
        "lvm" | "csv" | "txt" => {
            let bytes = std::fs::read(path)
                .map_err(|e| RecordError::new(&file, format!("cannot read: {e}")))?;
            let text = String::from_utf8_lossy(&bytes);
            let text = text.trim_start_matches('\u{feff}');
            if ext == "lvm" {
                (Format::Lvm, lvm::parse(text, &file)?)
            } else {
                (Format::Csv, parse_csv(text, &file, declared_rate_hz)?)
            }
        }
        _ => {
            return Err(RecordError::new(
                &file,
                format!("extension `{ext}`; expected .csv, .txt, .lvm or .tdms"),
            ));
        }
    };
    if let Some(rate) = declared_rate_hz {
        let file_rate = 1.0 / table.interval_s;
        if (file_rate / rate - 1.0).abs() > UNIFORM_TOLERANCE {
            return Err(RecordError::new(
                &file,
                format!(
                    "samples {} ms apart ({file_rate:.3} Hz); the map declares capture.sample_rate_hz = {rate}",
                    table.interval_s * 1e3
                ),
            ));
        }
    }
    Ok((format, table))
}
