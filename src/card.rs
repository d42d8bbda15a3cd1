//! Stage 4 of the pipeline, the motion card (DIGEST §6: NI PCI-7356 in contoured-move
//! mode): it takes the set-point table, plays point k at k · `actual_interval_s` (the
//! thesis measured 10.12 ms for a commanded 10 ms), and interpolates between points,
//! with a cubic spline through the points (Catmull–Rom, from the `splines` crate) or
//! straight lines. Before the first point and after the last it holds them.
//!
//! The card's output is what the servos (simulated or real) are asked to follow.

use splines::{Interpolation as SplineKind, Key, Spline};

use crate::scenario::{Controller, Interpolation};
use crate::setpoints::SetpointTable;

/// The motion card loaded with one set-point table.
#[derive(Clone, Debug)]
pub struct Card {
    /// One spline per actuated joint [Δd1 Δd2 Δd3 θ1 θ2 θ3] over played time.
    splines: Vec<Spline<f64, f64>>,
    /// The interval the card really plays points at (s).
    pub actual_interval_s: f64,
    /// Number of points.
    pub points: usize,
    /// The last point, held after the table ends.
    last: [f64; 6],
}

impl Card {
    /// Loads `table` into a card that runs as `controller` says.
    ///
    /// The cubic's end segments are extended linearly (a Catmull–Rom spline needs a
    /// neighbour beyond each end), so the first and last segments take the chord's
    /// slope at their outer point.
    pub fn new(table: &SetpointTable, controller: &Controller) -> Self {
        let dt = controller.actual_interval_s;
        let n = table.points.len();
        let kind = match controller.interpolation {
            Interpolation::Cubic => SplineKind::CatmullRom,
            Interpolation::Linear => SplineKind::Linear,
        };
        let splines = (0..6)
            .map(|c| {
                let value = |k: usize| table.points[k][c];
                let mut keys: Vec<Key<f64, f64>> = (0..n)
                    .map(|k| Key::new(k as f64 * dt, value(k), kind))
                    .collect();
                if n >= 2 {
                    keys.insert(0, Key::new(-dt, 2.0 * value(0) - value(1), kind));
                    keys.push(Key::new(
                        n as f64 * dt,
                        2.0 * value(n - 1) - value(n - 2),
                        kind,
                    ));
                }
                Spline::from_vec(keys)
            })
            .collect();
        let last = table.points.last().copied().unwrap_or([0.0; 6]);
        Self {
            splines,
            actual_interval_s: dt,
            points: n,
            last,
        }
    }

    /// Time at which the card plays its last point (s).
    pub fn duration_s(&self) -> f64 {
        self.points.saturating_sub(1) as f64 * self.actual_interval_s
    }

    /// The set-point at `t_s` and its rate, the rate by a central difference of the
    /// card's output (one-sided at t = 0): what the servos follow, with feed-forward.
    pub fn setpoint_and_velocity(&self, t_s: f64) -> ([f64; 6], [f64; 6]) {
        const DIFF_S: f64 = 1e-6;
        let (ahead, behind) = (
            self.setpoint(t_s + DIFF_S),
            self.setpoint((t_s - DIFF_S).max(0.0)),
        );
        let span = t_s + DIFF_S - (t_s - DIFF_S).max(0.0);
        (
            self.setpoint(t_s),
            std::array::from_fn(|c| (ahead[c] - behind[c]) / span),
        )
    }

    /// The set-point the card outputs at `t_s` (changes from home: m, m, m, rad, rad, rad).
    pub fn setpoint(&self, t_s: f64) -> [f64; 6] {
        if t_s >= self.duration_s() {
            return self.last;
        }
        let t = t_s.max(0.0);
        let mut out = [0.0; 6];
        for (o, spline) in out.iter_mut().zip(&self.splines) {
            *o = spline.clamped_sample(t).unwrap_or(0.0);
        }
        out
    }
}
