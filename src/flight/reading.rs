//! What every flight reader gives and shares: the table read in body axes ([`Read`]),
//! its [`Format`], the rocket's axis of a plain file ([`RocketAxis`]), the stretches
//! without a value ([`Gap`]) and the rows merged under a repeated time
//! ([`RepeatedTimes`]), and the errors.

use nalgebra::Vector3;

/// Where a flight came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// An OpenRocket CSV export.
    OpenRocket,
    /// A RocketPy `Flight.export_data` file.
    RocketPy,
    /// A plain CSV of body-frame specific force and rates.
    Plain,
    /// A simulated IMU's own files: an accelerometer's and a gyroscope's (RocketPy's
    /// `export_measured_data`, CSV or JSON).
    Sensors,
}

/// Rows of a flight file under a time stamp the next row repeats, merged into that row
/// (the last under a stamp is kept; see the table's `merge_repeated_times`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RepeatedTimes {
    /// Rows merged away.
    pub rows_merged: usize,
    /// Time stamps that repeated.
    pub stamps: usize,
    /// The line of the first row merged away.
    pub first_line: Option<usize>,
}

impl std::fmt::Display for RepeatedTimes {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} rows repeated the time stamp of the row after them ({} stamps, the first at line {}); the last row under each stamp is kept",
            self.rows_merged,
            self.stamps,
            self.first_line.unwrap_or(0)
        )
    }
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

/// A boost: a specific force of at least this many g ...
pub const BOOST_G: f64 = 3.0;
/// ... for at least this long in all (s): a motor's burn, not a landing's jolt.
pub const BOOST_S: f64 = 0.2;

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

/// A flight table read in body axes.
pub(super) struct Read {
    pub(super) format: Format,
    pub(super) time_s: Vec<f64>,
    pub(super) force: Vec<Vector3<f64>>,
    pub(super) rate: Vec<Vector3<f64>>,
    pub(super) gaps: Vec<Gap>,
}
