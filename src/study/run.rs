//! The run of a study ([`run`]): stages 1–3 of the scenario, refused if unsafe; the plate
//! motions its variants need; each variant's sensor reading its motion; the full record
//! compared with the expectations; the error budgets; and, where asked, the engine's own
//! share from a run at a finer step.

use nalgebra::Vector3;
use rayon::prelude::*;

use super::analysis::{axis_studies, compared_rows, rms};
use super::budget::{Reference, budget_variants, error_budget, sensor_without};
use super::daq::{DaqClock, channels, record};
use super::motion::{MotionKind, full_run, physics_motion, plate_motions};
use super::results::Source;
use super::results::{CONVERGENCE_REFINEMENT, Options, Study, StudyError, check_mounting};
use crate::model::RigModel;
use crate::physics::PlateMotion;
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::{self, Plan};
use crate::scenario::Scenario;
use crate::sensor::imu::ImuSample;

/// Runs `scenario` with its sensor on the physics twin and compares the record with the
/// thesis's and the full-physics expectations; as `options` ask, also builds the error
/// budget from the variants run in parallel and keeps the link poses for a recording.
/// `omega_rad_s` is the profile's frequency for amplitude and phase (10 rad/s for the
/// thesis's tests).
pub fn run(
    model: &RigModel,
    scenario: &Scenario,
    omega_rad_s: f64,
    options: Options,
) -> Result<Study, StudyError> {
    let wall = std::time::Instant::now();
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    check_mounting(model, spec)?;
    // Stages 1–3, refused if anything would break.
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
        .map_err(|e| StudyError::Failed(e.to_string()))?;
    let plan = safe_plan(model, scenario, &trajectory)?;
    let dt = scenario.simulation.dt_s;
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let every = (1.0 / (spec.daq.sample_rate_hz * dt)).round().max(1.0) as usize;
    // The commanded profile's end: the card plays it out more slowly; compare over the
    // command's own duration, as the thesis does.
    let steps = (scenario.profile.duration_s / dt).round() as usize;
    let start = trajectory.samples[0].pose;

    // The full run alone, or with the budget's variants (see `budget_variants`).
    let friction = model.has_friction();
    let variants = if options.budget {
        budget_variants(friction)
    } else {
        vec![Vec::new()]
    };
    // The plate motions the variants need, in parallel.
    let motions = plate_motions(
        model,
        scenario,
        &trajectory,
        &plan,
        &variants,
        steps,
        options,
    )?;
    let motion = |kind: MotionKind| {
        &motions
            .iter()
            .find(|(k, _)| *k == kind)
            .expect("every needed motion ran")
            .1
    };

    // The sensor of each variant reading its motion. The thesis removes the static 1 g:
    // gravity as the sensor reads it at the start pose.
    let start_rotation = start.rotation() * spec.plate_from_sensor.rotation.to_rotation_matrix();
    let static_g = start_rotation.transpose() * -gravity;
    let records: Vec<Vec<ImuSample>> = variants
        .par_iter()
        .map(|removed| {
            let fixed = removed
                .contains(&Source::GravityProjection)
                .then_some(&static_g);
            let plate = &motion(MotionKind::without(removed, friction)).plate;
            let s = sensor_without(spec, removed);
            record(
                &s,
                plate,
                &gravity,
                fixed,
                scenario.seed,
                DaqClock {
                    dt,
                    every,
                    phase: 0,
                },
            )
        })
        .collect();

    // The full record against the expectations, and the budget from the variants.
    let rows = compared_rows(spec, &trajectory, &records[0], scenario, &gravity, every);
    let minus_g = |c: usize| if c < 3 { static_g[c] } else { 0.0 };
    let axes = axis_studies(&rows, &minus_g, omega_rad_s);
    let budget_against = |reference: &dyn Fn() -> Reference| {
        options
            .budget
            .then(|| error_budget(&variants, &records, &reference()))
    };
    let budget = budget_against(&|| Reference::thesis(&rows, &minus_g));
    let budget_vs_expected =
        budget_against(&|| Reference::expected(spec, &trajectory, scenario, &static_g, &rows));
    let numerical_rms = if options.convergence {
        let coarse = &motion(MotionKind::without(&[], false)).plate;
        Some(numerical_rms(
            model,
            scenario,
            &trajectory,
            &plan,
            coarse,
            steps,
            every,
        )?)
    } else {
        None
    };
    let (full, motions_summed_s) = full_run(motions);
    Ok(Study {
        static_reading: std::array::from_fn(minus_g),
        rows,
        axes,
        budget,
        budget_vs_expected,
        numerical_rms,
        loop_closure_max_m: full.loop_closure_max_m,
        plate_tracking_rms_m: (full.tracking_sq_m2 / steps.max(1) as f64).sqrt(),
        physics_steps: full.physics_steps,
        physics_wall_s: full.wall_s,
        physics_steps_wall_s: full.steps_wall_s,
        record_steps: full.trace.len(),
        motions_summed_s,
        trace: full.trace,
        frames: full.frames,
        runs: variants.len(),
        wall_s: wall.elapsed().as_secs_f64(),
    })
}

/// Stages 2 and 3 of `trajectory` at the card's planning interval, refused if anything
/// would break a limit or clash.
pub(crate) fn safe_plan(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
) -> Result<Plan, StudyError> {
    let plan = setpoints::plan(model, trajectory, scenario.controller.planning_interval_s());
    if let Some(v) = plan.violations.first() {
        return Err(StudyError::Unsafe(v.to_string()));
    }
    if let Some(c) = plan.clashes.first() {
        return Err(StudyError::Unsafe(c.to_string()));
    }
    Ok(plan)
}

/// The engine's share of the error: the full run again at a [`CONVERGENCE_REFINEMENT`]
/// times finer step, both motions read by the noiseless sensor at the same DAQ times;
/// per axis the RMS of the difference.
pub(super) fn numerical_rms(
    model: &RigModel,
    scenario: &Scenario,
    trajectory: &Trajectory,
    plan: &Plan,
    coarse: &[PlateMotion],
    steps: usize,
    every: usize,
) -> Result<[f64; 6], StudyError> {
    let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
    let r = CONVERGENCE_REFINEMENT;
    let mut fine = scenario.clone();
    fine.simulation.dt_s /= r as f64;
    let card = scenario.card(model, trajectory, &plan.setpoints);
    let motion = physics_motion(model, &fine, trajectory, &card, steps * r, 0.0)?;
    let (quiet, dt) = (spec.without_noise(), scenario.simulation.dt_s);
    let gravity = Vector3::new(0.0, 0.0, scenario.simulation.gravity_m_s2);
    let seed = scenario.seed;
    let a = record(
        &quiet,
        coarse,
        &gravity,
        None,
        seed,
        DaqClock {
            dt,
            every,
            phase: 0,
        },
    );
    // The fine run's sample at the end of the same coarse step.
    let fine_clock = DaqClock {
        dt: dt / r as f64,
        every: every * r,
        phase: r - 1,
    };
    let b = record(&quiet, &motion.plate, &gravity, None, seed, fine_clock);
    let n = a.len().min(b.len());
    Ok(std::array::from_fn(|c| {
        rms((0..n).map(|k| channels(&a[k])[c] - channels(&b[k])[c]))
    }))
}
