//! Kinematics speed (issue targets on the 2-core CI machine): inverse kinematics of
//! one pose ≤ 100 ns (the actuated q = F(X) of eq. 2.8; the full joint state with the
//! passive angles is measured beside it), the closed-form Jacobian ≤ 300 ns, forward
//! kinematics from a nearby guess ≤ 5 µs. Run with `cargo bench --bench kinematics`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector6;
use twin::model::RigModel;
use twin::model::kinematics;

fn kinematics_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let g = &model.geometry;
    let pose = g
        .home
        .offset_by(&Vector6::new(0.01, -0.02, 0.03, 0.02, -0.03, 0.04));
    let q = kinematics::inverse(g, &pose).q();
    // The previous 10 ms set-point of a 0.1 m/s, 0.35 rad/s motion.
    let guess = pose.offset_by(&Vector6::new(1e-3, -1e-3, 1e-3, 3.5e-3, -3.5e-3, 3.5e-3));

    c.bench_function("ik_one_pose_q", |b| {
        b.iter(|| kinematics::actuated(black_box(g), black_box(&pose)))
    });
    c.bench_function("ik_one_pose_with_passive", |b| {
        b.iter(|| kinematics::inverse(black_box(g), black_box(&pose)))
    });
    c.bench_function("jacobian", |b| {
        b.iter(|| kinematics::jacobian(black_box(g), black_box(&pose)))
    });
    c.bench_function("fk_from_nearby_guess", |b| {
        b.iter(|| {
            kinematics::forward(black_box(g), black_box(&q), black_box(&guess)).expect("converges")
        })
    });
}

criterion_group!(benches, kinematics_benches);
criterion_main!(benches);
