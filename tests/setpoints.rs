//! Stages 2 and 3 (DIGEST §6): inverse kinematics of every pose, the limit check, and
//! the set-point table at the contour interval. The table is the IK of the integrated
//! pose at each contour time; a profile that breaks a limit is reported with the leg,
//! joint, time and amount.

mod common;

use twin::model::kinematics;
use twin::pipeline::profile;
use twin::pipeline::setpoints::{self, LimitKind};
use twin::scenario::Scenario;

fn plan_of(text: &str) -> (twin::pipeline::profile::Trajectory, setpoints::Plan) {
    let model = common::sp100d();
    // Named as if it sat in scenarios/, so that relative paths (the sensor preset) resolve.
    let s = Scenario::parse(text, &common::repo_path("scenarios/t.toml")).unwrap();
    let t = profile::integrate(&s.profile, &model.geometry.home).unwrap();
    let p = setpoints::plan(&model, &t, s.controller.contour_interval_s);
    (t, p)
}

#[test]
fn setpoints_are_the_ik_of_the_pose_at_each_contour_time() {
    let model = common::sp100d();
    let g = &model.geometry;
    let text = std::fs::read_to_string(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let (trajectory, plan) = plan_of(&text);
    assert_eq!(plan.setpoints.interval_s, 0.01);
    assert_eq!(plan.setpoints.points.len(), 190, "1.89 s at 10 ms");
    let home = kinematics::inverse(g, &g.home);
    for (k, row) in plan.setpoints.points.iter().enumerate() {
        let sample = &trajectory.samples[10 * k];
        assert!((sample.time_s - 0.01 * k as f64).abs() < 1e-12);
        let q = kinematics::inverse(g, &sample.pose);
        for i in 0..3 {
            assert_eq!(row[i], q.leg_length_m[i] - home.leg_length_m[i]);
            assert_eq!(row[i + 3], q.theta_rad[i]);
        }
    }
    assert!(plan.violations.is_empty());
    assert_eq!(plan.setpoints.joints[0], "leg1_prismatic");
    assert_eq!(plan.setpoints.joints[5], "leg3_active");
}

#[test]
fn joint_speeds_match_the_jacobian() {
    // q̇ = J Ẋ (eq. 2.9): the central differences of the sampled joints agree with it.
    let model = common::sp100d();
    let g = &model.geometry;
    let text = std::fs::read_to_string(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let (trajectory, plan) = plan_of(&text);
    let mut peak = [0.0f64; 6];
    for s in &trajectory.samples {
        let qdot = kinematics::jacobian(g, &s.pose) * s.velocity;
        for (p, v) in peak.iter_mut().zip(qdot.iter()) {
            *p = p.max(v.abs());
        }
    }
    for (c, (finite_difference, jacobian)) in plan.peak_velocity.iter().zip(peak).enumerate() {
        assert!(
            (finite_difference - jacobian).abs() <= 1e-4 * jacobian.max(1e-6),
            "joint {c}: {finite_difference} vs {jacobian}"
        );
    }
}

#[test]
fn a_profile_past_the_stroke_is_reported_by_leg_joint_time_and_amount() {
    // Pz = 100 (1 − cos 10t) mm for half a second: once up to 200 mm, past the ±125 mm
    // stroke, and twice at 1 m/s, past 0.5 m/s.
    let (_, plan) = plan_of(
        "schema = 1\nname = \"too_far\"\n[profile]\nduration_s = 0.5\n[profile.accel_mm_s2]\nz = \"10000*cos(10*t)\"\n",
    );
    let stroke: Vec<_> = plan
        .violations
        .iter()
        .filter(|v| v.kind == LimitKind::Position && v.joint.ends_with("prismatic"))
        .collect();
    assert_eq!(stroke.len(), 3, "{:#?}", plan.violations);
    for v in &stroke {
        assert_eq!(v.limit, 0.125);
        assert!(v.worst_value > 0.125 && v.from_s > 0.0 && v.to_s > v.from_s);
        // Worst at the top of the cosine, t = π/10 s.
        assert!(
            (v.worst_at_s - std::f64::consts::PI / 10.0).abs() < 1e-3,
            "{v}"
        );
    }
    let speed = plan
        .violations
        .iter()
        .filter(|v| v.kind == LimitKind::Velocity)
        .count();
    assert_eq!(speed, 6, "{:#?}", plan.violations);
    let text = stroke[0].to_string();
    assert!(
        text.starts_with("leg 1 `leg1_prismatic` position")
            && text.contains("passes its limit +125.000 mm by"),
        "{text}"
    );
}

#[test]
fn csv_states_units_in_its_header() {
    let (_, plan) = plan_of(
        "schema = 1\nname = \"px\"\n[profile]\nduration_s = 0.02\n[profile.accel_mm_s2]\nx = \"500*cos(10*t)\"\n",
    );
    let mut out = Vec::new();
    plan.setpoints.write_csv(&mut out, &[]).unwrap();
    let text = String::from_utf8(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,leg1_prismatic_mm,leg2_prismatic_mm,leg3_prismatic_mm,leg1_active_deg,leg2_active_deg,leg3_active_deg"
    );
    assert_eq!(
        lines.next().unwrap(),
        "0.000000,0.000000,0.000000,0.000000,0.000000,0.000000,0.000000"
    );
    assert_eq!(text.lines().count(), 1 + 3);
}

#[test]
fn a_urdf_acceleration_limit_is_checked() {
    // URDF 1.2 declares accelerations in <limit>; URDF 1.0 (models/sp100d.urdf) cannot.
    let text = std::fs::read_to_string(common::repo_path("models/sp100d.urdf"))
        .unwrap()
        .replacen(
            "<robot name=\"sp100d\"",
            "<robot name=\"sp100d\" version=\"1.2\"",
            1,
        )
        .replacen(
            "effort=\"600\" velocity=\"0.5\"/>",
            "effort=\"600\" velocity=\"0.5\" acceleration=\"1.0\"/>",
            1,
        );
    let model = twin::model::RigModel::from_urdf_str(&text, "a.urdf").unwrap();
    assert_eq!(model.legs[0].prismatic.acceleration, 1.0);
    assert!(
        common::sp100d().legs[0]
            .prismatic
            .acceleration
            .is_infinite()
    );
    let s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let t = profile::integrate(&s.profile, &model.geometry.home).unwrap();
    let plan = setpoints::plan(&model, &t, s.controller.contour_interval_s);
    // Leg 1's stroke accelerates at up to 2.1 m/s² in the mixed test.
    let v = plan
        .violations
        .iter()
        .find(|v| v.kind == LimitKind::Acceleration)
        .expect("an acceleration violation");
    assert_eq!(
        (v.leg, v.joint.as_str(), v.limit.abs()),
        (1, "leg1_prismatic", 1.0)
    );
    assert!(
        v.to_string().contains("acceleration") && v.to_string().contains("mm/s²"),
        "{v}"
    );
}
