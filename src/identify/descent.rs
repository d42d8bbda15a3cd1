//! The descent: Levenberg–Marquardt (the `levenberg-marquardt` crate, MINPACK's
//! `lmder`) along the directions the fit moves in, on the twin near one point of its
//! physics at a time ([`Local`]), the physics run again at each point's minimum until
//! a point settles the fit.

use nalgebra034 as na34;

use super::noise::*;
use super::parameters::*;
use super::problem::*;
use crate::study::StudyError;

/// The least-squares problem handed to the crate: the parameters move from `origin`
/// along `basis` (columns, tolerance units), the residual is the whitened record
/// less the twin as it is near one point of its physics (`local`,
/// [`Problem::predict_near`]: no physics run within the crate's iterations).
pub(super) struct Fit<'p, 'a> {
    pub(super) problem: &'p Problem<'a>,
    pub(super) data: &'p Data,
    pub(super) noise: Noise,
    pub(super) origin: [f64; COUNT],
    pub(super) basis: Vec<[f64; COUNT]>,
    pub(super) z: na34::DVector<f64>,
    pub(super) local: Local,
}

impl Fit<'_, '_> {
    fn theta(&self, z: &na34::DVector<f64>) -> [f64; COUNT] {
        theta_along(&self.origin, &self.basis, z)
    }

    /// The record less the twin at `z`, per channel (not whitened).
    fn residual(&self, z: &na34::DVector<f64>) -> Channels {
        self.problem
            .residual_near(&self.theta(z), &self.local, self.data)
    }

    /// Half the whitened residual's sum of squares at `z`, as the crate counts it.
    fn cost(&self, z: &na34::DVector<f64>) -> f64 {
        0.5 * chi2(&self.residual(z), &self.noise)
    }
}

impl levenberg_marquardt::LeastSquaresProblem<f64, na34::Dyn, na34::Dyn> for Fit<'_, '_> {
    type ResidualStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;
    type JacobianStorage = na34::VecStorage<f64, na34::Dyn, na34::Dyn>;
    type ParameterStorage = na34::VecStorage<f64, na34::Dyn, na34::U1>;

    fn set_params(&mut self, z: &na34::DVector<f64>) {
        self.z.copy_from(z);
    }

    fn params(&self) -> na34::DVector<f64> {
        self.z.clone()
    }

    fn residuals(&self) -> Option<na34::DVector<f64>> {
        Some(na34::DVector::from_vec(whitened(
            &self.residual(&self.z),
            &self.noise,
        )))
    }

    fn jacobian(&self) -> Option<na34::DMatrix<f64>> {
        let d =
            self.problem
                .sensitivities_near(&self.theta(&self.z), &self.local, &self.data.times_s);
        let m: usize = self.data.values.iter().map(Vec::len).sum();
        let mut j = na34::DMatrix::zeros(m, self.basis.len());
        let white: Vec<Vec<f64>> = d.iter().map(|col| whitened(col, &self.noise)).collect();
        for (col, b) in self.basis.iter().enumerate() {
            for (i, w) in white.iter().enumerate() {
                if b[i] != 0.0 {
                    for (row, v) in w.iter().enumerate() {
                        // The residual is record − twin: its derivative is −d.
                        j[(row, col)] -= b[i] * v;
                    }
                }
            }
        }
        Some(j)
    }
}

/// A point of the physics has settled the fit when Levenberg–Marquardt, started where
/// the point before left it, lowers half the whitened sum of squares by less than
/// this: its step is then about √(2·this) = 0.2σ in the directions it moves, and each
/// point takes the fit four to nine times nearer the fixed point (measured on MuJoCo's
/// records of the mixed and the designed test, 2026-12-25), so what is left is a few
/// hundredths of σ.
pub const SETTLED_COST: f64 = 0.02;

/// How much half the whitened sum of squares moves between points of the physics by
/// the physics' own round-off, at most, where its cost is smooth: up to 0.7 on MuJoCo's
/// record of the 12 s designed test, the fit converging all the while (measured
/// 2026-12-25). A point worse than the one before by more than this says the cost is
/// rough at the scale of the physics' differences (on a rig with friction it rose by
/// 1.1–1.7 while the fit drifted).
pub const ROUGHNESS_COST: f64 = 1.0;

/// Points of the physics a fit visits at most.
pub const PHYSICS_POINTS: usize = 6;

/// Runs the crate's Levenberg–Marquardt from `origin` along `basis`, starting at `z0`,
/// first on the twin near one point of its physics at a time (`local` first): from each
/// point's minimum the physics is run again there (the point and its central
/// differences, in parallel), until a point's fit moves less than [`SETTLED_COST`]
/// says. Where the physics' cost is rough at the scale of its differences (a point
/// worse than the one before by more than [`ROUGHNESS_COST`], or no settling within
/// [`PHYSICS_POINTS`]: a rig with Coulomb friction), the fit ends at the best point
/// visited: the crate run on the physics itself from there lowered the cost by 0.06
/// and 0.7, less than the roughness, for 55 and 77 more runs on MuJoCo's record of the
/// rig with friction (measured 2026-12-25). The parameters it ends at, the crate's
/// evaluations and the twin near them (at the last point, within a step of
/// [`SETTLED_COST`], or at them).
pub(super) fn minimise(
    problem: &Problem,
    data: &Data,
    noise: Noise,
    origin: [f64; COUNT],
    basis: Vec<[f64; COUNT]>,
    z0: Vec<f64>,
    local: Local,
) -> Result<([f64; COUNT], usize, Local), StudyError> {
    let mut fit = Fit {
        problem,
        data,
        noise,
        origin,
        basis,
        z: na34::DVector::from_vec(z0),
        local,
    };
    let mut evaluations = 0;
    let mut cost = fit.cost(&fit.z);
    // The point of least cost visited, and that cost.
    let mut best = (fit.z.clone(), cost);
    for _ in 0..PHYSICS_POINTS {
        let (done, report) = descend(fit)?;
        fit = done;
        evaluations += report.number_of_evaluations;
        let theta = fit.theta(&fit.z);
        if cost - report.objective_function <= SETTLED_COST {
            return Ok((theta, evaluations, fit.local));
        }
        fit.local = problem.local(&theta, &data.times_s)?;
        let before = cost;
        cost = fit.cost(&fit.z);
        if cost < best.1 {
            best = (fit.z.clone(), cost);
        }
        if cost > before + ROUGHNESS_COST {
            break;
        }
    }
    // Rough: the best point visited (its runs made).
    let theta = fit.theta(&best.0);
    let local = problem.local(&theta, &data.times_s)?;
    Ok((theta, evaluations, local))
}

/// The crate's Levenberg–Marquardt on `fit`, its misuse an error.
fn descend<'p, 'a>(
    fit: Fit<'p, 'a>,
) -> Result<(Fit<'p, 'a>, levenberg_marquardt::MinimizationReport<f64>), StudyError> {
    let (fit, report) = levenberg_marquardt::LevenbergMarquardt::new()
        .with_xtol(1e-6)
        .with_ftol(1e-8)
        .minimize(fit);
    if report.termination.was_usage_issue() {
        return Err(StudyError::Failed(format!(
            "the identification's least squares stopped: {:?}",
            report.termination
        )));
    }
    Ok((fit, report))
}

/// The parameters `z` along `basis` from `origin` (tolerance units).
fn theta_along(
    origin: &[f64; COUNT],
    basis: &[[f64; COUNT]],
    z: &na34::DVector<f64>,
) -> [f64; COUNT] {
    let mut theta = *origin;
    for (b, zj) in basis.iter().zip(z.iter()) {
        for i in 0..COUNT {
            theta[i] += b[i] * zj * PARAMETERS[i].tolerance_si;
        }
    }
    theta
}
