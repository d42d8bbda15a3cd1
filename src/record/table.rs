//! What every record reader gives: the record as a [`Table`] of named channels on a
//! uniform time base, its [`Format`], the errors ([`RecordError`]) and the checks and
//! cells every format shares.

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
