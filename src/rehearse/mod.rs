//! Pre-flight rehearsal (`twin rehearse FLIGHT`): a rocket flight cued onto the rig
//! ([`crate::flight::cueing`]), played on the physics twin with the virtual IMU, and the rig's
//! record compared with what the IMU in flight would read, axis by axis, with the
//! limits that bound the cue, the flight's events, and a verdict in plain words.
//! It reads a [`Flight`] (from [`crate::flight`]) and a base scenario; `verdict.rs`
//! holds how each axis fared, the limits that bound the cue and the verdict.

mod verdict;

pub use verdict::{AxisRehearsal, Bound, FOLLOWS_CORRELATION};
use verdict::{bounds, verdict};

use nalgebra::{Rotation3, Vector3};

use crate::flight::Flight;
use crate::flight::cueing::{self, Cue};
use crate::model::RigModel;
use crate::scenario::Scenario;
use crate::study::{self, AXES, Study};
use crate::units::STANDARD_GRAVITY;

/// A rehearsed flight.
pub struct Rehearsal {
    /// The flight.
    pub flight: Flight,
    /// What the cue did.
    pub cue: Cue,
    /// The scenario the rig played (the base's controller, sensor and simulation).
    pub scenario: Scenario,
    /// The physics twin's run with the sensor.
    pub study: Study,
    /// The flight's signal at each DAQ sample, sensor axes, SI, pad's 1 g included.
    pub flight_signal: Vec<[f64; 6]>,
    /// Per sensor axis, in [`AXES`] order.
    pub axes: Vec<AxisRehearsal>,
    /// The limits that bound, in the order of the first time they did.
    pub bounds: Vec<Bound>,
    /// The flight's events inside the window: name, flight time, rig time (s).
    pub events: Vec<(String, f64, f64)>,
    /// What the rehearsal verifies and what it cannot, in plain words.
    pub verdict: String,
}

/// The rig time of flight time `t` under `params`.
fn rig_time(params: &cueing::Params, start: f64, t: f64) -> f64 {
    (t - start) * params.time_scale
}

/// The scenario a rehearsal of `flight` plays: `base` (its controller, sensor,
/// simulation and `[cueing]`) with the cue of the flight as its profile; and the cue.
pub fn cued_scenario(
    model: &RigModel,
    flight: &Flight,
    base: &Scenario,
) -> Result<(Scenario, Cue), String> {
    let spec = base.sensor.as_ref().ok_or(
        "the base scenario has no [sensor] table; expected the sensor preset and its mounting",
    )?;
    let mount: Rotation3<f64> = spec.plate_from_sensor.rotation.to_rotation_matrix();
    let cue = cueing::cue(
        model,
        flight,
        &base.cueing,
        base.profile.sample_interval_s,
        base.controller.contour_interval_s,
        &mount,
    )?;
    let mut scenario = base.clone();
    let stem = std::path::Path::new(&flight.source)
        .file_stem()
        .map_or_else(|| "flight".into(), |s| s.to_string_lossy().into_owned());
    scenario.name = format!("rehearsal of {stem}");
    scenario.profile = cue.profile.clone();
    Ok((scenario, cue))
}

/// Cues `flight` onto `model` and plays it with `base`'s controller, sensor, simulation
/// and `[cueing]`.
pub fn run(
    model: &RigModel,
    flight: Flight,
    base: &Scenario,
    frames_per_s: f64,
) -> Result<Rehearsal, String> {
    let (scenario, cue) = cued_scenario(model, &flight, base)?;
    let spec = base.sensor.as_ref().ok_or("no [sensor]")?;
    let mount: Rotation3<f64> = spec.plate_from_sensor.rotation.to_rotation_matrix();
    let params = &base.cueing;
    let study = study::run(
        model,
        &scenario,
        10.0,
        study::Options {
            budget: false,
            frames_per_s,
            convergence: false,
        },
    )
    .map_err(|e| e.to_string())?;
    let start = cue.samples.first().map_or(0.0, |s| s.flight_time_s);
    // The flight's reading at each DAQ sample, in the sensor's axes.
    let flight_signal: Vec<[f64; 6]> = study
        .rows
        .iter()
        .map(|r| {
            let (f, w) = flight.at(start + r.time_s / params.time_scale);
            let f = mount.transpose() * cueing::rocket_to_plate(&f);
            let w = mount.transpose() * cueing::rocket_to_plate(&w);
            [f.x, f.y, f.z, w.x, w.y, w.z]
        })
        .collect();
    let whole = |t: f64| cueing::taper_weight(t, cue.profile.duration_s, cue.taper_rig_s) == 1.0;
    let axes = axis_rehearsals(&study, &flight_signal, &mount, params, &whole);
    let bounds = bounds(&cue, params);
    let end = start + cue.profile.duration_s / params.time_scale;
    let events = flight
        .events
        .iter()
        .filter(|(_, t)| *t >= start && *t <= end)
        .map(|(n, t)| (n.clone(), *t, rig_time(params, start, *t)))
        .collect();
    let verdict = verdict(&flight, &axes, &cue, start, end);
    Ok(Rehearsal {
        flight,
        cue,
        scenario,
        study,
        flight_signal,
        axes,
        bounds,
        events,
        verdict,
    })
}

/// Per sensor axis, the rig's record (less its reading at rest) against the flight's
/// signal (less the pad's 1 g) and against the cue at the sensor, over the DAQ samples
/// at the rig times `whole` admits (where the cue's taper is 1).
fn axis_rehearsals(
    study: &Study,
    flight_signal: &[[f64; 6]],
    mount: &Rotation3<f64>,
    params: &cueing::Params,
    whole: &dyn Fn(f64) -> bool,
) -> Vec<AxisRehearsal> {
    let pad = mount.transpose() * Vector3::new(0.0, 0.0, STANDARD_GRAVITY);
    let rest = study.static_reading;
    let inside: Vec<usize> = (0..study.rows.len())
        .filter(|&k| whole(study.rows[k].time_s))
        .collect();
    (0..6)
        .map(|c| {
            let fl: Vec<f64> = inside
                .iter()
                .map(|&k| flight_signal[k][c] - if c < 3 { pad[c] } else { 0.0 })
                .collect();
            let rig: Vec<f64> = inside
                .iter()
                .map(|&k| study.rows[k].recorded[c] - rest[c])
                .collect();
            let tolerance = if c < 3 {
                params.follow_tolerance_m_s2
            } else {
                params.follow_tolerance_rad_s
            };
            let n = fl.len() as f64;
            let mean = |v: &[f64]| v.iter().sum::<f64>() / n;
            let (mf, mr) = (mean(&fl), mean(&rig));
            let cov: f64 = fl.iter().zip(&rig).map(|(a, b)| (a - mf) * (b - mr)).sum();
            let var = |v: &[f64], m: f64| v.iter().map(|x| (x - m).powi(2)).sum::<f64>();
            let rms = |v: &[f64]| (v.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
            let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            // A flight signal this small is no signal (m/s² or rad/s).
            const NO_SIGNAL: f64 = 1e-9;
            let cue: Vec<f64> = inside
                .iter()
                .map(|&k| study.rows[k].physics[c] - rest[c])
                .collect();
            let mc = mean(&cue);
            let cov_cue: f64 = cue.iter().zip(&rig).map(|(a, b)| (a - mc) * (b - mr)).sum();
            AxisRehearsal {
                correlation: (var(&fl, mf) / n > NO_SIGNAL * NO_SIGNAL && var(&rig, mr) > 0.0)
                    .then(|| cov / (var(&fl, mf) * var(&rig, mr)).sqrt()),
                rms_ratio: (rms(&fl) > NO_SIGNAL).then(|| rms(&rig) / rms(&fl)),
                follow_fraction: fl
                    .iter()
                    .zip(&rig)
                    .filter(|(a, b)| (*a - *b).abs() <= tolerance)
                    .count() as f64
                    / n,
                correlation_vs_cue: (var(&cue, mc) / n > NO_SIGNAL * NO_SIGNAL
                    && var(&rig, mr) > 0.0)
                    .then(|| cov_cue / (var(&cue, mc) * var(&rig, mr)).sqrt()),
                cue_peak: peak(&cue),
                flight_peak: peak(&fl),
                rig_peak: peak(&rig),
            }
        })
        .collect()
}

impl Rehearsal {
    /// The rehearsal as markdown: the verdict, the axes, the bounds and the events.
    pub fn markdown(&self) -> String {
        let mut md = format!("# {}\n\n{}\n\n", self.scenario.name, self.verdict);
        md += "| axis | correlation | RMS ratio | follows | flight peak | rig peak | vs the cue |\n|---|---|---|---|---|---|---|\n";
        let or_dash = |v: Option<f64>| v.map_or("—".to_string(), |x| format!("{x:.3}"));
        for (name, a) in AXES.iter().zip(&self.axes) {
            md += &format!(
                "| {name} | {} | {} | {:.0} % | {:.3} | {:.3} | {} |\n",
                or_dash(a.correlation),
                or_dash(a.rms_ratio),
                100.0 * a.follow_fraction,
                a.flight_peak,
                a.rig_peak,
                or_dash(a.correlation_vs_cue)
            );
        }
        md += "\nPeaks in m/s² and rad/s, less the pad's reading.\n\n## Limits that bound\n\n";
        for b in &self.bounds {
            md += &format!(
                "- {} ({:.2}–{:.2} s, {:.0} % of the window)\n",
                b.limit,
                b.from_s,
                b.to_s,
                100.0 * b.fraction
            );
        }
        if !self.events.is_empty() {
            md += "\n## Events\n\n";
            for (name, flight_s, rig_s) in &self.events {
                md += &format!("- {name}: flight {flight_s:.2} s, rig {rig_s:.2} s\n");
            }
        }
        md
    }
}
