//! The identification's problem: the twin as a function of the parameters (the physics
//! re-run only when the card's interval, the servos' gain or the joints' friction or
//! damping moves, cached by their value; the sensor's parameters re-read the stored
//! motion), its residual against the record (the sensor's channels and the card's
//! encoder logs) and its derivatives.

use std::sync::{Arc, Mutex};

use nalgebra::{UnitQuaternion, Vector3};
use rayon::prelude::*;

use super::noise::Channels;
use super::parameters::*;
use crate::model::RigModel;
use crate::physics::{PlateMotion, SimRig};
use crate::pipeline::card::Card;
use crate::pipeline::profile::{self, Trajectory};
use crate::pipeline::setpoints::SetpointTable;
use crate::scenario::Scenario;
use crate::sensor::imu::{self, ImuSpec, ImuState};
use crate::study::{Simulated, StudyError, safe_plan, settled, simulated_plate};

/// The record as the fit sees it: per channel the samples in physical units at
/// `times_s` (the record's own time base).
pub struct Data {
    /// Record times of the samples (s), uniform.
    pub times_s: Vec<f64>,
    /// Per channel, the samples: the sensor's six (m/s², rad/s), then one per encoder
    /// log of [`Data::encoders`] (m, rad).
    pub values: Channels,
    /// The card's encoder logs the record has, in `values`' order after the sensor's.
    pub encoders: Vec<Encoder>,
}

/// An encoder log of the record: which actuated joint it reads and its count.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    /// The joint, in [`crate::record::JOINTS`] order.
    pub joint: usize,
    /// Its count (m or rad): the smallest step the log makes.
    pub resolution: f64,
}

/// The parameters a physics run depends on: the card's interval, the gain scale and
/// the friction's scales (where they act on the rig).
pub(super) type PhysicsKey = [f64; 4];
/// The parameters that move the plate, in [`PhysicsKey`]'s order.
const PHYSICS: [usize; 4] = [INTERVAL, SERVO_GAIN, JOINT_FRICTION, JOINT_DAMPING];
/// A physics run's plate and joints, one per step, shared between the fit's threads.
pub(super) type Motion = Arc<Simulated>;

/// The fit's physics step on a rig with Coulomb friction, at most (s). At the default
/// 1 ms the twin's joints stick and slip at its steps' ends (`tests/physics_reference.rs`,
/// FRICTION_ACCEL_SHORTFALL_M_S2: 31 mm/s² on az against a converged MuJoCo), and a fit
/// of MuJoCo's record of such a rig there walks off: the DAQ's start by 82σ, the clock
/// by 18σ, the friction by 4.5σ; at 0.25 ms every parameter is within 2.7σ or named
/// (`tests/identification.rs`). It costs the fit four times the physics there.
pub const FRICTION_DT_S: f64 = 0.25e-3;

impl Data {
    /// The samples whose time less `offset_s` lies within [0, `duration_s`]: the move,
    /// the command starting at `offset_s`.
    pub fn during(&self, offset_s: f64, duration_s: f64) -> Self {
        let inside: Vec<usize> = (0..self.times_s.len())
            .filter(|&k| (0.0..=duration_s).contains(&(self.times_s[k] - offset_s)))
            .collect();
        Self {
            times_s: inside.iter().map(|&k| self.times_s[k]).collect(),
            values: self
                .values
                .iter()
                .map(|v| inside.iter().map(|&k| v[k]).collect())
                .collect(),
            encoders: self.encoders.clone(),
        }
    }
}

/// What a settled rig depends on: the physics parameters but the interval, the card's
/// first point and the effort holding it.
type SettleKey = (PhysicsKey, [f64; 6], [f64; 6]);

/// The twin as a function of the parameters.
pub struct Problem<'a> {
    pub(super) model: &'a RigModel,
    /// The scenario, its physics step at most [`FRICTION_DT_S`] on a rig with Coulomb
    /// friction.
    pub(super) scenario: Scenario,
    pub(super) trajectory: Trajectory,
    pub(super) table: SetpointTable,
    /// The noiseless sensor with the scenario's assumptions.
    pub(super) base: ImuSpec,
    /// How long each physics run lasts from the card's start (s).
    pub(super) simulate_s: f64,
    /// Which parameters act on this rig ([`Problem::acts`]).
    acts: [bool; COUNT],
    /// The actuated joints whose encoders the record logs, read after the sensor's
    /// channels ([`Problem::reading_encoders`]).
    encoders: Vec<usize>,
    /// Physics runs made, by their parameters.
    pub(super) cache: Mutex<Vec<(PhysicsKey, Motion)>>,
    /// The rigs settled on the card's first point, by the physics parameters other than
    /// the card's interval (which moves the card, not where it rests), the point and the
    /// effort it is held with: a run at another interval starts from a copy
    /// (`SimRig: Clone`, the copy stepping as the rig would to the last bit).
    settles: Mutex<Vec<(SettleKey, SimRig)>>,
    /// Physics runs and their wall time (s).
    pub(super) physics: Mutex<(usize, f64)>,
}

impl<'a> Problem<'a> {
    /// The twin of `scenario` (its assumptions the starting point), simulated for
    /// `simulate_s` from the card's start; on a rig whose URDF declares Coulomb
    /// friction, at a physics step of at most [`FRICTION_DT_S`].
    pub fn new(
        model: &'a RigModel,
        scenario: &Scenario,
        simulate_s: f64,
    ) -> Result<Self, StudyError> {
        let spec = scenario.sensor.as_ref().ok_or(StudyError::NoSensor)?;
        let trajectory = profile::integrate(&scenario.profile, &model.geometry.home)
            .map_err(|e| StudyError::Failed(e.to_string()))?;
        let table = safe_plan(model, scenario, &trajectory)?.setpoints;
        let mut base = spec.clone();
        for triad in [&mut base.accel, &mut base.gyro] {
            triad.noise_density = 0.0;
            triad.bias_instability = 0.0;
        }
        base.daq.quantise = false;
        let mut acts = [true; COUNT];
        acts[JOINT_FRICTION] = model.joints.iter().any(|j| j.dynamics.friction != 0.0);
        // The damping acts once the record has an encoder log (`reading_encoders`).
        acts[JOINT_DAMPING] = false;
        let mut scenario = scenario.clone();
        if acts[JOINT_FRICTION] {
            scenario.simulation.dt_s = scenario.simulation.dt_s.min(FRICTION_DT_S);
        }
        Ok(Self {
            model,
            acts,
            encoders: Vec::new(),
            scenario,
            trajectory,
            table,
            base,
            simulate_s,
            cache: Mutex::new(Vec::new()),
            settles: Mutex::new(Vec::new()),
            physics: Mutex::new((0, 0.0)),
        })
    }

    /// The same twin reading, after the sensor's six channels, the encoders of
    /// `joints` ([`crate::record::JOINTS`] order), as a record with those encoder logs
    /// has them ([`Data::encoders`]).
    /// The joints' damping is fitted then, where the URDF declares it: from the
    /// sensor alone it is not (see [`Problem::why_not_fitted`]).
    pub fn reading_encoders(mut self, joints: Vec<usize>) -> Self {
        self.acts[JOINT_DAMPING] = !joints.is_empty() && self.declares_damping();
        self.encoders = joints;
        self
    }

    fn declares_damping(&self) -> bool {
        self.model.joints.iter().any(|j| j.dynamics.damping != 0.0)
    }

    /// Why parameter `i` is not fitted on this rig and record (None where it is
    /// fitted).
    pub fn why_not_fitted(&self, i: usize) -> Option<&'static str> {
        match (self.acts[i], i) {
            (true, _) => None,
            (false, JOINT_DAMPING) if self.declares_damping() => Some(
                "the sensor alone does not tell it from the servo gain: give the card's encoder log",
            ),
            (false, _) => Some("not in the rig's URDF: nothing to fit"),
        }
    }

    /// The actuated joints whose encoders the twin reads after the sensor's channels.
    pub fn encoders(&self) -> &[usize] {
        &self.encoders
    }

    /// Which parameters act on this rig and record: all but a friction scale where
    /// the URDF declares none of that friction (a scale of nothing, not fitted and not
    /// reported as a direction the record leaves open), and the damping's without an
    /// encoder log.
    pub fn acts(&self) -> [bool; COUNT] {
        self.acts
    }

    /// The parameters the scenario assumes, with `time_offset_s` for the record's start.
    pub fn assumed(&self, time_offset_s: f64) -> [f64; COUNT] {
        let mut theta = [0.0; COUNT];
        let s = &self.base;
        theta[INTERVAL] = self.scenario.controller.actual_interval_s;
        theta[SERVO_GAIN] = 1.0;
        theta[TIME_OFFSET] = time_offset_s;
        theta[JOINT_FRICTION] = self.scenario.simulation.joint_friction_scale;
        theta[JOINT_DAMPING] = self.scenario.simulation.joint_damping_scale;
        for i in 0..3 {
            theta[POSITION + i] = s.plate_from_sensor.translation.vector[i];
            theta[ACCEL_BIAS + i] = s.accel.bias[i];
            theta[GYRO_BIAS + i] = s.gyro.bias[i];
            theta[ACCEL_SCALE + i] = s.accel.scale_factor_error[i];
            theta[GYRO_SCALE + i] = s.gyro.scale_factor_error[i];
        }
        theta
    }

    /// The sensor with the parameters `theta` (noiseless).
    pub fn sensor(&self, theta: &[f64; COUNT]) -> ImuSpec {
        let mut s = self.base.clone();
        let v = |first: usize| Vector3::new(theta[first], theta[first + 1], theta[first + 2]);
        s.plate_from_sensor.translation.vector = v(POSITION);
        s.plate_from_sensor.rotation =
            self.base.plate_from_sensor.rotation * UnitQuaternion::from_scaled_axis(v(ROTATION));
        s.accel.bias = v(ACCEL_BIAS);
        s.gyro.bias = v(GYRO_BIAS);
        s.accel.scale_factor_error = v(ACCEL_SCALE);
        s.gyro.scale_factor_error = v(GYRO_SCALE);
        s
    }

    /// The scenario with the physics parameters of `theta`: the card at the fitted
    /// interval, every PD gain scaled, the Coulomb friction and the damping scaled (at
    /// least none).
    pub fn physics_scenario(&self, theta: &[f64; COUNT]) -> Scenario {
        let mut s = self.scenario.clone();
        s.controller.actual_interval_s = theta[INTERVAL];
        s.simulation.joint_friction_scale = theta[JOINT_FRICTION].max(0.0);
        s.simulation.joint_damping_scale = theta[JOINT_DAMPING].max(0.0);
        let g = &mut s.simulation.gains;
        let k = theta[SERVO_GAIN];
        g.prismatic_kp_n_m *= k;
        g.prismatic_kd_n_s_m *= k;
        g.revolute_kp_nm_rad *= k;
        g.revolute_kd_nm_s_rad *= k;
        s
    }

    /// What the physics run of `theta` depends on: its physics parameters, the
    /// friction's scales at least none and nothing where they do not act.
    fn physics_key(&self, theta: &[f64; COUNT]) -> PhysicsKey {
        PHYSICS.map(|i| match (self.acts[i], i) {
            (false, _) => 0.0,
            (true, JOINT_FRICTION | JOINT_DAMPING) => theta[i].max(0.0),
            (true, _) => theta[i],
        })
    }

    /// The plate's motion at the physics parameters of `theta`, run once per value.
    fn motion(&self, theta: &[f64; COUNT]) -> Result<Motion, StudyError> {
        let key = self.physics_key(theta);
        if let Some((_, m)) = self
            .cache
            .lock()
            .expect("cache")
            .iter()
            .find(|(k, _)| *k == key)
        {
            return Ok(m.clone());
        }
        if !(key[0] > 0.0 && key[1] > 0.0) {
            return Err(StudyError::Failed(format!(
                "the fit left the rig: interval {} ms, servo gain scale {}",
                key[0] * 1e3,
                key[1]
            )));
        }
        let wall = std::time::Instant::now();
        let scenario = self.physics_scenario(theta);
        let card = Card::load(
            self.model,
            &self.trajectory,
            &self.table,
            &scenario.controller,
            scenario.simulation.gravity_m_s2,
        );
        let rig = self.settled(&key, &scenario, &card)?;
        let motion = Arc::new(simulated_plate(
            rig,
            self.model,
            &scenario,
            &self.trajectory,
            &card,
            self.simulate_s,
        )?);
        let mut p = self.physics.lock().expect("physics");
        p.0 += 1;
        p.1 += wall.elapsed().as_secs_f64();
        let mut cache = self.cache.lock().expect("cache");
        if cache.len() > 64 {
            cache.remove(0);
        }
        cache.push((key, motion.clone()));
        Ok(motion)
    }

    /// The rig of the physics parameters `key` settled on `card`'s first point: a copy
    /// of one settled before where only the interval differed.
    fn settled(
        &self,
        key: &PhysicsKey,
        scenario: &Scenario,
        card: &Card,
    ) -> Result<SimRig, StudyError> {
        let mut at_rest = *key;
        at_rest[0] = 0.0;
        let settle_key = (at_rest, card.setpoint(0.0), card.holding());
        let known = self.settles.lock().expect("settles");
        if let Some((_, rig)) = known.iter().find(|(k, _)| *k == settle_key) {
            return Ok(rig.clone());
        }
        drop(known);
        let rig = settled(self.model, scenario, &self.trajectory, card)?;
        let mut known = self.settles.lock().expect("settles");
        if known.len() > 16 {
            known.remove(0);
        }
        known.push((settle_key, rig.clone()));
        Ok(rig)
    }

    /// Physics runs made and their summed wall time (s).
    pub fn physics_runs(&self) -> (usize, f64) {
        *self.physics.lock().expect("physics")
    }

    /// The twin's noiseless reading at every record time `times_s` with `theta`: the
    /// sensor's six channels, then the encoders it reads.
    pub fn predict(&self, theta: &[f64; COUNT], times_s: &[f64]) -> Result<Channels, StudyError> {
        let motion = self.motion(theta)?;
        Ok(self.read(theta, &motion, times_s))
    }

    /// The sensor of `theta` reading `motion`'s plate, and the encoders its joints.
    fn read(&self, theta: &[f64; COUNT], motion: &Simulated, times_s: &[f64]) -> Channels {
        let mut out = self.read_sensor(theta, &motion.plate, times_s);
        out.extend(self.read_encoders(theta, &motion.joints, times_s));
        out
    }

    /// The encoders at `times_s` with the record's start of `theta`: at rest before
    /// the card's start (`joints[0]`), linear between the steps' ends (`joints[k]` at
    /// the end of step k), held after the last.
    fn read_encoders(
        &self,
        theta: &[f64; COUNT],
        joints: &[[f64; 6]],
        times_s: &[f64],
    ) -> Channels {
        let dt = self.scenario.simulation.dt_s;
        let last = joints.len() - 1;
        self.encoders
            .iter()
            .map(|&c| {
                times_s
                    .iter()
                    .map(|&t| {
                        let x = ((t - theta[TIME_OFFSET]) / dt).clamp(0.0, last as f64);
                        let k = (x.floor() as usize).min(last.saturating_sub(1));
                        let u = x - k as f64;
                        let next = joints[(k + 1).min(last)][c];
                        joints[k][c] + u * (next - joints[k][c])
                    })
                    .collect()
            })
            .collect()
    }

    fn read_sensor(
        &self,
        theta: &[f64; COUNT],
        motion: &[PlateMotion],
        times_s: &[f64],
    ) -> Channels {
        let spec = self.sensor(theta);
        let dt = self.scenario.simulation.dt_s;
        let gravity = Vector3::new(0.0, 0.0, self.scenario.simulation.gravity_m_s2);
        let mut state = ImuState::new(&spec, 0);
        let reading = |s: imu::ImuSample| {
            let (a, g) = (s.accel_m_s2, s.gyro_rad_s);
            [a.x, a.y, a.z, g.x, g.y, g.z]
        };
        // As the record's sensor: at rest on the plate before the first step, reading
        // the rest at the card's start (one more step at rest changes nothing).
        let mut rest = [0.0; 6];
        if let Some(first) = motion.first() {
            let (f, w) = spec.sensed(&first.at_rest(), &gravity);
            state.settle(&spec, &f, &w, dt);
            rest = reading(imu::sample(&spec, &mut state.clone(), &f, &w, dt));
        }
        // Each sample at its place among the steps (or their parts, `PlateMotion::part`;
        // `k` counts the steps): at or before the card's start the rest, within a step
        // the pole's own curve from its start ([`imu::reading_within`]; held at the first
        // step's end it pulled the fitted start 0.46 ms early on an independent rig's
        // record, drawn as a line it gave the fit a tenth more slope), after the last held.
        let at = |t: f64| (t - theta[TIME_OFFSET]) / dt;
        let mut order: Vec<usize> = (0..times_s.len()).collect();
        order.sort_by(|&a, &b| times_s[a].total_cmp(&times_s[b]));
        let mut out: Channels = vec![vec![0.0; times_s.len()]; 6];
        let mut put = |i: usize, r: &[f64; 6]| (0..6).for_each(|c| out[c][i] = r[c]);
        let (mut next, mut last, mut k) = (0, rest, 0);
        for plate in motion {
            let (f, w) = spec.sensed(plate, &gravity);
            let jump = spec.sensed_jump(plate);
            let [from, to] = plate.part;
            let span = (to - from) * dt;
            while let Some(&i) = order.get(next) {
                let x = at(times_s[i]) - k as f64;
                if x >= to {
                    break;
                }
                let r = if x <= from {
                    last
                } else {
                    let u = (x - from) / (to - from);
                    imu::reading_within(&spec, &state, &f, &w, jump, span, u)
                };
                put(i, &r);
                next += 1;
            }
            last = reading(imu::sample_across(&spec, &mut state, &f, &w, jump, span));
            if to == 1.0 {
                k += 1;
            }
        }
        for &i in &order[next..] {
            put(i, &last);
        }
        out
    }

    /// The record less the twin, per channel (not whitened).
    pub fn residual(&self, theta: &[f64; COUNT], data: &Data) -> Result<Channels, StudyError> {
        Ok(less(&data.values, &self.predict(theta, &data.times_s)?))
    }

    /// The derivatives of the twin's reading at `times_s` along each parameter in
    /// tolerance units, by central differences of one tolerance (the parameters that
    /// move the plate of [`PHYSICS_DIFFERENCE`], re-running the physics in parallel;
    /// zero along a parameter that does not act): per parameter, per channel, per
    /// sample.
    pub fn sensitivities(
        &self,
        theta: &[f64; COUNT],
        times_s: &[f64],
    ) -> Result<Vec<Channels>, StudyError> {
        let local = self.local(theta, times_s)?;
        Ok(self.sensitivities_near(theta, &local, times_s))
    }

    /// Whether the physics is re-run when parameter `i` moves.
    fn moves(&self, i: usize) -> bool {
        PARAMETERS[i].moves_plate && self.acts[i]
    }

    /// `theta` moved along parameter `i` by `sign` steps of its central difference,
    /// and that step (tolerances).
    fn shifted(&self, theta: &[f64; COUNT], i: usize, sign: f64) -> ([f64; COUNT], f64) {
        let h = if self.moves(i) {
            PHYSICS_DIFFERENCE
        } else {
            1.0
        };
        let mut t = *theta;
        t[i] += sign * h * PARAMETERS[i].tolerance_si;
        (t, h)
    }

    /// The twin near the physics of `theta`, at `times_s`: its motion there and the
    /// reading's derivative along each parameter that moves the plate (central
    /// differences, the runs in parallel and cached).
    pub(super) fn local(&self, theta: &[f64; COUNT], times_s: &[f64]) -> Result<Local, StudyError> {
        let physics: Vec<usize> = (0..COUNT).filter(|&i| self.moves(i)).collect();
        let runs: Vec<[f64; COUNT]> = std::iter::once(*theta)
            .chain(physics.iter().flat_map(|&i| {
                [
                    self.shifted(theta, i, 1.0).0,
                    self.shifted(theta, i, -1.0).0,
                ]
            }))
            .collect();
        let motions = runs
            .par_iter()
            .map(|t| self.motion(t))
            .collect::<Result<Vec<Motion>, _>>()?;
        let columns = physics
            .par_iter()
            .map(|&i| {
                let ((up, h), (down, _)) =
                    (self.shifted(theta, i, 1.0), self.shifted(theta, i, -1.0));
                let (a, b) = (self.predict(&up, times_s)?, self.predict(&down, times_s)?);
                Ok((i, difference(&a, &b, h)))
            })
            .collect::<Result<Vec<_>, StudyError>>()?;
        Ok(Local {
            theta: *theta,
            motion: motions[0].clone(),
            columns,
        })
    }

    /// The twin's reading at `times_s` with `theta` as `local` has it: the sensor of
    /// `theta` reading `local`'s motion, and the physics parameters' moves from
    /// `local`'s along their derivatives there (exact at `local`'s physics, first
    /// order near it; no physics run).
    pub(super) fn predict_near(
        &self,
        theta: &[f64; COUNT],
        local: &Local,
        times_s: &[f64],
    ) -> Channels {
        let mut out = self.read(theta, &local.motion, times_s);
        for (i, column) in &local.columns {
            let moved = (theta[*i] - local.theta[*i]) / PARAMETERS[*i].tolerance_si;
            if moved != 0.0 {
                for (o, d) in out.iter_mut().zip(column) {
                    for (o, d) in o.iter_mut().zip(d) {
                        *o += moved * d;
                    }
                }
            }
        }
        out
    }

    /// The record less the twin as `local` has it ([`Problem::predict_near`]).
    pub(super) fn residual_near(
        &self,
        theta: &[f64; COUNT],
        local: &Local,
        data: &Data,
    ) -> Channels {
        less(
            &data.values,
            &self.predict_near(theta, local, &data.times_s),
        )
    }

    /// The derivatives of [`Problem::predict_near`] at `theta` along each parameter
    /// (tolerance units): `local`'s along the physics parameters, central differences
    /// of the sensor reading `local`'s motion along the others, zero along a
    /// parameter that does not act. At `local`'s own parameters these are
    /// [`Problem::sensitivities`].
    pub(super) fn sensitivities_near(
        &self,
        theta: &[f64; COUNT],
        local: &Local,
        times_s: &[f64],
    ) -> Vec<Channels> {
        (0..COUNT)
            .into_par_iter()
            .map(|i| {
                if let Some((_, column)) = local.columns.iter().find(|(j, _)| *j == i) {
                    return column.clone();
                }
                if !self.acts[i] {
                    return vec![vec![0.0; times_s.len()]; 6 + self.encoders.len()];
                }
                let ((up, h), (down, _)) =
                    (self.shifted(theta, i, 1.0), self.shifted(theta, i, -1.0));
                let (a, b) = (
                    self.read(&up, &local.motion, times_s),
                    self.read(&down, &local.motion, times_s),
                );
                difference(&a, &b, h)
            })
            .collect()
    }
}

/// The twin near one point of its physics ([`Problem::local`]): the motion there and,
/// per parameter that moves the plate, the reading's derivative (tolerance units, per
/// channel, per sample of the times it was made for).
pub(super) struct Local {
    /// The parameters it was made at.
    pub(super) theta: [f64; COUNT],
    motion: Motion,
    columns: Vec<(usize, Channels)>,
}

/// `a` less `b`, channel by channel.
pub(super) fn less(a: &Channels, b: &Channels) -> Channels {
    a.iter()
        .zip(b)
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x - y).collect())
        .collect()
}

/// The central difference of `up` and `down`, a step of `h` each way.
fn difference(up: &Channels, down: &Channels, h: f64) -> Channels {
    up.iter()
        .zip(down)
        .map(|(a, b)| a.iter().zip(b).map(|(x, y)| 0.5 * (x - y) / h).collect())
        .collect()
}
