//! `twin compare` of the mixed six-axis record (`tests/fixtures/records/mixed6_500hz.csv`,
//! 500 Hz, the fit included; target ≤ 10 s on the two cores): the whole command as a
//! user runs it (alignment, identification, the fitted twin's budget, the
//! identification test's design, the files), and the alignment with the identification
//! alone, whose split between physics re-runs and the rest is printed. Run with
//! `cargo bench --bench compare`.

use std::hint::black_box;
use std::path::Path;
use std::process::Command;

use criterion::{Criterion, criterion_group, criterion_main};
use twin::identify::compare;
use twin::identify::{self, Problem};
use twin::model::RigModel;
use twin::record::{self, CaptureToml};
use twin::scenario::Scenario;

const RECORD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/records/mixed6_500hz.csv"
);
const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/mixed6.toml");

fn identified(model: &RigModel, scenario: &Scenario) -> identify::Identification {
    let channels = record::load(Path::new(RECORD), &CaptureToml::default()).expect("record");
    let c = compare::compare(model, scenario, &channels, 10.0).expect("compares");
    let data = compare::record_data(&channels, scenario).expect("record");
    let problem =
        Problem::new(model, scenario, scenario.profile.duration_s * 1.02 + 0.1).expect("problem");
    identify::identify(&problem, &data, &c.search.best()).expect("identifies")
}

fn compare_benches(c: &mut Criterion) {
    let model = RigModel::load(concat!(env!("CARGO_MANIFEST_DIR"), "/models/sp100d.urdf"))
        .expect("model loads");
    let mixed6 = Scenario::load(SCENARIO).expect("mixed6 loads");
    let once = identified(&model, &mixed6);
    println!(
        "identification: {:.2} s, of which {} physics runs {:.2} s (summed over threads); {} + {} evaluations",
        once.wall_s, once.physics.0, once.physics.1, once.evaluations.0, once.evaluations.1
    );
    let mut group = c.benchmark_group("compare");
    group.sample_size(10);
    group.bench_function("mixed6_record_align_and_identify", |b| {
        b.iter(|| identified(&model, black_box(&mixed6)))
    });
    let out = std::env::temp_dir().join(format!("twin-bench-compare-{}", std::process::id()));
    group.bench_function("twin_compare_mixed6_record_end_to_end", |b| {
        b.iter(|| {
            let status = Command::new(env!("CARGO_BIN_EXE_twin"))
                .current_dir(env!("CARGO_MANIFEST_DIR"))
                .args(["compare", RECORD, "--scenario", SCENARIO, "--out"])
                .arg(&out)
                .stdout(std::process::Stdio::null())
                .status()
                .expect("twin runs");
            assert!(status.success());
        })
    });
    group.finish();
    std::fs::remove_dir_all(&out).ok();
}

criterion_group!(benches, compare_benches);
criterion_main!(benches);
