//! Halved steps about the card's corners (issue #25): where the servos' velocity
//! feed-forward steps, the plate's acceleration jumps and then runs a fast transient
//! that a 1 ms step and a sensor holding a line between its ends both miss (measured
//! against MuJoCo: the physics at 0.1 ms read through a 1 ms hold still left 3.8 mm/s²
//! on ay at the designed test's stop, the physics and the hold at 0.5 ms 1.2). Before
//! the card's last point, the Catmull–Rom's end segment bends the plate's acceleration
//! more than the step's error carries (ay 9.8 mm/s² off over the whole segment at 1 ms,
//! 2.0 at 0.5 ms). So the steps within one card interval on either side of a corner
//! are taken in two halves, each read ([`super::StepReport::within`]).
//!
//! rapier's step is symplectic Euler: a velocity is that of half a step before the
//! positions, so a step of another length first moves the velocities by the half
//! steps' difference, with the generalized accelerations of the last two steps'
//! windows carried to the middle of the move ([`SimRig::resize_step`]). The windows
//! then tile time as they do at one length.

use super::{SimRig, StepLength};
use crate::pipeline::card::Card;

/// Within this of a card's point (s), a time is the point's.
const POINT_S: f64 = 1e-9;
/// The span about a point that [`Card::corner_in`] is asked for its corner (s).
const QUERY_S: f64 = 1e-6;
/// At rest, every generalized velocity is below this (m/s, rad/s) ...
const REST_SPEED: f64 = 1e-10;
/// ... and every generalized acceleration below this (m/s², rad/s²): a plate
/// drifting at it would move 1e-12 m in the 10 ms of a card point.
const REST_ACCEL: f64 = 1e-8;

impl StepLength {
    /// Steps of `dt_s`, no corner yet.
    pub(super) fn new(dt_s: f64) -> Self {
        Self {
            now_s: dt_s,
            halved_from_s: f64::INFINITY,
            halved_until_s: f64::NEG_INFINITY,
            next_point: 0,
            windows: [(f64::NEG_INFINITY, Vec::new()), (0.0, Vec::new())],
            before: Vec::new(),
        }
    }
}

impl SimRig {
    /// Whether the step from the rig's time follows `card` in two halves: if it starts
    /// within one card interval on either side of a corner of the card where an effort
    /// jumps ([`SimRig::jumps`]). Only with one substep a step
    /// (rapier's substeps hold the law over the step).
    pub(super) fn halves_step(&mut self, card: &Card) -> bool {
        if self.options.solver_iterations != 1 {
            return false;
        }
        let (t, dt, interval) = (self.time_s, self.options.dt_s, card.actual_interval_s);
        // The card's points up to one interval past the step's end, each looked at once.
        while self.length.next_point < card.points {
            let at = self.length.next_point as f64 * interval;
            if at >= t + dt + interval {
                break;
            }
            self.length.next_point += 1;
            let Some(corner) = card.corner_in(at - QUERY_S, at + QUERY_S) else {
                continue;
            };
            if self.jumps(&self.effort_jump(&corner)) {
                self.length.halved_from_s = self.length.halved_from_s.min(at - interval);
                self.length.halved_until_s = at + interval;
            }
        }
        if t >= self.length.halved_until_s - POINT_S {
            self.length.halved_from_s = f64::INFINITY;
        }
        t >= self.length.halved_from_s - POINT_S && t < self.length.halved_until_s - POINT_S
    }

    /// Restarts the rig's clock at zero, the instants it keeps with it.
    pub(super) fn restart_clock(&mut self) {
        let shift = self.time_s;
        if let Some((_, _, at)) = &mut self.last_residual {
            *at -= shift;
        }
        if let Some((_, at)) = &mut self.last_joint_accel {
            *at -= shift;
        }
        self.length.halved_from_s -= shift;
        self.length.halved_until_s -= shift;
        for (at, _) in &mut self.length.windows {
            *at -= shift;
        }
        self.time_s = 0.0;
    }

    /// Makes the next steps `step_s` long: rapier's velocities, half the last step
    /// before its end, are moved to half this step before its start by the
    /// generalized acceleration there, carried on from the last two windows'.
    pub(super) fn resize_step(&mut self, step_s: f64) {
        let from = self.length.now_s;
        if step_s == from {
            return;
        }
        let shift = 0.5 * (from - step_s);
        let at = self.time_s - 0.25 * (from + step_s);
        let [(t0, a0), (t1, a1)] = &self.length.windows;
        let carried = |k: usize| -> f64 {
            match (a0.get(k), a1.get(k)) {
                (Some(a0), Some(a1)) if t1 > t0 => a1 + (a1 - a0) * (at - t1) / (t1 - t0),
                (_, Some(a1)) => *a1,
                _ => 0.0,
            }
        };
        let mut k = 0;
        for handle in &self.multibodies {
            if let Some((mb, _)) = self.world.multibody_joints.get_mut(*handle) {
                for v in mb.generalized_velocity_mut().iter_mut() {
                    *v += shift * carried(k);
                    k += 1;
                }
            }
        }
        self.length.now_s = step_s;
        self.world.integration_parameters.dt = step_s;
    }

    /// Whether the last step left the rig at rest: every generalized velocity at its
    /// start and acceleration over it below [`REST_SPEED`] and [`REST_ACCEL`]. The
    /// shipped rig settling on the mixed test's first point gets there after 0.27 s of
    /// its 0.5 s; the steps after it change the record by less than the record shows.
    pub(super) fn at_rest(&self) -> bool {
        let below = |x: &[f64], limit: f64| x.iter().all(|v| v.abs() < limit);
        below(&self.length.before, REST_SPEED) && below(&self.length.windows[1].1, REST_ACCEL)
    }

    /// The generalized velocities now, all the multibodies' in turn, into `out`.
    fn generalized_velocities(&self, out: &mut Vec<f64>) {
        out.clear();
        for handle in &self.multibodies {
            if let Some((mb, _)) = self.world.multibody_joints.get(*handle) {
                out.extend(mb.generalized_velocity().iter());
            }
        }
    }

    /// Before rapier's step: keeps the velocities at its start.
    pub(super) fn window_opens(&mut self) {
        let mut before = std::mem::take(&mut self.length.before);
        self.generalized_velocities(&mut before);
        self.length.before = before;
    }

    /// After rapier's step: its impulse window's generalized acceleration, and the
    /// window's `middle` (s).
    pub(super) fn window_closes(&mut self, middle: f64) {
        let step = self.length.now_s;
        self.length.windows.swap(0, 1);
        let mut after = std::mem::take(&mut self.length.windows[1].1);
        self.generalized_velocities(&mut after);
        for (a, v0) in after.iter_mut().zip(&self.length.before) {
            *a = (*a - v0) / step;
        }
        self.length.windows[1] = (middle, after);
    }
}
