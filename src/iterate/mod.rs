//! Drive iteration (`twin iterate`), the room that makes a rig play the profile: from a
//! run's record, the table for the next run. Reads the scenario (the model, and its
//! `[iteration]`: the learning gain and the band), the run's record and, offline, a
//! plant to stand for the rig; gives the next drive's set-point table, checked against
//! every limit, and the error per axis before and after.
//!
//! The files, one concept each (this one declares them and re-exports what the other
//! rooms use; none of them imports it):
//! - `learning.rs`: the learning law, u⁺ = u + Q L e with L the model's inverse (the
//!   sensor's, linearised along the command, and the servos' loop), and the margin
//!   |Q (1 − L P)| per band;
//! - `run.rs`: the next drive from a hardware run's record ([`from_record`]) and the
//!   loop offline on a plant ([`simulate`]), per iteration the error, the rig's
//!   motion's share of it, the sensor's own and what the model predicted;
//! - `drive.rs`: the drive a table was planned from, as `drive.csv`, written beside
//!   each table and read back for the next iteration.

pub mod drive;
mod learning;
mod run;

pub use learning::{Band, FADE_IN_S, JointError, correction, margins, q_filter};
pub use run::{
    CUT_FADE_S, ENDS_S, FromRecord, IterateError, IterationRow, JointRow, Learned, MAX_CUTS,
    Simulated, from_record, simulate,
};
