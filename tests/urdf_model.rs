//! The URDF convention (module `twin::model`): what the loader builds from the two
//! models, and how it refuses a malformed file, a missing closure, a closure that
//! does not meet the plate, and non-finite numbers: naming the element and why.

mod common;

use std::f64::consts::PI;

use twin::model::{ModelError, RigModel};

/// Model numbers are written to the nanometre; derived ones agree to this.
const MODEL_PRECISION: f64 = 1e-8;

fn azimuth_deg(v: &nalgebra::Vector3<f64>) -> f64 {
    v.y.atan2(v.x) * 180.0 / PI
}

#[test]
fn sp100d_frames_follow_the_thesis() {
    let model = common::sp100d();
    let g = &model.geometry;
    // DIGEST §3: X toward B2, B1 at +120°, B3 at −120°, Z up; x of the plate toward T2.
    let azimuths: Vec<f64> = g
        .legs
        .iter()
        .map(|l| azimuth_deg(&l.base_joint_m))
        .collect();
    for (got, want) in azimuths.iter().zip([120.0, 0.0, -120.0]) {
        assert!((got - want).abs() < 1e-6, "B azimuths {azimuths:?}");
    }
    assert!((azimuth_deg(&g.legs[1].plate_joint_m)).abs() < 1e-6);
    for leg in &g.legs {
        // Active axis: the outward radial direction through B_i.
        let radial =
            nalgebra::Vector3::new(leg.base_joint_m.x, leg.base_joint_m.y, 0.0).normalize();
        assert!((leg.active_axis.into_inner() - radial).norm() < MODEL_PRECISION);
        assert!(leg.passive_axis.dot(&leg.active_axis).abs() < MODEL_PRECISION);
        assert!(
            (leg.base_joint_m.xy().norm() - 0.35).abs() < MODEL_PRECISION,
            "R = 0.35 m (assumed)"
        );
    }
    assert!(
        g.home.roll_rad.abs() + g.home.pitch_rad.abs() + g.home.yaw_rad.abs() < MODEL_PRECISION
    );
    assert_eq!(model.links[model.plate_link].name, "top_plate");
    assert_eq!(model.tree_leg, 1, "leg 2 carries the plate in the tree");
    assert_eq!(model.closures.len(), 2);
    assert!(
        model.links.iter().filter(|l| l.mass_kg > 0.0).all(|l| l
            .inertia_kg_m2
            .symmetric_eigenvalues()
            .min()
            > 0.0)
    );
}

#[test]
fn thesis_ch3_has_the_fig_3_3b_parameters() {
    let model = common::thesis_ch3();
    let g = &model.geometry;
    assert!((g.base_radius_m() - 0.5).abs() < MODEL_PRECISION);
    assert!(
        (g.radial_offset_m() - 0.2).abs() < MODEL_PRECISION,
        "top radius 0.3 m"
    );
    assert!((g.home.position_m - nalgebra::Vector3::new(0.0, 0.0, 0.5)).norm() < MODEL_PRECISION);
    let plate = &model.links[model.plate_link];
    assert_eq!(plate.mass_kg, 1.0);
    assert_eq!(plate.inertia_kg_m2, nalgebra::Matrix3::identity());
    for leg in &model.legs {
        assert_eq!(model.links[leg.rod_link].mass_kg, 1.0);
    }
    let yoke = model.link_index("leg1_yoke").unwrap();
    assert_eq!(
        model.links[yoke].inertia_kg_m2[(0, 0)],
        1.0,
        "revolute-axis inertia 1 kg·m² about x, the active axis"
    );
}

fn sp100d_text() -> String {
    std::fs::read_to_string(common::repo_path("models/sp100d.urdf")).unwrap()
}

fn refuse(text: &str) -> String {
    match RigModel::from_urdf_str(text, "bad.urdf") {
        Ok(_) => panic!("accepted a bad URDF"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn malformed_xml_is_refused_with_its_line() {
    let text = sp100d_text().replacen("</link>", "</lnk>", 1);
    let err = RigModel::from_urdf_str(&text, "bad.urdf").unwrap_err();
    assert!(
        matches!(err, ModelError::Xml { line, .. } if line > 1),
        "{err}"
    );
    assert!(err.to_string().starts_with("bad.urdf:"), "{err}");
}

#[test]
fn a_missing_closure_is_refused_naming_the_leg() {
    let text = sp100d_text();
    let start = text
        .find("<twin:ball_constraint name=\"leg3_ball\">")
        .unwrap();
    let end = text[start..].find("</twin:ball_constraint>").unwrap()
        + start
        + "</twin:ball_constraint>".len();
    let err = refuse(&format!("{}{}", &text[..start], &text[end..]));
    assert!(
        err.contains("link `leg3_rod`") && err.contains("not closed to the plate"),
        "{err}"
    );
}

#[test]
fn a_closure_that_misses_the_plate_is_refused_with_the_gap() {
    let text = sp100d_text();
    let needle = "<twin:body_b link=\"top_plate\" xyz=\"";
    let at = text.find(needle).unwrap() + needle.len();
    let moved = format!(
        "{}0.01 {}",
        &text[..at],
        text[at..].split_once(' ').unwrap().1
    );
    let err = refuse(&moved);
    assert!(
        err.contains("twin:ball_constraint `leg1_ball`") && err.contains("mm apart"),
        "{err}"
    );
}

#[test]
fn a_non_finite_number_is_refused_naming_the_element() {
    let text = sp100d_text().replacen("<mass value=\"0.6\"/>", "<mass value=\"NaN\"/>", 1);
    let err = refuse(&text);
    assert!(
        err.contains("link `leg1_rod`") && err.contains("mass") && err.contains("NaN"),
        "{err}"
    );
    let line: u32 = err.split(':').nth(1).unwrap().parse().unwrap();
    assert!(line > 1, "{err}");
}

#[test]
fn a_joint_without_limits_is_refused() {
    let text = sp100d_text();
    let start = text.find("<joint name=\"leg2_prismatic\"").unwrap();
    let limit = text[start..].find("<limit").unwrap() + start;
    let limit_end = text[limit..].find("/>").unwrap() + limit + 2;
    let err = refuse(&format!("{}{}", &text[..limit], &text[limit_end..]));
    assert!(
        err.contains("joint `leg2_prismatic`") && err.contains("no <limit>"),
        "{err}"
    );
}

#[test]
fn an_unreadable_file_is_refused_naming_it() {
    let err = RigModel::load("no/such/model.urdf").unwrap_err();
    assert!(
        err.to_string()
            .starts_with("no/such/model.urdf: cannot read"),
        "{err}"
    );
}

/// A misspelt extension element was skipped silently (issue #15); it is refused with
/// its line and the element it most likely meant.
#[test]
fn a_misspelt_extension_element_is_refused_with_a_suggestion() {
    let text = sp100d_text().replacen(
        "<twin:ball_constraint name=\"leg3_ball\">",
        "<twin:ball_constrant name=\"leg3_ball\">",
        1,
    );
    // Close the misspelt element with its own name.
    let open = text.find("<twin:ball_constrant").unwrap();
    let close = open + text[open..].find("</twin:ball_constraint>").unwrap();
    let text = format!(
        "{}</twin:ball_constrant>{}",
        &text[..close],
        &text[close + "</twin:ball_constraint>".len()..]
    );
    let line = text[..open].lines().count() as u32;
    let err = refuse(&text);
    assert!(
        err.starts_with(&format!(
            "bad.urdf:{line}: twin:ball_constrant: is not an element of the twin extension"
        )),
        "{err}"
    );
    assert!(
        err.ends_with("did you mean <twin:ball_constraint>?"),
        "{err}"
    );
}

/// What urdf-rs read silently or without a line (issue #15): a number with a stray
/// word in it, a joint without its parent, an actuated joint that cannot push. Each is
/// refused naming the line, the element and what was expected.
#[test]
fn what_urdf_rs_reads_silently_or_without_a_line_is_refused_with_its_line() {
    let text = sp100d_text();
    let start = text.find("<joint name=\"leg1_active\"").unwrap();
    let line_of_joint = text[..start].matches('\n').count() + 1;
    let parent = text[start..].find("<parent").unwrap() + start;
    let parent_end = text[parent..].find("/>").unwrap() + parent + 2;
    let cases = [
        (
            text.replacen(
                "<origin xyz=\"0 0 -0.05\"/>",
                "<origin xyz=\"a 0 0 -0.05\"/>",
                1,
            ),
            "<origin xyz=\"a 0 0 -0.05\">: expected 3 finite numbers".to_string(),
        ),
        (
            format!("{}{}", &text[..parent], &text[parent_end..]),
            format!(
                "bad.urdf:{line_of_joint}: joint `leg1_active`: has no <parent link=\"…\"/>; expected one"
            ),
        ),
        (
            text.replacen("effort=\"600\"", "effort=\"0\"", 1),
            "joint `leg1_prismatic`: <limit effort=\"0\">: expected > 0 for an actuated joint"
                .to_string(),
        ),
    ];
    for (text, want) in cases {
        let err = refuse(&text);
        assert!(err.contains(&want), "got  {err}\nwant {want}");
        let line: u32 = err.split(':').nth(1).unwrap().parse().unwrap();
        assert!(line > 1, "{err}");
    }
}

/// A leg whose joint has the wrong type is refused naming that joint and its type, not
/// by counting joints (issue #27's leftovers): the prismatic written as a revolute, the
/// active revolute written as fixed.
#[test]
fn a_joint_of_the_wrong_type_is_refused_naming_the_joint_and_its_type() {
    let text = sp100d_text();
    let cases = [
        (
            text.replacen(
                "<joint name=\"leg1_prismatic\" type=\"prismatic\">",
                "<joint name=\"leg1_prismatic\" type=\"revolute\">",
                1,
            ),
            "found joint `leg1_prismatic` of type Revolute",
        ),
        (
            text.replacen(
                "<joint name=\"leg1_active\" type=\"revolute\">",
                "<joint name=\"leg1_active\" type=\"fixed\">",
                1,
            ),
            "joint `leg1_active`: a child of the base",
        ),
    ];
    for (text, want) in cases {
        let err = refuse(&text);
        assert!(err.contains(want), "got  {err}\nwant {want}");
        assert!(err.contains("type"), "{err}");
    }
}

#[test]
fn a_joints_dynamics_are_read_as_the_urdf_writes_them() {
    // Issue #25 item 5: the URDF's standard `<dynamics damping friction>` (zero where
    // absent, as URDF's default), read on the six actuated joints of the rig with
    // friction the MuJoCo reference plays.
    let with = RigModel::load(common::repo_path(
        "tests/reference/mujoco/sp100d_friction.urdf",
    ))
    .unwrap();
    let named =
        |m: &RigModel, name: &str| m.joints.iter().find(|j| j.name == name).unwrap().dynamics;
    let prismatic = named(&with, "leg1_prismatic");
    assert_eq!((prismatic.friction, prismatic.damping), (1.5, 10.0));
    let active = named(&with, "leg1_active");
    assert_eq!((active.friction, active.damping), (0.15, 3.0));
    assert!(!named(&with, "leg1_passive").any());
    let without = RigModel::load(common::repo_path("models/sp100d.urdf")).unwrap();
    assert!(without.joints.iter().all(|j| !j.dynamics.any()));
}

#[test]
fn friction_the_twin_cannot_simulate_is_refused_naming_the_joint() {
    let with = std::fs::read_to_string(common::repo_path(
        "tests/reference/mujoco/sp100d_friction.urdf",
    ))
    .unwrap();
    let negative = with.replacen("friction=\"1.5\"", "friction=\"-1.5\"", 1);
    let err = refuse(&negative);
    assert!(
        err.contains("joint `leg1_prismatic`") && err.contains("-1.5") && err.contains("≥ 0"),
        "{err}"
    );
    let passive = sp100d_text().replacen(
        "<limit lower=\"-0.523598776\" upper=\"0.523598776\" effort=\"0\" velocity=\"3\"/>",
        "<limit lower=\"-0.523598776\" upper=\"0.523598776\" effort=\"0\" velocity=\"3\"/><dynamics friction=\"0.2\"/>",
        1,
    );
    let err = refuse(&passive);
    assert!(
        err.contains("joint `leg1_passive`") && err.contains("passive joint"),
        "{err}"
    );
}
