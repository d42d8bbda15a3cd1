//! Interference (stage 2, DIGEST §6): the URDF's collision shapes of the legs and the
//! plate, measured pair by pair with parry3d at each set-point; pairs that touch by
//! design (a leg's own parts, a rod on the plate) are not checked; a pair closer than
//! the model's clearance is a clash that keeps the profile from the actuators.

mod common;

use twin::pipeline::interference::CollisionModel;
use twin::pipeline::profile;
use twin::pipeline::setpoints;
use twin::scenario::Scenario;

#[test]
fn the_pairs_that_may_clash() {
    let model = common::sp100d();
    let c = CollisionModel::new(&model);
    // 3 housings, 3 rods and the plate: 21 pairs, less 3 housing–rod pairs of one leg
    // and 3 rod–plate pairs at the spherical joints.
    assert_eq!(c.pair_count(), 15);
    assert_eq!(c.clearance_m, 0.005, "models/sp100d.urdf sets 5 mm");
}

#[test]
fn housings_are_apart_by_the_geometry_at_home() {
    // Legs 1 and 2's housings: their axes start at B1, B2 (0.606 m apart) and lean in;
    // with a 0.6 m clearance the pair is reported with its real distance.
    let mut model = common::sp100d();
    model.interference_clearance_m = 0.6;
    let contacts = CollisionModel::new(&model).contacts(&model, &model.geometry.home);
    let housings = contacts
        .iter()
        .find(|c| c.links == ("leg1_housing".to_string(), "leg2_housing".to_string()))
        .expect("leg 1 and leg 2 housings within 0.6 m");
    // The housings lean 300 mm · sin 12.49° = 65 mm inward, so their tops sit on a
    // 285 mm circle, 0.285 · √3 = 0.494 m apart; less the two 35 mm radii, about 0.424 m.
    assert!(
        (housings.distance_m - 0.424).abs() < 0.01,
        "{}",
        housings.distance_m
    );
    let at_home = CollisionModel::new(&common::sp100d()).contacts(&model, &model.geometry.home);
    assert!(at_home.is_empty(), "{at_home:?}");
}

#[test]
fn a_clash_is_reported_and_keeps_the_profile_from_export() {
    let mut model = common::sp100d();
    model.interference_clearance_m = 0.5;
    let s = Scenario::load(common::repo_path("scenarios/fig6_1a_px.toml")).unwrap();
    let t = profile::integrate(&s.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(&model, &t, s.controller.contour_interval_s);
    assert!(!plan.clashes.is_empty());
    let c = &plan.clashes[0];
    assert!(
        c.min_distance_m < 0.5 && c.from_s <= c.worst_at_s && c.worst_at_s <= c.to_s,
        "{c}"
    );
    assert!(
        c.to_string().contains("inside the 500.000 mm clearance"),
        "{c}"
    );
    // `twin export` of the same profile on a model with that clearance is refused,
    // naming the clash; nothing is written.
    let urdf = std::fs::read_to_string(common::repo_path("models/sp100d.urdf"))
        .unwrap()
        .replace(
            r#"<twin:interference clearance_m="0.005"/>"#,
            r#"<twin:interference clearance_m="0.5"/>"#,
        );
    let dir = std::env::temp_dir().join(format!("twin-clash-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let model_path = dir.join("sp100d_wide.urdf");
    std::fs::write(&model_path, urdf).unwrap();
    let table = dir.join("table.csv");
    let err = common::one_line_error(&common::twin(&[
        "--model",
        model_path.to_str().unwrap(),
        "export",
        "scenarios/fig6_1a_px.toml",
        "--out",
        table.to_str().unwrap(),
    ]));
    assert!(
        err.contains("refused to")
            && err.contains("interference(s), the first: ")
            && err.contains("inside the 500.000 mm clearance"),
        "{err}"
    );
    assert!(!table.exists(), "nothing written");
    std::fs::remove_dir_all(&dir).ok();
}
