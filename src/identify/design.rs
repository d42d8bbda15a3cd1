//! `twin design-test`: the short identification test whose record determines what the
//! thesis's mixed test cannot (issue #13, "the test that tells the rest").
//!
//! The mixed six-axis test drives every axis with one waveform, so the plate turns
//! about a nearly fixed axis and the sensor's offset along it is not determined, and
//! the mounting's tilt reads like the accelerometer's bias. The designed test gives
//! each of the six channels its own frequency, a whole number of cycles over the test
//! so that it ends where it started: accelerations near 11, 12.5 and 14 rad/s on x, y
//! and z (a few cm of travel) and Euler-angle rates near 6.5, 8 and 9.5 rad/s (a few
//! degrees of tilt). Its amplitudes start at [`ACCEL_MM_S2`] and [`RATE_DEG_S`] and
//! shrink by [`SHRINK`] until the plan keeps every limit and clearance; its duration is
//! the first of [`DURATIONS_S`] whose Cramér–Rao bound ([`super::bound`], the
//! sensor preset's own noise at the scenario's DAQ rate) puts three σ of every
//! parameter within its tolerance.
//!
//! The scenario keeps the base scenario's controller, sensor and simulation: it is the
//! same rig, asked a better question.

use std::path::Path;

use rayon::prelude::*;

use crate::identify::{self, COUNT, PARAMETERS, Problem, Unidentified};
use crate::model::RigModel;
use crate::scenario::Scenario;
use crate::study::StudyError;

/// Starting amplitude of each acceleration channel (mm/s²).
pub const ACCEL_MM_S2: f64 = 1500.0;
/// Starting amplitude of each Euler-angle rate (°/s).
pub const RATE_DEG_S: f64 = 30.0;
/// The amplitudes' factor per try while the plan breaks a limit.
pub const SHRINK: f64 = 0.8;
/// The durations tried (s), shortest first.
pub const DURATIONS_S: [f64; 4] = [4.0, 6.0, 8.0, 12.0];
/// Target frequencies (rad/s): accelerations x, y, z, then roll, pitch, yaw rates.
pub const TARGET_RAD_S: [f64; 6] = [11.0, 12.5, 14.0, 6.5, 8.0, 9.5];
/// Each parameter's bound must be within its tolerance this many times over.
pub const SIGMAS_WITHIN_TOLERANCE: f64 = 3.0;

/// A designed identification test.
pub struct Design {
    /// The scenario file's text.
    pub text: String,
    /// It, loaded.
    pub scenario: Scenario,
    /// Duration (s).
    pub duration_s: f64,
    /// Per channel its frequency (rad/s).
    pub omega_rad_s: [f64; 6],
    /// The amplitudes' factor on [`ACCEL_MM_S2`] and [`RATE_DEG_S`].
    pub amplitude_scale: f64,
    /// Per parameter, its σ from the bound (display units).
    pub sigma: Vec<f64>,
    /// The directions the bound still leaves undetermined.
    pub unidentified: Vec<Unidentified>,
    /// Whether every parameter's three σ is within its tolerance.
    pub meets_tolerances: bool,
}

/// The frequencies of a test of `duration_s`: each the nearest to its target with a
/// whole number of cycles, moved up a cycle where two would coincide.
fn frequencies(duration_s: f64) -> [f64; 6] {
    let step = 2.0 * std::f64::consts::PI / duration_s;
    let mut cycles: Vec<u32> = Vec::new();
    for target in TARGET_RAD_S {
        let mut n = ((target / step).round() as u32).max(1);
        while cycles.contains(&n) {
            n += 1;
        }
        cycles.push(n);
    }
    std::array::from_fn(|c| cycles[c] as f64 * step)
}

/// The identification test of the rig `base_path` describes, to be written at
/// `out_path` (its sensor preset named relative to it).
pub fn design(model: &RigModel, base_path: &Path, out_path: &Path) -> Result<Design, StudyError> {
    let failed = |e: String| StudyError::Failed(e);
    let text = std::fs::read_to_string(base_path)
        .map_err(|e| failed(format!("{}: cannot read: {e}", base_path.display())))?;
    let mut table: toml::Table = toml::from_str(&text)
        .map_err(|e| failed(format!("{}: {}", base_path.display(), e.message())))?;
    let base = Scenario::parse(&text, &base_path.display().to_string())
        .map_err(|e| failed(e.to_string()))?;
    let base_dir = base_path.parent().unwrap_or(Path::new(""));
    let out_dir = out_path.parent().unwrap_or(Path::new(""));
    // The preset, named from where the designed scenario will be (`written`), and
    // absolute for loading it here, where that folder may not exist yet (`loaded`).
    let Some(toml::Value::Table(sensor)) = table.get_mut("sensor") else {
        return Err(StudyError::NoSensor);
    };
    let preset = match sensor.get("preset") {
        Some(toml::Value::String(p)) => p.clone(),
        _ => return Err(StudyError::NoSensor),
    };
    let absolute = std::fs::canonicalize(base_dir.join(&preset)).map_err(|e| {
        failed(format!(
            "{}: sensor.preset {preset}: {e}",
            base_path.display()
        ))
    })?;
    let relative = pathdiff::diff_paths(&absolute, resolved(out_dir)).unwrap_or(absolute.clone());
    sensor.insert(
        "preset".into(),
        toml::Value::String(relative.to_string_lossy().replace('\\', "/")),
    );
    let mut loaded = table.clone();
    if let Some(toml::Value::Table(sensor)) = loaded.get_mut("sensor") {
        sensor.insert(
            "preset".into(),
            toml::Value::String(absolute.to_string_lossy().into_owned()),
        );
    }
    if let Some(toml::Value::Table(sim)) = table.get_mut("simulation") {
        sim.remove("output_dir");
    }
    table.remove("capture");
    table.remove("cueing");
    let rate_hz = base
        .sensor
        .as_ref()
        .ok_or(StudyError::NoSensor)?
        .daq
        .sample_rate_hz;

    // Every duration's test at once (each a few physics runs; the two cores share
    // them), then the first that meets every tolerance, or the longest.
    let designs = DURATIONS_S
        .par_iter()
        .map(|&duration_s| {
            let omega = frequencies(duration_s);
            let mut scale = 1.0;
            for _ in 0..8 {
                let text = scenario_text(&base, &table, duration_s, &omega, scale);
                let scenario = Scenario::parse(
                    &scenario_text(&base, &loaded, duration_s, &omega, scale),
                    &out_path.display().to_string(),
                )
                .map_err(|e| failed(format!("the designed test: {e}")))?;
                let simulate_s = duration_s * scenario.controller.actual_interval_s
                    / scenario.controller.contour_interval_s
                    + 0.1;
                let problem = match Problem::new(model, &scenario, simulate_s) {
                    Err(StudyError::Unsafe(_)) => {
                        scale *= SHRINK;
                        continue;
                    }
                    other => other?,
                };
                let (sigma, unidentified) = identify::bound(&problem, rate_hz, duration_s)?;
                let meets_tolerances = (0..COUNT).all(|i| {
                    let p = PARAMETERS[i];
                    !p.required || sigma[i] * SIGMAS_WITHIN_TOLERANCE <= p.tolerance_si * p.per_si
                }) && unidentified.is_empty();
                return Ok(Some(Design {
                    text,
                    scenario,
                    duration_s,
                    omega_rad_s: omega,
                    amplitude_scale: scale,
                    sigma,
                    unidentified,
                    meets_tolerances,
                }));
            }
            Ok(None)
        })
        .collect::<Result<Vec<Option<Design>>, StudyError>>()?;
    let mut found: Vec<Design> = designs.into_iter().flatten().collect();
    match found.iter().position(|d| d.meets_tolerances) {
        Some(first) => Ok(found.swap_remove(first)),
        None => found.pop().ok_or_else(|| {
            StudyError::Unsafe(format!(
                "no identification test within the rig's limits: the amplitudes were shrunk to {:.0} % of {ACCEL_MM_S2} mm/s² and {RATE_DEG_S} °/s",
                100.0 * SHRINK.powi(8)
            ))
        }),
    }
}

/// `dir` made absolute, symbolic links and `..` resolved as far as it exists.
fn resolved(dir: &Path) -> std::path::PathBuf {
    let absolute = std::path::absolute(dir).unwrap_or_else(|_| dir.to_path_buf());
    let mut existing = absolute.as_path();
    let mut rest = Vec::new();
    while !existing.exists() {
        match (existing.parent(), existing.file_name()) {
            (Some(parent), Some(name)) => {
                rest.push(name.to_owned());
                existing = parent;
            }
            _ => return absolute,
        }
    }
    let mut out = std::fs::canonicalize(existing).unwrap_or_else(|_| existing.to_path_buf());
    out.extend(rest.iter().rev());
    out
}

/// The designed scenario's text: `table` (the base file's, preset renamed) with its
/// own name, description and profile.
fn scenario_text(
    base: &Scenario,
    table: &toml::Table,
    duration_s: f64,
    omega: &[f64; 6],
    scale: f64,
) -> String {
    let mut t = table.clone();
    let name = format!("{}_identify", base.name);
    t.insert("name".into(), toml::Value::String(name));
    t.insert(
        "description".into(),
        toml::Value::String(format!(
            "identification test of the rig of {}: each channel at its own frequency (twin design-test)",
            base.name
        )),
    );
    let a = ACCEL_MM_S2 * scale;
    let r = RATE_DEG_S * scale;
    let round = |x: f64| (x * 1e6).round() / 1e6;
    let expr = |amp: f64, w: f64, f: &str| format!("{}*{f}({}*t)", round(amp), round(w));
    let mut accel = toml::Table::new();
    let mut rate = toml::Table::new();
    for (k, axis) in ["x", "y", "z"].into_iter().enumerate() {
        accel.insert(axis.into(), expr(a, omega[k], "cos").into());
    }
    for (k, axis) in ["roll", "pitch", "yaw"].into_iter().enumerate() {
        rate.insert(axis.into(), expr(r, omega[3 + k], "sin").into());
    }
    let mut profile = toml::Table::new();
    profile.insert("duration_s".into(), duration_s.into());
    profile.insert(
        "sample_interval_ms".into(),
        (base.profile.sample_interval_s * 1e3).into(),
    );
    profile.insert("accel_mm_s2".into(), accel.into());
    profile.insert("rate_deg_s".into(), rate.into());
    t.insert("profile".into(), profile.into());
    let body = toml::to_string(&t).unwrap_or_default();
    let cycles: Vec<String> = omega
        .iter()
        .map(|w| format!("{:.0}", w * duration_s / (2.0 * std::f64::consts::PI)))
        .collect();
    format!(
        "# The identification test of the rig of {}, written by `twin design-test`.\n\
         # Each channel at its own frequency, a whole number of cycles in {duration_s} s\n\
         # ({} cycles: ax ay az, then roll pitch yaw rates), so that the record tells\n\
         # the sensor's mounting, biases and scale factors, the card's clock and the\n\
         # servos apart. Run it on the rig like the thesis's tests; `twin compare` its record.\n\
         {body}",
        base.name,
        cycles.join(", ")
    )
}
