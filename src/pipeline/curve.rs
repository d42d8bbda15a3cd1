//! The motion card's curve through its points: the `splines` crate's Catmull–Rom or
//! straight lines, or a C² cubic spline (`ndarray-interp`), over played time, six
//! joints at a time.

use ndarray::{Array1, Array2, Ix2, OwnedRepr};
use ndarray_interp::interp1d::cubic_spline::{
    BoundaryCondition, CubicSpline, CubicSplineStrategy, RowBoundary, SingleBoundary,
};
use ndarray_interp::interp1d::{Interp1D, Interp1DBuilder};
use splines::{Interpolate, Interpolation as SplineKind, Key, Spline};

use serde::Deserialize;

use super::setpoints::SetpointTable;

/// The motion card's interpolation between buffered contour points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// A cubic (Catmull–Rom) spline through the points: continuous velocity, but an
    /// acceleration that is linear in each interval and jumps at every point.
    Cubic,
    /// A C² cubic spline through the points (continuous acceleration), the card
    /// starting from rest (zero slope at the first point, which the card held) and
    /// not-a-knot at the last: what a contouring that splines its whole buffer gives.
    C2Cubic,
    /// Straight lines between points.
    Linear,
}

/// A C² cubic spline over time through rows of six values.
type C2Spline =
    Interp1D<OwnedRepr<f64>, OwnedRepr<f64>, Ix2, CubicSplineStrategy<OwnedRepr<f64>, Ix2>>;

/// How the card joins its points, per actuated joint over played time.
#[derive(Clone, Debug)]
pub(super) enum Curve {
    /// The `splines` crate's Catmull–Rom or linear keys, the six joints in one spline.
    Keys(Spline<f64, Joints>),
    /// One C² cubic spline through all six columns (`ndarray-interp`; shared, as the
    /// crate's interpolator is not `Clone`).
    C2(std::sync::Arc<C2Spline>),
}

impl Curve {
    /// The curve `interpolation` draws through `table`'s points at k · `dt`; where a
    /// C² spline has fewer than three points, straight lines.
    pub(super) fn new(table: &SetpointTable, dt: f64, interpolation: Interpolation) -> Self {
        match interpolation {
            Interpolation::C2Cubic if table.points.len() >= 3 => {
                Curve::C2(std::sync::Arc::new(c2_spline(table, dt)))
            }
            Interpolation::Linear | Interpolation::C2Cubic => {
                Curve::Keys(key_spline(table, dt, SplineKind::Linear))
            }
            Interpolation::Cubic => Curve::Keys(key_spline(table, dt, SplineKind::CatmullRom)),
        }
    }

    /// The six joints' values at `t` (s) within the points (zero where the curve has
    /// none there).
    pub(super) fn at(&self, t: f64) -> [f64; 6] {
        match self {
            Curve::Keys(spline) => spline.clamped_sample(t).map_or([0.0; 6], |j| j.0),
            Curve::C2(spline) => {
                let mut out = [0.0; 6];
                if let Ok(row) = spline.interp(t) {
                    for (o, v) in out.iter_mut().zip(row.iter()) {
                        *o = *v;
                    }
                }
                out
            }
        }
    }
}

/// The six joints at one key, interpolated as the `splines` crate interpolates one
/// `f64` each (every method hands each joint to the crate's own `f64` one, so the
/// values are its to the last bit), so that one search of the keys serves all six: it
/// was a tenth of the physics step when each joint had its own spline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Joints([f64; 6]);

impl Joints {
    fn each(f: impl Fn(usize) -> f64) -> Self {
        Self(std::array::from_fn(f))
    }
}

impl Interpolate<f64> for Joints {
    fn step(t: f64, threshold: f64, a: Self, b: Self) -> Self {
        Self::each(|c| f64::step(t, threshold, a.0[c], b.0[c]))
    }

    fn lerp(t: f64, a: Self, b: Self) -> Self {
        Self::each(|c| f64::lerp(t, a.0[c], b.0[c]))
    }

    fn cosine(t: f64, a: Self, b: Self) -> Self {
        Self::each(|c| f64::cosine(t, a.0[c], b.0[c]))
    }

    fn cubic_hermite(
        t: f64,
        x: (f64, Self),
        a: (f64, Self),
        b: (f64, Self),
        y: (f64, Self),
    ) -> Self {
        let at = |k: (f64, Self), c: usize| (k.0, k.1.0[c]);
        Self::each(|c| f64::cubic_hermite(t, at(x, c), at(a, c), at(b, c), at(y, c)))
    }

    fn quadratic_bezier(t: f64, a: Self, u: Self, b: Self) -> Self {
        Self::each(|c| f64::quadratic_bezier(t, a.0[c], u.0[c], b.0[c]))
    }

    fn cubic_bezier(t: f64, a: Self, u: Self, v: Self, b: Self) -> Self {
        Self::each(|c| f64::cubic_bezier(t, a.0[c], u.0[c], v.0[c], b.0[c]))
    }

    fn cubic_bezier_mirrored(t: f64, a: Self, u: Self, v: Self, b: Self) -> Self {
        Self::each(|c| f64::cubic_bezier_mirrored(t, a.0[c], u.0[c], v.0[c], b.0[c]))
    }
}

/// One `splines` spline of the six joints through the points at k · `dt`, with a
/// point beyond each end on the chord's extension.
fn key_spline(
    table: &SetpointTable,
    dt: f64,
    kind: SplineKind<f64, Joints>,
) -> Spline<f64, Joints> {
    let n = table.points.len();
    let value = |k: usize| Joints(table.points[k]);
    let mut keys: Vec<Key<f64, Joints>> = (0..n)
        .map(|k| Key::new(k as f64 * dt, value(k), kind))
        .collect();
    if n >= 2 {
        let beyond = |end: usize, next: usize| {
            Joints::each(|c| 2.0 * table.points[end][c] - table.points[next][c])
        };
        keys.insert(0, Key::new(-dt, beyond(0, 1), kind));
        keys.push(Key::new(n as f64 * dt, beyond(n - 1, n - 2), kind));
    }
    Spline::from_vec(keys)
}

/// The C² cubic spline through the points at k · `dt` (at least three), zero slope at
/// the first point and not-a-knot at the last.
fn c2_spline(table: &SetpointTable, dt: f64) -> C2Spline {
    let n = table.points.len();
    let data = Array2::from_shape_fn((n, 6), |(k, c)| table.points[k][c]);
    let x = Array1::from_shape_fn(n, |k| k as f64 * dt);
    let boundary = BoundaryCondition::Individual(Array2::from_elem(
        (1, 6),
        RowBoundary::Mixed {
            left: SingleBoundary::Clamped,
            right: SingleBoundary::NotAKnot,
        },
    ));
    Interp1DBuilder::new(data)
        .x(x)
        .strategy(CubicSpline::new().boundary(boundary))
        .build()
        .expect("at least three points at increasing times")
}
