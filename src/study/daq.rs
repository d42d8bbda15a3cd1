//! The virtual sensor on the plate read by the DAQ on its clock: the sensor's state
//! carried through every physics step, a sample kept every DAQ period. Reads a plate
//! motion and the sensor's spec; gives the DAQ's samples.

use nalgebra::Vector3;

use crate::physics::PlateMotion;
use crate::sensor::imu::{self, ImuSample, ImuSpec, ImuState};

/// When the DAQ reads the physics: every `every`-th step of `dt` (s), from step `phase`.
#[derive(Clone, Copy)]
pub(super) struct DaqClock {
    pub(super) dt: f64,
    pub(super) every: usize,
    pub(super) phase: usize,
}

/// Reads `motion` (each step's, or each part's where a step was taken in parts) with
/// `spec` as the DAQ records it: every `every`-th step's end. With
/// `static_gravity` the sensor reads that fixed specific force of gravity (sensor axes)
/// instead of projecting g through the plate's attitude.
pub(super) fn record(
    spec: &ImuSpec,
    motion: &[PlateMotion],
    gravity: &Vector3<f64>,
    static_gravity: Option<&Vector3<f64>>,
    seed: u64,
    clock: DaqClock,
) -> Vec<ImuSample> {
    let DaqClock { dt, every, phase } = clock;
    let mut state = ImuState::new(spec, seed);
    let mut out = Vec::with_capacity(motion.len() / every + 1);
    let sensed = |plate: &PlateMotion| match static_gravity {
        None => spec.sensed(plate, gravity),
        Some(up) => {
            let (a, w) = spec.sensed(plate, &Vector3::zeros());
            (a + up, w)
        }
    };
    // Before the first step the sensor sat on the plate at rest, the first step's
    // attitude to within its turn in one step.
    if let Some(first) = motion.first() {
        let (f, w) = sensed(&first.at_rest());
        state.settle(spec, &f, &w, dt);
    }
    // A motion ends a part of its step (a step taken in halves, `PlateMotion::part`);
    // the DAQ reads at the steps' ends.
    let mut k = 0;
    for plate in motion {
        let (f, w) = sensed(plate);
        let [from, to] = plate.part;
        let jump = spec.sensed_jump(plate);
        let sample = imu::sample_across(spec, &mut state, &f, &w, jump, (to - from) * dt);
        if to == 1.0 {
            if k % every == phase {
                out.push(sample);
            }
            k += 1;
        }
    }
    out
}

pub(super) fn channels(sample: &ImuSample) -> [f64; 6] {
    let (a, g) = (sample.accel_m_s2, sample.gyro_rad_s);
    [a.x, a.y, a.z, g.x, g.y, g.z]
}
