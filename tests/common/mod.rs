//! Shared by the integration tests: where the models are.
#![allow(dead_code)]

use twin::model::RigModel;

/// Path of a file in the repository.
pub fn repo_path(relative: &str) -> String {
    format!("{}/{relative}", env!("CARGO_MANIFEST_DIR"))
}

/// The SP-100D model.
pub fn sp100d() -> RigModel {
    RigModel::load(repo_path("models/sp100d.urdf")).expect("models/sp100d.urdf loads")
}

/// The chapter-3 simulation model.
pub fn thesis_ch3() -> RigModel {
    RigModel::load(repo_path("models/thesis_ch3.urdf")).expect("models/thesis_ch3.urdf loads")
}
