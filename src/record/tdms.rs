//! NI TDMS files, read with the `tdms` crate: the channels of one group, double or
//! single floats, timed by their waveform properties `wf_increment` (the sample
//! interval, s) and `wf_start_offset` (the first sample's time, s). Data the crate
//! cannot decode (DAQmx raw data, as DAQmx logging writes it, or integers) is refused
//! with how to convert it.

use std::path::Path;

use tdms::TDMSFile;
use tdms::data_type::{TDMSValue, TdmsDataType};
use tdms::segment::Endianness;

use super::table::{RecordError, Table};

/// How to turn a file this reader refuses into one it reads.
const CONVERT: &str = "save it as scaled double-precision waveforms (LabVIEW's TDMS File Viewer or \
`TDMS Convert Format`, or npTDMS in Python), or export it to .lvm or .csv";

/// A float property's value, as the file stores it.
fn float_property(value: &TDMSValue) -> Option<f64> {
    let bytes = value.value.as_ref()?;
    let little = matches!(value.endianness, Endianness::Little);
    match value.data_type {
        TdmsDataType::DoubleFloat(_) => {
            let b: [u8; 8] = bytes.get(..8)?.try_into().ok()?;
            Some(if little {
                f64::from_le_bytes(b)
            } else {
                f64::from_be_bytes(b)
            })
        }
        TdmsDataType::SingleFloat(_) => {
            let b: [u8; 4] = bytes.get(..4)?.try_into().ok()?;
            Some(f64::from(if little {
                f32::from_le_bytes(b)
            } else {
                f32::from_be_bytes(b)
            }))
        }
        _ => None,
    }
}

/// The name inside a TDMS path's last quotes: `/'AR10'/'Ax'` → `Ax`.
fn last_name(path: &str) -> String {
    let trimmed = path.trim_end_matches('\'');
    trimmed
        .rfind('\'')
        .map_or(path, |i| &trimmed[i + 1..])
        .replace("''", "'")
}

/// The group `group` names, or the file's one group with channels.
fn choose_group(tdms: &TDMSFile, group: Option<&str>, file: &str) -> Result<String, RecordError> {
    let groups: Vec<String> = tdms
        .groups()
        .into_iter()
        .filter(|g| !tdms.channels(g).is_empty())
        .collect();
    let listed = || {
        groups
            .iter()
            .map(|g| format!("`{}`", last_name(g)))
            .collect::<Vec<_>>()
            .join(", ")
    };
    match (group, groups.as_slice()) {
        (Some(name), _) => groups
            .iter()
            .find(|g| last_name(g) == name)
            .cloned()
            .ok_or_else(|| {
                RecordError::new(
                    file,
                    format!(
                        "capture.group = \"{name}\": no such group with channels; the file has {}",
                        listed()
                    ),
                )
            }),
        (None, [one]) => Ok(one.clone()),
        (None, []) => Err(RecordError::new(file, "no group with channels")),
        (None, _) => Err(RecordError::new(
            file,
            format!(
                "{} groups with channels ({}); expected capture.group to say which",
                groups.len(),
                listed()
            ),
        )),
    }
}

/// One channel's values, double or single floats, each finite.
fn values_of(
    tdms: &TDMSFile,
    channel: &tdms::segment::Channel,
    name: &str,
    file: &str,
) -> Result<Vec<f64>, RecordError> {
    let failed = |e: tdms::TdmsError| RecordError::new(file, format!("channel `{name}`: {e}"));
    let values: Vec<f64> = match channel.data_type {
        TdmsDataType::DoubleFloat(_) => tdms
            .channel_data_double_float(channel)
            .map_err(failed)?
            .collect(),
        TdmsDataType::SingleFloat(_) => tdms
            .channel_data_single_float(channel)
            .map_err(failed)?
            .map(f64::from)
            .collect(),
        TdmsDataType::DAQmxRawData => {
            return Err(RecordError::new(
                file,
                format!(
                    "channel `{name}` holds DAQmx raw data, which the reader cannot scale; {CONVERT}"
                ),
            ));
        }
        other => {
            return Err(RecordError::new(
                file,
                format!(
                    "channel `{name}` holds {} values; expected double or single floats; {CONVERT}",
                    // The type's name, without the crate's size in bytes: `I16(2)` is I16.
                    format!("{other:?}").split('(').next().unwrap_or_default()
                ),
            ));
        }
    };
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(RecordError::new(
            file,
            format!(
                "channel `{name}`, sample {k}: {} is not a finite number",
                values[k]
            ),
        ));
    }
    Ok(values)
}

/// The TDMS lead-in's table-of-contents flag for a big-endian segment.
const TOC_BIG_ENDIAN: u32 = 1 << 6;
/// A lead-in's length (bytes): tag, table of contents, version, next-segment offset,
/// raw-data offset.
const LEAD_IN: u64 = 28;

/// Walks the segments' lead-ins of a TDMS file `length` bytes long before the `tdms`
/// crate reads it, refusing a chain of segments it would not survive: a segment whose
/// end (start + 28 + its next-segment offset) overflows, runs past the file's end or is
/// unset (all ones: the writer stopped inside it), or whose raw data starts past its
/// end. The crate adds the offset unchecked, so 2⁶⁴ − 28 brought it back to the same
/// segment for ever.
fn check_segments(
    reader: &mut (impl std::io::Read + std::io::Seek),
    length: u64,
    file: &str,
) -> Result<(), RecordError> {
    let truncated = |start: u64, end: &dyn std::fmt::Display| {
        RecordError::new(
            file,
            format!(
                "truncated: a segment from byte {start} should end at byte {end}, the file ends at {length}"
            ),
        )
    };
    let mut start = 0u64;
    let mut lead_in = [0u8; LEAD_IN as usize];
    while start < length {
        if length - start < LEAD_IN {
            return Err(truncated(start, &(start + LEAD_IN)));
        }
        reader
            .read_exact(&mut lead_in)
            .map_err(|e| RecordError::new(file, format!("cannot read: {e}")))?;
        if &lead_in[..4] != b"TDSm" {
            return Err(RecordError::new(
                file,
                format!(
                    "not a TDMS file the reader can decode: no segment tag `TDSm` at byte {start}; another format"
                ),
            ));
        }
        let toc = u32::from_le_bytes(lead_in[4..8].try_into().expect("4 bytes"));
        let word = |at: usize| {
            let bytes: [u8; 8] = lead_in[at..at + 8].try_into().expect("8 bytes");
            if toc & TOC_BIG_ENDIAN != 0 {
                u64::from_be_bytes(bytes)
            } else {
                u64::from_le_bytes(bytes)
            }
        };
        let (next, raw) = (word(12), word(20));
        if next == u64::MAX {
            return Err(truncated(
                start,
                &"an unset length (the writer stopped inside it)",
            ));
        }
        let end = match (start + LEAD_IN).checked_add(next) {
            Some(end) if end <= length => end,
            Some(end) => return Err(truncated(start, &end)),
            None => {
                return Err(truncated(
                    start,
                    &format!("{start} + 28 + {next}, past 2⁶⁴"),
                ));
            }
        };
        if raw > next {
            return Err(RecordError::new(
                file,
                format!(
                    "the segment from byte {start} puts its raw data at offset {raw}, past its own end ({next})"
                ),
            ));
        }
        reader
            .seek(std::io::SeekFrom::Start(end))
            .map_err(|e| RecordError::new(file, format!("cannot read: {e}")))?;
        start = end;
    }
    Ok(())
}

/// Opens `path`, refusing a file whose segments do not chain to its end
/// ([`check_segments`]).
fn open<'a>(path: &'a Path, file: &str) -> Result<TDMSFile<'a>, RecordError> {
    let cannot = |e: std::io::Error| RecordError::new(file, format!("cannot read: {e}"));
    let handle = std::fs::File::open(path).map_err(cannot)?;
    let length = handle.metadata().map_err(cannot)?.len();
    check_segments(&mut std::io::BufReader::new(handle), length, file)?;
    TDMSFile::from_path(path).map_err(|e| {
        RecordError::new(
            file,
            format!(
                "not a TDMS file the reader can decode ({e}); a truncated segment or another format"
            ),
        )
    })
}

/// Reads the channels of `group` (default: the file's one group with channels).
pub fn read_group(
    path: &Path,
    declared_rate_hz: Option<f64>,
    group: Option<&str>,
) -> Result<Table, RecordError> {
    let file = path.display().to_string();
    let tdms = open(path, &file)?;
    let chosen = choose_group(&tdms, group, &file)?;
    let mut channels: Vec<(String, Vec<f64>)> = Vec::new();
    let mut timing: Option<(String, f64, f64)> = None;
    for (channel_path, channel) in tdms.channels(chosen.as_str()) {
        let name = last_name(&channel_path);
        let values = values_of(&tdms, channel, &name, &file)?;
        let property = |key: &str| {
            channel
                .properties
                .iter()
                .find(|p| p.name == key)
                .and_then(|p| float_property(&p.value))
        };
        let increment = property("wf_increment")
            .or(declared_rate_hz.map(|r| 1.0 / r))
            .ok_or_else(|| {
                RecordError::new(
                    &file,
                    format!("channel `{name}` has no wf_increment; expected one, or capture.sample_rate_hz in the map"),
                )
            })?;
        let start = property("wf_start_offset").unwrap_or(0.0);
        if let Some((first, dt, t0)) = &timing
            && ((increment / dt - 1.0).abs() > 1e-9 || (start - t0).abs() > 0.5 * dt)
        {
            return Err(RecordError::new(
                &file,
                format!(
                    "channel `{name}` is sampled every {increment} s from {start} s, channel `{first}` every {dt} s from {t0} s; expected one timing for the record"
                ),
            ));
        }
        timing.get_or_insert((name.clone(), increment, start));
        if let Some((first, v)) = channels.first()
            && values.len() != v.len()
        {
            return Err(RecordError::new(
                &file,
                format!(
                    "channel `{name}` has {} samples, channel `{first}` {}; expected channels of one length",
                    values.len(),
                    v.len()
                ),
            ));
        }
        channels.push((name, values));
    }
    let (_, interval_s, start_s) = timing.ok_or_else(|| RecordError::new(&file, "no channels"))?;
    if !(interval_s > 0.0 && interval_s.is_finite()) {
        return Err(RecordError::new(
            &file,
            format!("wf_increment = {interval_s}; expected a sample interval > 0 s"),
        ));
    }
    Ok(Table {
        start_s,
        interval_s,
        channels,
    })
}
