//! Sweeps (`twin sweep SWEEP.toml`): how sure the error budget is. A sweep file names a
//! base scenario and the parameters to vary, each by its path into the scenario
//! (`sensor.position_mm[0]`, `controller.actual_interval_ms`,
//! `controller.servo.prismatic_kp_n_m`, `sensor.accelerometer.noise_density_ug_rthz`,
//! `profile.accel_mm_s2.x` through a `format`), each drawn from a distribution (normal,
//! uniform, with bounds) or stepped through a grid. Every run is a full study of the
//! scenario with the sampled values; its parameters and its sensor noise's seed come
//! from the sweep's seed and the run's index alone, so that a result does not depend on
//! how the sweep was split over threads, machines or shards.
//!
//! ```toml
//! schema = 1
//! name = "mounting"
//! scenario = "../scenarios/mixed6.toml"   # relative to the sweep file
//! runs = 1000                             # per grid point (default 1)
//! seed = 7                                # the sweep's seed (default 1)
//! budget = false                          # each run's error budget (default false)
//!
//! [[parameter]]
//! path = "sensor.position_mm[0]"
//! normal = { mean = 80.0, sd = 2.0 }      # optional min, max: truncated
//! [[parameter]]
//! path = "controller.actual_interval_ms"
//! uniform = { min = 10.10, max = 10.14 }
//! [[parameter]]
//! path = "profile.accel_mm_s2.x"
//! format = "{}*cos(10*t)"                 # the value written into a string key
//! grid = [800.0, 1000.0, 1200.0]
//! ```
//!
//! Runs are numbered point-major: run `k` is grid point `k / runs` (the first grid
//! parameter varying slowest), repeat `k % runs`.
//!
//! The files: this one the sweep and its runs; `sampling.rs` the sweep file's
//! parameters and their distributions; `path.rs` a parameter's path into the scenario;
//! `summary.rs` the summary of the runs (quantiles, Spearman rank correlations). The
//! table the runs stream to is [`crate::output::table`]'s.

mod path;
mod sampling;
mod summary;

use path::set;
pub use sampling::{Distribution, Parameter};
use sampling::{SweepToml, number};
pub use summary::{AxisSummary, Summary, spearman, summarise};

use std::path::{Path, PathBuf};

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::toml_error;
use crate::model::RigModel;
use crate::scenario::Scenario;
use crate::study::{self, AXES, Options, Source};

/// The sweep-file schema this build reads.
pub const SCHEMA: u32 = 1;

/// Why a sweep was refused; each names the sweep file.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct SweepError {
    /// The sweep file.
    pub path: String,
    /// What is wrong: the key or parameter, the value, what was expected.
    pub message: String,
}

/// A loaded, validated sweep.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The sweep's name.
    pub name: String,
    /// Free text.
    pub description: String,
    /// The sweep file.
    pub source: String,
    /// The base scenario's file.
    pub scenario_path: PathBuf,
    /// Runs per grid point.
    pub repeats: usize,
    /// The sweep's seed.
    pub seed: u64,
    /// Whether each run builds its error budget.
    pub budget: bool,
    /// The parameters, in the file's order.
    pub parameters: Vec<Parameter>,
    base: toml::Table,
}

/// One run's parameters: the values and the scenario they make.
#[derive(Clone, Debug)]
pub struct Sample {
    /// The run's index.
    pub run: usize,
    /// Each parameter's value, in [`Sweep::parameters`] order.
    pub values: Vec<f64>,
    /// The seed of the run's sensor noise.
    pub seed: u64,
}

/// One run's result: what the table holds of it.
#[derive(Clone, Debug)]
pub struct RunResult {
    /// The sample it ran.
    pub sample: Sample,
    /// Why the run failed (a limit the sampled values break, say), if it did.
    pub error: Option<String>,
    /// The metrics, in [`Sweep::metric_names`] order (NaN where the run failed).
    pub metrics: Vec<f64>,
}

impl Sweep {
    /// Reads and validates a sweep file: its keys, every parameter's path and
    /// distribution, and the base scenario with each parameter at its extremes (the
    /// others at their centres), so that a bad path or value is refused before any run.
    pub fn load(path: impl AsRef<Path>) -> Result<Self, SweepError> {
        let path = path.as_ref();
        let source = path.display().to_string();
        let fail = |message: String| SweepError {
            path: source.clone(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| fail(format!("cannot read: {e}")))?;
        let raw: SweepToml =
            toml::from_str(&text).map_err(|e| fail(toml_error(Some(&text), &e)))?;
        if raw.schema != SCHEMA {
            return Err(fail(format!(
                "schema = {}: expected {SCHEMA}, the schema this twin reads",
                raw.schema
            )));
        }
        let repeats = raw.runs.unwrap_or(1);
        if repeats == 0 {
            return Err(fail(
                "runs = 0: expected at least 1 run per grid point".into(),
            ));
        }
        let scenario_path = path.parent().unwrap_or(Path::new("")).join(&raw.scenario);
        let base_text = std::fs::read_to_string(&scenario_path).map_err(|e| {
            fail(format!(
                "scenario = \"{}\": cannot read {}: {e}",
                raw.scenario,
                scenario_path.display()
            ))
        })?;
        let base: toml::Table = toml::from_str(&base_text).map_err(|e| {
            fail(format!(
                "scenario {}: {}",
                scenario_path.display(),
                toml_error(Some(&base_text), &e)
            ))
        })?;
        let parameters = raw
            .parameter
            .into_iter()
            .map(Parameter::from_toml)
            .collect::<Result<Vec<_>, _>>()
            .map_err(fail)?;
        for (i, p) in parameters.iter().enumerate() {
            if parameters[..i].iter().any(|q| q.path == p.path) {
                return Err(fail(format!("parameter `{}`: varied twice", p.path)));
            }
        }
        let sweep = Self {
            name: raw.name,
            description: raw.description,
            source: source.clone(),
            scenario_path,
            repeats,
            seed: raw.seed.unwrap_or(1),
            budget: raw.budget,
            parameters,
            base,
        };
        let centres: Vec<toml::Value> = sweep
            .parameters
            .iter()
            .map(|p| p.distribution.centre())
            .collect();
        for (i, p) in sweep.parameters.iter().enumerate() {
            for extreme in p.distribution.extremes() {
                let mut values = centres.clone();
                values[i] = extreme.clone();
                sweep.scenario_with(&values).map_err(|e| {
                    fail(format!(
                        "parameter `{}` = {}: {e}",
                        p.path,
                        p.toml_value(extreme)
                    ))
                })?;
            }
        }
        Ok(sweep)
    }

    /// Grid points (1 without a grid parameter).
    pub fn points(&self) -> usize {
        self.parameters
            .iter()
            .map(|p| match &p.distribution {
                Distribution::Grid(v) => v.len(),
                _ => 1,
            })
            .product()
    }

    /// Runs in all.
    pub fn runs(&self) -> usize {
        self.points() * self.repeats
    }

    /// The parameters of run `run`: grid values by its point, drawn values and the
    /// noise seed from a ChaCha8 stream of the sweep's seed numbered by the run.
    pub fn sample(&self, run: usize) -> Sample {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(run as u64);
        let mut point = run / self.repeats;
        let mut grid_index = vec![0; self.parameters.len()];
        for (i, p) in self.parameters.iter().enumerate().rev() {
            if let Distribution::Grid(v) = &p.distribution {
                grid_index[i] = point % v.len();
                point /= v.len();
            }
        }
        let values = self
            .parameters
            .iter()
            .zip(&grid_index)
            .map(|(p, &g)| match &p.distribution {
                Distribution::Grid(v) => number(&v[g]),
                d => d.draw(&mut rng),
            })
            .collect();
        Sample {
            run,
            values,
            seed: rng.next_u64(),
        }
    }

    /// The base scenario with `values` (TOML values, in parameter order) set.
    fn scenario_with(&self, values: &[toml::Value]) -> Result<Scenario, String> {
        let mut table = self.base.clone();
        for (p, v) in self.parameters.iter().zip(values) {
            set(&mut table, &p.segments, p.toml_value(v.clone()))
                .map_err(|e| format!("`{}`: {e}", p.path))?;
        }
        let text = toml::to_string(&table).map_err(|e| e.to_string())?;
        Scenario::parse(&text, &self.scenario_path.display().to_string()).map_err(|e| e.to_string())
    }

    /// The scenario of `sample`, its noise seed the sample's (or the swept
    /// `simulation.seed`'s).
    pub fn scenario(&self, sample: &Sample) -> Result<Scenario, String> {
        let values: Vec<toml::Value> = self
            .parameters
            .iter()
            .zip(&sample.values)
            .map(|(p, &v)| match &p.distribution {
                // A grid keeps the TOML type it was written with.
                Distribution::Grid(g) => g
                    .iter()
                    .find(|x| number(x) == v)
                    .cloned()
                    .unwrap_or(toml::Value::Float(v)),
                _ => toml::Value::Float(v),
            })
            .collect();
        let mut scenario = self.scenario_with(&values)?;
        // The run's own noise seed, unless the sweep varies the seed itself.
        if !self.parameters.iter().any(|p| p.path == "simulation.seed") {
            scenario.seed = sample.seed;
        }
        Ok(scenario)
    }

    /// The names of the metrics each run reports: per axis the RMS error against the
    /// thesis's expectation and against full physics, the amplitude ratio and the phase
    /// lag, the plate's tracking error, and with the budget each source's contribution.
    pub fn metric_names(&self) -> Vec<String> {
        let mut names = Vec::new();
        for axis in AXES {
            for m in [
                "rms_error_vs_thesis",
                "rms_error_vs_physics",
                "amplitude_ratio",
                "phase_lag_deg",
            ] {
                names.push(format!("{m}_{axis}"));
            }
        }
        names.push("plate_tracking_rms_m".into());
        if self.budget {
            for source in Source::ALL {
                for axis in AXES {
                    names.push(format!("budget_{}_{axis}", source.key()));
                }
            }
        }
        names
    }

    /// Runs `sample` on `model`: a full study, the budget if the sweep asks for it.
    pub fn run(&self, model: &RigModel, sample: Sample) -> RunResult {
        let n = self.metric_names().len();
        let failed = |sample: Sample, error: String| RunResult {
            sample,
            error: Some(error),
            metrics: vec![f64::NAN; n],
        };
        let scenario = match self.scenario(&sample) {
            Ok(s) => s,
            Err(e) => return failed(sample, e),
        };
        let options = Options {
            budget: self.budget,
            frames_per_s: 0.0,
            convergence: false,
        };
        let s = match study::run(model, &scenario, 10.0, options) {
            Ok(s) => s,
            Err(e) => return failed(sample, e.to_string()),
        };
        let mut metrics = Vec::with_capacity(n);
        for a in &s.axes {
            metrics.extend([
                a.rms_error_vs_thesis,
                a.rms_error_vs_physics,
                a.amplitude_ratio,
                a.phase_lag_deg,
            ]);
        }
        metrics.push(s.plate_tracking_rms_m);
        if let Some(b) = &s.budget {
            for c in &b.contributions {
                metrics.extend(c.iter().copied());
            }
        }
        RunResult {
            sample,
            error: None,
            metrics,
        }
    }

    /// The base scenario at the parameters' centres (for the cost estimate).
    pub fn centre_scenario(&self) -> Result<Scenario, String> {
        let centres: Vec<toml::Value> = self
            .parameters
            .iter()
            .map(|p| p.distribution.centre())
            .collect();
        self.scenario_with(&centres)
    }
}

/// Which runs shard `k` of `n` (1-based) takes of `runs`: a contiguous slice, the
/// shards together every run once.
pub fn shard_range(runs: usize, k: usize, n: usize) -> std::ops::Range<usize> {
    (k - 1) * runs / n..k * runs / n
}
