//! A hardware test record (`twin compare RECORD`): what the thesis's chain recorded on
//! the real rig (DIGEST §6: the AR10's six outputs on an NI PXIe-6363 under LabVIEW),
//! read from the files LabVIEW writes and mapped onto the sensor's axes.
//!
//! Three formats, by extension:
//! - CSV (`.csv`, `.txt`): a header row of channel names, `,`, `;` or tab separated, a
//!   time column (a name starting `time` or `t`, in s or ms by its unit) or, without
//!   one, the map's declared `sample_rate_hz`;
//! - LabVIEW Measurement File (`.lvm`, text; [`lvm`]): the `LabVIEW Measurement` header
//!   and each segment's header up to `***End_of_Header***`, `Delta_X` for the sample
//!   interval, `X_Columns` `One`, `Multi` or `No`, the separator and
//!   `Decimal_Separator` honoured;
//! - TDMS (`.tdms`, NI's binary format; [`tdms`], through the `tdms` crate): the
//!   channels of one group, double or single floats, timed by their `wf_increment` and
//!   `wf_start_offset`.
//!
//! A record is refused, naming the file, the channel and the sample or line, when a
//! time is not increasing or not uniform, a value is not a number, a channel the map
//! names is missing, or a rate the map declares contradicts the file's.
//!
//! The channel map ([`CaptureToml`], `[capture]` in the scenario or a file of its own)
//! says which channel is which sensor axis and with which sign, and whether it holds
//! volts (converted with the sensor preset's zero and sensitivity, by the caller) or
//! physical units.

pub mod lvm;
pub mod tdms;

use std::collections::BTreeMap;
use std::path::Path;

use serde::Deserialize;

/// The six sensor axes a record maps, in the study's order.
pub const AXES: [&str; 6] = ["ax", "ay", "az", "wx", "wy", "wz"];

/// Which format a record was read from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// A CSV table.
    Csv,
    /// A LabVIEW Measurement File.
    Lvm,
    /// An NI TDMS file.
    Tdms,
}

/// Channels sampled together at a uniform interval, as a file holds them.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Time of the first sample in the file's own time base (s).
    pub start_s: f64,
    /// Sample interval (s).
    pub interval_s: f64,
    /// (channel name, values), in file order, all of one length.
    pub channels: Vec<(String, Vec<f64>)>,
}

impl Table {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.channels.first().map_or(0, |c| c.1.len())
    }

    /// Whether the table has no samples.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// What is wrong with a record, one line naming the file and where.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("{file}: {message}")]
pub struct RecordError {
    /// The file.
    pub file: String,
    /// What and where.
    pub message: String,
}

impl RecordError {
    pub(crate) fn new(file: &str, message: impl Into<String>) -> Self {
        Self {
            file: file.to_string(),
            message: message.into(),
        }
    }
}

/// Times spaced by more than this fraction of the interval from uniform are refused.
pub const UNIFORM_TOLERANCE: f64 = 0.01;

/// The interval of strictly increasing, uniform `times`, or where they are not; `line`
/// names sample k's line.
pub(crate) fn uniform_interval(
    file: &str,
    times: &[f64],
    line: &dyn Fn(usize) -> String,
) -> Result<f64, RecordError> {
    if times.len() < 2 {
        return Err(RecordError::new(
            file,
            format!(
                "{} sample(s); expected at least 2 to time a record",
                times.len()
            ),
        ));
    }
    if let Some(k) = (1..times.len()).find(|&k| times[k] <= times[k - 1]) {
        return Err(RecordError::new(
            file,
            format!(
                "{}: time {} s after {} s; expected increasing times",
                line(k),
                times[k],
                times[k - 1]
            ),
        ));
    }
    // The typical step (the median of the differences), so that one shifted stretch is
    // found where it starts.
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let interval = steps[steps.len() / 2];
    for (k, &t) in times.iter().enumerate() {
        let want = times[0] + k as f64 * interval;
        if (t - want).abs() > UNIFORM_TOLERANCE * interval {
            return Err(RecordError::new(
                file,
                format!(
                    "{}: time {t} s, {:.3} ms off a uniform {} ms; expected a fixed sample rate",
                    line(k),
                    (t - want) * 1e3,
                    interval * 1e3
                ),
            ));
        }
    }
    Ok(interval)
}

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

/// A number as a DAQ file writes it, a decimal comma read where `,` does not separate.
pub(crate) fn number(cell: &str, decimal_comma: bool) -> Option<f64> {
    let cell = cell.trim();
    let v = if decimal_comma {
        cell.replace(',', ".").parse::<f64>()
    } else {
        cell.parse::<f64>()
    };
    v.ok().filter(|v| v.is_finite())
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

/// What a mapped channel holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Units {
    /// The sensor's analog output (V).
    Volts,
    /// m/s² and rad/s.
    Physical,
    /// m/s² and °/s.
    PhysicalDegrees,
    /// g (9.80665 m/s²) and °/s.
    GDegrees,
}

/// One axis's channel: its name in the file, or a table with a sign and units.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum ChannelToml {
    /// The channel's name.
    Name(String),
    /// The channel with its sign and units.
    Full {
        /// Its name in the file.
        channel: String,
        /// +1 or −1: the sensor axis is the channel times this.
        #[serde(default = "plus_one")]
        sign: f64,
        /// What it holds (default: the map's `units`).
        units: Option<Units>,
    },
}

fn plus_one() -> f64 {
    1.0
}

/// The actuated joints a record may log, in the twin's order [Δd1 Δd2 Δd3 θ1 θ2 θ3]
/// (`twin export`'s columns without their unit).
pub const JOINTS: [&str; 6] = [
    "leg1_prismatic",
    "leg2_prismatic",
    "leg3_prismatic",
    "leg1_active",
    "leg2_active",
    "leg3_active",
];

/// What a joint's channel logs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// The motion card's encoder: where the joint is.
    Encoder,
    /// The card's set-point: where it was asked to be.
    Setpoint,
}

/// The unit of a joint's channel: a change from the home pose.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointUnits {
    /// Millimetres (a prismatic joint).
    Mm,
    /// Metres.
    M,
    /// Degrees (a revolute joint).
    Deg,
    /// Radians.
    Rad,
}

impl JointUnits {
    fn per_si(self) -> f64 {
        match self {
            JointUnits::Mm => 1e3,
            JointUnits::M | JointUnits::Rad => 1.0,
            JointUnits::Deg => 180.0 / std::f64::consts::PI,
        }
    }
}

/// `[capture.joints.<joint>]`: a channel logging a joint, as a change from home.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JointChannelToml {
    /// Its name in the file.
    pub channel: String,
    /// Encoder (default) or set-point.
    #[serde(default = "encoder")]
    pub kind: JointKind,
    /// Its unit.
    pub units: JointUnits,
}

fn encoder() -> JointKind {
    JointKind::Encoder
}

/// One joint's log in a record.
#[derive(Clone, Debug)]
pub struct JointChannel {
    /// The joint's index in [`JOINTS`].
    pub joint: usize,
    /// What it logs.
    pub kind: JointKind,
    /// The channel's name in the file.
    pub channel: String,
    /// The values, changes from home in SI units (m, rad).
    pub values: Vec<f64>,
}

/// `[capture]`: how a record's channels map onto the sensor.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureToml {
    /// The DAQ's sample rate (Hz): required where the file does not time its samples,
    /// checked against the file where it does.
    pub sample_rate_hz: Option<f64>,
    /// What the sensor channels hold unless a channel says (default volts).
    #[serde(default = "default_units")]
    pub units: Units,
    /// For TDMS: the group holding the channels (default: the only one with channels).
    pub group: Option<String>,
    /// Per sensor axis (`ax` … `wz`), the channel (default: the one whose name has the
    /// axis as a word, e.g. `AR10 Ax (V)`).
    #[serde(default)]
    pub channels: BTreeMap<String, ChannelToml>,
    /// Per actuated joint ([`JOINTS`]), the channel of its encoder or set-point log
    /// (none by default).
    #[serde(default)]
    pub joints: BTreeMap<String, JointChannelToml>,
}

fn default_units() -> Units {
    Units::Volts
}

impl Default for CaptureToml {
    fn default() -> Self {
        Self {
            sample_rate_hz: None,
            units: Units::Volts,
            group: None,
            channels: BTreeMap::new(),
            joints: BTreeMap::new(),
        }
    }
}

/// A file of its own holding `[capture]`.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MapFile {
    capture: CaptureToml,
}

impl CaptureToml {
    /// Reads a map file (`[capture]` and nothing else).
    pub fn load(path: &Path) -> Result<Self, String> {
        let file = path.display().to_string();
        let text =
            std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
        let map: MapFile = toml::from_str(&text)
            .map_err(|e| format!("{file}: {}", crate::config::toml_error(Some(&text), &e)))?;
        Ok(map.capture)
    }
}

/// The six sensor channels of a record, mapped: per axis the values (in the channel's
/// units, times its sign) and the units.
#[derive(Clone, Debug)]
pub struct SensorChannels {
    /// Where the record came from.
    pub source: String,
    /// Its format.
    pub format: Format,
    /// Time of the first sample in the file's time base (s).
    pub start_s: f64,
    /// Sample interval (s).
    pub interval_s: f64,
    /// Per axis in [`AXES`] order: (file channel, units, values × sign).
    pub axes: Vec<(String, Units, Vec<f64>)>,
    /// The joints' logs the map names, in [`JOINTS`] order.
    pub joints: Vec<JointChannel>,
}

/// The file's channel names, quoted, for messages.
fn channel_names(table: &Table) -> String {
    table
        .channels
        .iter()
        .map(|c| format!("`{}`", c.0))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The channel the map names for `axis`, or the only one whose name has it as a word.
fn find_channel<'a>(
    table: &'a Table,
    axis: &str,
    named: Option<&str>,
    file: &str,
) -> Result<&'a (String, Vec<f64>), RecordError> {
    let names = || channel_names(table);
    if let Some(name) = named {
        return table.channels.iter().find(|c| c.0 == name).ok_or_else(|| {
            RecordError::new(
                file,
                format!(
                    "capture.channels.{axis} = \"{name}\": no such channel; the file has {}",
                    names()
                ),
            )
        });
    }
    let words = |n: &str| -> Vec<String> {
        n.split(|c: char| !c.is_alphanumeric())
            .map(str::to_ascii_lowercase)
            .collect()
    };
    let found: Vec<&(String, Vec<f64>)> = table
        .channels
        .iter()
        .filter(|c| words(&c.0).iter().any(|w| w == axis))
        .collect();
    match found.as_slice() {
        [one] => Ok(one),
        [] => Err(RecordError::new(
            file,
            format!(
                "no channel for the sensor's {axis}; the file has {}; expected one named with `{axis}` or capture.channels.{axis}",
                names()
            ),
        )),
        _ => Err(RecordError::new(
            file,
            format!(
                "{} channels could be the sensor's {axis} ({}); expected capture.channels.{axis} to say which",
                found.len(),
                found
                    .iter()
                    .map(|c| format!("`{}`", c.0))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        )),
    }
}

/// Reads the record at `path` and maps its sensor channels as `capture` says.
pub fn load(path: &Path, capture: &CaptureToml) -> Result<SensorChannels, RecordError> {
    let file = path.display().to_string();
    if let Some(k) = capture
        .channels
        .keys()
        .find(|k| !AXES.contains(&k.as_str()))
    {
        return Err(RecordError::new(
            &file,
            format!("capture.channels.{k}: expected one of {}", AXES.join(", ")),
        ));
    }
    let (format, table) = read(path, capture.sample_rate_hz, capture.group.as_deref())?;
    let axes = AXES
        .iter()
        .map(|&axis| {
            let spec = capture.channels.get(axis);
            let (named, sign, units) = match spec {
                None => (None, 1.0, capture.units),
                Some(ChannelToml::Name(n)) => (Some(n.as_str()), 1.0, capture.units),
                Some(ChannelToml::Full {
                    channel,
                    sign,
                    units,
                }) => (
                    Some(channel.as_str()),
                    *sign,
                    units.unwrap_or(capture.units),
                ),
            };
            if sign.abs() != 1.0 {
                return Err(RecordError::new(
                    &file,
                    format!("capture.channels.{axis}.sign = {sign}; expected 1 or -1"),
                ));
            }
            let (name, values) = find_channel(&table, axis, named, &file)?;
            Ok((
                name.clone(),
                units,
                values.iter().map(|v| sign * v).collect(),
            ))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let mut joints = Vec::new();
    for (key, spec) in &capture.joints {
        let joint = JOINTS.iter().position(|j| j == key).ok_or_else(|| {
            RecordError::new(
                &file,
                format!(
                    "capture.joints.{key}: expected one of {}",
                    JOINTS.join(", ")
                ),
            )
        })?;
        let (channel, values) = table
            .channels
            .iter()
            .find(|c| c.0 == spec.channel)
            .ok_or_else(|| {
                RecordError::new(
                    &file,
                    format!(
                        "capture.joints.{key}.channel = \"{}\": no such channel; the file has {}",
                        spec.channel,
                        channel_names(&table)
                    ),
                )
            })?;
        joints.push(JointChannel {
            joint,
            kind: spec.kind,
            channel: channel.clone(),
            values: values.iter().map(|v| v / spec.units.per_si()).collect(),
        });
    }
    joints.sort_by_key(|j| j.joint);
    Ok(SensorChannels {
        source: file,
        format,
        start_s: table.start_s,
        interval_s: table.interval_s,
        axes,
        joints,
    })
}
