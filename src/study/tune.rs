//! `twin tune`: the servos' acceleration feed-forward gains (and, on request, their PD
//! gains) that make the plate follow the card best on a scenario, within the actuators'
//! limits.
//!
//! The measure is the plate's tracking error: per physics step, the distance of the
//! simulated plate from where forward kinematics puts the card's set-point at that time
//! (angles weighed by the plate radius), less that distance at the first step (the
//! static sag of PD loops without an integrator under the rig's weight, which moves no
//! sensor), RMS over the run. It is the servos' share alone: the card's own clock and
//! interpolation are upstream of it. A
//! candidate that drives any actuator to its effort or velocity limit at any step is
//! refused. The search is argmin's Nelder–Mead over the acceleration gains (kg and
//! kg·m²) and, with the PD gains, their logarithms (a gain stays positive and is
//! searched by ratio, within [`PD_RANGE`] of the scenario's and with the damping ratio
//! kept, [`DAMPING_KEPT`]).

use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::Vector6;

use crate::model::{RigModel, kinematics};
use crate::physics::{self, SimRig};
use crate::pipeline::card::{Card, ServoGains};
use crate::pipeline::profile::Trajectory;
use crate::pipeline::setpoints::Plan;
use crate::scenario::Scenario;

/// What tuning found.
#[derive(Clone, Debug)]
pub struct Tuning {
    /// The scenario's gains.
    pub before: ServoGains,
    /// The gains found.
    pub after: ServoGains,
    /// Plate tracking error with the scenario's gains (m, RMS).
    pub before_rms_m: f64,
    /// With the gains found (m, RMS).
    pub after_rms_m: f64,
    /// Physics runs the search made.
    pub runs: usize,
}

/// How far the PD gains may move from the scenario's, as a factor either way: the
/// rapier servo is an implicit spring, stable at any stiffness, while a real loop's
/// bandwidth is bounded by its update rate, its encoders' noise and the rig's
/// resonances; twice the loop's frequency (four times the stiffness) at most.
pub const PD_RANGE: f64 = 4.0;
/// The damping ratio stays at least this fraction of the scenario's (0.5 of the
/// default 0.7): a search for tracking alone would trade damping for stiffness.
pub const DAMPING_KEPT: f64 = 0.5 / 0.7;

/// Most Nelder–Mead iterations: the feed-forward alone, and with the PD gains.
const ITERATIONS: [u64; 2] = [60, 200];
/// The search stops when the simplex's tracking errors spread less than this (m).
const SPREAD_M: f64 = 1e-9;

/// The scenario's run, ready to be played with any gains.
struct Problem<'a> {
    model: &'a RigModel,
    scenario: &'a Scenario,
    trajectory: Trajectory,
    card: Card,
    base: ServoGains,
    pd: bool,
    runs: std::sync::atomic::AtomicUsize,
    /// The actuated joints' names, in the card's order.
    joints: [String; 6],
}

impl Problem<'_> {
    /// The gains a parameter vector stands for; `None` for a negative feed-forward or
    /// PD gains outside their range ([`PD_RANGE`], [`DAMPING_KEPT`]).
    fn gains(&self, p: &[f64]) -> Option<ServoGains> {
        if p[0] < 0.0 || p[1] < 0.0 {
            return None;
        }
        if self.pd {
            let ratio_ok = p[2..6].iter().all(|v| v.abs() <= PD_RANGE.ln());
            // ζ ∝ Kd / √Kp: its ratio to the scenario's, for each joint kind.
            let damping = |kp: f64, kd: f64| (kd - 0.5 * kp).exp();
            if !ratio_ok || damping(p[2], p[3]) < DAMPING_KEPT || damping(p[4], p[5]) < DAMPING_KEPT
            {
                return None;
            }
        }
        let mut g = self.base;
        g.prismatic_ka_n_s2_m = p[0];
        g.revolute_ka_nm_s2_rad = p[1];
        if self.pd {
            g.prismatic_kp_n_m = self.base.prismatic_kp_n_m * p[2].exp();
            g.prismatic_kd_n_s_m = self.base.prismatic_kd_n_s_m * p[3].exp();
            g.revolute_kp_nm_rad = self.base.revolute_kp_nm_rad * p[4].exp();
            g.revolute_kd_nm_s_rad = self.base.revolute_kd_nm_s_rad * p[5].exp();
        }
        Some(g)
    }

    /// The plate's tracking error with `gains` (m, RMS), or why the run is refused.
    fn tracking_rms_m(&self, gains: ServoGains) -> Result<f64, String> {
        self.runs.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let mut options = self.scenario.simulation;
        options.gains = gains;
        let start = self.trajectory.samples[0].pose;
        let mut rig = SimRig::new(self.model, &start, options).map_err(|e| e.to_string())?;
        let run = physics::simulate(&mut rig, &self.card, self.scenario.profile.duration_s);
        if let Some(e) = run.error {
            return Err(e.to_string());
        }
        let g = &self.model.geometry;
        let home = kinematics::inverse(g, &g.home).q();
        let radius = g.characteristic_length_m;
        let mut guess = start;
        let mut sum = 0.0;
        let mut sag = None;
        for s in &run.samples {
            if let Some(c) =
                (0..6).find(|&c| s.report.effort_saturated[c] || s.report.velocity_saturated[c])
            {
                return Err(format!(
                    "{} at its limit at t = {:.3} s",
                    self.joints[c], s.time_s
                ));
            }
            let q = home + Vector6::from(s.setpoint);
            let want = kinematics::forward(g, &q, &guess)
                .map_err(|e| format!("the card's set-point at t = {:.3} s: {e}", s.time_s))?
                .pose;
            guess = want;
            let error = s.plate.to_vector() - want.to_vector();
            let d = error - *sag.get_or_insert(error);
            sum += d.fixed_rows::<3>(0).norm_squared()
                + radius * radius * d.fixed_rows::<3>(3).norm_squared();
        }
        Ok((sum / run.samples.len().max(1) as f64).sqrt())
    }
}

impl CostFunction for Problem<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self
            .gains(p)
            .and_then(|g| self.tracking_rms_m(g).ok())
            .unwrap_or(f64::INFINITY))
    }
}

/// Tunes the servos of `scenario`, whose `trajectory` stages 1–3 planned as `plan` (and
/// found safe): the acceleration feed-forward gains, and the PD gains too with `pd`,
/// starting from the scenario's own.
pub fn tune(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: Trajectory,
    plan: &Plan,
    pd: bool,
) -> Result<Tuning, String> {
    let card = scenario.card(model, &trajectory, &plan.setpoints);
    let base = scenario.simulation.gains;
    let problem = Problem {
        model,
        scenario,
        trajectory,
        card,
        base,
        pd,
        runs: std::sync::atomic::AtomicUsize::new(0),
        joints: plan.setpoints.joints.clone(),
    };
    let before_rms_m = problem
        .tracking_rms_m(base)
        .map_err(|e| format!("with the scenario's own gains: {e}"))?;
    // The start and one step along each parameter: 1 kg, 0.1 kg·m², a third of a gain.
    let start = if pd {
        vec![
            base.prismatic_ka_n_s2_m,
            base.revolute_ka_nm_s2_rad,
            0.0,
            0.0,
            0.0,
            0.0,
        ]
    } else {
        vec![base.prismatic_ka_n_s2_m, base.revolute_ka_nm_s2_rad]
    };
    let steps = [1.0, 0.1, 0.3, 0.3, 0.3, 0.3];
    let mut simplex = vec![start.clone()];
    for k in 0..start.len() {
        let mut p = start.clone();
        p[k] += steps[k];
        simplex.push(p);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(SPREAD_M)
        .map_err(|e| e.to_string())?;
    let result = Executor::new(problem, solver)
        .configure(|state| state.max_iters(ITERATIONS[usize::from(pd)]))
        .run()
        .map_err(|e| e.to_string())?;
    let state = result.state();
    let best = state.get_best_param().cloned().unwrap_or(start);
    let problem = &result
        .problem
        .problem
        .as_ref()
        .ok_or("the search lost its problem")?;
    let after = problem.gains(&best).unwrap_or(base);
    let after_rms_m = state.get_best_cost().min(before_rms_m);
    let after = if after_rms_m < before_rms_m {
        after
    } else {
        base
    };
    Ok(Tuning {
        before: base,
        after,
        before_rms_m,
        after_rms_m,
        runs: problem.runs.load(std::sync::atomic::Ordering::Relaxed),
    })
}
