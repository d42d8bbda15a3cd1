//! The virtual IMU on the physics twin, at rest at home: the accelerometer reads the
//! static 1 g up (the sensor's z along the plate's), the gyro reads its bias, both
//! within the preset's bias and noise.

mod common;

use nalgebra::Vector3;
use twin::physics::{SimOptions, SimRig};
use twin::scenario::Scenario;
use twin::sensor::imu::{self, ImuState};

#[test]
fn at_rest_the_accelerometer_reads_one_g_up() {
    let model = common::sp100d();
    let s = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let spec = s.sensor.clone().expect("mixed6 carries the AR10");
    let mut rig = SimRig::new(&model, &model.geometry.home, SimOptions::default()).unwrap();
    let mut state = ImuState::new(&spec, 5);
    let gravity = Vector3::new(0.0, 0.0, -9.81);
    let (mut sum_a, mut sum_w, mut n) = (Vector3::zeros(), Vector3::zeros(), 0.0);
    for k in 0..2000 {
        let r = rig.step(&[0.0; 6], &[0.0; 6]).unwrap();
        let (f, w) = spec.sensed(&r.plate, &gravity);
        let sample = imu::sample(&spec, &mut state, &f, &w, 1e-3);
        if k >= 1000 {
            sum_a += sample.accel_m_s2;
            sum_w += sample.gyro_rad_s;
            n += 1.0;
        }
    }
    let (a, w) = (sum_a / n, sum_w / n);
    // Mean over 1 s: the bias, its walk, the scale and cross-axis terms of 1 g, and noise.
    let tolerance_a =
        spec.accel.bias.amax() + 4.0 * spec.accel.bias_instability + 0.01 * 9.81 + 0.01;
    assert!(
        (a - Vector3::new(0.0, 0.0, 9.81)).amax() <= tolerance_a,
        "{a}"
    );
    let tolerance_w = spec.gyro.bias.amax() + 4.0 * spec.gyro.bias_instability + 0.005;
    assert!(w.amax() <= tolerance_w, "{w}");
}
