//! The twin meets the rig (`twin compare`, `twin design-test`): a hardware record read
//! back, aligned with the twin and compared ([`compare`]), the rig's unknowns identified
//! from it, and the identification test designed ([`design`]). It reads a record's
//! sensor channels (from [`crate::record`]), the scenario and the rig model; it gives the
//! comparison, the fitted parameters with their σ, and the test that determines what
//! the record leaves open.
//!
//! The files, one concept each: `parameters.rs` (what is identified, its units and
//! tolerance), `noise.rs` (the record's coloured noise, its whitening and the Fisher
//! information), `problem.rs` (the twin as a function of the parameters, its residual
//! and derivatives, exact or near one point of its physics), `descent.rs`
//! (Levenberg–Marquardt on the twin near one point of its physics at a time, the physics
//! run again at each point's minimum), `fit.rs` (the identification within the
//! determined directions, the correlations and the Cramér–Rao bound), `estimate.rs` (the answer and its overlay), `search.rs` (the card's clock and the
//! record's start aligned and searched over before the fit).
//!
//! **The identification.** What a hardware record determines about the rig (issue #13, step 3): the card's
//! actual contour interval, the servos' gain, the record's time of the command's start,
//! the sensor's position and rotation on the plate, and its biases and scale factors,
//! on a rig with friction its Coulomb friction and, with the card's encoder log, its
//! viscous damping, fitted together by nonlinear least squares (the
//! `levenberg-marquardt` crate, a port of MINPACK's `lmder`). The record's channels are
//! the sensor's six and each encoder log it has (issue #25 item 5), each whitened by
//! its own noise; an encoder's is its count's rounding at least.
//!
//! **The model.** The physics twin plays the scenario's own set-point table with the
//! card at the fitted interval and every PD gain times the fitted scale; the noiseless
//! sensor ([`crate::sensor::imu`]: no white noise, walk or quantisation) with the
//! fitted mounting, biases and scale factors reads the plate at every physics step,
//! and the reading at the record's sample `k` is that at command time t_k − τ: between
//! steps the pole's own curve through the step (`imu::reading_within`), the rest before
//! the card's start, held after the last step. Only the interval, the gain and the
//! friction re-run the physics (cached by their value); the sensor's parameters re-read
//! the stored motion.
//! Cross-axis coupling and the filter stay as the preset assumes.
//!
//! **The noise.** The record's noise is coloured: the sensor's 50 Hz pole correlates
//! neighbouring samples (0.54 at 500 Hz). Each channel's residual is modelled as AR(1)
//! with the spread σ and lag-one correlation ρ measured on the record's own residual
//! after a first fit, and the residuals are whitened, e_k = (r_k − ρ r_{k−1}) /
//! (σ √(1 − ρ²)), so that the least squares are generalised least squares and the
//! covariance (JᵀJ)⁻¹, scaled by the fit's χ² per degree of freedom, is honest.
//!
//! **Identifiability.** Every parameter is scaled by its [`Parameter::tolerance_si`],
//! the resolution a test of the sensor needs. The Fisher information JᵀJ of the
//! whitened residuals in those units is split into its eigen-directions; a direction
//! the record determines to worse than [`NOT_IDENTIFIABLE_BEYOND`] tolerances is not
//! identifiable: it is held at the assumed values and the fit moves only in the
//! directions the record determines, so nothing is fitted to noise. A parameter with
//! half its weight or more in the held directions is reported as not identifiable and
//! keeps its assumed value exactly. Each parameter's σ is reported twice: with every
//! parameter fitted together (what the record alone determines, the Cramér–Rao σ at
//! the fit) and given the held directions at their assumed values.
//!
//! The same machinery, evaluated at the assumed parameters with the noise the sensor
//! preset predicts instead of a record, is the Cramér–Rao bound of a test not yet run
//! ([`bound`], for `twin design-test`).

pub mod compare;
pub mod design;

mod descent;
mod estimate;
mod fit;
mod noise;
mod parameters;
mod problem;
pub mod search;

pub use estimate::*;
pub use fit::{bound, identify};
pub use noise::{ChannelNoise, Channels, Noise, measured_noise, predicted_noise, quantisation};
pub use parameters::*;
pub use problem::{Data, Encoder, FRICTION_DT_S, Problem};
