//! Flight input for a rehearsal (`twin rehearse FLIGHT`): a rocket flight read from an
//! OpenRocket CSV export, a RocketPy export, or a plain CSV, turned into what an IMU in
//! the rocket would read: specific force and angular rate in the rocket's body axes
//! (x along the rocket's axis, toward the nose), SI units, plus the flight's events.
//!
//! All three are comma-separated tables whose columns are named `Name (unit)`:
//! - OpenRocket: comment lines start with `#`; the header is itself a comment line
//!   (`# Time (s),Altitude (m),…`); event lines (`# Event BURNOUT occurred at t=2.53
//!   seconds`) are interleaved. Units are whatever the user chose. OpenRocket's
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
//! - RocketPy (`Flight.export_data`): a `# `-prefixed header naming the columns, which
//!   may be fewer than the data's (the extra columns are ignored); `Ax`, `Ay`, `Az` are
//!   the inertial accelerations and `e0`…`e3` the attitude quaternion (body to
//!   inertial), `ω1`, `ω2`, `ω3` the body rates.
//! - Plain: a header line `time (s),fx (m/s²),fy (…),fz (…),wx (rad/s),wy (…),wz (…)`
//!   (any order) of body-frame specific force and rates.
//!
//! Units are converted from the header: time s or ms; acceleration m/s², ft/s² or G;
//! rates rad/s, °/s, r/s (revolutions per second) or rpm; angles ° or rad. Missing
//! columns, unknown units, non-monotonic time and non-numbers are refused naming the
//! file, the line and the column.

pub mod cueing;

use std::f64::consts::PI;
use std::path::Path;

use nalgebra::{UnitQuaternion, Vector3};

use crate::units::STANDARD_GRAVITY;

/// Where a flight came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// An OpenRocket CSV export.
    OpenRocket,
    /// A RocketPy `Flight.export_data` file.
    RocketPy,
    /// A plain CSV of body-frame specific force and rates.
    Plain,
}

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
}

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

/// What a column measures, for its unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Quantity {
    Time,
    Acceleration,
    Rate,
    Angle,
    Plain,
}

/// The factor from `unit` to SI for `quantity`, or what was expected.
fn si_factor(quantity: Quantity, unit: &str) -> Result<f64, &'static str> {
    let u = unit.trim();
    match quantity {
        Quantity::Time => match u {
            "s" => Ok(1.0),
            "ms" => Ok(1e-3),
            _ => Err("s or ms"),
        },
        Quantity::Acceleration => match u {
            "m/s²" | "m/s^2" | "m/s2" => Ok(1.0),
            "ft/s²" | "ft/s^2" | "ft/s2" => Ok(0.3048),
            "G" | "g" => Ok(STANDARD_GRAVITY),
            _ => Err("m/s², ft/s² or G"),
        },
        Quantity::Rate => match u {
            "rad/s" => Ok(1.0),
            "°/s" | "deg/s" => Ok(PI / 180.0),
            "r/s" | "rps" => Ok(2.0 * PI),
            "rpm" => Ok(2.0 * PI / 60.0),
            _ => Err("rad/s, °/s, r/s or rpm"),
        },
        Quantity::Angle => match u {
            "rad" => Ok(1.0),
            "°" | "deg" => Ok(PI / 180.0),
            _ => Err("° or rad"),
        },
        Quantity::Plain => Ok(1.0),
    }
}

/// `Name (unit)` → (name, unit); the unit is the last parenthesised part.
fn split_header(cell: &str) -> (String, String) {
    let cell = cell.trim();
    match (cell.rfind('('), cell.ends_with(')')) {
        (Some(open), true) => (
            cell[..open].trim().to_string(),
            cell[open + 1..cell.len() - 1].trim().to_string(),
        ),
        _ => (cell.to_string(), String::new()),
    }
}

/// The table in a flight file.
struct Table {
    path: String,
    header_line: usize,
    columns: Vec<(String, String)>,
    rows: Vec<(usize, Vec<f64>)>,
    events: Vec<(String, f64)>,
}

impl Table {
    fn parse(text: &str, path: &str) -> Result<Self, FlightError> {
        let at = |line: usize, message: String| FlightError::At {
            path: path.to_string(),
            line,
            message,
        };
        let mut header: Option<(usize, Vec<(String, String)>)> = None;
        let mut rows = Vec::new();
        let mut events = Vec::new();
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() {
                continue;
            }
            if let Some(comment) = trimmed.strip_prefix('#') {
                let comment = comment.trim();
                if let Some(rest) = comment.strip_prefix("Event ") {
                    // `Event NAME occurred at t=2.53 seconds`
                    let name = rest.split_whitespace().next().unwrap_or("").to_string();
                    let time = rest
                        .split("t=")
                        .nth(1)
                        .and_then(|s| s.split_whitespace().next())
                        .and_then(|s| s.parse::<f64>().ok())
                        .ok_or_else(|| at(line, format!("event line `{trimmed}`: expected `Event NAME occurred at t=T seconds`")))?;
                    events.push((name, time));
                } else if header.is_none() && comment.contains(',') && comment.contains('(') {
                    let cells = comment.split(',').map(split_header).collect();
                    header = Some((line, cells));
                }
                continue;
            }
            if header.is_none() {
                let cells = trimmed.split(',').map(split_header).collect();
                header = Some((line, cells));
                continue;
            }
            let values: Result<Vec<f64>, FlightError> = trimmed
                .split(',')
                .enumerate()
                .map(|(c, v)| {
                    let v = v.trim();
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            let name = header
                                .as_ref()
                                .and_then(|h| h.1.get(c))
                                .map_or(format!("column {}", c + 1), |(n, _)| {
                                    format!("column `{n}`")
                                });
                            at(line, format!("{name}: `{v}` is not a finite number"))
                        })
                })
                .collect();
            rows.push((line, values?));
        }
        let (header_line, columns) = header.ok_or_else(|| FlightError::Header {
            path: path.to_string(),
            message: "no header line `Name (unit),…`".into(),
        })?;
        Ok(Self {
            path: path.to_string(),
            header_line,
            columns,
            rows,
            events,
        })
    }

    fn has(&self, name: &str) -> bool {
        self.columns
            .iter()
            .any(|(n, _)| n.eq_ignore_ascii_case(name))
    }

    /// The column `name` in SI units.
    fn column(&self, name: &str, quantity: Quantity) -> Result<Vec<f64>, FlightError> {
        let c = self
            .columns
            .iter()
            .position(|(n, _)| n.eq_ignore_ascii_case(name))
            .ok_or_else(|| FlightError::At {
                path: self.path.clone(),
                line: self.header_line,
                message: format!(
                    "no column `{name}`; the header has {}",
                    self.columns
                        .iter()
                        .map(|(n, u)| format!("`{n} ({u})`"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            })?;
        let unit = &self.columns[c].1;
        let factor = si_factor(quantity, unit).map_err(|expected| FlightError::At {
            path: self.path.clone(),
            line: self.header_line,
            message: format!("column `{name}`: unit `{unit}`; expected {expected}"),
        })?;
        self.rows
            .iter()
            .map(|(line, values)| {
                values
                    .get(c)
                    .map(|v| v * factor)
                    .ok_or_else(|| FlightError::At {
                        path: self.path.clone(),
                        line: *line,
                        message: format!(
                            "column `{name}`: missing (the row has {} values)",
                            values.len()
                        ),
                    })
            })
            .collect()
    }

    /// The time column, checked to increase strictly.
    fn time(&self, name: &str) -> Result<Vec<f64>, FlightError> {
        let t = self.column(name, Quantity::Time)?;
        for (k, w) in t.windows(2).enumerate() {
            if w[1] <= w[0] {
                return Err(FlightError::At {
                    path: self.path.clone(),
                    line: self.rows[k + 1].0,
                    message: format!(
                        "column `{name}`: time {} s after {} s; expected increasing times",
                        w[1], w[0]
                    ),
                });
            }
        }
        if t.len() < 2 {
            return Err(FlightError::Header {
                path: self.path.clone(),
                message: format!("{} data rows; expected at least 2", t.len()),
            });
        }
        Ok(t)
    }
}

impl Flight {
    /// Reads a flight file, recognising its format from its columns.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, FlightError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| FlightError::Io {
            path: p.clone(),
            error,
        })?;
        Self::parse(&text, &p)
    }

    /// Parses flight text; `path` names it in errors.
    pub fn parse(text: &str, path: &str) -> Result<Self, FlightError> {
        let table = Table::parse(text, path)?;
        let g = STANDARD_GRAVITY;
        let (format, time_s, specific_force_m_s2, rate_rad_s) = if table
            .has("Vertical acceleration")
        {
            let t = table.time("Time")?;
            let a_v = table.column("Vertical acceleration", Quantity::Acceleration)?;
            let a_l = table.column("Lateral acceleration", Quantity::Acceleration)?;
            let zenith = table.column("Vertical orientation (zenith)", Quantity::Angle)?;
            let rates = [
                table.column("Roll rate", Quantity::Rate)?,
                table.column("Pitch rate", Quantity::Rate)?,
                table.column("Yaw rate", Quantity::Rate)?,
            ];
            let f = (0..t.len())
                .map(|k| {
                    let (s, c) = (PI / 2.0 - zenith[k]).sin_cos();
                    let up = a_v[k] + g;
                    let normal = |a_h: f64| a_h * c - up * s;
                    let a_h = if normal(a_l[k]).abs() <= normal(-a_l[k]).abs() {
                        a_l[k]
                    } else {
                        -a_l[k]
                    };
                    Vector3::new(up * c + a_h * s, 0.0, normal(a_h))
                })
                .collect();
            let w = (0..t.len())
                .map(|k| Vector3::new(rates[0][k], rates[1][k], rates[2][k]))
                .collect();
            (Format::OpenRocket, t, f, w)
        } else if table.has("ω1") {
            let t = table.time("Time")?;
            let a = [
                table.column("Ax", Quantity::Acceleration)?,
                table.column("Ay", Quantity::Acceleration)?,
                table.column("Az", Quantity::Acceleration)?,
            ];
            let e = ["e0", "e1", "e2", "e3"]
                .iter()
                .map(|n| table.column(n, Quantity::Plain))
                .collect::<Result<Vec<_>, _>>()?;
            let w = [
                table.column("ω1", Quantity::Rate)?,
                table.column("ω2", Quantity::Rate)?,
                table.column("ω3", Quantity::Rate)?,
            ];
            // RocketPy's body z is the rocket's axis; ours is x: (x, y, z)_ours = (z, x, y)_rocketpy.
            let f = (0..t.len())
                .map(|k| {
                    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                        e[0][k], e[1][k], e[2][k], e[3][k],
                    ));
                    let body = q.inverse() * Vector3::new(a[0][k], a[1][k], a[2][k] + g);
                    Vector3::new(body.z, body.x, body.y)
                })
                .collect();
            let rates = (0..t.len())
                .map(|k| Vector3::new(w[2][k], w[0][k], w[1][k]))
                .collect();
            (Format::RocketPy, t, f, rates)
        } else if table.has("fx") {
            let t = table.time("time")?;
            let c = |n| table.column(n, Quantity::Acceleration);
            let r = |n| table.column(n, Quantity::Rate);
            let (fx, fy, fz, wx, wy, wz) =
                (c("fx")?, c("fy")?, c("fz")?, r("wx")?, r("wy")?, r("wz")?);
            let f = (0..t.len())
                .map(|k| Vector3::new(fx[k], fy[k], fz[k]))
                .collect();
            let w = (0..t.len())
                .map(|k| Vector3::new(wx[k], wy[k], wz[k]))
                .collect();
            (Format::Plain, t, f, w)
        } else {
            return Err(FlightError::At {
                path: path.to_string(),
                line: table.header_line,
                message: "not a flight table: expected OpenRocket's `Vertical acceleration`, RocketPy's `ω1` (export Ax, Ay, Az, e0…e3 and ω1…ω3) or a plain `fx` column".into(),
            });
        };
        let mut events = table.events;
        events.sort_by(|a, b| a.1.total_cmp(&b.1));
        Ok(Self {
            source: path.to_string(),
            format,
            time_s,
            specific_force_m_s2,
            rate_rad_s,
            events,
        })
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
