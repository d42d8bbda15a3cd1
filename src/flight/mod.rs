//! Flight input for a rehearsal (`twin rehearse FLIGHT`): a rocket flight read from an
//! OpenRocket CSV export, a RocketPy export, or a plain CSV, turned into what an IMU in
//! the rocket would read: specific force and angular rate in the rocket's body axes
//! (x along the rocket's axis, toward the nose), SI units, plus the flight's events.
//!
//! All three are tables whose columns are named `Name (unit)`, their cells separated by
//! `,`, `;`, a tab or spaces (the header's separator is the file's), with comment lines
//! starting `#`, `%`, `//` or `;`, in UTF-8 (a byte-order mark or not) or Windows-1252,
//! LF or CRLF:
//! - OpenRocket: the header is the last comment line before the data
//!   (`# Time (s),Altitude (m),…`); event lines (`# Event BURNOUT occurred at t=2.53
//!   seconds`) are interleaved. OpenRocket writes `NaN` for what it does not compute
//!   (the rates once a recovery device is out, the CP before the rod is cleared): only
//!   the columns a rehearsal reads are checked, and only inside the window played
//!   ([`Flight::check_window`]). Units are whatever the user chose. OpenRocket's
//!   vertical acceleration a_v is the rocket's kinematic acceleration upward and its
//!   lateral acceleration a_l the magnitude of the horizontal one (both world frame,
//!   gravity not included: 0 on the pad); its "vertical orientation (zenith)" is the
//!   axis's elevation above the horizon (90° when vertical), so the axis leans
//!   θ = 90° − zenith from vertical. The specific force f = a − g in body axes is then
//!   f_x = (a_v + g) cos θ + a_h sin θ, f_z = a_h cos θ − (a_v + g) sin θ, f_y = 0,
//!   with a_h = ±a_l the horizontal acceleration toward the lean; its sign is the one
//!   that makes the normal force |f_z| smaller (a stable rocket's aerodynamic normal
//!   force is small against thrust and drag along its axis). Roll, pitch and yaw rates
//!   are the body rates about x, y and z.
//! - RocketPy (1.13: `rocketpy.simulation.FlightDataExporter(flight).export_data(path,
//!   "ax", "ay", "az", "e0", "e1", "e2", "e3", "w1", "w2", "w3")`; up to 1.10
//!   `flight.export_data` with the same names): a `# `-prefixed header naming the
//!   columns (`,` between names from 1.13, `, ` up to 1.10); `Ax`, `Ay`, `Az` are the
//!   inertial accelerations (launch frame, z up, gravity not included) and `e0`…`e3`
//!   the attitude quaternion (scalar first, body to inertial), `ω1`, `ω2`, `ω3` the
//!   body rates; or, instead of `Ax`…, the body-frame `Ax Body Frame` … (`ax_body_frame`
//!   …), which need `e0`…`e3` beside them to add gravity. RocketPy's body z is the
//!   rocket's axis. Its export at the solver's own steps repeats time stamps (steps
//!   shorter than its six decimals): the rows under one stamp are merged, the last
//!   kept, as are OpenRocket's rows of two events in one time step.
//! - Plain: a header line `time (s),fx (m/s²),fy (…),fz (…),wx (rad/s),wy (…),wz (…)`
//!   (any order) of body-frame specific force and rates, x along the rocket unless the
//!   reader declares another axis ([`RocketAxis`]: RocketPy and many flight computers
//!   put z along it). The first [`PAD_S`] must read the pad's 1 g along that axis.
//!
//! Units are converted from the header: time s or ms; acceleration m/s², ft/s² or G;
//! rates rad/s, °/s, r/s (revolutions per second) or rpm; angles ° or rad; a decimal
//! comma is read where the comma does not separate cells. Missing columns, unknown
//! units, a time that goes back, text that is no number, an infinite value and one no
//! rocket can have (beyond 1000 g, beyond 100 000 °/s) in a column read are refused
//! naming the file, the line and the column.
//!
//! The files: this one the flight and its checks; `table.rs` the table all three share
//! (header, units, separators, comments, events); one reader per program:
//! `openrocket.rs`, `rocketpy.rs`, `plain.rs`.

pub mod cueing;

mod filters;
mod openrocket;
mod plain;
mod reading;
mod rocketpy;
mod sensors;
mod table;
pub mod window;

pub use reading::{
    BOOST_G, BOOST_S, FlightError, Format, Gap, PAD_S, PAD_TOLERANCE, RepeatedTimes, RocketAxis,
};
use table::Table;

use std::path::Path;

use nalgebra::Vector3;

/// A flight as an IMU in the rocket would read it.
#[derive(Clone, Debug)]
pub struct Flight {
    /// The file.
    pub source: String,
    /// Its format.
    pub format: Format,
    /// Sample times, strictly increasing (s).
    pub time_s: Vec<f64>,
    /// Specific force in body axes (m/s²): on the pad, (g, 0, 0).
    pub specific_force_m_s2: Vec<Vector3<f64>>,
    /// Body rates about x (roll), y (pitch), z (yaw) (rad/s).
    pub rate_rad_s: Vec<Vector3<f64>>,
    /// The flight's events, (name, time in s), in time order.
    pub events: Vec<(String, f64)>,
    /// Where a column read has no value (NaN in the samples above), in time order.
    pub gaps: Vec<Gap>,
    /// The file's rows that repeated the next row's time stamp, merged into it.
    pub repeated_times: RepeatedTimes,
}

impl Flight {
    /// Reads a flight file, recognising its format from its columns; a plain file is
    /// read with `rocket_axis` along the rocket.
    pub fn load(path: impl AsRef<Path>, rocket_axis: RocketAxis) -> Result<Self, FlightError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|error| FlightError::Io {
            path: p.clone(),
            error,
        })?;
        // UTF-8 (with or without a byte-order mark), or the Windows code page that
        // OpenRocket up to 15.03 wrote on Windows (`°`, `²` as single bytes).
        let text = match std::str::from_utf8(&bytes) {
            Ok(text) => std::borrow::Cow::Borrowed(text),
            Err(_) => encoding_rs::WINDOWS_1252.decode(&bytes).0,
        };
        Self::parse(&text, &p, rocket_axis)
    }

    /// Reads a simulated IMU's own files as a flight: the accelerometer's `accel` and
    /// the gyroscope's `gyro` (RocketPy's `export_measured_data`, CSV or JSON, each on
    /// its own time base), with `rocket_axis` the sensor's axis along the rocket.
    pub fn load_sensors(
        accel: impl AsRef<Path>,
        gyro: impl AsRef<Path>,
        rocket_axis: RocketAxis,
    ) -> Result<Self, FlightError> {
        let read_text = |path: &Path| {
            let p = path.display().to_string();
            std::fs::read(path)
                .map_err(|error| FlightError::Io {
                    path: p.clone(),
                    error,
                })
                .map(|bytes| (String::from_utf8_lossy(&bytes).into_owned(), p))
        };
        let (a, a_path) = read_text(accel.as_ref())?;
        let (g, g_path) = read_text(gyro.as_ref())?;
        let (read, repeated_times) = sensors::read((&a, &a_path), (&g, &g_path), rocket_axis)?;
        Ok(Self {
            source: a_path,
            format: read.format,
            time_s: read.time_s,
            specific_force_m_s2: read.force,
            rate_rad_s: read.rate,
            events: Vec::new(),
            gaps: read.gaps,
            repeated_times,
        })
    }

    /// Parses flight text; `path` names it in errors.
    pub fn parse(text: &str, path: &str, rocket_axis: RocketAxis) -> Result<Self, FlightError> {
        let mut table = Table::parse(text, path)?;
        let repeated_times = table.merge_repeated_times("time");
        let read = if table.has("Vertical acceleration") {
            openrocket::read(&table)?
        } else if ["ω1", "e0", "Ax Body Frame"].iter().any(|c| table.has(c)) {
            rocketpy::read(&table)?
        } else if table.has("fx") {
            plain::read(&table, rocket_axis)?
        } else {
            return Err(FlightError::At {
                path: path.to_string(),
                line: table.header_line,
                message: format!(
                    "not a flight table: expected OpenRocket's `Vertical acceleration`, RocketPy's `ω1` ({}) or a plain `fx` column",
                    rocketpy::EXPORT_HINT
                ),
            });
        };
        let mut events = table.events;
        events.sort_by(|a, b| a.1.total_cmp(&b.1));
        Ok(Self {
            source: path.to_string(),
            format: read.format,
            time_s: read.time_s,
            specific_force_m_s2: read.force,
            rate_rad_s: read.rate,
            events,
            gaps: read.gaps,
            repeated_times,
        })
    }

    /// Refuses to play `[start, end]` (s) where a column read has no value: every
    /// column, or every column but the rates if `zero_rates` reads missing rates as 0.
    pub fn check_window(&self, start: f64, end: f64, zero_rates: bool) -> Result<(), String> {
        let Some(gap) = self
            .gaps
            .iter()
            .find(|g| !(g.rate && zero_rates) && start < g.reach_s[1] && end > g.reach_s[0])
        else {
            return Ok(());
        };
        let after = self
            .events
            .iter()
            .rev()
            .find(|(_, t)| *t <= gap.from_s)
            .map_or(String::new(), |(name, t)| {
                format!(", after {name} at {t} s")
            });
        let mut text = format!(
            "{}:{}: column `{}` has no value (NaN) from {} s to {} s{after}, inside the window played ({start} s to {end} s); play a window without it (cueing.window_s)",
            self.source, gap.line, gap.column, gap.from_s, gap.to_s
        );
        if gap.rate {
            text += ", or read the missing rates as zero (cueing.missing_rates = \"zero\")";
        }
        Err(text)
    }

    /// The body-frame reading at `t_s`, linearly interpolated (held beyond the ends).
    pub fn at(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let t = &self.time_s;
        let k = t.partition_point(|&x| x <= t_s);
        if k == 0 {
            return (self.specific_force_m_s2[0], self.rate_rad_s[0]);
        }
        if k >= t.len() {
            return (
                self.specific_force_m_s2[t.len() - 1],
                self.rate_rad_s[t.len() - 1],
            );
        }
        let u = (t_s - t[k - 1]) / (t[k] - t[k - 1]);
        (
            self.specific_force_m_s2[k - 1].lerp(&self.specific_force_m_s2[k], u),
            self.rate_rad_s[k - 1].lerp(&self.rate_rad_s[k], u),
        )
    }
}
