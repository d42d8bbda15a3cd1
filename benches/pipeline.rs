//! Stages 1–3 of the pipeline without physics (integration, IK and limit check of
//! every sample, set-points) for a 60 s mixed six-axis profile at 1 kHz. Target
//! ≤ 20 ms. Run with `cargo bench --bench pipeline`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twin::model::RigModel;
use twin::pipeline::profile;
use twin::pipeline::setpoints;
use twin::scenario::Scenario;

fn pipeline_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/mixed6.toml"
    ))
    .expect("scenario");
    let scenario = Scenario::parse(
        &text.replace("duration_s = 1.89", "duration_s = 60.0"),
        // Named as if beside mixed6.toml, so that its sensor preset resolves.
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/mixed6_60s.toml"),
    )
    .expect("parses");
    assert_eq!(scenario.profile.duration_s, 60.0);
    let mut group = c.benchmark_group("pipeline");
    group.sample_size(20);
    group.bench_function("stages_1_to_3_mixed6_60s_1khz", |b| {
        b.iter(|| {
            let t = profile::integrate(black_box(&scenario.profile), &model.geometry.home)
                .expect("finite");
            setpoints::plan(&model, &t, scenario.controller.contour_interval_s)
        })
    });
    group.bench_function("stage_1_integration", |b| {
        b.iter(|| {
            profile::integrate(black_box(&scenario.profile), &model.geometry.home).expect("finite")
        })
    });
    let trajectory = profile::integrate(&scenario.profile, &model.geometry.home).expect("finite");
    group.bench_function("stages_2_3_plan", |b| {
        b.iter(|| {
            setpoints::plan(
                &model,
                black_box(&trajectory),
                scenario.controller.contour_interval_s,
            )
        })
    });
    group.finish();
}

criterion_group!(benches, pipeline_benches);
criterion_main!(benches);
