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

use std::path::{Path, PathBuf};

use rand::{Rng, RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal};
use serde::Deserialize;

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

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepToml {
    schema: u32,
    name: String,
    #[serde(default)]
    description: String,
    scenario: String,
    runs: Option<usize>,
    seed: Option<u64>,
    #[serde(default)]
    budget: bool,
    #[serde(default)]
    parameter: Vec<ParameterToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct ParameterToml {
    path: String,
    normal: Option<NormalToml>,
    uniform: Option<UniformToml>,
    grid: Option<Vec<toml::Value>>,
    format: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NormalToml {
    mean: f64,
    sd: f64,
    min: Option<f64>,
    max: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct UniformToml {
    min: f64,
    max: f64,
}

/// How a parameter's values are chosen.
#[derive(Clone, Debug, PartialEq)]
pub enum Distribution {
    /// Normal, truncated to [min, max] (by drawing again).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        sd: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Uniform on [min, max].
    Uniform {
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Each value in turn (the values as TOML wrote them: integers stay integers).
    Grid(Vec<toml::Value>),
}

/// One segment of a parameter's path: a key or an array index.
#[derive(Clone, Debug, PartialEq)]
enum Segment {
    Key(String),
    Index(usize),
}

/// A parameter of the sweep.
#[derive(Clone, Debug)]
pub struct Parameter {
    /// Its path into the scenario, as written (`sensor.position_mm[0]`).
    pub path: String,
    /// How its values are chosen.
    pub distribution: Distribution,
    /// A string the value is written into (`{}` replaced), for string keys.
    pub format: Option<String>,
    segments: Vec<Segment>,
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

fn parse_path(path: &str) -> Result<Vec<Segment>, String> {
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (key, mut rest) = part.split_once('[').map_or((part, ""), |(k, r)| (k, r));
        let valid = !key.is_empty()
            && key
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
        if !valid {
            return Err(format!(
                "`{path}`: `{part}` is not a key; expected keys joined by `.`, each with an optional `[index]`"
            ));
        }
        segments.push(Segment::Key(key.to_string()));
        while !rest.is_empty() {
            let (index, after) = rest
                .split_once(']')
                .ok_or_else(|| format!("`{path}`: `[` without `]`"))?;
            let index = index.parse::<usize>().map_err(|_| {
                format!("`{path}`: `[{index}]` is not an index; expected [0], [1], …")
            })?;
            segments.push(Segment::Index(index));
            rest = after.strip_prefix('[').unwrap_or(after);
            if !after.is_empty() && !after.starts_with('[') {
                return Err(format!("`{path}`: `{after}` after an index"));
            }
        }
    }
    Ok(segments)
}

/// Sets `value` at `segments` in `table`, creating tables on the way; an index must
/// point into an array the base scenario has.
fn set(table: &mut toml::Table, segments: &[Segment], value: toml::Value) -> Result<(), String> {
    let Some(Segment::Key(key)) = segments.first() else {
        return Err("a path begins with a key".into());
    };
    // An absent key, with the keys its table has (for a suggestion).
    let created =
        (!table.contains_key(key)).then(|| (key.clone(), table.keys().cloned().collect()));
    let slot = table
        .entry(key.clone())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    set_in(slot, &segments[1..], value, created)
}

fn set_in(
    slot: &mut toml::Value,
    rest: &[Segment],
    value: toml::Value,
    created: Option<(String, Vec<String>)>,
) -> Result<(), String> {
    match rest.first() {
        None => {
            // An integer key (a seed, an iteration count) takes an integer.
            *slot = match (&*slot, value) {
                (toml::Value::Integer(_), toml::Value::Float(v)) => {
                    toml::Value::Integer(v.round() as i64)
                }
                (_, value) => value,
            };
            Ok(())
        }
        Some(Segment::Key(_)) => {
            if !slot.is_table() {
                *slot = toml::Value::Table(toml::Table::new());
            }
            set(slot.as_table_mut().expect("a table"), rest, value)
        }
        Some(Segment::Index(i)) => {
            if let Some((key, siblings)) = created {
                let near = siblings
                    .iter()
                    .min_by_key(|s| strsim::damerau_levenshtein(&key, s))
                    .filter(|s| strsim::damerau_levenshtein(&key, s) <= 3)
                    .map_or(String::new(), |s| format!("; did you mean `{s}`?"));
                return Err(format!(
                    "`{key}` is not in the base scenario, and [{i}] needs an array there{near}"
                ));
            }
            let array = slot.as_array_mut().ok_or_else(|| {
                format!("[{i}] into a key of the base scenario that is not an array")
            })?;
            let n = array.len();
            let item = array
                .get_mut(*i)
                .ok_or_else(|| format!("[{i}] into an array of {n} in the base scenario"))?;
            set_in(item, &rest[1..], value, None)
        }
    }
}

impl Distribution {
    /// A value inside the distribution's support, for checking the path before any
    /// run: its centre.
    fn centre(&self) -> toml::Value {
        match self {
            Self::Normal { mean, .. } => toml::Value::Float(*mean),
            Self::Uniform { min, max } => toml::Value::Float(0.5 * (min + max)),
            Self::Grid(values) => values[0].clone(),
        }
    }

    /// The values a run can take at the extremes, each checked before any run.
    fn extremes(&self) -> Vec<toml::Value> {
        match self {
            Self::Normal { mean, sd, min, max } => vec![
                toml::Value::Float((mean - 4.0 * sd).max(*min)),
                toml::Value::Float((mean + 4.0 * sd).min(*max)),
            ],
            Self::Uniform { min, max } => vec![toml::Value::Float(*min), toml::Value::Float(*max)],
            Self::Grid(values) => values.clone(),
        }
    }

    fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
        match self {
            Self::Normal { mean, sd, min, max } => {
                let normal = Normal::new(*mean, *sd).expect("a finite sd ≥ 0");
                (0..1000)
                    .map(|_| normal.sample(rng))
                    .find(|v| v >= min && v <= max)
                    .unwrap_or(mean.clamp(*min, *max))
            }
            Self::Uniform { min, max } => {
                if min == max {
                    *min
                } else {
                    rng.random_range(*min..*max)
                }
            }
            Self::Grid(_) => unreachable!("grid values are enumerated, not drawn"),
        }
    }
}

fn number(value: &toml::Value) -> f64 {
    match value {
        toml::Value::Float(v) => *v,
        toml::Value::Integer(v) => *v as f64,
        _ => f64::NAN,
    }
}

impl Parameter {
    fn from_toml(raw: ParameterToml) -> Result<Self, String> {
        let segments = parse_path(&raw.path)?;
        let key = &raw.path;
        let finite = |what: &str, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!(
                    "parameter `{key}`: {what} = {v}; expected a finite number"
                ))
            }
        };
        let distribution = match (raw.normal, raw.uniform, raw.grid) {
            (Some(n), None, None) => {
                let (mean, sd) = (finite("normal.mean", n.mean)?, finite("normal.sd", n.sd)?);
                let (min, max) = (
                    n.min.unwrap_or(f64::NEG_INFINITY),
                    n.max.unwrap_or(f64::INFINITY),
                );
                if sd < 0.0 || min > max || mean < min || mean > max {
                    return Err(format!(
                        "parameter `{key}`: normal = {{ mean = {mean}, sd = {sd}, min = {min}, max = {max} }}; expected sd ≥ 0 and min ≤ mean ≤ max"
                    ));
                }
                Distribution::Normal { mean, sd, min, max }
            }
            (None, Some(u), None) => {
                let (min, max) = (finite("uniform.min", u.min)?, finite("uniform.max", u.max)?);
                if min > max {
                    return Err(format!(
                        "parameter `{key}`: uniform = {{ min = {min}, max = {max} }}; expected min ≤ max"
                    ));
                }
                Distribution::Uniform { min, max }
            }
            (None, None, Some(values)) => {
                if values.is_empty() || values.iter().any(|v| !number(v).is_finite()) {
                    return Err(format!(
                        "parameter `{key}`: grid = {values:?}; expected a list of finite numbers"
                    ));
                }
                Distribution::Grid(values)
            }
            _ => {
                return Err(format!(
                    "parameter `{key}`: expected exactly one of normal, uniform or grid"
                ));
            }
        };
        if let Some(f) = &raw.format
            && f.matches("{}").count() != 1
        {
            return Err(format!(
                "parameter `{key}`: format = \"{f}\"; expected a string with one `{{}}` for the value"
            ));
        }
        Ok(Self {
            path: raw.path,
            distribution,
            format: raw.format,
            segments,
        })
    }

    /// The TOML value the scenario gets for `value`.
    fn toml_value(&self, value: toml::Value) -> toml::Value {
        match &self.format {
            Some(f) => toml::Value::String(f.replace("{}", &number(&value).to_string())),
            None => value,
        }
    }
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

/// Per axis, what a sweep found: the error's spread and what drives it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AxisSummary {
    /// Mean of the RMS error against the thesis's expectation (m/s², rad/s).
    pub mean: f64,
    /// 5 % quantile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95 % quantile.
    pub p95: f64,
    /// Spearman's rank correlation of the error with each parameter, in parameter order.
    pub rank_correlation: Vec<f64>,
    /// The parameter with the largest |rank correlation|, if any varies.
    pub driver: Option<String>,
}

/// The summary of a sweep's runs (or of merged shards).
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
    /// Runs summarised.
    pub runs: usize,
    /// Runs that failed (their errors are in the table).
    pub failed: usize,
    /// The parameters' paths.
    pub parameters: Vec<String>,
    /// Per axis, [`AXES`] order.
    pub axes: Vec<AxisSummary>,
}

/// The `q` quantile of sorted `v` (linear between order statistics).
fn quantile(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let x = q * (v.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    if i + 1 < v.len() {
        v[i] + f * (v[i + 1] - v[i])
    } else {
        v[i]
    }
}

/// Ranks of `v` (1-based, ties averaged).
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let rank = 0.5 * (i + j) as f64 + 1.0;
        for &k in &order[i..=j] {
            r[k] = rank;
        }
        i = j + 1;
    }
    r
}

/// Spearman's rank correlation: Pearson's of the ranks (NaN when either is constant).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    let (ra, rb) = (ranks(a), ranks(b));
    let n = ra.len() as f64;
    let (ma, mb) = (ra.iter().sum::<f64>() / n, rb.iter().sum::<f64>() / n);
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        sab += (x - ma) * (y - mb);
        saa += (x - ma) * (x - ma);
        sbb += (y - mb) * (y - mb);
    }
    sab / (saa * sbb).sqrt()
}

/// The summary of runs given as columns: each parameter's values and each axis's RMS
/// error against the thesis, per run, failed runs (NaN errors) left out.
pub fn summarise(parameters: &[String], values: &[Vec<f64>], errors: &[Vec<f64>; 6]) -> Summary {
    let runs = errors[0].len();
    let ok: Vec<usize> = (0..runs)
        .filter(|&k| errors.iter().all(|e| e[k].is_finite()))
        .collect();
    let axes = errors
        .iter()
        .map(|e| {
            let mut sorted: Vec<f64> = ok.iter().map(|&k| e[k]).collect();
            sorted.sort_by(f64::total_cmp);
            let rank_correlation: Vec<f64> = values
                .iter()
                .map(|v| {
                    let x: Vec<f64> = ok.iter().map(|&k| v[k]).collect();
                    let y: Vec<f64> = ok.iter().map(|&k| e[k]).collect();
                    spearman(&x, &y)
                })
                .collect();
            let driver = rank_correlation
                .iter()
                .enumerate()
                .filter(|(_, r)| r.is_finite())
                .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()))
                .map(|(i, _)| parameters[i].clone());
            AxisSummary {
                mean: sorted.iter().sum::<f64>() / sorted.len().max(1) as f64,
                p5: quantile(&sorted, 0.05),
                p50: quantile(&sorted, 0.5),
                p95: quantile(&sorted, 0.95),
                rank_correlation,
                driver,
            }
        })
        .collect();
    Summary {
        runs,
        failed: runs - ok.len(),
        parameters: parameters.to_vec(),
        axes,
    }
}
