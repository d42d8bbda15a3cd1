//! An output folder is one run (issue #15): a run into a used folder replaces what the
//! previous run wrote, a failed or interrupted run leaves the previous results as they
//! were with no partial files, a second run into a folder being written is refused, a
//! folder holding the user's own files is not replaced, and `report.json` names every
//! file of its run.

use std::collections::{BTreeMap, BTreeSet};
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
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

/// Every file of `dir` with its bytes.
fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    entries(dir)
        .into_iter()
        .map(|name| {
            let bytes = std::fs::read(dir.join(&name)).unwrap();
            (name, bytes)
        })
        .collect()
}

/// `scenarios/mixed6.toml` ten times longer (18.9 s; its preset's path made absolute), in
/// a folder of its own: seconds of physics, so that a signal sent once the run has begun
/// lands inside it however the test threads are scheduled.
fn long_mixed6(name: &str) -> PathBuf {
    let dir = scratch(&format!("{name}-scenario"));
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/scenarios/mixed6.toml"))
        .unwrap()
        .replace("\"../assets/", &format!("\"{root}/assets/"))
        .replacen("duration_s = 1.89", "duration_s = 18.9", 1);
    let path = dir.join("mixed6.toml");
    std::fs::write(&path, text).unwrap();
    path
}

/// Starts the long run into `dir` and returns once its staging folder exists (its signal
/// handler is installed before it, its swap comes seconds after), with that folder.
fn start_long_run(dir: &Path, name: &str) -> (Child, PathBuf) {
    let scenario = long_mixed6(name);
    let mut child = twin(&[
        "scenario",
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ])
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .unwrap();
    let folder = dir.file_name().unwrap().to_str().unwrap();
    let staging = dir.with_file_name(format!(".{folder}.run-{}", child.id()));
    let started = Instant::now();
    while !staging.exists() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("twin ended ({status}) before its staging folder appeared");
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "no staging folder"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    assert!(
        child.try_wait().unwrap().is_none(),
        "the run ended before the signal"
    );
    (child, staging)
}

/// Ctrl-C or SIGTERM (a scheduler's stop) during a run: twin exits with 130, removes its
/// staging folder and partial files, and the previous results stay byte for byte.
#[test]
fn an_interrupted_or_terminated_run_leaves_the_previous_results_intact() {
    for (signal, name) in [(libc::SIGINT, "interrupted"), (libc::SIGTERM, "terminated")] {
        let root = scratch(name);
        let dir = root.join("mixed6");
        ok(&scenario(&dir, &[]));
        let before = snapshot(&dir);
        let (child, staging) = start_long_run(&dir, name);
        // SAFETY: sending a signal to our own child process.
        unsafe {
            libc::kill(child.id() as i32, signal);
        }
        let out = child.wait_with_output().unwrap();
        assert_eq!(out.status.code(), Some(130), "{name}: {out:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            err.contains("interrupted: nothing written; previous results are unchanged"),
            "{name}: {err}"
        );
        assert!(!staging.exists(), "{name}");
        assert_eq!(snapshot(&dir), before, "{name}");
        assert_eq!(
            entries(&root),
            [".mixed6.lock", "mixed6"].map(String::from).into(),
            "{name}"
        );
    }
}

/// SIGKILL during a run: twin cannot clean up, but the previous results stay byte for
/// byte, only the staging folder is left, and the next run into the folder removes it.
#[test]
fn a_killed_run_leaves_the_previous_results_intact() {
    let root = scratch("killed");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &[]));
    let before = snapshot(&dir);
    let (mut child, staging) = start_long_run(&dir, "killed");
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.signal(), Some(libc::SIGKILL), "{status}");
    assert_eq!(snapshot(&dir), before);
    assert!(
        staging.is_dir(),
        "a killed run's staging folder is left for the next run"
    );
    ok(&scenario(&dir, &[]));
    assert!(!staging.exists());
    assert_eq!(entries(&dir), listed(&dir));
    assert_eq!(
        entries(&root),
        [".mixed6.lock", "mixed6"].map(String::from).into()
    );
}

/// Only `.NAME.run-<pid>` is a stale staging folder of NAME: the staging folder of a run
/// into `mixed6.run-1` (`.mixed6.run-1.run-<pid>`) and a folder the user named
/// `.mixed6.run-notes` are not a run into `mixed6`'s to remove; stale ones are.
#[test]
fn a_run_removes_only_its_own_folders_stale_staging() {
    let root = scratch("stale");
    let dir = root.join("mixed6");
    for other in [
        ".mixed6.run-1.run-12345",
        ".mixed6.run-notes",
        ".mixed6.run-1",
        ".mixed6.run-4294967295",
    ] {
        std::fs::create_dir(root.join(other)).unwrap();
        std::fs::write(root.join(other).join("keep.txt"), "mine").unwrap();
    }
    ok(&scenario(&dir, &[]));
    assert_eq!(
        entries(&root),
        [
            ".mixed6.lock",
            ".mixed6.run-1.run-12345",
            ".mixed6.run-notes",
            "mixed6"
        ]
        .map(String::from)
        .into()
    );
    for other in [".mixed6.run-1.run-12345", ".mixed6.run-notes"] {
        assert_eq!(
            std::fs::read(root.join(other).join("keep.txt")).unwrap(),
            b"mine"
        );
    }
}

/// A previous run that a swap by two renames (where the file system cannot exchange two
/// folders) had moved aside when it was killed comes back as the folder.
#[test]
fn a_previous_run_a_killed_swap_left_aside_is_put_back() {
    let root = scratch("old");
    let dir = root.join("mixed6");
    ok(&scenario(&dir, &[]));
    let before = snapshot(&dir);
    let aside = root.join(".mixed6.old-12345");
    std::fs::rename(&dir, &aside).unwrap();
    // The next run puts it back before it starts: killed in its turn, it leaves the
    // previous run as the folder.
    let (mut child, _) = start_long_run(&dir, "old");
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!aside.exists());
    assert_eq!(snapshot(&dir), before);
}

/// Two exports of different tables into one file at once: each writes its own partial
/// file and renames it, so the file is always one of the two tables whole, and no
/// partial file is left.
#[test]
fn two_runs_writing_one_file_leave_one_of_them_whole() {
    let root = scratch("one-file");
    let export = |scenario: &str, out: &Path| {
        let mut c = twin(&["export", scenario, "--out", out.to_str().unwrap()]);
        c.stdout(Stdio::null()).stderr(Stdio::null());
        c
    };
    let (plain, corrected) = (root.join("plain.csv"), root.join("corrected.csv"));
    ok(&export("scenarios/mixed6.toml", &plain).output().unwrap());
    ok(&export("scenarios/mixed6_corrected.toml", &corrected)
        .output()
        .unwrap());
    let plain = std::fs::read(&plain).unwrap();
    let corrected = std::fs::read(&corrected).unwrap();
    assert_ne!(plain, corrected);
    let same = root.join("same.csv");
    for round in 0..10 {
        let mut a = export("scenarios/mixed6.toml", &same).spawn().unwrap();
        let mut b = export("scenarios/mixed6_corrected.toml", &same)
            .spawn()
            .unwrap();
        let (a, b) = (a.wait().unwrap(), b.wait().unwrap());
        assert!(a.success() && b.success(), "round {round}: {a} {b}");
        let got = std::fs::read(&same).unwrap();
        assert!(
            got == plain || got == corrected,
            "round {round}: same.csv ({} bytes) is neither table whole",
            got.len()
        );
        assert_eq!(
            entries(&root),
            ["corrected.csv", "plain.csv", "same.csv"]
                .map(String::from)
                .into(),
            "round {round}: a partial file was left"
        );
    }
}

/// A real second twin run into a folder a running twin holds is refused at once; the
/// first run then ends with its own results in the folder, whole.
#[test]
fn a_second_run_into_a_folder_being_written_is_refused() {
    let root = scratch("concurrent");
    let dir = root.join("mixed6");
    let (child, _) = start_long_run(&dir, "concurrent");
    let out = scenario(&dir, &[]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        format!(
            "error: {}: another twin run is writing this folder (it holds {}); wait for it to finish or choose another --out",
            dir.display(),
            root.join(".mixed6.lock").display()
        )
    );
    let first = child.wait_with_output().unwrap();
    assert!(first.status.success(), "{first:?}");
    // The long run's own record, 18.9 s: more rows than the plain mixed test's.
    let rows = std::fs::read_to_string(dir.join("imu.csv"))
        .unwrap()
        .lines()
        .count();
    assert!(rows > 10 * 1890, "{rows} rows");
    assert_eq!(entries(&dir), listed(&dir));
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
