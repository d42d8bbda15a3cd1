//! Profiles from a CSV table (scenario `[profile.table]`): declared columns, units in the
//! keys, values interpolated between rows; the same motion as the expression gives the
//! same integrated poses; a bad table is refused naming the file, line and column.

mod common;

use twin::pipeline::profile;
use twin::scenario::Scenario;

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-table-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

const SCENARIO: &str = "schema = 1\nname = \"table\"\n[profile]\nduration_s = 2.0\n[profile.table]\nfile = \"profile.csv\"\ntime_column_s = \"t\"\n[profile.table.accel_mm_s2]\nx = \"ax\"\n[profile.table.rate_deg_s]\nyaw = \"r\"\n";

fn write_table(dir: &std::path::Path, rows: impl Iterator<Item = String>) -> std::path::PathBuf {
    let mut text = String::from("t, ax, r\n");
    for row in rows {
        text += &row;
        text.push('\n');
    }
    std::fs::write(dir.join("profile.csv"), text).unwrap();
    let scenario = dir.join("table.toml");
    std::fs::write(&scenario, SCENARIO).unwrap();
    scenario
}

#[test]
fn a_table_gives_the_same_motion_as_its_expression() {
    let dir = scratch("same");
    let rows = (0..=2000).map(|k| {
        let t = k as f64 * 1e-3;
        format!(
            "{t}, {}, {}",
            1000.0 * (10.0 * t).cos(),
            20.0 * (10.0 * t).sin()
        )
    });
    let from_table = Scenario::load(write_table(&dir, rows)).unwrap();
    let from_expression = Scenario::parse(
        "schema = 1\nname = \"e\"\n[profile]\nduration_s = 2.0\n[profile.accel_mm_s2]\nx = \"1000*cos(10*t)\"\n[profile.rate_deg_s]\nyaw = \"20*sin(10*t)\"\n",
        "e.toml",
    )
    .unwrap();
    assert!(from_table.profile.accel[0].text.contains("column `ax`"));
    let home = common::sp100d().geometry.home;
    let a = profile::integrate(&from_table.profile, &home).unwrap();
    let b = profile::integrate(&from_expression.profile, &home).unwrap();
    for (x, y) in a.samples.iter().zip(&b.samples) {
        let d = (x.pose.to_vector() - y.pose.to_vector()).amax();
        assert!(d < 1e-9, "t = {}: {d:e}", x.time_s);
    }
}

#[test]
fn bad_tables_name_file_line_and_column() {
    let cases: [(&str, Vec<String>, &str); 4] = [
        ("missing", vec!["0, 1, 2".into()], "no column"),
        (
            "nan",
            vec!["0, 1, 2".into(), "1, abc, 2".into(), "2, 1, 2".into()],
            "line 3, column `ax`: \"abc\" is not a finite number",
        ),
        (
            "backwards",
            vec![
                "0, 1, 2".into(),
                "1.5, 1, 2".into(),
                "1.0, 1, 2".into(),
                "2, 1, 2".into(),
            ],
            "line 4, column `t`: time 1 s does not increase",
        ),
        (
            "short",
            vec!["0, 1, 2".into(), "1, 1, 2".into()],
            "must cover the profile, 0 to 2 s",
        ),
    ];
    for (name, rows, want) in cases {
        let dir = scratch(name);
        let scenario = write_table(&dir, rows.into_iter());
        if name == "missing" {
            std::fs::write(dir.join("profile.csv"), "t, ay, r\n0, 1, 2\n2, 1, 2\n").unwrap();
        }
        let err = Scenario::load(&scenario).unwrap_err().to_string();
        assert!(
            err.contains("profile.csv") && err.contains(want),
            "{name}: {err}"
        );
    }
}

#[test]
fn a_channel_with_two_sources_is_refused() {
    let dir = scratch("both");
    let scenario = write_table(&dir, (0..=2).map(|k| format!("{k}, 0, 0")));
    let text = SCENARIO.replace(
        "[profile.table]",
        "[profile.accel_mm_s2]\nx = \"1\"\n[profile.table]",
    );
    std::fs::write(&scenario, text).unwrap();
    let err = Scenario::load(&scenario).unwrap_err().to_string();
    assert!(
        err.contains("profile.accel_mm_s2.x") && err.contains("one source per channel"),
        "{err}"
    );
}
