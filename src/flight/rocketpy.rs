//! RocketPy's export read in body axes: the accelerations (inertial, or body-frame)
//! turned into the body by the attitude quaternion, gravity added, the rates as they
//! are. RocketPy's body z is the rocket's axis; twin's is x: (x, y, z)_twin =
//! (z, x, y)_RocketPy.

use nalgebra::{Quaternion, UnitQuaternion, Vector3};

use super::reading::{FlightError, Format, Read};
use super::table::{Quantity, Table};
use crate::units::STANDARD_GRAVITY;

/// How to export what a rehearsal reads, in RocketPy's own names (1.13's exporter; up to
/// 1.10 `flight.export_data` takes the same names).
pub(super) const EXPORT_HINT: &str = "export it with rocketpy.simulation.FlightDataExporter(flight).export_data(path, \"ax\", \"ay\", \"az\", \"e0\", \"e1\", \"e2\", \"e3\", \"w1\", \"w2\", \"w3\") (RocketPy 1.13; up to 1.10 flight.export_data(path, …) with the same names)";

/// The columns of RocketPy's body-frame accelerations (`ax_body_frame` …).
const BODY_FRAME: [&str; 3] = ["Ax Body Frame", "Ay Body Frame", "Az Body Frame"];

/// RocketPy: the specific force f = a − g in body axes from the accelerations and the
/// attitude: inertial `Ax` … turned by q⁻¹ with gravity added, f = q⁻¹ (a + g ẑ), or
/// body-frame `Ax Body Frame` … with gravity turned in, f = a_B + q⁻¹ g ẑ.
pub(super) fn read(table: &Table) -> Result<Read, FlightError> {
    let g = STANDARD_GRAVITY;
    let mut gaps = Vec::new();
    let t = table.time("Time")?;
    let body_frame = !table.has("Ax") && BODY_FRAME.iter().all(|c| table.has(c));
    let refuse = |message: String| FlightError::At {
        path: table.path.clone(),
        line: table.header_line,
        message,
    };
    let attitude = ["e0", "e1", "e2", "e3"];
    if body_frame && !attitude.iter().all(|c| table.has(c)) {
        return Err(refuse(format!(
            "RocketPy's body-frame accelerations (`Ax Body Frame` …) are the rocket's kinematic acceleration without gravity; the specific force its IMU reads needs the attitude to add gravity: export e0, e1, e2, e3 beside them (\"ax_body_frame\", \"ay_body_frame\", \"az_body_frame\", \"e0\", \"e1\", \"e2\", \"e3\", \"w1\", \"w2\", \"w3\"), or {EXPORT_HINT}"
        )));
    }
    if !body_frame && !table.has("Ax") {
        return Err(refuse(format!(
            "a RocketPy export without the accelerations (`Ax`, `Ay`, `Az`); {EXPORT_HINT}"
        )));
    }
    if !table.has("ω1") {
        return Err(refuse(format!(
            "a RocketPy export without the body rates (`ω1`, `ω2`, `ω3`); {EXPORT_HINT}"
        )));
    }
    let names = if body_frame {
        BODY_FRAME
    } else {
        ["Ax", "Ay", "Az"]
    };
    let a = table.read(&t, names, Quantity::Acceleration, &mut gaps)?;
    let e = table.read(&t, attitude, Quantity::Plain, &mut gaps)?;
    let w = table.read(&t, ["ω1", "ω2", "ω3"], Quantity::Rate, &mut gaps)?;
    let up = Vector3::new(0.0, 0.0, g);
    let force = (0..t.len())
        .map(|k| {
            let body_from_world = UnitQuaternion::from_quaternion(Quaternion::new(
                e[0][k], e[1][k], e[2][k], e[3][k],
            ))
            .inverse();
            let a = Vector3::new(a[0][k], a[1][k], a[2][k]);
            let f = if body_frame {
                a + body_from_world * up
            } else {
                body_from_world * (a + up)
            };
            Vector3::new(f.z, f.x, f.y)
        })
        .collect();
    let rate = (0..t.len())
        .map(|k| Vector3::new(w[2][k], w[0][k], w[1][k]))
        .collect();
    Ok(Read {
        format: Format::RocketPy,
        time_s: t,
        force,
        rate,
        gaps,
    })
}
