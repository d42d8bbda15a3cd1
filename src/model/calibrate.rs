//! Geometric calibration: fit the rig's radial offset R − r and home height h to a
//! table of reference IK cases (a pose, and the published or measured leg-length and
//! angle changes) by weighted least squares.
//!
//! Each reference value is weighed by its own precision: half a unit of its last
//! printed digit, which the case file keeps by writing values as decimal strings
//! exactly as published ("20.95" is ±0.005). Rounding errors are bounded, so the fit
//! is minimax (Chebyshev): the geometry whose worst-matched value is matched best.
//! A value that no geometry can match within its precision together with the others
//! is inconsistent; the fit rejects such values one at a time, worst first, until one
//! geometry matches every remaining value within its rounding, and reports which it
//! rejected.
//!
//! Only R − r and h are fitted (DIGEST §4: translation commands determine nothing
//! else); the base joints B_i and the axes stay as the model gives them.

use std::path::Path;

use nalgebra::{DMatrix, DVector, Vector6};
use serde::Deserialize;

use super::kinematics::{self, JointState};
use super::rig::{Geometry, GeometryError};

/// A value as published: its number and its precision.
#[derive(Clone, Debug, PartialEq)]
pub struct Published {
    /// The text as written, e.g. "-11.16".
    pub text: String,
    /// Its value, in the unit of the key it came from.
    pub value: f64,
    /// Half a unit of the last printed digit (same unit).
    pub half_unit: f64,
}

impl Published {
    /// Parses a decimal string such as "20.95", "-0.5" or "8.2".
    pub fn parse(text: &str) -> Option<Self> {
        let t = text.trim();
        let digits = t.strip_prefix(['+', '-']).unwrap_or(t);
        let valid = !digits.is_empty()
            && digits.chars().all(|c| c.is_ascii_digit() || c == '.')
            && digits.chars().filter(|&c| c == '.').count() <= 1
            && digits.chars().any(|c| c.is_ascii_digit());
        if !valid {
            return None;
        }
        let decimals = digits.split_once('.').map_or(0, |(_, frac)| frac.len());
        let value: f64 = t.parse().ok()?;
        Some(Self {
            text: t.to_string(),
            value,
            half_unit: 0.5 * 10f64.powi(-(decimals as i32)),
        })
    }
}

/// Which joint value a reference entry gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Quantity {
    /// Leg length change Δd_i (mm), leg 1..3.
    LegLengthChange(usize),
    /// Active revolute change Δθ_i (deg), leg 1..3.
    ThetaChange(usize),
}

impl Quantity {
    /// Short name as the thesis writes it: "d1", "θ3".
    pub fn symbol(&self) -> String {
        match self {
            Quantity::LegLengthChange(leg) => format!("d{leg}"),
            Quantity::ThetaChange(leg) => format!("θ{leg}"),
        }
    }

    /// Unit of the value ("mm" or "deg").
    pub fn unit(&self) -> &'static str {
        match self {
            Quantity::LegLengthChange(_) => "mm",
            Quantity::ThetaChange(_) => "deg",
        }
    }

    /// This quantity's value of `change` (joint values minus home), in mm or deg.
    pub fn of(&self, change: &JointState) -> f64 {
        match *self {
            Quantity::LegLengthChange(leg) => change.leg_length_m[leg - 1] * 1e3,
            Quantity::ThetaChange(leg) => change.theta_rad[leg - 1].to_degrees(),
        }
    }
}

/// One reference IK case.
#[derive(Clone, Debug)]
pub struct Case {
    /// Name, e.g. "Case 1".
    pub name: String,
    /// Where it is published, e.g. "Fig. 2.5(b)".
    pub figure: String,
    /// Pose change from home, [ΔPx ΔPy ΔPz Δα Δβ Δγ] (m, rad).
    pub pose_change: Vector6<f64>,
    /// Reference values, three leg-length changes then three θ changes.
    pub values: Vec<(Quantity, Published)>,
}

/// A reference case table could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CasesError {
    /// The file could not be read.
    #[error("{path}: cannot read: {error}")]
    Io {
        /// File path.
        path: String,
        /// The I/O error.
        error: std::io::Error,
    },
    /// TOML syntax or schema error (the message names line, column and key).
    #[error("{path}: {message}")]
    Toml {
        /// File path.
        path: String,
        /// toml's message.
        message: String,
    },
    /// A value is not a decimal string.
    #[error(
        "{path}: case `{case}`: {key}[{index}] = {text:?} is not a decimal number; expected a string such as \"20.95\" written as published"
    )]
    NotDecimal {
        /// File path.
        path: String,
        /// Case name.
        case: String,
        /// TOML key.
        key: &'static str,
        /// 0-based index in the array.
        index: usize,
        /// The text found.
        text: String,
    },
    /// A pose component is not finite.
    #[error("{path}: case `{case}`: pose_change_mm_deg has the non-finite value {value}")]
    NonFinitePose {
        /// File path.
        path: String,
        /// Case name.
        case: String,
        /// The value.
        value: f64,
    },
    /// The table has no case.
    #[error("{path}: no [[case]] tables; expected at least one")]
    Empty {
        /// File path.
        path: String,
    },
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CasesFile {
    case: Vec<CaseToml>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CaseToml {
    name: String,
    figure: String,
    /// [ΔPx ΔPy ΔPz (mm), Δroll Δpitch Δyaw (deg)].
    #[serde(deserialize_with = "crate::config::numbers")]
    pose_change_mm_deg: [f64; 6],
    leg_length_change_mm: [String; 3],
    theta_change_deg: [String; 3],
}

/// Reads a reference-case table (TOML; see `assets/thesis/ik_cases.toml`).
pub fn read_cases(path: &Path) -> Result<Vec<Case>, CasesError> {
    let p = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|error| CasesError::Io {
        path: p.clone(),
        error,
    })?;
    parse_cases(&text, &p)
}

/// Parses a reference-case table; `path` names it in errors.
pub fn parse_cases(text: &str, path: &str) -> Result<Vec<Case>, CasesError> {
    let file: CasesFile = toml::from_str(text).map_err(|e| CasesError::Toml {
        path: path.to_string(),
        message: crate::config::toml_error(Some(text), &e),
    })?;
    if file.case.is_empty() {
        return Err(CasesError::Empty {
            path: path.to_string(),
        });
    }
    let mut cases = Vec::new();
    for c in file.case {
        if let Some(&value) = c.pose_change_mm_deg.iter().find(|v| !v.is_finite()) {
            return Err(CasesError::NonFinitePose {
                path: path.to_string(),
                case: c.name,
                value,
            });
        }
        let pose_change = crate::model::kinematics::Pose::change_from_mm_deg(c.pose_change_mm_deg);
        let mut values = Vec::new();
        for (key, texts, quantity) in [
            (
                "leg_length_change_mm",
                &c.leg_length_change_mm,
                Quantity::LegLengthChange as fn(usize) -> Quantity,
            ),
            (
                "theta_change_deg",
                &c.theta_change_deg,
                Quantity::ThetaChange,
            ),
        ] {
            for (index, text) in texts.iter().enumerate() {
                let published = Published::parse(text).ok_or_else(|| CasesError::NotDecimal {
                    path: path.to_string(),
                    case: c.name.clone(),
                    key,
                    index,
                    text: text.clone(),
                })?;
                values.push((quantity(index + 1), published));
            }
        }
        cases.push(Case {
            name: c.name,
            figure: c.figure,
            pose_change,
            values,
        });
    }
    Ok(cases)
}

/// Joint-value changes from home for a pose change from home.
pub fn joint_change(geometry: &Geometry, pose_change: &Vector6<f64>) -> JointState {
    let home = kinematics::inverse(geometry, &geometry.home);
    let moved = kinematics::inverse(geometry, &geometry.home.offset_by(pose_change));
    let mut change = moved;
    for i in 0..3 {
        change.leg_length_m[i] -= home.leg_length_m[i];
        change.theta_rad[i] -= home.theta_rad[i];
        change.passive_rad[i] -= home.passive_rad[i];
    }
    change
}

/// One reference value against the fitted geometry.
#[derive(Clone, Debug)]
pub struct Residual {
    /// Case name.
    pub case: String,
    /// Where the case is published.
    pub figure: String,
    /// Which joint value.
    pub quantity: Quantity,
    /// The reference value.
    pub published: Published,
    /// The fitted geometry's value (mm or deg).
    pub fitted: f64,
    /// (fitted − published) / half_unit: within ±1 means matched at the published rounding.
    pub normalized: f64,
    /// Whether the fit rejected this value as inconsistent with the others.
    pub rejected: bool,
}

/// The calibrated geometry and how well it matches every reference value.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The fitted geometry.
    pub geometry: Geometry,
    /// Base-joint radius R, kept from the model (m).
    pub base_radius_m: f64,
    /// Fitted R − r (m).
    pub radial_offset_m: f64,
    /// Fitted home height h (m).
    pub home_height_m: f64,
    /// Every reference value, in file order.
    pub residuals: Vec<Residual>,
}

/// Calibration failed.
#[derive(Debug, thiserror::Error)]
pub enum CalibrationError {
    /// Too few consistent values remain to determine two parameters.
    #[error(
        "no consistent subset: only {remaining} reference values remain after rejecting the inconsistent ones; two parameters need at least 3"
    )]
    NoConsistentSubset {
        /// Values left.
        remaining: usize,
    },
    /// The fit wandered into an impossible geometry.
    #[error(
        "the fit reached an invalid geometry (R − r = {radial_offset_m} m, h = {home_height_m} m): {error}"
    )]
    InvalidGeometry {
        /// Offset tried.
        radial_offset_m: f64,
        /// Height tried.
        home_height_m: f64,
        /// Why it is invalid.
        error: GeometryError,
    },
    /// Levenberg–Marquardt did not converge.
    #[error("least squares did not converge in {iterations} iterations")]
    NotConverged {
        /// Iterations run.
        iterations: usize,
    },
}

/// Values farther than this many half-units from the fit are inconsistent: a rounded
/// value is never more than one half-unit from the truth.
pub const REJECT_BEYOND_HALF_UNITS: f64 = 1.0;

fn normalized_residuals(
    start: &Geometry,
    cases: &[Case],
    params: &[f64; 2],
) -> Result<(Geometry, Vec<f64>), CalibrationError> {
    let geometry = start
        .with_radial_offset_and_height(params[0], params[1])
        .map_err(|error| CalibrationError::InvalidGeometry {
            radial_offset_m: params[0],
            home_height_m: params[1],
            error,
        })?;
    let mut r = Vec::new();
    for case in cases {
        let change = joint_change(&geometry, &case.pose_change);
        for (quantity, published) in &case.values {
            r.push((quantity.of(&change) - published.value) / published.half_unit);
        }
    }
    Ok((geometry, r))
}

/// Levenberg–Marquardt on Σ w_k r_k² (nalgebra's Cholesky for the damped normal
/// equations; forward-difference Jacobian). A zero weight leaves a value out.
fn fit(
    start: &Geometry,
    cases: &[Case],
    weights: &[f64],
    mut params: [f64; 2],
) -> Result<[f64; 2], CalibrationError> {
    const MAX_ITERATIONS: usize = 200;
    const STEP_M: f64 = 1e-8;
    let sqrt_w: Vec<f64> = weights.iter().map(|w| w.sqrt()).collect();
    let weighted =
        |r: Vec<f64>| DVector::from_iterator(r.len(), r.iter().zip(&sqrt_w).map(|(r, s)| r * s));
    let mut r = weighted(normalized_residuals(start, cases, &params)?.1);
    let mut lambda = 1e-3;
    for _ in 0..MAX_ITERATIONS {
        let mut j = DMatrix::zeros(r.len(), 2);
        for col in 0..2 {
            let mut p = params;
            p[col] += STEP_M;
            let rp = weighted(normalized_residuals(start, cases, &p)?.1);
            j.set_column(col, &((rp - &r) / STEP_M));
        }
        let jtj = j.transpose() * &j;
        let jtr = j.transpose() * &r;
        loop {
            let mut damped = jtj.clone();
            for k in 0..2 {
                damped[(k, k)] *= 1.0 + lambda;
            }
            let Some(step) = damped.cholesky().map(|c| c.solve(&(-&jtr))) else {
                lambda *= 10.0;
                if lambda > 1e12 {
                    return Ok(params);
                }
                continue;
            };
            let trial = [params[0] + step[0], params[1] + step[1]];
            match normalized_residuals(start, cases, &trial).map(|(_, r)| weighted(r)) {
                Ok(tr) if tr.norm_squared() <= r.norm_squared() => {
                    let reduction = r.norm_squared() - tr.norm_squared();
                    let converged = step.amax() < 1e-12 || reduction <= 1e-14 * r.norm_squared();
                    params = trial;
                    r = tr;
                    lambda = (lambda * 0.1).max(1e-12);
                    if converged {
                        return Ok(params);
                    }
                    break;
                }
                _ => {
                    lambda *= 10.0;
                    if lambda > 1e12 {
                        return Ok(params);
                    }
                }
            }
        }
    }
    Err(CalibrationError::NotConverged {
        iterations: MAX_ITERATIONS,
    })
}

/// Largest |r_k| over the kept values.
fn worst(r: &[f64], keep: &[bool]) -> (usize, f64) {
    (0..r.len())
        .filter(|&k| keep[k])
        .map(|k| (k, r[k].abs()))
        .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a })
}

/// Minimax (Chebyshev) fit: the geometry that minimises the largest |r_k| over the
/// kept values, by Lawson's iteratively reweighted least squares (weights
/// w_k ← w_k |r_k| / Σ w_j |r_j|). For values known to a bounded rounding error this is
/// the natural estimate, and it answers directly whether one geometry matches them
/// all within their rounding.
fn minimax_fit(
    start: &Geometry,
    cases: &[Case],
    keep: &[bool],
    params: [f64; 2],
) -> Result<([f64; 2], f64), CalibrationError> {
    const LAWSON_ITERATIONS: usize = 200;
    let kept = keep.iter().filter(|&&k| k).count() as f64;
    let mut weights: Vec<f64> = keep
        .iter()
        .map(|&k| if k { 1.0 / kept } else { 0.0 })
        .collect();
    let mut p = params;
    let mut best = (p, worst(&normalized_residuals(start, cases, &p)?.1, keep).1);
    for _ in 0..LAWSON_ITERATIONS {
        // With a gross error among the values the reweighting can drive the fit
        // into impossible geometry; the best point so far still answers the question.
        let Ok(next) = fit(start, cases, &weights, p) else {
            break;
        };
        p = next;
        let Ok((_, r)) = normalized_residuals(start, cases, &p) else {
            break;
        };
        let max = worst(&r, keep).1;
        if max < best.1 {
            best = (p, max);
        }
        let total: f64 = weights.iter().zip(&r).map(|(w, r)| w * r.abs()).sum();
        if total <= 0.0 {
            break;
        }
        for (w, r) in weights.iter_mut().zip(&r) {
            *w *= r.abs() / total;
        }
    }
    Ok(best)
}

/// Fits R − r and h of `start` to `cases`, rejecting inconsistent values (see the
/// module doc). Starts from `start`'s own offset and height.
///
/// Each round fits by least squares and by minimax. If the minimax fit matches every
/// kept value within its rounding, it is the answer. Otherwise the value worst
/// matched by the least-squares fit (where a gross error stands out) is rejected.
pub fn calibrate(start: &Geometry, cases: &[Case]) -> Result<Calibration, CalibrationError> {
    let n = cases.iter().map(|c| c.values.len()).sum();
    let mut keep = vec![true; n];
    let mut params = [start.radial_offset_m(), start.home_height_m()];
    loop {
        let kept = keep.iter().filter(|&&k| k).count();
        let weights: Vec<f64> = keep.iter().map(|&k| if k { 1.0 } else { 0.0 }).collect();
        let least_squares = fit(start, cases, &weights, params)?;
        let (minimax, max) = minimax_fit(start, cases, &keep, least_squares)?;
        if max <= REJECT_BEYOND_HALF_UNITS {
            params = minimax;
            break;
        }
        if kept <= 3 {
            return Err(CalibrationError::NoConsistentSubset { remaining: kept });
        }
        let (_, r) = normalized_residuals(start, cases, &least_squares)?;
        let (reject, _) = worst(&r, &keep);
        keep[reject] = false;
        params = least_squares;
    }
    let (geometry, r) = normalized_residuals(start, cases, &params)?;
    let mut residuals = Vec::with_capacity(n);
    let mut k = 0;
    for case in cases {
        for (quantity, published) in &case.values {
            residuals.push(Residual {
                case: case.name.clone(),
                figure: case.figure.clone(),
                quantity: *quantity,
                published: published.clone(),
                fitted: published.value + r[k] * published.half_unit,
                normalized: r[k],
                rejected: !keep[k],
            });
            k += 1;
        }
    }
    Ok(Calibration {
        base_radius_m: geometry.base_radius_m(),
        radial_offset_m: params[0],
        home_height_m: params[1],
        geometry,
        residuals,
    })
}
