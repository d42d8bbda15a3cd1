//! Scenario files (`scenarios/*.toml`, schema 1): the command profile, the motion
//! controller, the simulation, the sensor, the cueing of a flight and drive iteration.
//! Read once into an immutable [`Scenario`] in SI units; every key that carries a unit
//! names it.
//!
//! The scenario sits above the stages: each stage owns its table and parses it
//! (`[profile]`: [`crate::pipeline::profile`], `[controller]`: [`crate::pipeline::card`],
//! `[simulation]`: [`crate::physics`], `[sensor]`: [`crate::sensor::imu`], `[cueing]`:
//! [`crate::flight::cueing`]; `[iteration]`, small and read by `twin iterate` alone, is
//! parsed here, [`Iteration`]); this file composes them, checks what spans two stages
//! (the card's interval against the profile's samples) and names the file in errors.
//!
//! ```toml
//! schema = 1
//! name = "mixed6"
//! description = "Fig. 6.2: all six axes at once"
//!
//! [profile]
//! duration_s = 10.0
//! sample_interval_ms = 1.0          # integration and check step (default 1 ms)
//!
//! [profile.accel_mm_s2]             # plate-centre acceleration, inertial axes (default "0")
//! x = "1000*cos(10*t)"
//! [profile.rate_deg_s]              # Euler-angle rates α̇, β̇, γ̇ (default "0")
//! roll = "20*sin(10*t)"
//! [profile.initial]                 # from the home pose (default: at rest at home)
//! position_mm = [0, 0, 0]
//! attitude_deg = [0, 0, 0]
//! velocity_mm_s = [0, 0, 0]
//!
//! [controller]
//! contour_interval_ms = 10.0        # the interval the card is commanded with (default 10)
//! actual_interval_ms = 10.12        # the interval it runs at (default: as commanded)
//! interpolation = "cubic"           # "cubic" (Catmull–Rom), "c2_cubic" or "linear"
//! retime = false                    # plan the table for the actual interval
//! [controller.servo]                # PD and feed-forward gains (pipeline::card::ServoGains)
//! prismatic_kp_n_m = 47600.0
//! model_feedforward = false         # the rig model's inverse dynamics as feed-forward
//!
//! [capture]                         # how a hardware record maps (record::CaptureToml)
//! sample_rate_hz = 1000.0
//!
//! [simulation]
//! dt_ms = 1.0                       # physics step (default 1)
//! solver_iterations = 2             # rapier substeps (default 2)
//! constraint_iterations = 4         # constraint iterations per substep (default 4)
//! project_closures = false          # post-step closure projection (default false)
//! ```

use std::path::{Path, PathBuf};

use serde::Deserialize;

use crate::config::Invalid;
use crate::flight::cueing::{self, ParamsToml};
use crate::model::RigModel;
use crate::physics::{SimOptions, SimulationToml};
use crate::pipeline::card::{Card, Controller, ControllerToml};
use crate::pipeline::profile::{Profile, ProfileError, ProfileToml, Trajectory};
use crate::pipeline::setpoints::SetpointTable;
use crate::record::CaptureToml;
use crate::sensor::imu::{ImuError, ImuSpec};
use crate::sensor::preset::{SensorError, SensorToml};

/// The schema version this build reads.
pub const SCHEMA: u32 = 1;

/// A loaded, validated scenario.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The command profile.
    pub profile: Profile,
    /// The motion controller.
    pub controller: Controller,
    /// Physics options: time step, solver, and the servo gains read from
    /// `[controller.servo]`.
    pub simulation: SimOptions,
    /// Seed of the sensor noise (`simulation.seed`, default 1).
    pub seed: u64,
    /// Where `twin scenario` writes its outputs (`simulation.output_dir`, default
    /// `runs/<name>`, relative to the working directory).
    pub output_dir: PathBuf,
    /// The sensor on the plate, if the scenario has one.
    pub sensor: Option<ImuSpec>,
    /// How `twin rehearse` cues a flight onto the rig (`[cueing]`, the `classical`
    /// preset when absent).
    pub cueing: cueing::Params,
    /// How a hardware record of this test maps onto the sensor (`[capture]`, for
    /// `twin compare`).
    pub capture: Option<CaptureToml>,
    /// How `twin iterate` learns the next drive (`[iteration]`, defaults when absent).
    pub iteration: Iteration,
}

/// Why a scenario was refused. Each names the file; `Toml` carries toml's line and
/// column.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// Syntax error, wrong type or unknown key.
    #[error("{path}: {message}")]
    Toml {
        /// File path.
        path: String,
        /// toml's message (line, column, key), with a suggestion for a near-miss key.
        message: String,
    },
    /// The sensor preset is unreadable or wrong.
    #[error("{path}: sensor: {error}")]
    Sensor {
        /// The scenario file.
        path: String,
        /// What the preset loader said.
        error: ImuError,
    },
    /// A profile table is unreadable or wrong.
    #[error("{path}: {message}")]
    Table {
        /// The CSV file.
        path: String,
        /// What is wrong, with the line and column.
        message: String,
    },
    /// A key has a value outside what it accepts.
    #[error("{path}: {key} = {value}: expected {expected}")]
    Invalid {
        /// File path.
        path: String,
        /// Dotted key.
        key: String,
        /// The value found.
        value: String,
        /// What is accepted.
        expected: String,
    },
}

impl ScenarioError {
    fn invalid(path: &str, e: Invalid) -> Self {
        Self::Invalid {
            path: path.to_string(),
            key: e.key,
            value: e.value,
            expected: e.expected,
        }
    }
}

/// The file's tables, each owned by its stage.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ScenarioToml {
    schema: u32,
    name: String,
    #[serde(default)]
    description: String,
    profile: ProfileToml,
    #[serde(default)]
    controller: ControllerToml,
    #[serde(default)]
    simulation: SimulationToml,
    sensor: Option<SensorToml>,
    cueing: Option<ParamsToml>,
    capture: Option<CaptureToml>,
    iteration: Option<IterationToml>,
}

/// How `twin iterate` learns the next drive from a run (`[iteration]`): the learning
/// gain on the model's inverse, and the band of the robustness filter Q, outside which
/// the drive is left as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Iteration {
    /// The fraction of the model-inverse correction applied per iteration
    /// (`learning_gain`, default 0.5; below 2 the nominal loop converges). 1 would
    /// take the whole correction, converged in one run on a rig the model describes
    /// exactly, but it also plays each record's noise back into the next drive in full;
    /// at 0.5 the noise a drive inherits is averaged over the runs (its variance a third
    /// of 1's, γ/(2 − γ)), and the mixed test on an unknown rig ends lower (0.015–0.016
    /// m/s² against 0.017–0.024 after four iterations), the sample flight's cue settles.
    pub learning_gain: f64,
    /// The band Q passes whole (Hz; `band_hz`, default [1, 20]): above where a test of
    /// a few seconds tells a position from its accelerations (the double integral
    /// grows as 1/f²; the thesis's tests run at 1.6 Hz) and below where the card's 10 ms
    /// points and the servos' loop leave the model's inverse uncertain. Q tapers to zero over
    /// half an octave below and above (a raised cosine).
    pub band_hz: [f64; 2],
}

impl Default for Iteration {
    fn default() -> Self {
        Self {
            learning_gain: 0.5,
            band_hz: [1.0, 20.0],
        }
    }
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct IterationToml {
    learning_gain: Option<f64>,
    band_hz: Option<[f64; 2]>,
}

impl IterationToml {
    fn iteration(&self, contour_interval_s: f64) -> Result<Iteration, Invalid> {
        let d = Iteration::default();
        let gain = self.learning_gain.unwrap_or(d.learning_gain);
        if !(gain.is_finite() && gain > 0.0) {
            return Err(Invalid::new(
                "learning_gain",
                gain.to_string(),
                "a positive number (1: the model's whole inverse)",
            ));
        }
        let band = self.band_hz.unwrap_or(d.band_hz);
        let nyquist = 0.5 / contour_interval_s;
        if !(band[0] > 0.0 && band[0] < band[1] && 1.5 * band[1] < nyquist) {
            return Err(Invalid::new(
                "band_hz",
                format!("{band:?}"),
                format!(
                    "[low, high] with 0 < low < high and its taper, 1.5 × high, below the card's {nyquist} Hz"
                ),
            ));
        }
        Ok(Iteration {
            learning_gain: gain,
            band_hz: band,
        })
    }
}

impl Scenario {
    /// The motion card of this scenario loaded with `table`, planned from `trajectory`
    /// ([`Card::load`]: the scenario's controller, and its gravity for the model
    /// feed-forward).
    pub fn card(&self, model: &RigModel, trajectory: &Trajectory, table: &SetpointTable) -> Card {
        Card::load(
            model,
            trajectory,
            table,
            &self.controller,
            self.simulation.gravity_m_s2,
        )
    }

    /// Reads and validates a scenario file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ScenarioError::Io {
            path: p.clone(),
            error,
        })?;
        Self::parse(&text, &p)
    }

    /// Reads a scenario file with `overlays` laid over it in order: each a TOML file of
    /// the scenario's own tables and keys (`fitted.toml`, which `twin compare` writes
    /// from what a hardware record taught), whose values replace the scenario's and
    /// whose tables merge into its tables. Errors name the scenario and the overlay.
    pub fn load_with(path: impl AsRef<Path>, overlays: &[PathBuf]) -> Result<Self, ScenarioError> {
        let path = path.as_ref();
        if overlays.is_empty() {
            return Self::load(path);
        }
        let read = |file: &Path| {
            let p = file.display().to_string();
            let text = std::fs::read_to_string(file).map_err(|error| ScenarioError::Io {
                path: p.clone(),
                error,
            })?;
            toml::from_str::<toml::Table>(&text).map_err(|e| ScenarioError::Toml {
                path: p,
                message: crate::config::toml_error(Some(&text), &e),
            })
        };
        let mut merged = read(path)?;
        let mut label = path.display().to_string();
        for overlay in overlays {
            let table = read(overlay)?;
            if let Some(key) = ["schema", "name"]
                .into_iter()
                .find(|k| table.contains_key(*k))
            {
                return Err(ScenarioError::Invalid {
                    path: overlay.display().to_string(),
                    key: key.into(),
                    value: table[key].to_string(),
                    expected: "no schema or name in an overlay: it changes values of the scenario it is laid over".into(),
                });
            }
            overlay_into(&mut merged, table);
            label = format!("{label} with overlay {}", overlay.display());
        }
        // Parsed from the merged tables' text, so that an error names the key.
        let text = toml::to_string(&merged).unwrap_or_default();
        let raw: ScenarioToml = toml::from_str(&text).map_err(|e| ScenarioError::Toml {
            path: label.clone(),
            message: merged_error(&text, &e),
        })?;
        Self::from_raw(raw, &path.display().to_string(), &label)
    }

    /// Parses scenario text; `path` names it in errors, and the files it refers to
    /// (a profile table, the sensor preset) are resolved beside it.
    pub fn parse(text: &str, path: &str) -> Result<Self, ScenarioError> {
        let raw: ScenarioToml = toml::from_str(text).map_err(|e| ScenarioError::Toml {
            path: path.to_string(),
            message: crate::config::toml_error(Some(text), &e),
        })?;
        Self::from_raw(raw, path, path)
    }

    /// The scenario `raw` describes: files resolved beside `path`, errors naming `label`.
    fn from_raw(raw: ScenarioToml, file: &str, label: &str) -> Result<Self, ScenarioError> {
        let path = label;
        let invalid =
            |table: &'static str| move |e: Invalid| ScenarioError::invalid(path, e.under(table));
        if raw.schema != SCHEMA {
            return Err(ScenarioError::invalid(
                path,
                Invalid::new(
                    "schema",
                    raw.schema.to_string(),
                    format!("{SCHEMA}, the schema this twin reads"),
                ),
            ));
        }
        let dir = Path::new(file).parent().unwrap_or(Path::new(""));
        let profile = Profile::from_toml(&raw.profile, dir).map_err(|e| match e {
            ProfileError::Invalid(e) => invalid("profile")(e),
            ProfileError::Table(e) => ScenarioError::Table {
                path: e.path,
                message: e.message,
            },
        })?;
        let controller = raw.controller.controller().map_err(invalid("controller"))?;
        check_contour_timing(&profile, &controller, &raw.profile, &raw.controller)
            .map_err(|e| ScenarioError::invalid(path, e))?;
        let gains = raw
            .controller
            .servo_gains()
            .map_err(invalid("controller"))?;
        let simulation = raw
            .simulation
            .options(gains)
            .map_err(invalid("simulation"))?;
        let sensor = match &raw.sensor {
            None => None,
            Some(s) => Some(s.spec(dir).map_err(|e| match e {
                SensorError::Invalid(e) => invalid("sensor")(e),
                SensorError::Preset(error) => ScenarioError::Sensor {
                    path: path.to_string(),
                    error,
                },
            })?),
        };
        if let Some(spec) = &sensor {
            check_daq_rate(spec, &simulation, profile.duration_s)
                .map_err(|e| ScenarioError::invalid(path, e))?;
        }
        let output_dir = raw
            .simulation
            .output_dir()
            .map_or_else(|| Path::new("runs").join(&raw.name), PathBuf::from);
        let cueing = cueing::Params::from_toml(&raw.cueing.unwrap_or_default())
            .map_err(invalid("cueing"))?;
        let iteration = raw
            .iteration
            .unwrap_or_default()
            .iteration(controller.contour_interval_s)
            .map_err(invalid("iteration"))?;
        Ok(Self {
            iteration,
            capture: raw.capture,
            cueing,
            output_dir,
            seed: raw.simulation.seed().unwrap_or(1),
            sensor,
            name: raw.name,
            description: raw.description,
            profile,
            controller,
            simulation,
        })
    }
}

/// A TOML error in the merged text of a scenario and its overlays: the dotted key it
/// is at (the merged text's lines mean nothing to the user), then toml's message.
fn merged_error(text: &str, e: &toml::de::Error) -> String {
    let message = crate::config::toml_error(None, e);
    let Some(span) = e.span() else {
        return message;
    };
    let before = &text[..span.start.min(text.len())];
    let line = text.lines().nth(before.matches('\n').count()).unwrap_or("");
    let table = before.lines().rev().find_map(|l| {
        let l = l.trim();
        (l.starts_with('[') && l.ends_with(']')).then(|| l.trim_matches(['[', ']']).to_string())
    });
    match (table, line.split_once('=')) {
        (Some(t), Some((key, _))) => format!("{t}.{}: {message}", key.trim()),
        (None, Some((key, _))) => format!("{}: {message}", key.trim()),
        _ => message,
    }
}

/// Lays `overlay` over `base`: a table merges into the table of the same key, any
/// other value replaces.
fn overlay_into(base: &mut toml::Table, overlay: toml::Table) {
    for (key, value) in overlay {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => overlay_into(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

/// What spans the profile and the card: the contour interval is a whole multiple of
/// the sample interval, and the duration a whole number of contour intervals (the
/// card's last point ends the profile; otherwise the tail would be dropped silently).
fn check_contour_timing(
    profile: &Profile,
    controller: &Controller,
    raw_profile: &ProfileToml,
    raw: &ControllerToml,
) -> Result<(), Invalid> {
    let ratio = controller.contour_interval_s / profile.sample_interval_s;
    if (ratio - ratio.round()).abs() > 1e-9 || ratio.round() < 1.0 {
        return Err(Invalid::new(
            "controller.contour_interval_ms",
            raw.contour_interval_ms().to_string(),
            format!(
                "a whole multiple of profile.sample_interval_ms = {}",
                raw_profile.sample_interval_ms()
            ),
        ));
    }
    let intervals = profile.duration_s / controller.contour_interval_s;
    if (intervals - intervals.round()).abs() > 1e-9 * intervals.max(1.0) {
        return Err(Invalid::new(
            "profile.duration_s",
            profile.duration_s.to_string(),
            format!(
                "a whole number of controller.contour_interval_ms = {} (the card's last point ends the profile)",
                raw.contour_interval_ms()
            ),
        ));
    }
    Ok(())
}

/// The fewest DAQ samples a test's record is compared on.
pub const MIN_DAQ_SAMPLES: f64 = 10.0;

/// The DAQ reads the physics every k-th step: its rate must divide the physics rate,
/// and give at least [`MIN_DAQ_SAMPLES`] over the test's `duration_s`.
fn check_daq_rate(spec: &ImuSpec, simulation: &SimOptions, duration_s: f64) -> Result<(), Invalid> {
    let rate = spec.daq.sample_rate_hz;
    if rate * duration_s < MIN_DAQ_SAMPLES {
        return Err(Invalid::new(
            "sensor.daq.sample_rate_hz",
            rate.to_string(),
            format!(
                "at least {MIN_DAQ_SAMPLES} samples over the test (profile.duration_s = {duration_s} s gives {} at this rate): at least {} Hz",
                rate * duration_s,
                MIN_DAQ_SAMPLES / duration_s
            ),
        ));
    }
    let steps = 1.0 / (rate * simulation.dt_s);
    if steps.round() >= 1.0 && (steps - steps.round()).abs() <= 1e-9 * steps {
        return Ok(());
    }
    Err(Invalid::new(
        "sensor.daq.sample_rate_hz",
        spec.daq.sample_rate_hz.to_string(),
        format!(
            "a rate that divides the physics rate, {} Hz (simulation.dt_ms = {}), so that the DAQ reads every k-th step",
            1.0 / simulation.dt_s,
            simulation.dt_s * 1e3
        ),
    ))
}
