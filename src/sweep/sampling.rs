//! A sweep file's parameters: how each is drawn (normal or uniform, with bounds) or
//! stepped (a grid), its extremes for the check before any run, and the TOML it is read
//! from.

use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution as _, Normal};
use serde::Deserialize;

use super::path::{Segment, parse_path};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SweepToml {
    pub(super) schema: u32,
    pub(super) name: String,
    #[serde(default)]
    pub(super) description: String,
    pub(super) scenario: String,
    pub(super) runs: Option<usize>,
    pub(super) seed: Option<u64>,
    #[serde(default)]
    pub(super) budget: bool,
    #[serde(default)]
    pub(super) parameter: Vec<ParameterToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct ParameterToml {
    pub(super) path: String,
    pub(super) normal: Option<NormalToml>,
    pub(super) uniform: Option<UniformToml>,
    pub(super) grid: Option<Vec<toml::Value>>,
    pub(super) format: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct NormalToml {
    pub(super) mean: f64,
    pub(super) sd: f64,
    pub(super) min: Option<f64>,
    pub(super) max: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct UniformToml {
    pub(super) min: f64,
    pub(super) max: f64,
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

/// A parameter of the sweep.
#[derive(Clone, Debug)]
pub struct Parameter {
    /// Its path into the scenario, as written (`sensor.position_mm[0]`).
    pub path: String,
    /// How its values are chosen.
    pub distribution: Distribution,
    /// A string the value is written into (`{}` replaced), for string keys.
    pub format: Option<String>,
    pub(super) segments: Vec<Segment>,
}

impl Distribution {
    /// A value inside the distribution's support, for checking the path before any
    /// run: its centre.
    pub(super) fn centre(&self) -> toml::Value {
        match self {
            Self::Normal { mean, .. } => toml::Value::Float(*mean),
            Self::Uniform { min, max } => toml::Value::Float(0.5 * (min + max)),
            Self::Grid(values) => values[0].clone(),
        }
    }

    /// The values a run can take at the extremes, each checked before any run.
    pub(super) fn extremes(&self) -> Vec<toml::Value> {
        match self {
            Self::Normal { mean, sd, min, max } => vec![
                toml::Value::Float((mean - 4.0 * sd).max(*min)),
                toml::Value::Float((mean + 4.0 * sd).min(*max)),
            ],
            Self::Uniform { min, max } => vec![toml::Value::Float(*min), toml::Value::Float(*max)],
            Self::Grid(values) => values.clone(),
        }
    }

    pub(super) fn draw(&self, rng: &mut ChaCha8Rng) -> f64 {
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

pub(super) fn number(value: &toml::Value) -> f64 {
    match value {
        toml::Value::Float(v) => *v,
        toml::Value::Integer(v) => *v as f64,
        _ => f64::NAN,
    }
}

impl Parameter {
    pub(super) fn from_toml(raw: ParameterToml) -> Result<Self, String> {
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
    pub(super) fn toml_value(&self, value: toml::Value) -> toml::Value {
        match &self.format {
            Some(f) => toml::Value::String(f.replace("{}", &number(&value).to_string())),
            None => value,
        }
    }
}
