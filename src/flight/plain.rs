//! A plain CSV of body-frame specific force and rates, the rocket's axis as declared.

use nalgebra::Vector3;

use super::reading::{
    BOOST_G, BOOST_S, FlightError, Format, PAD_S, PAD_TOLERANCE, Read, RocketAxis,
};
use super::table::{Quantity, Table};
use crate::units::STANDARD_GRAVITY;

/// Plain: body-frame columns with `rocket_axis` along the rocket, checked on the pad.
pub(super) fn read(table: &Table, rocket_axis: RocketAxis) -> Result<Read, FlightError> {
    let mut gaps = Vec::new();
    let t = table.time("time")?;
    let f = table.read(&t, ["fx", "fy", "fz"], Quantity::Acceleration, &mut gaps)?;
    let w = table.read(&t, ["wx", "wy", "wz"], Quantity::Rate, &mut gaps)?;
    let file_f: Vec<Vector3<f64>> = (0..t.len())
        .map(|k| Vector3::new(f[0][k], f[1][k], f[2][k]))
        .collect();
    check_pad(table, &t, &file_f, rocket_axis)?;
    check_boost(table, &t, &file_f, rocket_axis)?;
    let force = file_f.iter().map(|v| rocket_axis.to_body(v)).collect();
    let rate = (0..t.len())
        .map(|k| rocket_axis.to_body(&Vector3::new(w[0][k], w[1][k], w[2][k])))
        .collect();
    Ok(Read {
        format: Format::Plain,
        time_s: t,
        force,
        rate,
        gaps,
    })
}

/// A plain file must begin with the rocket at rest on the pad (its first rows, up to
/// [`PAD_S`], at 1 g within [`PAD_TOLERANCE`]), their mean 1 g along the declared axis:
/// otherwise the file is refused saying where the 1 g is.
pub(super) fn check_pad(
    table: &Table,
    t: &[f64],
    f: &[Vector3<f64>],
    axis: RocketAxis,
) -> Result<(), FlightError> {
    let g = STANDARD_GRAVITY;
    let at_rest = |k: usize| ((f[k].norm() - g) / g).abs() <= PAD_TOLERANCE;
    let n = (0..t.len())
        .take_while(|&k| t[k] <= t[0] + PAD_S && at_rest(k))
        .count();
    let fail = |message: String| FlightError::At {
        path: table.path.clone(),
        line: table.rows[0].line,
        message,
    };
    if n == 0 {
        return Err(fail(format!(
            "the first row reads |f| = {:.3} g, not the 1 g of a rocket at rest on the pad; a plain flight must begin on the pad, where its 1 g shows which axis runs along the rocket",
            f[0].norm() / g
        )));
    }
    let mean = f[..n].iter().sum::<Vector3<f64>>() / n as f64;
    let rest = format!("the first {n} rows, {:.2} s at rest", t[n - 1] - t[0]);
    let along = axis.sign * mean[axis.index];
    if along >= (1.0 - PAD_TOLERANCE) * mean.norm() {
        return Ok(());
    }
    let (found, value) = dominant_axis(&mean);
    Err(fail(format!(
        "the pad reading ({rest}) is {:.3} g on {found}, {:.3} g on the axis declared along the rocket ({axis}); declare the rocket's axis with --rocket-axis {}",
        value.abs() / g,
        along / g,
        found.to_string().trim_start_matches('+')
    )))
}

/// A plain file's boost must push along the axis declared along the rocket: a motor's
/// thrust presses the sensor toward the nose, so where the specific force is at least
/// [`BOOST_G`] for [`BOOST_S`] or longer in all, its mean points along the declared
/// axis. A boost against it, with the pad's 1 g along it (the pad check passed), is a
/// file whose gravity has the wrong sign: refused, naming the axis the boost is on, so
/// that the flight is not played mirrored.
pub(super) fn check_boost(
    table: &Table,
    t: &[f64],
    f: &[Vector3<f64>],
    axis: RocketAxis,
) -> Result<(), FlightError> {
    let g = STANDARD_GRAVITY;
    let boost: Vec<usize> = (0..t.len())
        .filter(|&k| f[k].norm() >= BOOST_G * g)
        .collect();
    let step = |k: usize| t[(k + 1).min(t.len() - 1)] - t[k.saturating_sub(1)];
    let duration: f64 = boost.iter().map(|&k| step(k) / 2.0).sum();
    let Some(&first) = boost.first() else {
        return Ok(());
    };
    if duration < BOOST_S {
        return Ok(());
    }
    let mean = boost.iter().map(|&k| f[k]).sum::<Vector3<f64>>() / boost.len() as f64;
    if axis.sign * mean[axis.index] > 0.0 {
        return Ok(());
    }
    let (on, value) = dominant_axis(&mean);
    Err(FlightError::At {
        path: table.path.clone(),
        line: table.rows[first].line,
        message: format!(
            "the boost ({duration:.2} s at |f| ≥ {BOOST_G} g from t = {} s, mean {:.1} m/s² along {on}) pushes against the axis declared along the rocket ({axis}), on which the pad reads +1 g; an accelerometer reads both the pad's 1 g and the thrust toward the nose, so this file's gravity has the wrong sign (RocketPy 1.13.0's Accelerometer with consider_gravity=True adds gravity instead of subtracting it); played, the flight would be mirrored. Rehearse the flight's own export instead ({})",
            t[first],
            value.abs(),
            super::rocketpy::EXPORT_HINT
        ),
    })
}

/// The axis a vector points along most, signed, and its component there.
fn dominant_axis(v: &Vector3<f64>) -> (RocketAxis, f64) {
    let index = v.iamax();
    (
        RocketAxis {
            index,
            sign: v[index].signum(),
        },
        v[index],
    )
}
