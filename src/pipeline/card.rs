//! Stage 4 of the pipeline, the motion card (DIGEST §6: NI PCI-7356 in contoured-move
//! mode): it takes the set-point table, plays point k at k · `actual_interval_s` (the
//! thesis measured 10.12 ms for a commanded 10 ms), and interpolates between points:
//! a Catmull–Rom cubic (the `splines` crate), a C² cubic spline (`ndarray-interp`), or
//! straight lines. Before the first point and after the last it holds them.
//!
//! The card's output is what the servos (simulated or real) are asked to follow, with
//! the feed-forward efforts loaded beside the points ([`Card::with_feedforward`]).

use serde::Deserialize;

use super::curve::Curve;
pub use super::curve::Interpolation;
use super::feedforward;
use super::profile::Trajectory;
use super::setpoints::SetpointTable;
use crate::config::{self, Invalid};
use crate::model::{RigModel, kinematics};

/// The motion controller (DIGEST §6, stage 4: NI PCI-7356 in contoured-move mode).
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Interval the card is commanded with (s).
    pub contour_interval_s: f64,
    /// Interval the card really plays the points at (s).
    pub actual_interval_s: f64,
    /// Interpolation between points.
    pub interpolation: Interpolation,
    /// The table is planned for the interval the card really plays (`retime`): point k
    /// is the pose at k · `actual_interval_s`, so the card, slow as it is, plays the
    /// profile on time.
    pub retime: bool,
    /// The servos add the rig's own inverse dynamics along the plan
    /// ([`crate::pipeline::feedforward`]) to their force (`servo.model_feedforward`).
    pub model_feedforward: bool,
}

impl Controller {
    /// The interval the set-point table is planned at: the actual one when re-timed,
    /// else the commanded one.
    pub fn planning_interval_s(&self) -> f64 {
        if self.retime {
            self.actual_interval_s
        } else {
            self.contour_interval_s
        }
    }
}

/// The gains of the card's six servo loops: PD on position, with the set-point's
/// velocity as feed-forward in the D term and its acceleration times `*_ka` as
/// acceleration feed-forward (the card family's Kvff and Aff terms); the physics twin
/// applies them at each actuator ([`crate::physics::SimRig::step`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ServoGains {
    /// Prismatic stiffness (N/m) (default 47 600: a 20 Hz loop on 3 kg).
    pub prismatic_kp_n_m: f64,
    /// Prismatic damping (N·s/m) (default 530: ζ = 0.7).
    pub prismatic_kd_n_s_m: f64,
    /// Revolute stiffness (N·m/rad) (default 12 700: a 20 Hz loop on 0.8 kg·m²).
    pub revolute_kp_nm_rad: f64,
    /// Revolute damping (N·m·s/rad) (default 140: ζ = 0.7).
    pub revolute_kd_nm_s_rad: f64,
    /// Prismatic acceleration feed-forward (N per m/s²: an effective mass) (default 0).
    pub prismatic_ka_n_s2_m: f64,
    /// Revolute acceleration feed-forward (N·m per rad/s²: an effective inertia)
    /// (default 0).
    pub revolute_ka_nm_s2_rad: f64,
}

impl ServoGains {
    /// A joint's (Kp, Kd, Ka): the prismatic gains or the revolute ones.
    pub fn of_joint(&self, prismatic: bool) -> (f64, f64, f64) {
        if prismatic {
            (
                self.prismatic_kp_n_m,
                self.prismatic_kd_n_s_m,
                self.prismatic_ka_n_s2_m,
            )
        } else {
            (
                self.revolute_kp_nm_rad,
                self.revolute_kd_nm_s_rad,
                self.revolute_ka_nm_s2_rad,
            )
        }
    }

    /// Each actuator's (Kp, Kd, Ka) in the order [d1 d2 d3 θ1 θ2 θ3].
    pub fn per_actuator(&self) -> [(f64, f64, f64); 6] {
        std::array::from_fn(|c| self.of_joint(c < 3))
    }
}

impl Default for ServoGains {
    fn default() -> Self {
        Self {
            prismatic_kp_n_m: 47_600.0,
            prismatic_kd_n_s_m: 530.0,
            revolute_kp_nm_rad: 12_700.0,
            revolute_kd_nm_s_rad: 140.0,
            prismatic_ka_n_s2_m: 0.0,
            revolute_ka_nm_s2_rad: 0.0,
        }
    }
}

/// `[controller]`: the card's intervals, interpolation and `[controller.servo]` gains.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerToml {
    #[serde(default = "default_contour_interval_ms")]
    contour_interval_ms: f64,
    actual_interval_ms: Option<f64>,
    #[serde(default = "default_interpolation")]
    interpolation: Interpolation,
    #[serde(default)]
    retime: bool,
    #[serde(default)]
    servo: ServoToml,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ServoToml {
    prismatic_kp_n_m: Option<f64>,
    prismatic_kd_n_s_m: Option<f64>,
    revolute_kp_nm_rad: Option<f64>,
    revolute_kd_nm_s_rad: Option<f64>,
    prismatic_ka_n_s2_m: Option<f64>,
    revolute_ka_nm_s2_rad: Option<f64>,
    #[serde(default)]
    model_feedforward: bool,
}

impl Default for ControllerToml {
    fn default() -> Self {
        Self {
            contour_interval_ms: default_contour_interval_ms(),
            actual_interval_ms: None,
            retime: false,
            servo: ServoToml::default(),
            interpolation: default_interpolation(),
        }
    }
}

fn default_contour_interval_ms() -> f64 {
    10.0
}

fn default_interpolation() -> Interpolation {
    Interpolation::Cubic
}

impl ControllerToml {
    /// The commanded contour interval as written (ms), for messages.
    pub fn contour_interval_ms(&self) -> f64 {
        self.contour_interval_ms
    }

    /// The card: intervals > 0, the actual one as commanded unless given.
    pub fn controller(&self) -> Result<Controller, Invalid> {
        let contour_interval_s =
            config::positive("contour_interval_ms", self.contour_interval_ms)? * 1e-3;
        let actual_interval_s = match self.actual_interval_ms {
            Some(v) => config::positive("actual_interval_ms", v)? * 1e-3,
            None => contour_interval_s,
        };
        Ok(Controller {
            contour_interval_s,
            actual_interval_s,
            interpolation: self.interpolation,
            retime: self.retime,
            model_feedforward: self.servo.model_feedforward,
        })
    }

    /// The servo gains: each PD gain > 0 (a servo without stiffness or damping does not
    /// hold the rig), each feed-forward gain ≥ 0, [`ServoGains::default`] where not
    /// given.
    pub fn servo_gains(&self) -> Result<ServoGains, Invalid> {
        let d = ServoGains::default();
        let s = &self.servo;
        let gain = |key: &str, v: Option<f64>, default: f64| {
            v.map_or(Ok(default), |v| config::positive(key, v))
                .map_err(|e| e.under("servo"))
        };
        let feedforward = |key: &str, v: Option<f64>| {
            v.map_or(Ok(0.0), |v| config::non_negative(key, v))
                .map_err(|e| e.under("servo"))
        };
        Ok(ServoGains {
            prismatic_kp_n_m: gain("prismatic_kp_n_m", s.prismatic_kp_n_m, d.prismatic_kp_n_m)?,
            prismatic_kd_n_s_m: gain(
                "prismatic_kd_n_s_m",
                s.prismatic_kd_n_s_m,
                d.prismatic_kd_n_s_m,
            )?,
            revolute_kp_nm_rad: gain(
                "revolute_kp_nm_rad",
                s.revolute_kp_nm_rad,
                d.revolute_kp_nm_rad,
            )?,
            revolute_kd_nm_s_rad: gain(
                "revolute_kd_nm_s_rad",
                s.revolute_kd_nm_s_rad,
                d.revolute_kd_nm_s_rad,
            )?,
            prismatic_ka_n_s2_m: feedforward("prismatic_ka_n_s2_m", s.prismatic_ka_n_s2_m)?,
            revolute_ka_nm_s2_rad: feedforward("revolute_ka_nm_s2_rad", s.revolute_ka_nm_s2_rad)?,
        })
    }
}

/// The motion card loaded with one set-point table.
#[derive(Clone, Debug)]
pub struct Card {
    curve: Curve,
    /// The interval the card really plays points at (s).
    pub actual_interval_s: f64,
    /// Number of points.
    pub points: usize,
    /// The first point, held before the table starts.
    first: [f64; 6],
    /// The last point, held after the table ends.
    last: [f64; 6],
    /// Feed-forward effort per point (N, N·m), linear between points; empty for none.
    feedforward: Vec<[f64; 6]>,
    /// The feed-forward effort that holds the first point at rest (N, N·m).
    holding: [f64; 6],
}

impl Card {
    /// Loads `table` into a card that runs as `controller` says.
    ///
    /// The Catmull–Rom's end segments are extended linearly (it needs a neighbour
    /// beyond each end), so the first and last segments take the chord's slope at
    /// their outer point.
    pub fn new(table: &SetpointTable, controller: &Controller) -> Self {
        let dt = controller.actual_interval_s;
        let n = table.points.len();
        let curve = Curve::new(table, dt, controller.interpolation);
        let last = table.points.last().copied().unwrap_or([0.0; 6]);
        Self {
            first: table.points.first().copied().unwrap_or([0.0; 6]),
            curve,
            actual_interval_s: dt,
            points: n,
            last,
            feedforward: Vec::new(),
            holding: [0.0; 6],
        }
    }

    /// Loads `table`, planned from `trajectory`, into the card `controller` describes,
    /// with the rig's own inverse dynamics at every point as played when the
    /// controller asks for the model feed-forward
    /// ([`feedforward::model_efforts`]): point k is played at k · `actual_interval_s`
    /// and is the pose at k · `table.interval_s` of the profile, so the efforts are for
    /// the profile at the pace the card really plays it. Where the model is singular
    /// the point has none.
    pub fn load(
        model: &RigModel,
        trajectory: &Trajectory,
        table: &SetpointTable,
        controller: &Controller,
        gravity_z_m_s2: f64,
    ) -> Self {
        let card = Self::new(table, controller);
        if !controller.model_feedforward {
            return card;
        }
        let pace = table.interval_s / controller.actual_interval_s;
        let pose_at = |t: f64| trajectory.pose_at(t * pace);
        let times: Vec<f64> = (0..table.points.len())
            .map(|k| k as f64 * controller.actual_interval_s)
            .collect();
        let efforts = feedforward::model_efforts(model, &pose_at, &times, gravity_z_m_s2)
            .into_iter()
            .map(|e| e.unwrap_or([0.0; 6]))
            .collect();
        let start = crate::model::Pose::from_vector(&trajectory.pose_at(0.0));
        let holding = kinematics::static_actuator_forces(model, &start, gravity_z_m_s2)
            .map_or([0.0; 6], |f| std::array::from_fn(|c| f[c]));
        Self {
            holding,
            ..card.with_feedforward(efforts)
        }
    }

    /// The feed-forward effort that holds the first point at rest, before the card
    /// starts (N, N·m): the model's static efforts with the model feed-forward, else
    /// zero.
    pub fn holding(&self) -> [f64; 6] {
        self.holding
    }

    /// The card with `efforts` (one per point, N and N·m) added to the servos' force as
    /// the points are played, linear between them and held after the last.
    pub fn with_feedforward(mut self, efforts: Vec<[f64; 6]>) -> Self {
        self.feedforward = efforts;
        self
    }

    /// The feed-forward effort loaded with each point (N, N·m); empty without one.
    pub fn feedforward_points(&self) -> &[[f64; 6]] {
        &self.feedforward
    }

    /// The feed-forward effort at `t_s` (N, N·m): zero without one.
    pub fn feedforward(&self, t_s: f64) -> [f64; 6] {
        let n = self.feedforward.len();
        if n == 0 {
            return [0.0; 6];
        }
        let x = (t_s / self.actual_interval_s).clamp(0.0, (n - 1) as f64);
        let k = (x.floor() as usize).min(n.saturating_sub(2));
        let u = x - k as f64;
        let (a, b) = (self.feedforward[k], self.feedforward[(k + 1).min(n - 1)]);
        std::array::from_fn(|c| a[c] + u * (b[c] - a[c]))
    }

    /// Time at which the card plays its last point (s).
    pub fn duration_s(&self) -> f64 {
        self.points.saturating_sub(1) as f64 * self.actual_interval_s
    }

    /// The set-point as the card reaches `t_s` and its rate then (m/s, rad/s), the
    /// left limit where the curve has a corner: zero until the first point, as the card
    /// held it. The rate is a backward difference over 0.1 µs of the card's output, off
    /// by 0.05 µs of its acceleration (1e-7 m/s at 2 m/s²).
    pub fn reached(&self, t_s: f64) -> ([f64; 6], [f64; 6]) {
        const DIFF_S: f64 = 1e-7;
        let (a, b) = (self.setpoint(t_s), self.setpoint(t_s - DIFF_S));
        (a, std::array::from_fn(|i| (a[i] - b[i]) / DIFF_S))
    }

    /// The card's corners in [`from_s`, `to_s`) (within 1 ns): the points it plays there (its start
    /// and its last point among them, where it leaves and takes its holds), summed, at
    /// their mean time, with how the set-point's rate and acceleration jump across them
    /// (the right limit less the left: one-sided differences of second order). A
    /// smooth curve's points jump by nothing but the differences' error (below
    /// 1e-12 m/s); None where the span has no point.
    pub fn corner_in(&self, from_s: f64, to_s: f64) -> Option<Corner> {
        const RATE_S: f64 = 1e-6;
        const ACCELERATION_S: f64 = 1e-4;
        // A point within this of an end belongs to the span that starts there, as the
        // rounding of a clock's sum of steps has it on either side.
        const SAME_S: f64 = 1e-9;
        let interval = self.actual_interval_s;
        let first = (((from_s - SAME_S) / interval).ceil().max(0.0)) as usize;
        let knots: Vec<f64> = (first..self.points)
            .map(|k| k as f64 * interval)
            .take_while(|&t| t < to_s - SAME_S)
            .collect();
        if knots.is_empty() {
            return None;
        }
        let mut corner = Corner {
            time_s: knots.iter().sum::<f64>() / knots.len() as f64,
            rate: [0.0; 6],
            acceleration: [0.0; 6],
        };
        for t in knots {
            let [a, b, c] = [0.0, 1.0, 2.0].map(|k| self.setpoint(t + k * RATE_S));
            let [d, e] = [1.0, 2.0].map(|k| self.setpoint(t - k * RATE_S));
            let [f, g] = [1.0, 2.0].map(|k| self.setpoint(t + k * ACCELERATION_S));
            let [h, i] = [1.0, 2.0].map(|k| self.setpoint(t - k * ACCELERATION_S));
            for j in 0..6 {
                let right = (-3.0 * a[j] + 4.0 * b[j] - c[j]) / (2.0 * RATE_S);
                let left = (3.0 * a[j] - 4.0 * d[j] + e[j]) / (2.0 * RATE_S);
                corner.rate[j] += right - left;
                let right = (a[j] - 2.0 * f[j] + g[j]) / ACCELERATION_S.powi(2);
                let left = (a[j] - 2.0 * h[j] + i[j]) / ACCELERATION_S.powi(2);
                corner.acceleration[j] += right - left;
            }
        }
        Some(corner)
    }

    /// The set-point's acceleration as the card reaches `t_s` (m/s², rad/s²), its left
    /// limit: a one-sided second difference.
    pub fn acceleration(&self, t_s: f64) -> [f64; 6] {
        const DIFF_S: f64 = 1e-4;
        let [a, b, c] = [0.0, 1.0, 2.0].map(|k| self.setpoint(t_s - k * DIFF_S));
        std::array::from_fn(|i| (a[i] - 2.0 * b[i] + c[i]) / (DIFF_S * DIFF_S))
    }

    /// The set-point's mean over [`from_s`, `to_s`] and its mean rate there, the chord:
    /// exactly where the card holds a point (before the first, after the last), by
    /// Simpson's rule over each piece of the curve between (exact for a cubic). The
    /// curve has corners at its points (a linear card's rate and a Catmull–Rom's
    /// acceleration jump there) and where the holds meet it, so the pieces are taken
    /// apart: one rule across a linear card's point was off by Δq̇ · dt/12, the servo's
    /// spring taking it as a set-point error (8 mm/s² on the plate at every point).
    pub fn over(&self, from_s: f64, to_s: f64) -> ([f64; 6], [f64; 6]) {
        let span = to_s - from_s;
        if span <= 0.0 {
            return (self.setpoint(from_s), [0.0; 6]);
        }
        let (start, end) = (from_s.max(0.0), to_s.min(self.duration_s()));
        let mut sum = [0.0; 6];
        let mut add = |weight: f64, value: &[f64; 6]| {
            for (s, v) in sum.iter_mut().zip(value) {
                *s += weight * v;
            }
        };
        if start > from_s {
            add(start.min(to_s) - from_s, &self.first);
        }
        if end < to_s {
            add(to_s - end.max(from_s), &self.last);
        }
        let (at_from, at_to) = if end > start {
            // Simpson's rule on each of the curve's pieces between its points.
            let interval = self.actual_interval_s;
            let inner = ((start / interval).floor() as usize + 1)..;
            let cuts = std::iter::once(start)
                .chain(inner.map(|k| k as f64 * interval).take_while(|&t| t < end))
                .chain(std::iter::once(end));
            let mut from = None;
            for t in cuts {
                if let Some(a) = from
                    && t > a
                {
                    let m = 0.5 * (a + t);
                    let [pa, pm, pt] = [a, m, t].map(|t| self.setpoint(t));
                    add((t - a) / 6.0, &pa);
                    add(4.0 * (t - a) / 6.0, &pm);
                    add((t - a) / 6.0, &pt);
                }
                from = Some(t);
            }
            (
                if start > from_s {
                    self.first
                } else {
                    self.setpoint(start)
                },
                if end < to_s {
                    self.last
                } else {
                    self.setpoint(end)
                },
            )
        } else {
            (self.setpoint(from_s), self.setpoint(to_s))
        };
        (
            sum.map(|s| s / span),
            std::array::from_fn(|c| (at_to[c] - at_from[c]) / span),
        )
    }

    /// The set-point the card outputs at `t_s` (changes from home: m, m, m, rad, rad, rad).
    pub fn setpoint(&self, t_s: f64) -> [f64; 6] {
        if t_s >= self.duration_s() {
            return self.last;
        }
        self.curve.at(t_s.max(0.0))
    }
}

/// A corner of the card's curve ([`Card::corner_in`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Corner {
    /// When (s).
    pub time_s: f64,
    /// The jump of the set-point's rate (m/s, rad/s).
    pub rate: [f64; 6],
    /// The jump of the set-point's acceleration (m/s², rad/s²).
    pub acceleration: [f64; 6],
}
