//! The physics twin's step at dt = 1 ms with the default options (target ≤ 25 µs,
//! issue #12), as the twin runs it: [`SimRig::follow`] of the mixed six-axis test's
//! card, the servo update and the plate's reading at the step's end included; and
//! building a rig, which measures its mobility with six probe steps. Run with
//! `cargo bench --bench physics`; MuJoCo's step on the same model, for comparison:
//! `python3 tests/reference/mujoco/time_step.py` right after, in the same shell.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twin::model::RigModel;
use twin::physics::{self, SimOptions, SimRig};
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
    let start = trajectory.samples[0].pose;
    let mut settled = SimRig::new(&model, &start, SimOptions::default()).expect("assembles");
    settled.settle(&card, physics::SETTLE_S).expect("settles");
    let mut rig = settled.clone();
    c.bench_function("physics_step_1ms_mixed6", |b| {
        b.iter(|| {
            // The test again from the settled rig each time the card ends, its steps
            // about the card's corners halved as a run has them.
            if rig.time_s >= card.duration_s() {
                rig = settled.clone();
            }
            rig.follow(black_box(&card)).expect("finite")
        })
    });
    c.bench_function("physics_rig_new", |b| {
        b.iter(|| SimRig::new(&model, black_box(&start), SimOptions::default()).expect("assembles"))
    });
}

criterion_group!(benches, physics_benches);
criterion_main!(benches);
