//! The sensor test rehearsed end to end (`twin scenario`), the room of the test itself.
//! It reads a [`Scenario`] with a `[sensor]` and the rig model; it gives a [`Study`]: the
//! DAQ's record of the virtual IMU on the physics twin, compared with what the thesis
//! expects from the command (eq. 6.1 for the rates, eq. 6.2 for the accelerations) and
//! with the full physics of the command (specific force at the sensor point, gravity and
//! lever arm included), and the error budget that explains the difference.
//!
//! The files, one concept each (this one is the room's front door: it declares them
//! and re-exports what the other rooms use; none of them imports it):
//! - `results.rs`: what a study is asked ([`Options`]) and what it gives ([`Study`], the
//!   budget's [`Source`]s and [`Budget`]), and why it could not run ([`StudyError`]);
//! - `run.rs`: the run, [`run`]: stages 1–3 refused if unsafe, the plate motions, the
//!   sensor variants, the comparison and the budgets;
//! - `motion.rs`: the plate motions the run needs (the physics twin, the perfect servo),
//!   in parallel;
//! - `daq.rs`: the virtual sensor read by the DAQ on its clock;
//! - `expectation.rs`: what the sensor should read of the command (eqs. 6.1, 6.2, the
//!   full physics, [`expected_record`] for `twin expected`);
//! - `analysis.rs`: the record against an expectation, axis by axis;
//! - `budget.rs`: the error budget computed from the run's variants, against the
//!   references it is taken against;
//! - `play.rs`: any set-point table played on the twin and read by the sensor as mounted
//!   and ideal, and the expectation at its times ([`play`], for `twin iterate`);
//! - [`cost`]: a run's cost estimated before it starts; [`tune`]: the servos' gains
//!   chosen for the test (`twin tune`).
//!
//! The error budget explains the thesis-formula error (recorded − eq. 6.1/6.2): the same
//! run is repeated with one [`Source`] removed at a time, and each source's contribution
//! is the RMS change of the record it causes. The plate motions the variants need (the
//! physics twin with the card's real and commanded clocks, and a perfect servo that puts
//! the plate exactly where the card's set-points say, by forward kinematics) are
//! independent and run in parallel; the sensor variants re-read them.

pub mod cost;
pub mod tune;

mod analysis;
mod budget;
mod daq;
mod expectation;
mod motion;
mod play;
mod results;
mod run;

pub use analysis::fit_sinusoid;
pub(crate) use analysis::{compare_signals, rms};
pub use expectation::{ExpectedSample, expected_record};
pub(crate) use motion::{Simulated, settled, simulated_plate};
pub use play::{Played, expectation, play};
pub use results::*;
pub use run::run;
pub(crate) use run::safe_plan;
