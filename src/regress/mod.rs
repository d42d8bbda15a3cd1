//! The thesis regressions: every published number the twin can reproduce, checked
//! figure by figure, with the thesis's value, the twin's, and a verdict.
//!
//! A row passes when the twin matches the published value within the thesis's own
//! rounding (half a unit of the last printed digit). A published value that no
//! geometry reconciles with the others is a *documented deviation* only when both
//! hold: the calibration ([`crate::model::calibrate`]) rejects it as inconsistent, and
//! [`DOCUMENTED_DEVIATIONS`] gives the physical reason. Anything else fails.
//!
//! This file is the room's front door (it declares the files and re-exports them); the
//! rows and their verdicts are `rows.rs`. One file per thesis chapter: `chapter2.rs` (Fig. 2.5: the IK cases and the
//! geometry), `chapter3.rs` (Fig. 3.3: forward dynamics), `chapter6.rs` (Fig. 6.1, the
//! single-axis tests; Fig. 6.2, the mixed test) and `corrected.rs` (the corrected
//! procedure on the mixed test, fix by fix).

mod chapter2;
mod chapter3;
mod chapter6;
mod corrected;
mod rows;

pub use chapter2::*;
pub use chapter3::*;
pub use chapter6::*;
pub use corrected::*;
pub use rows::*;
