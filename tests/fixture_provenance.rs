//! The committed fixtures are what their scripts and `twin` write today: the set-point
//! tables the MuJoCo references play are `twin export` of their scenarios byte for byte;
//! the hardware-record fixtures' move (`tests/fixtures/records/make_records.py`) is what
//! the twin's DAQ writes today for the rig copies, code for code. A change to the twin's
//! physics or sensor fails here until the fixtures are written again. The rig with
//! friction is today's rig with friction added.

mod common;

use common::twin;

/// `twin export SCENARIO` today, against a committed set-point table.
#[test]
fn the_set_point_tables_the_references_play_are_todays_export() {
    for (scenario, table) in [
        (
            "tests/reference/mujoco/mixed6_1ms.toml",
            "tests/reference/mujoco/mixed6_1ms_setpoints.csv",
        ),
        (
            "scenarios/mixed6.toml",
            "tests/reference/mujoco/cards_mixed6_setpoints.csv",
        ),
        (
            "scenarios/identify_mixed6.toml",
            "tests/reference/mujoco/cards_identify_setpoints.csv",
        ),
    ] {
        let out = std::env::temp_dir().join(format!(
            "twin-provenance-{}-{}.csv",
            std::process::id(),
            table.len()
        ));
        let o = twin(&["export", scenario, "--out", out.to_str().unwrap()]);
        assert!(
            o.status.success(),
            "{scenario}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let today = std::fs::read(&out).unwrap();
        std::fs::remove_file(&out).ok();
        let committed = std::fs::read(common::repo_path(table)).unwrap();
        assert!(
            today == committed,
            "{table} is not `twin export {scenario}` today: regenerate it and the reference that plays it"
        );
    }
}

/// The rig with friction the references play is the SP-100D of `models/sp100d.urdf`
/// today, with a `<dynamics>` on each of its six actuated joints and nothing else
/// changed (`tests/reference/mujoco/make_cards.py`).
#[test]
fn the_rig_with_friction_is_todays_rig_with_friction_added() {
    let read = |path: &str| std::fs::read_to_string(common::repo_path(path)).unwrap();
    let with = read("tests/reference/mujoco/sp100d_friction.urdf");
    let added: Vec<&str> = with.lines().filter(|l| l.contains("<dynamics")).collect();
    let rest: Vec<&str> = with.lines().filter(|l| !l.contains("<dynamics")).collect();
    assert_eq!(added.len(), 6, "{added:?}");
    assert!(
        rest == read("models/sp100d.urdf").lines().collect::<Vec<_>>(),
        "sp100d_friction.urdf is not today's models/sp100d.urdf with friction: regenerate it and the references that play it"
    );
}

/// The six voltage columns of a CSV, per row.
fn volts(path: &std::path::Path, first_column: usize) -> Vec<[f64; 6]> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            std::array::from_fn(|c| v[first_column + c])
        })
        .collect()
}

#[test]
fn the_fixture_records_move_is_what_the_twin_writes_today() {
    let lsb = 20.0 / 65536.0;
    let (mut report, mut ok) = (String::new(), true);
    for (rig, record, truth) in [
        ("mixed6_rig.toml", "mixed6_500hz.csv", "truth.json"),
        (
            "translation_rig.toml",
            "translation_500hz.csv",
            "translation_truth.json",
        ),
        (
            "identify_rig.toml",
            "identify_500hz.csv",
            "identify_truth.json",
        ),
    ] {
        let dir = |f: &str| {
            std::path::PathBuf::from(common::repo_path(&format!("tests/fixtures/records/{f}")))
        };
        let t: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir(truth)).unwrap()).unwrap();
        let first = t["first_twin_sample_index"].as_u64().unwrap() as usize;
        let out =
            std::env::temp_dir().join(format!("twin-provenance-{rig}-{}", std::process::id()));
        let o = twin(&[
            "scenario",
            dir(rig).to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(
            o.status.success(),
            "{rig}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let today = volts(&out.join("imu.csv"), 7);
        std::fs::remove_dir_all(&out).ok();
        let committed = volts(&dir(record), 1);
        assert_eq!(
            t["twin_samples"].as_u64().unwrap() as usize,
            today.len(),
            "{record}"
        );
        for c in 0..6 {
            let codes: Vec<i64> = today
                .iter()
                .zip(&committed[first..])
                .map(|(a, b)| ((b[c] - a[c]) / lsb).round() as i64)
                .collect();
            let changed: Vec<(usize, i64)> = codes
                .iter()
                .copied()
                .enumerate()
                .filter(|(_, d)| *d != 0)
                .collect();
            report += &format!(
                "{record} channel {c}: {} samples differ, {:?}\n",
                changed.len(),
                &changed[..changed.len().min(12)]
            );
            ok &= changed.is_empty();
        }
    }
    eprintln!("{report}");
    assert!(
        ok,
        "a fixture record is no longer what the twin writes: write it again with make_records.py\n{report}"
    );
}
