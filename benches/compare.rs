//! `twin compare` end to end, as a user runs it (alignment, clock search,
//! identification, the fitted twin's budget, the identification test's design, the
//! files), on records the twin did not write (issue #25, item 7: on this machine's two
//! cores the mixed test's record ≤ 5 s, the designed 12 s test's ≤ 20 s): MuJoCo's
//! 1 kHz record of the mixed test (`tests/reference/mujoco/foreign_mixed6_1khz.csv`) and
//! of the designed test (`foreign_designed.csv`, `scenarios/identify_mixed6.toml`); and
//! on the twin's own 500 Hz fixture of the mixed test the alignment with the
//! identification alone, whose split between physics re-runs and the rest is printed.
//! Run with `cargo bench --bench compare`.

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
const FOREIGN_MIXED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/reference/mujoco/foreign_mixed6_1khz.csv"
);
const FOREIGN_DESIGNED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/reference/mujoco/foreign_designed.csv"
);
const DESIGNED: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/identify_mixed6.toml"
);

/// `twin compare RECORD --scenario SCENARIO --out OUT`, as a user runs it.
fn twin_compare(record: &str, scenario: &str, out: &Path) {
    let status = Command::new(env!("CARGO_BIN_EXE_twin"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(["compare", record, "--scenario", scenario, "--out"])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .status()
        .expect("twin runs");
    assert!(status.success());
}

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
    for (name, record, scenario) in [
        ("twin_compare_mixed6_record_end_to_end", RECORD, SCENARIO),
        (
            "twin_compare_foreign_mixed6_1khz_end_to_end",
            FOREIGN_MIXED,
            SCENARIO,
        ),
        (
            "twin_compare_foreign_designed_end_to_end",
            FOREIGN_DESIGNED,
            DESIGNED,
        ),
    ] {
        group.bench_function(name, |b| b.iter(|| twin_compare(record, scenario, &out)));
    }
    group.finish();
    std::fs::remove_dir_all(&out).ok();
}

criterion_group!(benches, compare_benches);
criterion_main!(benches);
