//! The `[capture]` channel map (in the scenario or a `--map` file): which of a record's
//! channels are the sensor's six axes and the card's joint logs, in which units, and
//! the channels read by it.

use std::collections::BTreeMap;
use std::path::Path;

use super::read::read;
use super::table::{AXES, Format, RecordError, Table};
use serde::Deserialize;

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

pub(super) fn plus_one() -> f64 {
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

pub(super) fn encoder() -> JointKind {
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

pub(super) fn default_units() -> Units {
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
pub(super) struct MapFile {
    pub(super) capture: CaptureToml,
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
pub(super) fn channel_names(table: &Table) -> String {
    table
        .channels
        .iter()
        .map(|c| format!("`{}`", c.0))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The channel the map names for `axis`, or the only one whose name has it as a word.
pub(super) fn find_channel<'a>(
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
