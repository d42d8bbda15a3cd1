//! Sweeps (issue #16): a sweep's runs depend only on the sweep's seed and their index,
//! so a sweep split into shards and merged is the sweep one machine runs; bad sweep
//! files are refused before any run, naming the parameter, the value and what was
//! expected; the summary's statistics match their closed forms; and the table is
//! Parquet with the documented columns.

mod common;

use std::path::{Path, PathBuf};

use common::{one_line_error, twin};
use twin::output::table;
use twin::sweep::{self, Sweep};

/// A sweep file in the temporary folder over the repository's mixed test.
fn sweep_file(name: &str, body: &str) -> PathBuf {
    let path = std::env::temp_dir().join(format!("twin-sweep-{name}-{}.toml", std::process::id()));
    let text = format!(
        "schema = 1\nname = \"{name}\"\nscenario = \"{}\"\n{body}",
        common::repo_path("scenarios/mixed6.toml")
    );
    std::fs::write(&path, text).unwrap();
    path
}

fn out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-sweep-out-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn ok(o: &std::process::Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

const SMALL: &str = "runs = 3\nseed = 11\n\
[[parameter]]\npath = \"sensor.position_mm[0]\"\nnormal = { mean = 80.0, sd = 2.0, min = 76.0, max = 84.0 }\n\
[[parameter]]\npath = \"controller.actual_interval_ms\"\ngrid = [10.10, 10.14]\n";

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Three shards merged give, row for row and bit for bit, the table and summary of
/// the unsplit sweep (as a Slurm or Kubernetes array job would run it).
#[test]
fn a_sweep_split_into_shards_and_merged_is_the_sweep_one_machine_runs() {
    let file = sweep_file("shards", SMALL);
    let whole = out("whole");
    ok(&twin(&["sweep", p(&file), "--out", p(&whole)]));
    let shards: Vec<PathBuf> = (1..=3).map(|k| out(&format!("shard{k}"))).collect();
    for (k, dir) in shards.iter().enumerate() {
        ok(&twin(&[
            "sweep",
            p(&file),
            "--out",
            p(dir),
            "--shard",
            &format!("{}/3", k + 1),
        ]));
    }
    let merged = out("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(shards.iter().map(|d| p(d)));
    args.extend(["--out", p(&merged)]);
    ok(&twin(&args));
    let (la, a) = table::read(&whole.join("results.parquet")).unwrap();
    let (lb, b) = table::read(&merged.join("results.parquet")).unwrap();
    assert_eq!(la, lb);
    assert_eq!(a.len(), 6, "3 runs at each of 2 grid points");
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.sample.run, y.sample.run);
        assert_eq!(x.sample.seed, y.sample.seed);
        assert_eq!(x.sample.values, y.sample.values);
        assert_eq!(x.error, y.error);
        let bits = |v: &[f64]| v.iter().map(|f| f.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&x.metrics), bits(&y.metrics), "run {}", x.sample.run);
    }
    let summary = |d: &Path| std::fs::read_to_string(d.join("summary.json")).unwrap();
    assert_eq!(summary(&whole), summary(&merged));
    // The grid, point-major: runs 0–2 at 10.10 ms, 3–5 at 10.14 ms.
    let intervals: Vec<f64> = a.iter().map(|r| r.sample.values[1]).collect();
    assert_eq!(intervals, [10.10, 10.10, 10.10, 10.14, 10.14, 10.14]);
    // A shard missing from the merge is named.
    let err = one_line_error(&twin(&[
        "sweep",
        "merge",
        p(&shards[0]),
        p(&shards[2]),
        "--out",
        p(&out("partial")),
    ]));
    assert!(
        err.contains("2 of the sweep's 6 runs are in no shard given (the first: run 2)"),
        "{err}"
    );
}

/// Every parameter is checked at its extremes before anything runs; the refusal names
/// the sweep file, the parameter, the value and what the scenario expected.
#[test]
fn bad_sweep_files_are_refused_before_any_run() {
    let cases = [
        (
            "[[parameter]]\npath = \"sensor.position_mmm[0]\"\nuniform = { min = 1.0, max = 2.0 }\n",
            "parameter `sensor.position_mmm[0]`",
            "`position_mmm` is not in the base scenario, and [0] needs an array there; did you mean `position_mm`?",
        ),
        (
            "[[parameter]]\npath = \"controller.servo.prismatic_kp_n\"\nuniform = { min = 1.0, max = 2.0 }\n",
            "parameter `controller.servo.prismatic_kp_n`",
            "unknown field `prismatic_kp_n`",
        ),
        (
            "[[parameter]]\npath = \"sensor.position_mm[5]\"\nuniform = { min = 1.0, max = 2.0 }\n",
            "parameter `sensor.position_mm[5]`",
            "[5] into an array of 3 in the base scenario",
        ),
        (
            "[[parameter]]\npath = \"controller.servo.prismatic_kp_n_m\"\nuniform = { min = -1.0, max = 10.0 }\n",
            "parameter `controller.servo.prismatic_kp_n_m` = -1.0",
            "expected a finite number > 0",
        ),
        (
            "[[parameter]]\npath = \"controller.actual_interval_ms\"\n",
            "parameter `controller.actual_interval_ms`",
            "expected exactly one of normal, uniform or grid",
        ),
        (
            "[[parameter]]\npath = \"sensor.position_mm[0]\"\nnormal = { mean = 80.0, sd = -1.0 }\n",
            "parameter `sensor.position_mm[0]`",
            "expected sd ≥ 0",
        ),
        (
            "[[parameter]]\npath = \"sensor..x\"\ngrid = [1.0]\n",
            "`sensor..x`",
            "is not a key",
        ),
    ];
    for (k, (body, who, what)) in cases.iter().enumerate() {
        let file = sweep_file(&format!("bad{k}"), body);
        let dir = out(&format!("bad{k}"));
        let err = one_line_error(&twin(&["sweep", p(&file), "--out", p(&dir)]));
        assert!(
            err.contains(p(&file)) && err.contains(who) && err.contains(what),
            "got {err}\nwant {who} … {what}"
        );
        assert!(!dir.exists(), "nothing is written");
    }
    let file = sweep_file("shard", SMALL);
    let err = one_line_error(&twin(&[
        "sweep",
        p(&file),
        "--out",
        p(&out("shard")),
        "--shard",
        "4/3",
    ]));
    assert!(
        err.contains("--shard 4/3: expected K/N with 1 ≤ K ≤ N"),
        "{err}"
    );
}

/// A run's parameters and noise seed come from the sweep's seed and its index alone;
/// a normal with bounds stays inside them; the sampled value is what the run's
/// scenario gets, an integer key an integer.
#[test]
fn a_run_depends_only_on_the_sweep_seed_and_its_index() {
    let file = sweep_file(
        "samples",
        "runs = 200\nseed = 5\n\
         [[parameter]]\npath = \"sensor.position_mm[0]\"\nnormal = { mean = 80.0, sd = 2.0, min = 78.0, max = 82.0 }\n\
         [[parameter]]\npath = \"simulation.solver_iterations\"\ngrid = [1, 2]\n\
         [[parameter]]\npath = \"sensor.accelerometer.noise_density_ug_rthz\"\nuniform = { min = 150.0, max = 450.0 }\n",
    );
    let s = Sweep::load(&file).unwrap();
    assert_eq!(s.runs(), 400);
    let a = s.sample(123);
    assert_eq!(a.values, s.sample(123).values);
    assert_eq!(a.seed, s.sample(123).seed);
    assert_ne!(a.seed, s.sample(124).seed);
    let x: Vec<f64> = (0..400).map(|k| s.sample(k).values[0]).collect();
    assert!(x.iter().all(|v| (78.0..=82.0).contains(v)));
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    assert!((mean - 80.0).abs() < 0.3, "{mean}");
    let scenario = s.scenario(&a).unwrap();
    let spec = scenario.sensor.as_ref().unwrap();
    assert!((spec.plate_from_sensor.translation.vector.x - a.values[0] * 1e-3).abs() < 1e-15);
    assert_eq!(scenario.seed, a.seed);
    // A preset's value, overridden as `[sensor.accelerometer]` does (µg/√Hz → SI).
    let density = a.values[2] * 1e-6 * twin::units::STANDARD_GRAVITY;
    assert!((spec.accel.noise_density - density).abs() < 1e-15 * density);
    assert_eq!(scenario.simulation.solver_iterations, 1);
    assert_eq!(
        s.scenario(&s.sample(300))
            .unwrap()
            .simulation
            .solver_iterations,
        2
    );
}

/// A run whose sampled values break a limit is recorded as failed, with the reason,
/// and the sweep goes on.
#[test]
fn a_run_that_breaks_a_limit_is_recorded_not_fatal() {
    let file = sweep_file(
        "limits",
        "[[parameter]]\npath = \"profile.accel_mm_s2.x\"\nformat = \"{}*cos(10*t)\"\ngrid = [1000.0, 100000.0]\n",
    );
    let s = Sweep::load(&file).unwrap();
    let model = common::sp100d();
    let fine = s.run(&model, s.sample(0));
    assert!(fine.error.is_none() && fine.metrics.iter().all(|m| m.is_finite()));
    let broken = s.run(&model, s.sample(1));
    let err = broken.error.expect("a limit breaks at 100 m/s²");
    assert!(err.contains("refused") && err.contains("limit"), "{err}");
    assert!(broken.metrics.iter().all(|m| m.is_nan()));
}

/// Spearman's rank correlation and the quantiles against their closed forms.
#[test]
fn the_summary_statistics_match_their_closed_forms() {
    assert_eq!(
        sweep::spearman(&[1.0, 2.0, 3.0, 4.0], &[2.0, 4.0, 8.0, 16.0]),
        1.0
    );
    assert_eq!(
        sweep::spearman(&[1.0, 2.0, 3.0, 4.0], &[4.0, 3.0, 2.0, 1.0]),
        -1.0
    );
    // With a tie: ranks (1, 2, 3, 4, 5) and (1, 2, 3.5, 5, 3.5); Pearson's of them is
    // 0.8207826816681234 (numpy.corrcoef).
    let r = sweep::spearman(&[1.0, 2.0, 3.0, 4.0, 5.0], &[5.0, 6.0, 7.0, 8.0, 7.0]);
    assert!((r - 0.820_782_681_668_123_4).abs() < 1e-12, "{r}");
    let errors: [Vec<f64>; 6] = std::array::from_fn(|_| (0..=100).map(f64::from).collect());
    let values = vec![(0..=100).map(|k| -f64::from(k)).collect::<Vec<_>>()];
    let s = sweep::summarise(&["p".into()], &values, &errors);
    let a = &s.axes[0];
    assert_eq!((a.p5, a.p50, a.p95, a.mean), (5.0, 50.0, 95.0, 50.0));
    assert_eq!(a.rank_correlation, [-1.0]);
    assert_eq!(a.driver.as_deref(), Some("p"));
}

/// `scenarios/sweeps/mixed6_tolerances.toml`, the README's sweep, run whole (1000 runs,
/// about 45 s on 2 cores): its summary is what the README states, each number to its
/// printed digit. Per axis: the 5 %, median and 95 % of the RMS error against the
/// thesis where the README gives them, the driver and its rank correlation.
#[test]
fn the_shipped_tolerance_sweep_is_what_the_readme_states() {
    let file = common::repo_path("scenarios/sweeps/mixed6_tolerances.toml");
    let sweep = Sweep::load(&file).unwrap();
    assert_eq!(sweep.runs(), 1000);
    let dir = out("shipped");
    ok(&twin(&["sweep", &file, "--out", p(&dir)]));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["runs"], 1000);
    assert_eq!(summary["failed"], 0);
    assert_eq!(summary["parameters"].as_array().unwrap().len(), 9);
    let axis = |c: usize, key: &str| summary["axes"][c][key].as_f64().unwrap();
    let driver = |c: usize| summary["axes"][c]["driver"].as_str().unwrap().to_string();
    let correlation_of_driver = |c: usize| {
        let names = summary["parameters"].as_array().unwrap();
        let k = names
            .iter()
            .position(|n| n.as_str() == Some(&driver(c)))
            .unwrap();
        summary["axes"][c]["rank_correlation"][k].as_f64().unwrap()
    };
    let at_digit =
        |v: f64, stated: f64, half_unit: f64| (v - stated).abs() <= half_unit * (1.0 + 1e-9);
    // ax: 0.415–0.430 (median 0.423), the card's interval +0.65; ay: 0.389–0.403, the
    // sensor's yaw on the plate +0.62.
    for (c, [p5, p50, p95], name, rho) in [
        (
            0,
            [Some(0.415), Some(0.423), Some(0.430)],
            "controller.actual_interval_ms",
            0.65,
        ),
        (
            1,
            [Some(0.389), None, Some(0.403)],
            "sensor.rotation_deg[2]",
            0.62,
        ),
    ] {
        for (key, stated) in [("p5", p5), ("p50", p50), ("p95", p95)] {
            if let Some(stated) = stated {
                assert!(
                    at_digit(axis(c, key), stated, 0.0005),
                    "axis {c} {key}: {}",
                    axis(c, key)
                );
            }
        }
        assert_eq!(driver(c), name);
        assert!(
            at_digit(correlation_of_driver(c), rho, 0.005),
            "axis {c}: {}",
            correlation_of_driver(c)
        );
    }
    // az and the rates: the card's interval, +0.91 to +0.98.
    let rhos: Vec<f64> = (2..6).map(correlation_of_driver).collect();
    assert!(
        (2..6).all(|c| driver(c) == "controller.actual_interval_ms"),
        "{summary}"
    );
    let (least, most) = rhos
        .iter()
        .fold((1.0f64, -1.0f64), |(a, b), &r| (a.min(r), b.max(r)));
    assert!(
        at_digit(least, 0.91, 0.005) && at_digit(most, 0.98, 0.005),
        "{rhos:?}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
