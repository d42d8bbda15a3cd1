//! OpenRocket's CSV export read in body axes (see the module's notes in
//! [`crate::flight`]).

use std::f64::consts::PI;

use nalgebra::Vector3;

use super::reading::{FlightError, Format, Read};
use super::table::{Quantity, Table};
use crate::units::STANDARD_GRAVITY;

/// OpenRocket: the body-frame specific force from the vertical and lateral
/// accelerations and the zenith angle (see the module's notes).
pub(super) fn read(table: &Table) -> Result<Read, FlightError> {
    let g = STANDARD_GRAVITY;
    let mut gaps = Vec::new();
    let t = table.time("Time")?;
    let [a_v, a_l] = table.read(
        &t,
        ["Vertical acceleration", "Lateral acceleration"],
        Quantity::Acceleration,
        &mut gaps,
    )?;
    let [zenith] = table.read(
        &t,
        ["Vertical orientation (zenith)"],
        Quantity::Angle,
        &mut gaps,
    )?;
    let [roll, pitch, yaw] = table.read(
        &t,
        ["Roll rate", "Pitch rate", "Yaw rate"],
        Quantity::Rate,
        &mut gaps,
    )?;
    let force = (0..t.len())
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
    let rate = (0..t.len())
        .map(|k| Vector3::new(roll[k], pitch[k], yaw[k]))
        .collect();
    Ok(Read {
        format: Format::OpenRocket,
        time_s: t,
        force,
        rate,
        gaps,
    })
}
