//! Drive iteration run offline ([`simulate`]): the drive played on a plant the model
//! does not know (a scenario overlay of other servos, clock or mounting), its error at
//! the sensor learned by the model's inverse ([`learning`](super::learning)), the next
//! drive's table planned and checked against every limit, and again; per iteration the
//! error per axis, the part of it the rig's motion makes and the part the sensor makes.

use std::f64::consts::PI;

use nalgebra::Vector6;

use super::learning::{Band, JointError, correction, margins};
use crate::identify::compare;
use crate::model::RigModel;
use crate::model::kinematics::{self, Pose};
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::{self, SetpointTable};
use crate::record::SensorChannels;
use crate::scenario::Scenario;
use crate::study::{self, Played, Row, StudyError};

/// One iteration's run, per axis [ax ay az wx wy wz] (m/s², rad/s; RMS over the record).
#[derive(Clone, Debug, PartialEq)]
pub struct IterationRow {
    /// 0 for the scenario's own table.
    pub iteration: usize,
    /// The record against the expectation: what a rig's run shows (the record without
    /// its first and last [`ENDS_S`], as the others).
    pub error_rms: [f64; 6],
    /// The same over the whole record, its ends included.
    pub whole_record_error_rms: [f64; 6],
    /// The ideal sensor's reading of the plate's motion against the expectation: what
    /// the rig's motion contributes.
    pub motion_error_rms: [f64; 6],
    /// The record against the ideal sensor on the same motion: the sensor's own error
    /// (noise, bias, scale, cross-axis, quantisation), which no drive can remove.
    pub sensor_own_rms: [f64; 6],
    /// What the model predicted for this run's error from the run before (none for
    /// the first).
    pub predicted_error_rms: Option<[f64; 6]>,
}

impl IterationRow {
    /// Whether the motion's share is below the sensor's own on every axis.
    pub fn below_the_sensor(&self) -> bool {
        (0..6).all(|c| self.motion_error_rms[c] < self.sensor_own_rms[c])
    }
}

/// A drive iteration's outcome.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// One row per run, the scenario's own table first.
    pub rows: Vec<IterationRow>,
    /// The margin |Q (1 − L P)| per band, with P the plant's servos.
    pub margins: Vec<Band>,
    /// The last drive.
    pub drive: Trajectory,
    /// Its table, as `twin export` writes it.
    pub table: SetpointTable,
    /// The first iteration whose motion error is below the sensor's own on every axis.
    pub below_the_sensor_at: Option<usize>,
}

/// Why an iteration could not run.
#[derive(Debug, thiserror::Error)]
pub enum IterateError {
    /// The study's refusal (no sensor, a limit, the physics).
    #[error(transparent)]
    Study(#[from] StudyError),
    /// The learning law would not converge on the plant.
    #[error(
        "refused: iteration.learning_gain = {gain}: the loop would grow the error between {from_hz:.2} and {to_hz:.2} Hz (margin |Q (1 − L P)| = {margin:.2}; expected below 1); lower the gain or narrow iteration.band_hz"
    )]
    Diverges {
        /// The learning gain.
        gain: f64,
        /// The band's lower edge (Hz).
        from_hz: f64,
        /// Its upper edge (Hz).
        to_hz: f64,
        /// Its margin.
        margin: f64,
    },
    /// A drive broke a limit.
    #[error("iteration {iteration}: {error}")]
    Unsafe {
        /// Which iteration's drive.
        iteration: usize,
        /// The refusal.
        error: StudyError,
    },
}

/// The ends of the record left out of the comparison (s): the thesis's profiles start
/// and stop with a step of acceleration (mixed6's 1 m/s² at both ends, cos 10t), which
/// no rig's servos follow and no drive within the band can make them follow; the drive
/// learns from the record between them (the error faded over
/// [`FADE_IN_S`](super::FADE_IN_S)).
pub const ENDS_S: f64 = 0.1;

/// Per axis the RMS of `a` − `b` over the samples `within` keeps.
fn rms_by_axis(a: &[[f64; 6]], b: &[[f64; 6]], within: &[bool]) -> [f64; 6] {
    std::array::from_fn(|c| {
        study::rms(
            a.iter()
                .zip(b)
                .zip(within)
                .filter(|(_, keep)| **keep)
                .map(|((x, y), _)| x[c] - y[c]),
        )
    })
}

/// The next drive: the command `reference` plus, at each sample (drive time τ, played
/// by the card at τ / `pace`), `keep`(τ) times the change so far (`drive` − reference)
/// and `delta` (at the record's real times `times_s`, uniform). Where `keep` cuts the
/// change (near a limit), the drive goes back toward the command, which keeps every
/// limit, and what the cut holds back cannot pile up from one iteration to the next.
fn moved(
    reference: &Trajectory,
    drive: &Trajectory,
    times_s: &[f64],
    delta: &[Vector6<f64>],
    pace: f64,
    keep: &dyn Fn(f64) -> f64,
) -> Trajectory {
    let dt = times_s[1] - times_s[0];
    let at = |tau: f64| -> Vector6<f64> {
        // Zero before the record (the change fades in from zero), held after it.
        let x = ((tau / pace - times_s[0]) / dt).min((times_s.len() - 1) as f64);
        if x < 0.0 {
            return Vector6::zeros();
        }
        let k = (x.floor() as usize).min(times_s.len() - 2);
        let f = x - k as f64;
        delta[k] * (1.0 - f) + delta[k + 1] * f
    };
    let n = reference.samples.len();
    let change: Vec<Vector6<f64>> = (0..n)
        .map(|i| {
            let tau = reference.samples[i].time_s;
            let so_far = drive.samples[i].pose.to_vector() - reference.samples[i].pose.to_vector();
            (so_far + at(tau)) * keep(tau)
        })
        .collect();
    let h = reference.sample_interval_s;
    let mut next = reference.clone();
    for (i, s) in next.samples.iter_mut().enumerate() {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        s.pose = s.pose.offset_by(&change[i]);
        if b > a {
            s.velocity += (change[b] - change[a]) / ((b - a) as f64 * h);
        }
    }
    next
}

/// The learning law's margins on `plant_gains`, refused if any band's passes 1.
fn checked_margins(
    model: &RigModel,
    scenario: &Scenario,
    reference: &Trajectory,
    plant_gains: &crate::pipeline::card::ServoGains,
) -> Result<Vec<Band>, IterateError> {
    let law = scenario.iteration;
    let bands = margins(
        model,
        reference,
        &scenario.simulation.gains,
        plant_gains,
        &law,
    );
    match bands.iter().find(|b| b.margin >= 1.0) {
        Some(b) => Err(IterateError::Diverges {
            gain: law.learning_gain,
            from_hz: b.from_hz,
            to_hz: b.to_hz,
            margin: b.margin,
        }),
        None => Ok(bands),
    }
}

/// The samples the comparison keeps: the record without its first and last [`ENDS_S`]
/// of the command's duration.
fn within_ends(scenario: &Scenario, times_s: &[f64]) -> Vec<bool> {
    let end = scenario.profile.duration_s;
    times_s
        .iter()
        .map(|&t| t >= ENDS_S && t <= end - ENDS_S)
        .collect()
}

/// `values` (one per `played` sample) at `times_s`, linear between the samples.
fn played_at(played: &Played, values: &[[f64; 6]], times_s: &[f64]) -> Vec<[f64; 6]> {
    let t = &played.times_s;
    let dt = t[1] - t[0];
    times_s
        .iter()
        .map(|&time| {
            let x = ((time - t[0]) / dt).clamp(0.0, (t.len() - 1) as f64);
            let k = (x.floor() as usize).min(t.len() - 2);
            let f = x - k as f64;
            let (a, b) = (values[k], values[k + 1]);
            std::array::from_fn(|c| a[c] * (1.0 - f) + b[c] * f)
        })
        .collect()
}

/// A joint the record logs by its encoder, in a hardware run learned from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointRow {
    /// The joint's index in [`JOINTS`](crate::record::JOINTS).
    pub joint: usize,
    /// The encoder against the set-point trajectory the scenario wants, its mean (m or
    /// rad; the comparison's window): the servos' static sag under the plate's weight
    /// and what else is constant, outside Q's band, which the iteration leaves.
    pub error_mean: f64,
    /// The same about its mean, RMS: what the iteration works on.
    pub error_rms: f64,
    /// What the model predicts for it in the next run (about its mean, RMS).
    pub predicted_error_rms: f64,
}

/// How many times the learned change is cut where the next drive would break a limit
/// before the iteration is refused with the limit it breaks.
pub const MAX_CUTS: usize = 4;

/// A cut fades the change out over this much drive time each side (s).
pub const CUT_FADE_S: f64 = 0.3;

/// What one run teaches the model.
#[derive(Clone, Debug)]
pub struct Learned {
    /// The next drive.
    pub drive: Trajectory,
    /// Its table, checked against every limit.
    pub table: SetpointTable,
    /// How long the learned change was cut for, where it would have driven the rig past
    /// a limit or made parts clash (s of the record; 0 where nothing was cut).
    pub cut_s: f64,
    /// The model playing the next drive (the prediction's base for the run after it).
    pub played: Played,
    /// The error the model predicts for the next run, per axis (the comparison's
    /// window): this run's less what the change of drive changes in the model's reading.
    pub predicted_error_rms: [f64; 6],
    /// The encoders learned from, this run's error and the next run's predicted (the
    /// same way, from the model's encoders).
    pub joints: Vec<JointRow>,
}

/// The next drive from a run of `drive` whose record at the command's times `times_s`
/// (uniform) reads `recorded` against `expected`; the model is `scenario`, and `before`
/// the model playing `drive` (from the run before, not played again); `joints` the
/// record's encoders against the set-point trajectory, where it logs them. `iteration`
/// names the next drive in a refusal.
#[allow(clippy::too_many_arguments)]
fn learn(
    model: &RigModel,
    scenario: &Scenario,
    reference: &Trajectory,
    drive: &Trajectory,
    times_s: &[f64],
    recorded: &[[f64; 6]],
    expected: &[[f64; 6]],
    joints: &[JointError],
    before: &Played,
    iteration: usize,
) -> Result<Learned, IterateError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let error: Vec<[f64; 6]> = expected
        .iter()
        .zip(recorded)
        .map(|(e, r)| std::array::from_fn(|c| e[c] - r[c]))
        .collect();
    let delta = correction(
        model,
        spec,
        &scenario.simulation.gains,
        reference,
        &scenario.iteration,
        times_s,
        &error,
        joints,
    );
    // Where the changed drive would break a limit or make parts clash, the change is
    // cut there (faded out over CUT_FADE_S each side), not played past the limit.
    let c = &scenario.controller;
    let pace = c.planning_interval_s() / c.actual_interval_s;
    let mut stretches: Vec<(f64, f64)> = Vec::new();
    let keep = |stretches: &[(f64, f64)], tau: f64| {
        stretches.iter().fold(1.0, |k: f64, &(from, to)| {
            let outside = (from - tau).max(tau - to).max(0.0);
            k.min((0.5 * PI * (outside / CUT_FADE_S).min(1.0)).sin().powi(2))
        })
    };
    let mut cuts = 0;
    let (next, next_table) = loop {
        let next = moved(reference, drive, times_s, &delta, pace, &|tau| {
            keep(&stretches, tau)
        });
        let plan = setpoints::plan(model, &next, c.planning_interval_s());
        let found: Vec<(f64, f64)> = plan
            .violations
            .iter()
            .map(|v| (v.from_s, v.to_s))
            .chain(plan.clashes.iter().map(|c| (c.from_s, c.to_s)))
            .collect();
        if found.is_empty() {
            break (next, plan.setpoints);
        }
        if cuts == MAX_CUTS {
            let error = study::safe_plan(model, scenario, &next)
                .err()
                .unwrap_or_else(|| StudyError::Unsafe("a limit".into()));
            return Err(IterateError::Unsafe { iteration, error });
        }
        cuts += 1;
        stretches.extend(found);
    };
    let cut_s = times_s
        .iter()
        .filter(|&&t| keep(&stretches, t * pace) < 1.0)
        .count() as f64
        * (times_s[1] - times_s[0]);
    let span = scenario.profile.duration_s;
    let played = study::play(model, scenario, &next, &next_table, span, scenario.seed)?;
    let change = |pick: fn(&Played) -> &[[f64; 6]]| -> Vec<[f64; 6]> {
        let (a, b) = (
            played_at(before, pick(before), times_s),
            played_at(&played, pick(&played), times_s),
        );
        a.iter()
            .zip(&b)
            .map(|(a, b)| std::array::from_fn(|c| b[c] - a[c]))
            .collect()
    };
    let within = within_ends(scenario, times_s);
    let reading = change(|p| &p.ideal);
    let predicted: Vec<[f64; 6]> = (0..times_s.len())
        .map(|k| std::array::from_fn(|ch| error[k][ch] - reading[k][ch]))
        .collect();
    let zero = vec![[0.0; 6]; predicted.len()];
    let encoders = change(|p| &p.encoders);
    let joints = joint_rows(joints, &encoders, &within);
    Ok(Learned {
        drive: next,
        table: next_table,
        cut_s,
        predicted_error_rms: rms_by_axis(&predicted, &zero, &within),
        joints,
        played,
    })
}

/// Each logged joint's error (mean, RMS) over the comparison's window `within`, and its
/// RMS predicted once the next drive changes the encoders by `encoders`.
fn joint_rows(joints: &[JointError], encoders: &[[f64; 6]], within: &[bool]) -> Vec<JointRow> {
    // (mean, RMS about it) over the comparison's window.
    let spread = |x: &[f64]| -> (f64, f64) {
        let x: Vec<f64> = x
            .iter()
            .zip(within)
            .filter(|(_, keep)| **keep)
            .map(|(v, _)| *v)
            .collect();
        let mean = x.iter().sum::<f64>() / x.len().max(1) as f64;
        (mean, study::rms(x.iter().map(|v| v - mean)))
    };
    joints
        .iter()
        .map(|j| {
            let (error_mean, error_rms) = spread(&j.error);
            let after: Vec<f64> = j
                .error
                .iter()
                .zip(encoders)
                .map(|(e, d)| e - d[j.joint])
                .collect();
            JointRow {
                joint: j.joint,
                error_mean,
                error_rms,
                predicted_error_rms: spread(&after).1,
            }
        })
        .collect()
}

/// Runs `iterations` of drive iteration of `scenario` (the model) on `plant` (the same
/// test on another rig: a scenario overlay), from the scenario's own table. Refused
/// before any run if the margin on the plant passes 1 in any band, and at the first
/// drive that would break a limit.
pub fn simulate(
    model: &RigModel,
    scenario: &Scenario,
    plant: &Scenario,
    iterations: usize,
) -> Result<Simulated, IterateError> {
    let reference = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let bands = checked_margins(model, scenario, &reference, &plant.simulation.gains)?;
    let mut drive = reference.clone();
    let mut table = study::safe_plan(model, scenario, &drive)?.setpoints;
    let span = scenario.profile.duration_s;
    let mut model_run = study::play(model, scenario, &drive, &table, span, scenario.seed)?;
    let mut predicted = None;
    let mut rows = Vec::new();
    // The record over the command's duration, on the command's time, as the thesis
    // compares (the expectation holds the command's last value after it).
    loop {
        let k = rows.len();
        let Played {
            times_s,
            recorded,
            ideal,
            ..
        } = study::play(model, plant, &drive, &table, span, plant.seed + k as u64)?;
        let expected = study::expectation(scenario, &reference, &times_s)?;
        let within = within_ends(scenario, &times_s);
        let whole = vec![true; times_s.len()];
        rows.push(IterationRow {
            iteration: k,
            error_rms: rms_by_axis(&recorded, &expected, &within),
            motion_error_rms: rms_by_axis(&ideal, &expected, &within),
            sensor_own_rms: rms_by_axis(&recorded, &ideal, &within),
            whole_record_error_rms: rms_by_axis(&recorded, &expected, &whole),
            predicted_error_rms: predicted,
        });
        if k == iterations {
            return Ok(Simulated {
                below_the_sensor_at: rows.iter().position(IterationRow::below_the_sensor),
                rows,
                margins: bands,
                drive,
                table,
            });
        }
        let l = learn(
            model,
            scenario,
            &reference,
            &drive,
            &times_s,
            &recorded,
            &expected,
            &[],
            &model_run,
            k + 1,
        )?;
        (drive, table, predicted) = (l.drive, l.table, Some(l.predicted_error_rms));
        model_run = l.played;
    }
}

/// One hardware run learned from ([`from_record`]).
#[derive(Clone, Debug)]
pub struct FromRecord {
    /// The record's time of the command's start, in its own time base (s).
    pub command_start_in_record_s: f64,
    /// The record against the expectation, per axis (the comparison's window).
    pub error_rms: [f64; 6],
    /// The same over the whole record within the command's duration.
    pub whole_record_error_rms: [f64; 6],
    /// The margin per band, with the model as the plant (|1 − γ| where Q passes).
    pub margins: Vec<Band>,
    /// What the run teaches: the next drive, its table, the predicted error.
    pub learned: Learned,
}

/// The next drive from a hardware run of `drive` recorded as `record`. `scenario` is
/// the model (with a `fitted.toml` overlay where the rig was identified). The record
/// is aligned as `twin compare` aligns it, against the model playing `drive`'s table
/// (not the scenario's own: an iterated drive leads it), and compared on the command's
/// time over its duration.
pub fn from_record(
    model: &RigModel,
    scenario: &Scenario,
    drive: &Trajectory,
    record: &SensorChannels,
) -> Result<FromRecord, IterateError> {
    let reference = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let bands = checked_margins(model, scenario, &reference, &scenario.simulation.gains)?;
    let table = study::safe_plan(model, scenario, drive)?.setpoints;
    // The model's prediction of this drive, over the card's play and a little after.
    let c = &scenario.controller;
    let stretch = (c.actual_interval_s / c.planning_interval_s()).max(1.0);
    let span = scenario.profile.duration_s * stretch * 1.02 + 0.1;
    let prediction = study::play(model, scenario, drive, &table, span, scenario.seed)?;
    let rows: Vec<Row> = prediction
        .times_s
        .iter()
        .zip(&prediction.ideal)
        .map(|(&time_s, &ideal)| Row {
            time_s,
            recorded: ideal,
            volts: [0.0; 6],
            thesis: [0.0; 6],
            physics: [0.0; 6],
        })
        .collect();
    let offset_s = compare::offset_of(record, scenario, &rows)?;
    let data = compare::record_data(record, scenario)?;
    let end = scenario.profile.duration_s;
    let kept: Vec<usize> = (0..data.times_s.len())
        .filter(|&k| (0.0..=end).contains(&(data.times_s[k] - offset_s)))
        .collect();
    let times: Vec<f64> = kept.iter().map(|&k| data.times_s[k] - offset_s).collect();
    let recorded: Vec<[f64; 6]> = kept
        .iter()
        .map(|&k| std::array::from_fn(|ch| data.values[ch][k]))
        .collect();
    if times.len() < 3 {
        return Err(StudyError::Failed(format!(
            "the record overlaps the command in {} sample(s); expected the whole move recorded",
            times.len()
        ))
        .into());
    }
    let (times_s, recorded) = (&times[..], &recorded[..]);
    let expected = study::expectation(scenario, &reference, times_s)?;
    // The encoders against the set-point trajectory the scenario wants: the command's
    // inverse kinematics (eqs. 2.6, 2.7) as a change from home, at the same times.
    let g = &model.geometry;
    let home = kinematics::actuated(g, &g.home);
    let wanted: Vec<nalgebra::Vector6<f64>> = times_s
        .iter()
        .map(|&t| kinematics::actuated(g, &Pose::from_vector(&reference.pose_at(t))) - home)
        .collect();
    let joints: Vec<JointError> = record
        .joints
        .iter()
        .filter(|j| j.kind == crate::record::JointKind::Encoder)
        .map(|j| JointError {
            joint: j.joint,
            error: kept
                .iter()
                .zip(&wanted)
                .map(|(&k, q)| q[j.joint] - j.values[k])
                .collect(),
        })
        .collect();
    let learned = learn(
        model,
        scenario,
        &reference,
        drive,
        times_s,
        recorded,
        &expected,
        &joints,
        &prediction,
        1,
    )?;
    Ok(FromRecord {
        command_start_in_record_s: offset_s,
        error_rms: rms_by_axis(recorded, &expected, &within_ends(scenario, times_s)),
        whole_record_error_rms: rms_by_axis(recorded, &expected, &vec![true; times_s.len()]),
        margins: bands,
        learned,
    })
}
