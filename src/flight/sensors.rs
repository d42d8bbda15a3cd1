//! A simulated IMU's own files read as a flight: RocketPy's `Accelerometer` and
//! `Gyroscope` exports (`export_measured_data(path, file_format="csv")`: `t,ax,ay,az` and
//! `t,wx,wy,wz`, SI without units; `file_format="json"`: `{"t": […], "ax": […], …}`),
//! each on its own time base. The gyroscope is read at the accelerometer's times (linear
//! between its samples, held beyond its ends); the sensor's axis along the rocket is
//! declared as for a plain file, and checked the same way (the pad's 1 g, the boost).

use std::collections::BTreeMap;

use nalgebra::Vector3;

use super::plain::{check_boost, check_pad};
use super::reading::{FlightError, Format, Read, RepeatedTimes, RocketAxis};
use super::table::{Quantity, Row, Table};

/// One sensor file as a table: CSV (units SI where the header names none) or JSON.
fn table(text: &str, path: &str, units: &[(&str, &str)]) -> Result<Table, FlightError> {
    let mut table = if text.trim_start().starts_with('{') {
        json_table(text, path, units)?
    } else {
        Table::parse(text, path)?
    };
    for (name, unit) in &mut table.columns {
        if unit.is_empty()
            && let Some((_, si)) = units.iter().find(|(n, _)| n.eq_ignore_ascii_case(name))
        {
            *unit = si.to_string();
        }
    }
    Ok(table)
}

/// A column-oriented JSON export, `{"t": […], "ax": […], …}`, as a table of one row
/// per sample (every row on the file's line 1: the file is one line).
fn json_table(text: &str, path: &str, units: &[(&str, &str)]) -> Result<Table, FlightError> {
    let refuse = |message: String| FlightError::Header {
        path: path.to_string(),
        message,
    };
    let columns: BTreeMap<String, Vec<Option<f64>>> = serde_json::from_str(text)
        .map_err(|e| refuse(format!("{e}; expected {{\"t\": […], {} …}}", units[1].0)))?;
    let names: Vec<&str> = units.iter().map(|(n, _)| *n).collect();
    let mut values = Vec::new();
    for name in &names {
        let column = columns.get(*name).ok_or_else(|| {
            refuse(format!(
                "no key `{name}`; the file has {}",
                columns.keys().cloned().collect::<Vec<_>>().join(", ")
            ))
        })?;
        values.push(column);
    }
    let n = values[0].len();
    if let Some((name, column)) = names.iter().zip(&values).find(|(_, c)| c.len() != n) {
        return Err(refuse(format!(
            "key `{name}` has {} values, `t` {n}; expected one per time",
            column.len()
        )));
    }
    Ok(Table {
        path: path.to_string(),
        header_line: 1,
        columns: units
            .iter()
            .map(|(n, u)| (n.to_string(), u.to_string()))
            .collect(),
        rows: (0..n)
            .map(|k| Row {
                line: 1,
                values: values.iter().map(|c| c[k].unwrap_or(f64::NAN)).collect(),
                bad: Vec::new(),
            })
            .collect(),
        events: Vec::new(),
    })
}

/// The accelerometer's specific force and the gyroscope's rates, on the accelerometer's
/// times, with `rocket_axis` along the rocket; `accel` and `gyro` are (text, path). Also
/// gives the accelerometer's rows merged under a repeated time.
pub(super) fn read(
    accel: (&str, &str),
    gyro: (&str, &str),
    rocket_axis: RocketAxis,
) -> Result<(Read, RepeatedTimes), FlightError> {
    let mut gaps = Vec::new();
    let mut a = table(
        accel.0,
        accel.1,
        &[("t", "s"), ("ax", "m/s²"), ("ay", "m/s²"), ("az", "m/s²")],
    )?;
    let mut g = table(
        gyro.0,
        gyro.1,
        &[
            ("t", "s"),
            ("wx", "rad/s"),
            ("wy", "rad/s"),
            ("wz", "rad/s"),
        ],
    )?;
    let repeated = a.merge_repeated_times("t");
    g.merge_repeated_times("t");
    let t = a.time("t")?;
    let f = a.read(&t, ["ax", "ay", "az"], Quantity::Acceleration, &mut gaps)?;
    let tg = g.time("t")?;
    let w = g.read(&tg, ["wx", "wy", "wz"], Quantity::Rate, &mut gaps)?;
    let file_f: Vec<Vector3<f64>> = (0..t.len())
        .map(|k| Vector3::new(f[0][k], f[1][k], f[2][k]))
        .collect();
    check_pad(&a, &t, &file_f, rocket_axis)?;
    check_boost(&a, &t, &file_f, rocket_axis)?;
    let rate_at = |time: f64| {
        let k = tg.partition_point(|&x| x <= time);
        let at = |j: usize| Vector3::new(w[0][j], w[1][j], w[2][j]);
        match k {
            0 => at(0),
            k if k >= tg.len() => at(tg.len() - 1),
            k => at(k - 1).lerp(&at(k), (time - tg[k - 1]) / (tg[k] - tg[k - 1])),
        }
    };
    let read = Read {
        format: Format::Sensors,
        force: file_f.iter().map(|v| rocket_axis.to_body(v)).collect(),
        rate: t
            .iter()
            .map(|&x| rocket_axis.to_body(&rate_at(x)))
            .collect(),
        time_s: t,
        gaps,
    };
    Ok((read, repeated))
}
