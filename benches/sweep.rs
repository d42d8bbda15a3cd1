//! `twin sweep` without the files: 100 runs of the mixed six-axis test without budget,
//! in parallel on every core, as `twin sweep` runs them (target: 1 000 runs in ≤ 90 s
//! on 2 cores, so 100 runs in ≤ 9 s; the runs are independent, the time linear in
//! their number). Run with `cargo bench --bench sweep`.

use criterion::{Criterion, criterion_group, criterion_main};
use rayon::prelude::*;
use twin::model::RigModel;
use twin::sweep::Sweep;

fn sweep_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let mut sweep = Sweep::load(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/scenarios/sweeps/mixed6_tolerances.toml"
    ))
    .expect("the shipped sweep loads");
    sweep.repeats = 100;
    let mut group = c.benchmark_group("sweep");
    group.sample_size(10);
    group.bench_function("mixed6_tolerances_100_runs", |b| {
        b.iter(|| {
            let rows: Vec<_> = (0..sweep.runs())
                .into_par_iter()
                .map(|k| sweep.run(&model, sweep.sample(k)))
                .collect();
            assert!(rows.iter().all(|r| r.error.is_none()));
            rows
        })
    });
    group.finish();
}

criterion_group!(benches, sweep_benches);
criterion_main!(benches);
