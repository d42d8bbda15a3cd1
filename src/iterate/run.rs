//! Drive iteration run offline ([`simulate`]): the drive played on a plant the model
//! does not know (a scenario overlay of other servos, clock or mounting), its error at
//! the sensor learned by the model's inverse ([`learning`](super::learning)), the next
//! drive's table planned and checked against every limit, and again; per iteration the
//! error per axis, the part of it the rig's motion makes and the part the sensor makes.

use nalgebra::Vector6;

use super::learning::{Band, correction, margins};
use crate::model::RigModel;
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::SetpointTable;
use crate::scenario::Scenario;
use crate::study::{self, Played, StudyError};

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
    /// The last drive's table, as `twin export` writes it.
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

/// The drive moved by `delta` (at the record's real times `times_s`, uniform): each
/// sample of the drive, at drive time τ, played by the card at τ / `pace`.
fn moved(drive: &Trajectory, times_s: &[f64], delta: &[Vector6<f64>], pace: f64) -> Trajectory {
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
    let h = drive.sample_interval_s;
    let mut next = drive.clone();
    for s in &mut next.samples {
        let tau = s.time_s;
        s.pose = s.pose.offset_by(&at(tau));
        s.velocity += (at(tau + h) - at(tau - h)) / (2.0 * h);
    }
    next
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
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let law = scenario.iteration;
    let reference = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let bands = margins(
        model,
        &reference,
        &scenario.simulation.gains,
        &plant.simulation.gains,
        &law,
    );
    if let Some(b) = bands.iter().find(|b| b.margin >= 1.0) {
        return Err(IterateError::Diverges {
            gain: law.learning_gain,
            from_hz: b.from_hz,
            to_hz: b.to_hz,
            margin: b.margin,
        });
    }
    let c = &scenario.controller;
    let pace = c.planning_interval_s() / c.actual_interval_s;
    let mut drive = reference.clone();
    let mut rows = Vec::new();
    let mut record_s: Option<f64> = None;
    loop {
        let k = rows.len();
        let table = study::safe_plan(model, scenario, &drive)
            .map_err(|error| IterateError::Unsafe {
                iteration: k,
                error,
            })?
            .setpoints;
        // The record over the command's duration, on the command's time, as the thesis
        // compares (the expectation holds the command's last value after it).
        let span = *record_s.get_or_insert(scenario.profile.duration_s);
        let Played {
            times_s,
            recorded,
            ideal,
        } = study::play(model, plant, &drive, &table, span, plant.seed + k as u64)?;
        let expected = study::expectation(scenario, &reference, &times_s)?;
        let within: Vec<bool> = times_s
            .iter()
            .map(|&t| t >= ENDS_S && t <= span - ENDS_S)
            .collect();
        let whole = vec![true; times_s.len()];
        rows.push(IterationRow {
            iteration: k,
            error_rms: rms_by_axis(&recorded, &expected, &within),
            motion_error_rms: rms_by_axis(&ideal, &expected, &within),
            sensor_own_rms: rms_by_axis(&recorded, &ideal, &within),
            whole_record_error_rms: rms_by_axis(&recorded, &expected, &whole),
        });
        if k == iterations {
            return Ok(Simulated {
                below_the_sensor_at: rows.iter().position(IterationRow::below_the_sensor),
                rows,
                margins: bands,
                table,
            });
        }
        let error: Vec<[f64; 6]> = expected
            .iter()
            .zip(&recorded)
            .map(|(e, r)| std::array::from_fn(|c| e[c] - r[c]))
            .collect();
        let delta = correction(
            model,
            spec,
            &scenario.simulation.gains,
            &reference,
            &law,
            &times_s,
            &error,
        );
        drive = moved(&drive, &times_s, &delta, pace);
    }
}
