//! Stages 1–4 of the pipeline (DIGEST §6), each owning its configuration:
//! - [`profile`]: stage 1, the command profile (`[profile]`, its [`channel`]s) integrated
//!   to plate poses;
//! - [`setpoints`]: stages 2 and 3, inverse kinematics of every pose, the limit check
//!   (with [`interference`], clashes between legs and plate) and the set-point table;
//! - [`card`]: stage 4, the motion card (`[controller]`) playing the set-points at its
//!   real interval (`curve`: the curve it draws through them), and its servo gains;
//! - [`feedforward`]: the servos' model feed-forward, the rig's inverse dynamics along
//!   the plan.

pub mod card;
pub mod channel;
mod curve;
pub mod feedforward;
pub mod interference;
pub mod profile;
pub mod setpoints;
