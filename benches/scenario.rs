//! `twin scenario` without the files: the study of the mixed six-axis test with its
//! error budget (target ≤ 1.5 s end to end; the CLI adds loading and writing, measured
//! separately), and a single simulated run of a 60 s mixed profile with its sensor
//! (target ≤ 3 s, 20× faster than real time); and the rerun recording of the mixed
//! study (target ≤ 30 % of the study's time; the recording's size is printed). Run with
//! `cargo bench --bench scenario`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use twin::model::RigModel;
use twin::output::report;
use twin::scenario::Scenario;
use twin::study;

fn scenario_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/mixed6.toml");
    let mixed6 = Scenario::load(path).expect("mixed6 loads");
    let text = std::fs::read_to_string(path).expect("scenario");
    let long = Scenario::parse(
        &text.replace("duration_s = 1.89", "duration_s = 60.0"),
        // Named as if beside mixed6.toml, so that its sensor preset resolves.
        concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/mixed6_60s.toml"),
    )
    .expect("parses");
    assert_eq!(long.profile.duration_s, 60.0);
    let mut group = c.benchmark_group("scenario");
    group.sample_size(10);
    group.bench_function("mixed6_study_with_budget", |b| {
        b.iter(|| {
            let s = study::run(&model, black_box(&mixed6), 10.0, study::Options::default())
                .expect("runs");
            (
                report::imu_csv(&s),
                report::expected_csv(&s),
                report::json(&s, &mixed6),
            )
        })
    });
    let recorded = study::run(
        &model,
        &mixed6,
        10.0,
        study::Options {
            frames_per_s: twin::output::recording::FRAMES_PER_S,
            ..Default::default()
        },
    )
    .expect("runs");
    let file = std::env::temp_dir().join(format!("twin-bench-{}.rrd", std::process::id()));
    group.bench_function("mixed6_study_with_budget_and_frames", |b| {
        b.iter(|| {
            study::run(
                &model,
                black_box(&mixed6),
                10.0,
                study::Options {
                    frames_per_s: twin::output::recording::FRAMES_PER_S,
                    ..Default::default()
                },
            )
            .expect("runs")
        })
    });
    group.bench_function("mixed6_recording", |b| {
        b.iter(|| {
            twin::output::recording::write(&file, &model, &mixed6, black_box(&recorded))
                .expect("writes")
        })
    });
    eprintln!(
        "mixed6 recording: {:.2} MB",
        std::fs::metadata(&file).map_or(0.0, |m| m.len() as f64 / 1e6)
    );
    group.bench_function("single_run_mixed_60s", |b| {
        b.iter(|| {
            study::run(
                &model,
                black_box(&long),
                10.0,
                study::Options {
                    budget: false,
                    ..Default::default()
                },
            )
            .expect("runs")
        })
    });
    group.finish();
}

criterion_group!(benches, scenario_benches);
criterion_main!(benches);
