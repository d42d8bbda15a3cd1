//! A set-point table played on the physics twin and read by the DAQ, as a rig's run
//! records it: the plate following the card loaded with the table, the scenario's
//! sensor as mounted, and the same sensor ideal (no noise, bias, scale or cross-axis;
//! its pole kept), so that what the rig's motion adds and what the sensor adds can be
//! told apart. Also what the sensor should read of the command at the record's times.
//! Reads the model, a scenario and the table; gives [`Played`]. For drive iteration
//! (`twin iterate`), where the table is not the scenario's own.

use nalgebra::Vector3;

use super::daq::{DaqClock, channels, record};
use super::expectation::filtered_expectation;
use super::motion::physics_motion;
use super::results::StudyError;
use crate::model::RigModel;
use crate::pipeline::profile::Trajectory;
use crate::pipeline::setpoints::SetpointTable;
use crate::scenario::Scenario;

/// One run's record on the DAQ's clock, from the card's start.
#[derive(Clone, Debug)]
pub struct Played {
    /// Each sample's time from the card's start (s).
    pub times_s: Vec<f64>,
    /// The scenario's sensor (m/s², rad/s; sensor axes, gravity included).
    pub recorded: Vec<[f64; 6]>,
    /// The same sensor ideal: its pole alone.
    pub ideal: Vec<[f64; 6]>,
    /// The card's encoders at the same samples [Δd1 Δd2 Δd3 θ1 θ2 θ3] (m, rad; changes
    /// from home).
    pub encoders: Vec<[f64; 6]>,
}

/// Plays `table` on `scenario`'s rig (its controller, servos, clock and sensor) for
/// `record_s` from the card's start, the card's model feed-forward (where the scenario
/// has it) planned along `drive`, the trajectory the table is the inverse kinematics of.
/// The noise is drawn from `seed`.
pub fn play(
    model: &RigModel,
    scenario: &Scenario,
    drive: &Trajectory,
    table: &SetpointTable,
    record_s: f64,
    seed: u64,
) -> Result<Played, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let dt = scenario.simulation.dt_s;
    let every = (1.0 / (spec.daq.sample_rate_hz * dt)).round().max(1.0) as usize;
    let steps = (record_s / dt).round() as usize;
    let card = scenario.card(model, drive, table);
    let motion = physics_motion(model, scenario, drive, &card, steps, 0.0)?;
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let clock = DaqClock {
        dt,
        every,
        phase: 0,
    };
    let read = |s| -> Vec<[f64; 6]> {
        record(s, &motion.plate, &gravity, None, seed, clock)
            .iter()
            .map(channels)
            .collect()
    };
    let recorded = read(spec);
    let ideal = read(&spec.without_noise().without_scale_alignment());
    let times_s = (0..recorded.len())
        .map(|n| (n * every + 1) as f64 * dt)
        .collect();
    // Sample n is read at the end of step n·every, as the sensor's.
    let encoders = (0..recorded.len())
        .map(|n| motion.trace[n * every].report.position)
        .collect();
    Ok(Played {
        times_s,
        recorded,
        ideal,
        encoders,
    })
}

/// What `scenario`'s sensor, as mounted and ideal but for its pole, should read of the
/// commanded `trajectory` at `times_s` (from the command's start; held after the
/// profile's end): the full physics of the command through the pole (`twin expected`).
pub fn expectation(
    scenario: &Scenario,
    trajectory: &Trajectory,
    times_s: &[f64],
) -> Result<Vec<[f64; 6]>, StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    Ok(filtered_expectation(
        spec,
        trajectory,
        scenario.profile.duration_s,
        &gravity,
        None,
        times_s,
    ))
}
