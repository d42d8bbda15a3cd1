//! Stage 2 and 3 of the pipeline (DIGEST §6): inverse kinematics of every sampled
//! pose, the limit check, and the set-point table at the contour interval: the table
//! that the real motion card is given and that drives the simulated actuators.
//!
//! Joint velocities and accelerations are central differences of the sampled joint
//! values (one-sided at the ends): second-order, 1e-5 relative at 1 kHz for 10 rad/s
//! profiles, far inside what a limit check needs. The samples' inverse kinematics
//! runs in parallel (rayon).

use std::io::Write;

use rayon::prelude::*;

use crate::model::kinematics::{self, JointState};
use crate::model::{JointLimit, Pose, RigModel};
use crate::pipeline::profile::Trajectory;

/// Which joint of a leg.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// Active prismatic (m).
    Prismatic,
    /// Active revolute θ (rad).
    Active,
    /// Passive revolute ψ (rad).
    Passive,
}

/// Which limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LimitKind {
    /// Position against `<limit lower upper>`.
    Position,
    /// Speed against `<limit velocity>`.
    Velocity,
    /// Acceleration against URDF 1.2's `<limit acceleration>`, where declared.
    Acceleration,
}

/// A stretch of time over which one joint breaks one limit.
#[derive(Clone, Debug, PartialEq)]
pub struct Violation {
    /// Leg 1..3.
    pub leg: usize,
    /// URDF joint name.
    pub joint: String,
    /// Position or velocity.
    pub kind: LimitKind,
    /// First sample out of limits (s).
    pub from_s: f64,
    /// Last sample out of limits (s).
    pub to_s: f64,
    /// When it is worst (s).
    pub worst_at_s: f64,
    /// The worst value (m, rad, m/s or rad/s; positions from home).
    pub worst_value: f64,
    /// The limit it passes (same unit).
    pub limit: f64,
    /// Unit of the values.
    pub unit: &'static str,
}

impl Violation {
    /// How far past the limit the worst value goes (same unit, positive).
    pub fn excess(&self) -> f64 {
        (self.worst_value - self.limit).abs()
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (scale, unit) = match self.unit {
            "m" => (1e3, "mm"),
            "m/s" => (1e3, "mm/s"),
            "m/s²" => (1e3, "mm/s²"),
            "rad" => (1f64.to_degrees(), "deg"),
            "rad/s" => (1f64.to_degrees(), "deg/s"),
            _ => (1f64.to_degrees(), "deg/s²"),
        };
        let what = match self.kind {
            LimitKind::Position => "position",
            LimitKind::Velocity => "speed",
            LimitKind::Acceleration => "acceleration",
        };
        write!(
            f,
            "leg {} `{}` {what} {:+.3} {unit} at t = {:.3} s passes its limit {:+.3} {unit} by {:.3} {unit} (out of limits from {:.3} s to {:.3} s)",
            self.leg,
            self.joint,
            self.worst_value * scale,
            self.worst_at_s,
            self.limit * scale,
            self.excess() * scale,
            self.from_s,
            self.to_s
        )
    }
}

/// A stretch of set-points over which two parts come closer than the clearance.
#[derive(Clone, Debug, PartialEq)]
pub struct Clash {
    /// The two links.
    pub links: (String, String),
    /// First set-point time in the stretch (s).
    pub from_s: f64,
    /// Last (s).
    pub to_s: f64,
    /// When they are closest (s).
    pub worst_at_s: f64,
    /// Their smallest distance (m).
    pub min_distance_m: f64,
    /// The model's clearance (m).
    pub clearance_m: f64,
}

impl std::fmt::Display for Clash {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "`{}` and `{}` come {:.3} mm apart at t = {:.3} s, inside the {:.3} mm clearance (from {:.3} s to {:.3} s)",
            self.links.0,
            self.links.1,
            self.min_distance_m * 1e3,
            self.worst_at_s,
            self.clearance_m * 1e3,
            self.from_s,
            self.to_s
        )
    }
}

/// The set-point table: actuated joint positions, as changes from home, at the contour
/// interval.
#[derive(Clone, Debug, PartialEq)]
pub struct SetpointTable {
    /// The contour interval the points are meant for (s).
    pub interval_s: f64,
    /// Point k is meant for time k · interval_s.
    /// Each row: [Δd1 Δd2 Δd3 (m), θ1 θ2 θ3 (rad)], changes from home.
    pub points: Vec<[f64; 6]>,
    /// Joint names in column order.
    pub joints: [String; 6],
}

/// The outcome of stages 2 and 3 for one trajectory.
#[derive(Clone, Debug)]
pub struct Plan {
    /// Joint values at every trajectory sample.
    pub joints: Vec<JointState>,
    /// Largest |velocity| of each actuated joint [d1 d2 d3 θ1 θ2 θ3] (m/s, rad/s).
    pub peak_velocity: [f64; 6],
    /// Largest |acceleration| of each actuated joint (m/s², rad/s²).
    pub peak_acceleration: [f64; 6],
    /// Every limit the trajectory breaks, in time order.
    pub violations: Vec<Violation>,
    /// Every interference between parts at the set-points, in time order.
    pub clashes: Vec<Clash>,
    /// The set-points at the contour interval.
    pub setpoints: SetpointTable,
}

/// Central difference of `values` at sample `k` (one-sided at the ends).
fn derivative(values: &[f64], k: usize, h: f64) -> f64 {
    let n = values.len();
    match (k, n) {
        (_, 0 | 1) => 0.0,
        (0, _) => (values[1] - values[0]) / h,
        (k, n) if k == n - 1 => (values[n - 1] - values[n - 2]) / h,
        (k, _) => (values[k + 1] - values[k - 1]) / (2.0 * h),
    }
}

/// Runs stages 2 and 3: IK of every sample, the limit check, and the set-points every
/// `interval_s`. At a whole multiple of the trajectory's sample interval the points are
/// samples; at any other interval (a table re-timed for the card's actual interval)
/// point k is the IK of the pose at k · `interval_s` ([`Trajectory::pose_at`]), and the
/// table runs on to the first point at or past the profile's end, so that the card
/// plays the whole profile. The limits are checked at every sample, the clashes every
/// whole number of samples nearest the interval.
pub fn plan(model: &RigModel, trajectory: &Trajectory, interval_s: f64) -> Plan {
    let g = &model.geometry;
    let h = trajectory.sample_interval_s;
    let home = kinematics::inverse(g, &g.home);
    let ratio = interval_s / h;
    let stride = ratio.round().max(1.0) as usize;
    let on_samples = (ratio - stride as f64).abs() < 1e-9;
    // The interference check runs beside the joint checks.
    let (clashes, joints): (Vec<Clash>, Vec<JointState>) = rayon::join(
        || clashes(model, trajectory, stride),
        || {
            trajectory
                .samples
                .par_iter()
                .map(|s| kinematics::inverse(g, &s.pose))
                .collect()
        },
    );
    let times: Vec<f64> = trajectory.samples.iter().map(|s| s.time_s).collect();

    // The nine joints are checked in parallel.
    let tasks: Vec<(usize, Role)> = (0..3)
        .flat_map(|i| [(i, Role::Prismatic), (i, Role::Active), (i, Role::Passive)])
        .collect();
    let checks: Vec<JointCheck> = tasks
        .par_iter()
        .map(|&(i, role)| {
            let leg = &model.legs[i];
            let (limit, position): (&JointLimit, Vec<f64>) = match role {
                Role::Prismatic => (
                    &leg.prismatic,
                    joints
                        .iter()
                        .map(|j| j.leg_length_m[i] - home.leg_length_m[i])
                        .collect(),
                ),
                Role::Active => (&leg.active, joints.iter().map(|j| j.theta_rad[i]).collect()),
                Role::Passive => (
                    &leg.passive,
                    joints.iter().map(|j| j.passive_rad[i]).collect(),
                ),
            };
            check_joint(&times, &position, h, i + 1, role, limit)
        })
        .collect();
    let mut violations = Vec::new();
    let mut peak_velocity = [0.0; 6];
    let mut peak_acceleration = [0.0; 6];
    for (&(i, role), check) in tasks.iter().zip(checks) {
        let column = match role {
            Role::Prismatic => Some(i),
            Role::Active => Some(i + 3),
            Role::Passive => None,
        };
        if let Some(c) = column {
            peak_velocity[c] = check.peak_velocity;
            peak_acceleration[c] = check.peak_acceleration;
        }
        violations.extend(check.violations);
    }
    violations.sort_by(|a, b| a.from_s.total_cmp(&b.from_s).then(a.leg.cmp(&b.leg)));

    let row = |j: &JointState| {
        let mut row = [0.0; 6];
        for i in 0..3 {
            row[i] = j.leg_length_m[i] - home.leg_length_m[i];
            row[i + 3] = j.theta_rad[i];
        }
        row
    };
    let (points, interval_s) = if on_samples {
        (
            joints.iter().step_by(stride).map(row).collect(),
            stride as f64 * h,
        )
    } else {
        let end = trajectory.samples.last().map_or(0.0, |s| s.time_s);
        let count = (end / interval_s - 1e-9).ceil().max(0.0) as usize + 1;
        let points = (0..count)
            .into_par_iter()
            .map(|k| {
                let pose = Pose::from_vector(&trajectory.pose_at(k as f64 * interval_s));
                row(&kinematics::inverse(g, &pose))
            })
            .collect();
        (points, interval_s)
    };
    let names = |f: fn(&crate::model::LegJoints) -> &JointLimit| {
        model.legs.each_ref().map(|l| f(l).joint.clone())
    };
    let [p1, p2, p3] = names(|l| &l.prismatic);
    let [a1, a2, a3] = names(|l| &l.active);
    Plan {
        joints,
        peak_velocity,
        peak_acceleration,
        violations,
        clashes,
        setpoints: SetpointTable {
            interval_s,
            points,
            joints: [p1, p2, p3, a1, a2, a3],
        },
    }
}

/// Interference at every set-point (every `stride`-th sample), in parallel, grouped into
/// stretches per pair of links.
fn clashes(model: &RigModel, trajectory: &Trajectory, stride: usize) -> Vec<Clash> {
    let collisions = crate::pipeline::interference::CollisionModel::new(model);
    let checked: Vec<(f64, Vec<crate::pipeline::interference::Contact>)> = trajectory
        .samples
        .par_iter()
        .step_by(stride)
        .map(|s| (s.time_s, collisions.contacts(model, &s.pose)))
        .collect();
    let mut open: Vec<Clash> = Vec::new();
    let mut done = Vec::new();
    for (t, contacts) in checked {
        let mut still = Vec::new();
        for c in contacts {
            match open.iter().position(|o| o.links == c.links) {
                Some(k) => {
                    let mut o = open.remove(k);
                    o.to_s = t;
                    if c.distance_m < o.min_distance_m {
                        (o.min_distance_m, o.worst_at_s) = (c.distance_m, t);
                    }
                    still.push(o);
                }
                None => still.push(Clash {
                    links: c.links,
                    from_s: t,
                    to_s: t,
                    worst_at_s: t,
                    min_distance_m: c.distance_m,
                    clearance_m: collisions.clearance_m,
                }),
            }
        }
        done.append(&mut open);
        open = still;
    }
    done.append(&mut open);
    done.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
    done
}

/// One joint's limit check over the whole trajectory.
struct JointCheck {
    peak_velocity: f64,
    peak_acceleration: f64,
    violations: Vec<Violation>,
}

fn check_joint(
    times: &[f64],
    position: &[f64],
    h: f64,
    leg: usize,
    role: Role,
    limit: &JointLimit,
) -> JointCheck {
    let velocity: Vec<f64> = (0..position.len())
        .map(|k| derivative(position, k, h))
        .collect();
    let acceleration: Vec<f64> = (0..velocity.len())
        .map(|k| derivative(&velocity, k, h))
        .collect();
    let peak = |v: &[f64]| v.iter().fold(0.0, |m: f64, x| m.max(x.abs()));
    let units = if role == Role::Prismatic {
        ["m", "m/s", "m/s²"]
    } else {
        ["rad", "rad/s", "rad/s²"]
    };
    let base = Violation {
        leg,
        joint: limit.joint.clone(),
        kind: LimitKind::Position,
        from_s: 0.0,
        to_s: 0.0,
        worst_at_s: 0.0,
        worst_value: 0.0,
        limit: 0.0,
        unit: units[0],
    };
    let mut violations = Vec::new();
    let checks = [
        (
            LimitKind::Position,
            position,
            limit.lower,
            limit.upper,
            units[0],
        ),
        (
            LimitKind::Velocity,
            &velocity[..],
            -limit.velocity,
            limit.velocity,
            units[1],
        ),
        (
            LimitKind::Acceleration,
            &acceleration[..],
            -limit.acceleration,
            limit.acceleration,
            units[2],
        ),
    ];
    for (kind, series, lower, upper, unit) in checks {
        collect(
            times,
            series,
            lower,
            upper,
            Violation {
                kind,
                unit,
                ..base.clone()
            },
            &mut violations,
        );
    }
    JointCheck {
        peak_velocity: peak(&velocity),
        peak_acceleration: peak(&acceleration),
        violations,
    }
}

/// Appends one [`Violation`] per stretch of samples outside [lower, upper].
fn collect(
    times: &[f64],
    values: &[f64],
    lower: f64,
    upper: f64,
    template: Violation,
    out: &mut Vec<Violation>,
) {
    let mut open: Option<Violation> = None;
    for (k, (&t, &v)) in times.iter().zip(values).enumerate() {
        let limit = if v > upper {
            Some(upper)
        } else if v < lower {
            Some(lower)
        } else {
            None
        };
        match (limit, open.as_mut()) {
            (Some(limit), Some(o)) => {
                o.to_s = t;
                if (v - limit).abs() > o.excess() {
                    (o.worst_value, o.worst_at_s, o.limit) = (v, t, limit);
                }
            }
            (Some(limit), None) => {
                open = Some(Violation {
                    from_s: t,
                    to_s: t,
                    worst_at_s: t,
                    worst_value: v,
                    limit,
                    ..template.clone()
                });
            }
            (None, _) => out.extend(open.take()),
        }
        if k + 1 == values.len() {
            out.extend(open.take());
        }
    }
}

impl SetpointTable {
    /// Writes the table as CSV for the motion card: `time_s` (the profile time point k
    /// is the pose of, k · `interval_s`), then each actuated joint in the card's units
    /// (prismatic in mm, revolute in degrees, as changes from home), the header naming
    /// joint and unit; with `feedforward` (one row of efforts per point, or empty for
    /// none) then each joint's feed-forward effort (`_ff_n`, `_ff_nm`).
    pub fn write_csv(&self, out: impl Write, feedforward: &[[f64; 6]]) -> csv::Result<()> {
        let mut w = csv::Writer::from_writer(out);
        let mut header = vec!["time_s".to_string()];
        for (c, joint) in self.joints.iter().enumerate() {
            header.push(format!("{joint}_{}", if c < 3 { "mm" } else { "deg" }));
        }
        if !feedforward.is_empty() {
            for (c, joint) in self.joints.iter().enumerate() {
                header.push(format!("{joint}_ff_{}", if c < 3 { "n" } else { "nm" }));
            }
        }
        w.write_record(&header)?;
        for (k, row) in self.points.iter().enumerate() {
            let mut record = vec![format!("{:.6}", k as f64 * self.interval_s)];
            for (c, v) in row.iter().enumerate() {
                record.push(if c < 3 {
                    format!("{:.6}", v * 1e3)
                } else {
                    format!("{:.6}", v.to_degrees())
                });
            }
            if let Some(efforts) = feedforward.get(k) {
                record.extend(efforts.iter().map(|e| format!("{e:.6}")));
            }
            w.write_record(&record)?;
        }
        w.flush()?;
        Ok(())
    }
}
