//! `twin`: a physics-based digital twin of the SP-100D 3-RRPS motion rig that verifies
//! rocket inertial sensors (NCTU thesis, 2013; see `../shared/thesis/DIGEST.md`).
//!
//! The pipeline, one folder per part, each importing only the ones listed before it:
//! - [`units`], [`config`]: what every part shares (SI units and their conversions,
//!   gravity, the glam ↔ nalgebra edge; the errors and checks of configuration keys);
//! - [`model`]: the immutable rig model read from a URDF (geometry, inertias, limits,
//!   loop closures), its kinematics (IK eqs. 2.6, 2.7, Jacobian eq. 2.10, FK) and the
//!   calibration of its geometry;
//! - [`pipeline`]: stage 1, the command profile integrated to plate poses; stages 2–3,
//!   the inverse kinematics of every pose, the limit and interference check and the
//!   set-point table; stage 4, the motion card playing it;
//! - [`physics`]: the physics twin, the rig as a rapier multibody with servo actuators;
//! - [`sensor`]: the virtual AR10 IMU on the plate and its DAQ;
//! - [`flight`]: rocket flights (OpenRocket, RocketPy, plain CSV) and the classical
//!   washout that cues them onto the rig; [`record`]: hardware records (CSV, LabVIEW
//!   `.lvm`, NI `.tdms`) and the channel map that reads them;
//! - [`scenario`]: a test scenario, composing every stage's configuration table;
//!
//! Above the stages, one room per activity a user runs by name, each importing the
//! stages and the rooms listed before it:
//! - [`study`]: the sensor test rehearsed (`twin scenario`, `twin tune`): the run, the
//!   expectation and the error budget;
//! - [`identify`]: the twin meets the rig (`twin compare`, `twin design-test`): a
//!   hardware record aligned and compared, the rig's unknowns fitted, the
//!   identification test designed;
//! - [`rehearse`]: a rocket flight rehearsed on the rig (`twin rehearse`);
//! - [`sweep`]: the rig's uncertainties swept (`twin sweep`);
//! - [`iterate`]: drive iteration (`twin iterate`): from a run's record, the table that
//!   makes the next run play the profile;
//! - [`regress`]: the thesis regressions, chapter by chapter (`twin regress`);
//! - [`output`]: the files, figures and rerun recordings of a run.
//!
//! The `twin` binary (`src/main.rs`, the commands in `src/cli/`) sits on top.
#![warn(missing_docs)]

pub mod config;
pub mod flight;
pub mod identify;
pub mod iterate;
pub mod model;
pub mod output;
pub mod physics;
pub mod pipeline;
pub mod record;
pub mod regress;
pub mod rehearse;
pub mod scenario;
pub mod sensor;
pub mod study;
pub mod sweep;
pub mod units;
