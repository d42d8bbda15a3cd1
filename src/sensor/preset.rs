//! The sensor's configuration: the scenario's `[sensor]` table (a preset file, the
//! mounting and per-key overrides) and the preset files (`assets/sensors/*.toml`), each
//! key checked and converted to SI on load.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Vector3};
use serde::Deserialize;

use super::imu::{DaqSpec, ImuError, ImuSpec, TriadSpec};
use crate::config::{self, Invalid};
use crate::units::{M_PER_MM, STANDARD_GRAVITY};

/// `[sensor]`: the preset, where the sensor sits on the plate, and preset values
/// replaced for this scenario (under the preset's own keys).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorToml {
    /// The sensor preset, relative to the scenario file.
    preset: String,
    #[serde(default, deserialize_with = "config::numbers")]
    position_mm: [f64; 3],
    #[serde(default, deserialize_with = "config::numbers")]
    rotation_deg: [f64; 3],
    supply_v: Option<toml::Value>,
    accelerometer: Option<toml::Table>,
    gyroscope: Option<toml::Table>,
    daq: Option<toml::Table>,
}

/// Why `[sensor]` was refused.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// A key's value (the key relative to `[sensor]`).
    #[error(transparent)]
    Invalid(#[from] Invalid),
    /// The preset, or an override of it.
    #[error(transparent)]
    Preset(#[from] ImuError),
}

impl SensorToml {
    /// The sensor `[sensor]` describes, its preset resolved in `dir` (the scenario's
    /// folder) and mounted at `position_mm`, turned by `rotation_deg` (roll, pitch, yaw).
    pub fn spec(&self, dir: &Path) -> Result<ImuSpec, SensorError> {
        let position = config::finite3("position_mm", self.position_mm, M_PER_MM)?;
        let rpy = config::finite3("rotation_deg", self.rotation_deg, 1f64.to_radians())?;
        let mount = Isometry3::from_parts(
            position.into(),
            nalgebra::UnitQuaternion::from_euler_angles(rpy.x, rpy.y, rpy.z),
        );
        let mut overrides = toml::Table::new();
        if let Some(v) = &self.supply_v {
            overrides.insert("supply_v".into(), v.clone());
        }
        for (name, table) in [
            ("accelerometer", &self.accelerometer),
            ("gyroscope", &self.gyroscope),
            ("daq", &self.daq),
        ] {
            if let Some(t) = table {
                overrides.insert(name.into(), toml::Value::Table(t.clone()));
            }
        }
        Ok(ImuSpec::load_with_overrides(
            dir.join(&self.preset),
            &overrides,
            mount,
        )?)
    }
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct PresetToml {
    pub(super) supply_v: f64,
    pub(super) accelerometer: AccelToml,
    pub(super) gyroscope: GyroToml,
    pub(super) daq: DaqToml,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct AccelToml {
    pub(super) range_g: f64,
    pub(super) bandwidth_hz: f64,
    #[serde(deserialize_with = "config::numbers")]
    pub(super) scale_factor_error: [f64; 3],
    #[serde(deserialize_with = "config::numbers")]
    pub(super) bias_mg: [f64; 3],
    #[serde(deserialize_with = "config::square")]
    pub(super) cross_axis: [[f64; 3]; 3],
    pub(super) noise_density_ug_rthz: f64,
    pub(super) bias_instability_mg: f64,
    pub(super) bias_correlation_time_s: f64,
    pub(super) zero_v: f64,
    pub(super) sensitivity_v_per_g: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct GyroToml {
    pub(super) range_deg_s: f64,
    pub(super) bandwidth_hz: f64,
    #[serde(deserialize_with = "config::numbers")]
    pub(super) scale_factor_error: [f64; 3],
    #[serde(deserialize_with = "config::numbers")]
    pub(super) bias_deg_s: [f64; 3],
    #[serde(deserialize_with = "config::square")]
    pub(super) cross_axis: [[f64; 3]; 3],
    pub(super) noise_density_deg_s_rthz: f64,
    pub(super) bias_instability_deg_s: f64,
    pub(super) bias_correlation_time_s: f64,
    pub(super) zero_v: f64,
    pub(super) sensitivity_mv_per_deg_s: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DaqToml {
    pub(super) bits: u32,
    pub(super) range_v: f64,
    pub(super) sample_rate_hz: f64,
}

/// The checks of a preset's values; errors name the preset's `path` and the key.
pub(super) struct Checker<'a> {
    pub(super) path: &'a str,
}

impl Checker<'_> {
    pub(super) fn check(
        &self,
        key: &str,
        v: f64,
        ok: bool,
        expected: &'static str,
    ) -> Result<f64, ImuError> {
        if v.is_finite() && ok {
            Ok(v)
        } else {
            Err(ImuError::Invalid {
                path: self.path.to_string(),
                key: key.to_string(),
                value: v.to_string(),
                expected,
            })
        }
    }

    pub(super) fn positive(&self, key: &str, v: f64) -> Result<f64, ImuError> {
        self.check(key, v, v > 0.0, "a finite number > 0")
    }

    pub(super) fn non_negative(&self, key: &str, v: f64) -> Result<f64, ImuError> {
        self.check(key, v, v >= 0.0, "a finite number ≥ 0")
    }

    pub(super) fn finite3(&self, key: &str, v: [f64; 3]) -> Result<Vector3<f64>, ImuError> {
        for x in v {
            self.check(key, x, true, "finite numbers")?;
        }
        Ok(Vector3::from(v))
    }

    pub(super) fn matrix(&self, key: &str, m: [[f64; 3]; 3]) -> Result<Matrix3<f64>, ImuError> {
        let mut out = Matrix3::zeros();
        for (r, row) in m.iter().enumerate() {
            for (c, &x) in row.iter().enumerate() {
                self.check(
                    key,
                    x,
                    r != c || x == 0.0,
                    "finite numbers with a zero diagonal",
                )?;
                out[(r, c)] = x;
            }
        }
        Ok(out)
    }
}

/// The accelerometer's triad from the preset's `[accelerometer]`, in SI (g → m/s²).
pub(super) fn accelerometer(
    a: &AccelToml,
    supply_v: f64,
    c: &Checker,
) -> Result<TriadSpec, ImuError> {
    let g = STANDARD_GRAVITY;
    Ok(TriadSpec {
        range: c.positive("accelerometer.range_g", a.range_g)? * g,
        bandwidth_hz: c.positive("accelerometer.bandwidth_hz", a.bandwidth_hz)?,
        scale_factor_error: c.finite3("accelerometer.scale_factor_error", a.scale_factor_error)?,
        bias: c.finite3("accelerometer.bias_mg", a.bias_mg)? * 1e-3 * g,
        cross_axis: c.matrix("accelerometer.cross_axis", a.cross_axis)?,
        noise_density: c.non_negative(
            "accelerometer.noise_density_ug_rthz",
            a.noise_density_ug_rthz,
        )? * 1e-6
            * g,
        bias_instability: c
            .non_negative("accelerometer.bias_instability_mg", a.bias_instability_mg)?
            * 1e-3
            * g,
        bias_correlation_time_s: c.positive(
            "accelerometer.bias_correlation_time_s",
            a.bias_correlation_time_s,
        )?,
        zero_v: c.check(
            "accelerometer.zero_v",
            a.zero_v,
            (0.0..=supply_v).contains(&a.zero_v),
            "a voltage within the supply",
        )?,
        sensitivity_v: c.positive("accelerometer.sensitivity_v_per_g", a.sensitivity_v_per_g)? / g,
    })
}

/// The gyroscope's triad from the preset's `[gyroscope]`, in SI (° → rad).
pub(super) fn gyroscope(w: &GyroToml, supply_v: f64, c: &Checker) -> Result<TriadSpec, ImuError> {
    let deg = 1f64.to_radians();
    Ok(TriadSpec {
        range: c.positive("gyroscope.range_deg_s", w.range_deg_s)? * deg,
        bandwidth_hz: c.positive("gyroscope.bandwidth_hz", w.bandwidth_hz)?,
        scale_factor_error: c.finite3("gyroscope.scale_factor_error", w.scale_factor_error)?,
        bias: c.finite3("gyroscope.bias_deg_s", w.bias_deg_s)? * deg,
        cross_axis: c.matrix("gyroscope.cross_axis", w.cross_axis)?,
        noise_density: c.non_negative(
            "gyroscope.noise_density_deg_s_rthz",
            w.noise_density_deg_s_rthz,
        )? * deg,
        bias_instability: c
            .non_negative("gyroscope.bias_instability_deg_s", w.bias_instability_deg_s)?
            * deg,
        bias_correlation_time_s: c.positive(
            "gyroscope.bias_correlation_time_s",
            w.bias_correlation_time_s,
        )?,
        zero_v: c.check(
            "gyroscope.zero_v",
            w.zero_v,
            (0.0..=supply_v).contains(&w.zero_v),
            "a voltage within the supply",
        )?,
        sensitivity_v: c.positive(
            "gyroscope.sensitivity_mv_per_deg_s",
            w.sensitivity_mv_per_deg_s,
        )? * 1e-3
            / deg,
    })
}

/// Replaces `preset`'s values by those of `overrides`, table by table; every key must
/// already be in the preset (`prefix` is the dotted path so far, for the error).
pub(super) fn merge(
    preset: &mut toml::Table,
    overrides: &toml::Table,
    prefix: &str,
) -> Result<(), ImuError> {
    for (key, value) in overrides {
        let dotted = format!("{prefix}{key}");
        let Some(slot) = preset.get_mut(key) else {
            let mut keys: Vec<&str> = preset.keys().map(String::as_str).collect();
            keys.sort_by_key(|k| strsim::damerau_levenshtein(k, key));
            return Err(ImuError::UnknownOverride {
                path: String::new(),
                key: dotted,
                expected: keys.join(", "),
            });
        };
        match (slot, value) {
            (toml::Value::Table(inner), toml::Value::Table(v)) => {
                merge(inner, v, &format!("{dotted}."))?
            }
            (slot, value) => *slot = value.clone(),
        }
    }
    Ok(())
}

impl ImuSpec {
    /// Reads a preset (see `assets/sensors/ar10.toml`) and mounts the sensor at
    /// `plate_from_sensor`.
    pub fn load(
        path: impl AsRef<Path>,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        Self::load_with_overrides(path, &toml::Table::new(), plate_from_sensor)
    }

    /// Loads the preset at `path` with some of its values replaced: `overrides` has the
    /// preset's own tables and keys (`accelerometer.noise_density_ug_rthz = 150`, say).
    /// A key the preset does not have is refused, naming it and the keys it could be.
    pub fn load_with_overrides(
        path: impl AsRef<Path>,
        overrides: &toml::Table,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let path = path.as_ref();
        let p = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|error| ImuError::Io {
            path: p.clone(),
            error,
        })?;
        if overrides.is_empty() {
            // Parsed from the text, so that errors carry toml's line and column.
            return Self::parse(&text, &p, plate_from_sensor);
        }
        let mut preset: toml::Table = toml::from_str(&text).map_err(|e| ImuError::Toml {
            path: p.clone(),
            message: config::toml_error(Some(&text), &e),
        })?;
        merge(&mut preset, overrides, "").map_err(|e| match e {
            ImuError::UnknownOverride { key, expected, .. } => ImuError::UnknownOverride {
                path: p.clone(),
                key,
                expected,
            },
            other => other,
        })?;
        let label = format!("{p} with the scenario's overrides");
        let raw: PresetToml = preset
            .try_into()
            .map_err(|e: toml::de::Error| ImuError::Toml {
                path: label.clone(),
                message: config::toml_error(None, &e),
            })?;
        Self::from_raw(raw, &label, plate_from_sensor)
    }

    /// Parses preset text; `path` names it in errors.
    pub fn parse(
        text: &str,
        path: &str,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let raw: PresetToml = toml::from_str(text).map_err(|e| ImuError::Toml {
            path: path.to_string(),
            message: config::toml_error(Some(text), &e),
        })?;
        Self::from_raw(raw, path, plate_from_sensor)
    }

    fn from_raw(
        raw: PresetToml,
        path: &str,
        plate_from_sensor: Isometry3<f64>,
    ) -> Result<Self, ImuError> {
        let c = Checker { path };
        let accel = accelerometer(&raw.accelerometer, raw.supply_v, &c)?;
        let gyro = gyroscope(&raw.gyroscope, raw.supply_v, &c)?;
        let d = &raw.daq;
        let bits = d.bits;
        if !(2..=24).contains(&bits) {
            return Err(ImuError::Invalid {
                path: path.to_string(),
                key: "daq.bits".into(),
                value: bits.to_string(),
                expected: "2 to 24",
            });
        }
        let daq = DaqSpec {
            bits,
            range_v: c.positive("daq.range_v", d.range_v)?,
            sample_rate_hz: c.positive("daq.sample_rate_hz", d.sample_rate_hz)?,
            quantise: true,
        };
        Ok(Self {
            accel,
            gyro,
            daq,
            supply_v: c.positive("supply_v", raw.supply_v)?,
            plate_from_sensor,
        })
    }
}
