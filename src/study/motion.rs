//! The plate motions a study needs, one entry per physics step: the physics twin's plate
//! with its servos following the card, and the perfect servo's (forward kinematics of
//! the card's output). Reads the model, the scenario and the plan; the run's variants
//! say which motions ([`MotionKind`]) they need, and those run in parallel.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
use rayon::prelude::*;

use super::expectation::command_at;
use super::results::Source;
use super::results::{Frame, Options, StepTrace, StudyError};
use crate::model::RigModel;
use crate::model::kinematics::{self, Pose};
use crate::physics::{self, PlateMotion, SimRig};
use crate::pipeline::card::Card;
use crate::pipeline::profile::Trajectory;
use crate::pipeline::setpoints::{self, Plan};
use crate::scenario::Scenario;

/// How the plate moves in one variant, one entry per physics step of the record.
pub(super) struct Motion {
    /// The plate at the end of each step.
    pub(super) plate: Vec<PlateMotion>,
    /// The physics steps (empty for the perfect servo).
    pub(super) trace: Vec<StepTrace>,
    /// The actuated joints at rest on the card's first point, before its start
    /// (changes from home, m and rad).
    pub(super) rest_joints: [f64; 6],
    /// Link poses at the asked frame rate (physics only).
    pub(super) frames: Vec<Frame>,
    /// Largest closure gap (m).
    pub(super) loop_closure_max_m: f64,
    /// Sum of squared plate-to-command distances (m²).
    pub(super) tracking_sq_m2: f64,
    /// Physics steps run, settling included.
    pub(super) physics_steps: usize,
    /// Wall time of this motion (s): the rig's build and settle, the steps and what is
    /// read at each.
    pub(super) wall_s: f64,
    /// Wall time of the record's physics steps alone (`SimRig::follow`), summed (s).
    pub(super) steps_wall_s: f64,
}

/// The physics twin's plate, its servos following `card` after settling on the first
/// point ([`physics::SETTLE_S`]).
pub(super) fn physics_motion(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
    steps: usize,
    frames_per_s: f64,
) -> Result<Motion, StudyError> {
    let wall = std::time::Instant::now();
    let rig = settled(model, scenario, trajectory, card)?;
    let mut motion = motion_from(rig, model, scenario, trajectory, card, steps, frames_per_s)?;
    motion.wall_s = wall.elapsed().as_secs_f64();
    Ok(motion)
}

/// The physics twin of `model` built at the trajectory's start and settled on `card`'s
/// first point with the effort that holds it ([`SimRig::settle`]).
pub(crate) fn settled(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
) -> Result<SimRig, StudyError> {
    let failed = |e: physics::PhysicsError| StudyError::Failed(e.to_string());
    let mut rig =
        SimRig::new(model, &trajectory.samples[0].pose, scenario.simulation).map_err(failed)?;
    rig.settle(card, physics::SETTLE_S).map_err(failed)?;
    Ok(rig)
}

/// The plate of `rig`, settled on `card`'s first point, its servos following `card`
/// for `steps`; its wall time that of the steps and what is read at each.
fn motion_from(
    mut rig: SimRig,
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
    steps: usize,
    frames_per_s: f64,
) -> Result<Motion, StudyError> {
    let wall = std::time::Instant::now();
    let options = scenario.simulation;
    let frame_every = if frames_per_s > 0.0 {
        ((1.0 / (frames_per_s * options.dt_s)).round() as usize).max(1)
    } else {
        usize::MAX
    };
    let mut frames = Vec::new();
    let failed = |e: physics::PhysicsError| StudyError::Failed(e.to_string());
    let rest_joints = rig.joint_positions();
    let settle_steps = rig.settle_steps();
    let mut plate = Vec::with_capacity(steps);
    let mut trace = Vec::with_capacity(steps);
    let (mut gap, mut track_sq) = (0.0f64, 0.0);
    let mut steps_wall_s = 0.0;
    for k in 0..steps {
        let step = std::time::Instant::now();
        let report = rig.follow(card).map_err(failed)?;
        steps_wall_s += step.elapsed().as_secs_f64();
        let setpoint = card.setpoint(rig.time_s);
        gap = gap
            .max(report.closure_gap_m[0])
            .max(report.closure_gap_m[1]);
        let (commanded, _, _) = command_at(trajectory, rig.time_s.min(scenario.profile.duration_s));
        track_sq += (report.plate.world_from_plate.translation.vector - commanded.position_m)
            .norm_squared();
        // A step taken in halves is read at the end of each.
        plate.extend(report.within);
        plate.push(report.plate);
        if k % frame_every == 0 {
            frames.push(Frame {
                time_s: rig.time_s,
                links: (0..model.links.len()).map(|i| rig.link_pose(i)).collect(),
            });
        }
        trace.push(StepTrace {
            time_s: rig.time_s,
            setpoint,
            report,
        });
    }
    Ok(Motion {
        plate,
        trace,
        rest_joints,
        frames,
        loop_closure_max_m: gap,
        tracking_sq_m2: track_sq,
        physics_steps: steps + settle_steps,
        wall_s: wall.elapsed().as_secs_f64(),
        steps_wall_s,
    })
}

pub(super) fn isometry(pose: &Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(pose.position_m),
        UnitQuaternion::from_rotation_matrix(&pose.rotation()),
    )
}

/// The plate of a perfect servo: at the end of each step exactly where forward
/// kinematics of the card's output puts it; velocities and accelerations by central
/// differences over one step (the card's cubic makes them piecewise smooth), one-sided
/// at the card's last point, where the card stops.
pub(super) fn perfect_servo_motion(
    model: &RigModel,
    start: &Pose,
    card: &Card,
    steps: usize,
    dt: f64,
) -> Result<Motion, StudyError> {
    let wall = std::time::Instant::now();
    let g = &model.geometry;
    let home = kinematics::inverse(g, &g.home).q();
    // Poses at t = (i − 1) dt from one step before the start (the rig at rest on the
    // first point) to two steps past the record or the card's end, whichever is first;
    // step k ends at i = k + 2.
    let last = (steps + 3).min(((card.duration_s() / dt).round() as usize + 1).max(3));
    let mut guess = *start;
    let mut poses = Vec::with_capacity(last + 1);
    for i in 0..=last {
        let t = (i as f64 - 1.0) * dt;
        let q = home + Vector6::from(card.setpoint(t.max(0.0)));
        let fk = kinematics::forward(g, &q, &guess)
            .map_err(|e| StudyError::Failed(format!("perfect servo at t = {t:.3} s: {e}")))?;
        guess = fk.pose;
        poses.push(isometry(&fk.pose));
    }
    let p = |j: usize| poses[j].translation.vector;
    // Central differences about `j`, moved inward where the stencil would leave the poses.
    let omega = |j: usize| {
        let j = j.clamp(1, last - 1);
        (poses[j + 1].rotation * poses[j - 1].rotation.inverse()).scaled_axis() / (2.0 * dt)
    };
    let plate = (0..steps)
        .map(|k| {
            let i = k + 2;
            if i > last {
                // The card has stopped: the plate is held at its last point.
                return PlateMotion {
                    com_m: p(last),
                    com_accel_m_s2: Vector3::zeros(),
                    angvel_rad_s: Vector3::zeros(),
                    ang_accel_rad_s2: Vector3::zeros(),
                    world_from_plate: poses[last],
                    jump: None,
                    part: [0.0, 1.0],
                };
            }
            let c = i.min(last - 1);
            let a = i.clamp(2, last - 2);
            PlateMotion {
                com_m: p(i),
                com_accel_m_s2: (p(c + 1) - 2.0 * p(c) + p(c - 1)) / (dt * dt),
                angvel_rad_s: omega(i),
                ang_accel_rad_s2: (omega(a + 1) - omega(a - 1)) / (2.0 * dt),
                world_from_plate: poses[i],
                jump: None,
                part: [0.0, 1.0],
            }
        })
        .collect();
    Ok(Motion {
        plate,
        trace: Vec::new(),
        rest_joints: card.setpoint(0.0),
        frames: Vec::new(),
        loop_closure_max_m: 0.0,
        tracking_sq_m2: 0.0,
        physics_steps: 0,
        wall_s: wall.elapsed().as_secs_f64(),
        steps_wall_s: 0.0,
    })
}

/// The full run among the study's `motions` (none of its sources removed), and the
/// wall time of them all, summed (s).
pub(super) fn full_run(motions: Vec<(MotionKind, Motion)>) -> (Motion, f64) {
    let summed = motions.iter().map(|(_, m)| m.wall_s).sum();
    let full = motions
        .into_iter()
        .find(|(k, _)| *k == MotionKind::without(&[], false))
        .expect("the full run ran")
        .1;
    (full, summed)
}

/// Which plate motion a set of removed sources needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(super) struct MotionKind {
    /// The plate exactly at the card's set-points (`servo_tracking` removed).
    pub(super) perfect_servo: bool,
    /// The card on its commanded clock (`contour_clock` removed).
    pub(super) on_time: bool,
    /// A card point at every profile sample (`contour_interpolation` removed).
    pub(super) every_sample: bool,
    /// The rig's joints frictionless (`joint_friction` removed from a rig that has it).
    pub(super) frictionless: bool,
}

impl MotionKind {
    /// The motion with `removed` taken out, on a rig that has joint `friction` or not.
    pub(super) fn without(removed: &[Source], friction: bool) -> Self {
        let perfect_servo = removed.contains(&Source::ServoTracking);
        Self {
            perfect_servo,
            frictionless: friction && !perfect_servo && removed.contains(&Source::JointFriction),
            on_time: removed.contains(&Source::ContourClock),
            every_sample: removed.contains(&Source::ContourInterpolation)
                || removed.contains(&Source::ServoTracking),
        }
    }
}

/// The physics twin's plate and actuated joints, one per step.
pub(crate) struct Simulated {
    /// The plate at the end of each step, and of each half of a step taken in halves
    /// (`PlateMotion::part`).
    pub(crate) plate: Vec<PlateMotion>,
    /// The actuated joints (changes from home, m and rad): at rest before the card's
    /// start, then at the end of each step.
    pub(crate) joints: Vec<[f64; 6]>,
}

/// The physics twin of `scenario` from `rig`, settled on `card`'s first point
/// ([`settled`]), one step after another of its physics, its servos following `card`
/// for `duration_s` from the card's start: what the identification re-runs when a
/// parameter moves the plate.
pub(crate) fn simulated_plate(
    rig: SimRig,
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    card: &Card,
    duration_s: f64,
) -> Result<Simulated, StudyError> {
    let steps = (duration_s / scenario.simulation.dt_s).ceil() as usize;
    let motion = motion_from(rig, model, scenario, trajectory, card, steps, 0.0)?;
    let joints = std::iter::once(motion.rest_joints)
        .chain(motion.trace.iter().map(|s| s.report.position))
        .collect();
    Ok(Simulated {
        plate: motion.plate,
        joints,
    })
}

/// Every plate motion that `variants` need, run in parallel: the physics twin or the
/// perfect servo, each on the card it needs (the plan's set-points or one point per
/// profile sample, played at the real or the commanded interval). Only the full run
/// keeps frames for a recording.
pub(super) fn plate_motions(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    plan: &Plan,
    variants: &[Vec<Source>],
    steps: usize,
    options: Options,
) -> Result<Vec<(MotionKind, Motion)>, StudyError> {
    let dt = scenario.simulation.dt_s;
    let start = trajectory.samples[0].pose;
    let friction = model.has_friction();
    let mut needed: Vec<MotionKind> = variants
        .iter()
        .map(|v| MotionKind::without(v, friction))
        .collect();
    needed.sort_unstable();
    needed.dedup();
    let frictionless = needed
        .iter()
        .any(|k| k.frictionless)
        .then(|| model.without_friction());
    let rig_of = |kind: MotionKind| match &frictionless {
        Some(frictionless) if kind.frictionless => frictionless,
        _ => model,
    };
    let cards = cards_for(model, scenario, trajectory, plan, &needed);
    // The physics runs start from a rig settled once per rig and first point: the cards
    // of one rig hold the same first point with the same effort (the plan's, the
    // commanded clock's and the every-sample table all start at the trajectory's start).
    let settles = |k: usize| {
        (
            needed[k].frictionless,
            cards[k].setpoint(0.0),
            cards[k].holding(),
        )
    };
    let mut first_of: Vec<usize> = Vec::new();
    let from: Vec<Option<usize>> = (0..needed.len())
        .map(|k| {
            (!needed[k].perfect_servo).then(|| {
                let at = first_of.iter().position(|&j| settles(j) == settles(k));
                at.unwrap_or_else(|| {
                    first_of.push(k);
                    first_of.len() - 1
                })
            })
        })
        .collect();
    let rigs = first_of
        .par_iter()
        .map(|&k| {
            let wall = std::time::Instant::now();
            let rig = settled(rig_of(needed[k]), scenario, trajectory, &cards[k])?;
            Ok((rig, wall.elapsed().as_secs_f64()))
        })
        .collect::<Result<Vec<(SimRig, f64)>, StudyError>>()?;
    needed
        .par_iter()
        .enumerate()
        .map(|(k, &kind)| {
            let card = &cards[k];
            let motion = match from[k] {
                None => perfect_servo_motion(model, &start, card, steps, dt),
                Some(r) => {
                    let full = kind == MotionKind::without(&[], false);
                    let frames_per_s = if full { options.frames_per_s } else { 0.0 };
                    let (rig, settle_s) = &rigs[r];
                    motion_from(
                        rig.clone(),
                        rig_of(kind),
                        scenario,
                        trajectory,
                        card,
                        steps,
                        frames_per_s,
                    )
                    .map(|mut m| {
                        // The settle's time, once, in the run it was settled for.
                        if first_of[r] == k {
                            m.wall_s += settle_s;
                        }
                        m
                    })
                }
            };
            motion.map(|m| (kind, m))
        })
        .collect()
}

/// The card each of the `needed` motions plays: the plan's set-points, or one point per
/// profile sample, or the table planned for the commanded interval, played at the real
/// or the commanded interval.
fn cards_for(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    plan: &Plan,
    needed: &[MotionKind],
) -> Vec<Card> {
    let c = &scenario.controller;
    let fine = needed
        .iter()
        .any(|k| k.every_sample)
        .then(|| setpoints::plan(model, trajectory, scenario.profile.sample_interval_s).setpoints);
    // A card on time plays a table planned for the commanded interval at that interval.
    let commanded = (c.retime && needed.iter().any(|k| k.on_time && !k.every_sample))
        .then(|| setpoints::plan(model, trajectory, c.contour_interval_s).setpoints);
    let card_for = |kind: MotionKind| {
        let table = match (&fine, &commanded) {
            (Some(table), _) if kind.every_sample => table,
            (_, Some(table)) if kind.on_time => table,
            _ => &plan.setpoints,
        };
        // How much slower than planned the card plays its points.
        let stretch = if kind.on_time {
            1.0
        } else {
            c.actual_interval_s / c.planning_interval_s()
        };
        let mut controller = c.clone();
        controller.contour_interval_s = table.interval_s;
        controller.actual_interval_s = table.interval_s * stretch;
        Card::load(
            model,
            trajectory,
            table,
            &controller,
            scenario.simulation.gravity_m_s2,
        )
    };
    needed.iter().map(|&k| card_for(k)).collect()
}
