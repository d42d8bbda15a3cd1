//! One physics step of the rig at dt = 1 ms with the default options, servo update
//! included (target ≤ 50 µs), on the mixed six-axis motion. Run with
//! `cargo bench --bench physics`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twin::model::RigModel;
use twin::physics::{SimOptions, SimRig};
use twin::pipeline::card::Card;
use twin::pipeline::profile;
use twin::pipeline::setpoints;
use twin::scenario::Scenario;

fn physics_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let scenario = Scenario::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/mixed6.toml"
    ))
    .expect("scenario");
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home).expect("finite");
    let plan = setpoints::plan(&model, &trajectory, scenario.controller.contour_interval_s);
    let card = Card::new(&plan.setpoints, &scenario.controller);
    let mut rig =
        SimRig::new(&model, &model.geometry.home, SimOptions::default()).expect("assembles");
    let mut k = 0usize;
    c.bench_function("physics_step_1ms_mixed6", |b| {
        b.iter(|| {
            // Cycle through the first 9 s of the motion.
            let t = (k % 9000) as f64 * 1e-3;
            k += 1;
            rig.step(black_box(&card.setpoint(t)), &[0.0; 6])
                .expect("finite")
        })
    });
}

criterion_group!(benches, physics_benches);
criterion_main!(benches);
