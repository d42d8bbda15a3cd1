//! An output folder is one run (issue #15): a run into a used folder replaces what the
//! previous run wrote, a failed or interrupted run leaves the previous results as they
//! were with no partial files, a second run into a folder being written is refused, a
//! folder holding the user's own files is not replaced, and `report.json` names every
//! file of its run.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::{Duration, Instant};

fn twin(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_twin"));
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn run(args: &[&str]) -> Output {
    twin(args).output().expect("the twin binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-run-folder-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Every entry of `dir`, hidden ones included.
fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

fn listed(dir: &Path) -> BTreeSet<String> {
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    report["files"]
        .as_array()
        .expect("report.json has `files`")
        .iter()
        .map(|f| f.as_str().unwrap().to_string())
        .collect()
}

fn scenario(out: &Path, extra: &[&str]) -> Output {
    let out = out.to_str().unwrap();
    let mut args = vec!["scenario", "scenarios/mixed6.toml", "--out", out];
    args.extend(extra);
    run(&args)
}

fn ok(out: &Output) {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A run with figures, then one without: the second replaces the first's folder, so no
/// figure of the first run is left beside the second's report; each report lists its
/// folder exactly.
#[test]
fn a_run_into_a_used_folder_replaces_what_the_previous_run_wrote() {
    let root = scratch("replace");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &["--plots"]));
    assert!(entries(&dir).contains("fig6_2a_ax.png"));
    assert_eq!(entries(&dir), listed(&dir));
    ok(&scenario(&dir, &[]));
    let files = entries(&dir);
    assert_eq!(
        files,
        ["expected.csv", "imu.csv", "report.json"]
            .map(String::from)
            .into()
    );
    assert_eq!(files, listed(&dir));
    // Beside the folder only its lock file; no staging folder, no partial file.
    assert_eq!(
        entries(&root),
        [".mixed6.lock", "mixed6"].map(String::from).into()
    );
}

/// A run that fails after it has begun writing (the recording cannot be created) leaves
/// the previous run's folder byte for byte, and nothing of its own.
#[test]
fn a_failed_run_leaves_the_previous_results_intact() {
    let root = scratch("failed");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &[]));
    let before = std::fs::read(dir.join("report.json")).unwrap();
    let out = scenario(&dir, &["--rrd", "/nonexistent-folder/r.rrd"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("/nonexistent-folder/r.rrd"), "{err}");
    assert_eq!(std::fs::read(dir.join("report.json")).unwrap(), before);
    assert_eq!(entries(&dir), listed(&dir));
    assert_eq!(
        entries(&root),
        [".mixed6.lock", "mixed6"].map(String::from).into()
    );
}

/// Ctrl-C during a run: twin exits with 130, removes its staging folder and partial
/// files, and the previous results stay as they were.
#[test]
fn an_interrupted_run_leaves_the_previous_results_intact() {
    let root = scratch("interrupted");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &[]));
    let before = std::fs::read(dir.join("report.json")).unwrap();
    // The convergence run makes the study last long enough to be interrupted in it.
    let child = twin(&[
        "scenario",
        "scenarios/mixed6.toml",
        "--convergence",
        "--rrd",
        dir.join("r.rrd").to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ])
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::piped())
    .spawn()
    .unwrap();
    let staging = root.join(format!(".mixed6.run-{}", child.id()));
    let started = Instant::now();
    while !staging.exists() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no staging folder"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // SAFETY: sending a signal to our own child process.
    unsafe {
        libc::kill(child.id() as i32, libc::SIGINT);
    }
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(130), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("interrupted"), "{err}");
    assert_eq!(std::fs::read(dir.join("report.json")).unwrap(), before);
    assert_eq!(entries(&dir), listed(&dir));
    assert_eq!(
        entries(&root),
        [".mixed6.lock", "mixed6"].map(String::from).into()
    );
}

/// A second run into a folder another run holds is refused at once, naming the folder.
#[test]
fn two_runs_into_one_folder_cannot_interleave() {
    let root = scratch("locked");
    let dir = root.join("mixed6");
    // Hold the lock as a running twin does.
    let lock = std::fs::File::create(root.join(".mixed6.lock")).unwrap();
    lock.try_lock().unwrap();
    let out = scenario(&dir, &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("mixed6: another twin run is writing this folder"),
        "{err}"
    );
    assert!(!dir.exists());
    drop(lock);
    ok(&scenario(&dir, &[]));
}

/// A folder that holds files no twin run wrote is not replaced (they would be lost).
#[test]
fn a_folder_with_the_users_own_files_is_not_replaced() {
    let root = scratch("foreign");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &[]));
    std::fs::write(dir.join("notes.txt"), "my notes").unwrap();
    let out = scenario(&dir, &[]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("holds `notes.txt`, which no twin run wrote"),
        "{err}"
    );
    assert_eq!(std::fs::read(dir.join("notes.txt")).unwrap(), b"my notes");
}

/// A recording inside the folder is part of the run and listed; the rehearsal's folder
/// too is one run.
#[test]
fn report_json_names_every_file_of_its_run() {
    let root = scratch("listed");
    let dir = root.join("flight");
    let out = run(&[
        "rehearse",
        "assets/flights/sample_openrocket.csv",
        "--out",
        dir.to_str().unwrap(),
        "--rrd",
        dir.join("r.rrd").to_str().unwrap(),
    ]);
    ok(&out);
    let files = entries(&dir);
    assert!(
        files.contains("r.rrd") && files.contains("cue.csv"),
        "{files:?}"
    );
    assert_eq!(files, listed(&dir));
}
