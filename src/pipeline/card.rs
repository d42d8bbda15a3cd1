//! Stage 4 of the pipeline, the motion card (DIGEST §6: NI PCI-7356 in contoured-move
//! mode): it takes the set-point table, plays point k at k · `actual_interval_s` (the
//! thesis measured 10.12 ms for a commanded 10 ms), and interpolates between points,
//! with a cubic spline through the points (Catmull–Rom, from the `splines` crate) or
//! straight lines. Before the first point and after the last it holds them.
//!
//! The card's output is what the servos (simulated or real) are asked to follow.

use serde::Deserialize;
use splines::{Interpolation as SplineKind, Key, Spline};

use super::setpoints::SetpointTable;
use crate::config::{self, Invalid};

/// The motion card's interpolation between buffered contour points.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Interpolation {
    /// A cubic (Catmull–Rom) spline through the points, as contoured moves spline them.
    Cubic,
    /// Straight lines between points.
    Linear,
}

/// The motion controller (DIGEST §6, stage 4: NI PCI-7356 in contoured-move mode).
#[derive(Clone, Debug, PartialEq)]
pub struct Controller {
    /// Interval the card is commanded with (s).
    pub contour_interval_s: f64,
    /// Interval the card really plays the points at (s).
    pub actual_interval_s: f64,
    /// Interpolation between points.
    pub interpolation: Interpolation,
}

/// The gains of the card's six servo loops (PD on position, with the set-point's
/// velocity as feed-forward in the D term); the physics twin applies them at each
/// actuator ([`crate::physics::SimRig::step`]).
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
}

impl Default for ServoGains {
    fn default() -> Self {
        Self {
            prismatic_kp_n_m: 47_600.0,
            prismatic_kd_n_s_m: 530.0,
            revolute_kp_nm_rad: 12_700.0,
            revolute_kd_nm_s_rad: 140.0,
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
    servo: ServoToml,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct ServoToml {
    prismatic_kp_n_m: Option<f64>,
    prismatic_kd_n_s_m: Option<f64>,
    revolute_kp_nm_rad: Option<f64>,
    revolute_kd_nm_s_rad: Option<f64>,
}

impl Default for ControllerToml {
    fn default() -> Self {
        Self {
            contour_interval_ms: default_contour_interval_ms(),
            actual_interval_ms: None,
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
        })
    }

    /// The servo gains: each > 0 (a servo without stiffness or damping does not hold
    /// the rig), [`ServoGains::default`] where not given.
    pub fn servo_gains(&self) -> Result<ServoGains, Invalid> {
        let d = ServoGains::default();
        let s = &self.servo;
        let gain = |key: &str, v: Option<f64>, default: f64| {
            v.map_or(Ok(default), |v| config::positive(key, v))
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
        })
    }
}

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
