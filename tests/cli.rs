//! The `twin` command line: `ik`, `fk`, `calibrate`, `regress`, and one clear
//! one-line error with a non-zero exit for bad input.

mod common;

use common::{one_line_error, twin};

use std::process::{Command, Output};

fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn numbers(v: &serde_json::Value, key: &str) -> Vec<f64> {
    v[key]
        .as_array()
        .unwrap_or_else(|| panic!("key {key}"))
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn ik_json_gives_the_four_arrays() {
    let v = stdout_json(&twin(&["ik", "--pose", "100,0,0,0,0,0", "--json"]));
    for key in [
        "leg_length_m",
        "leg_length_change_mm",
        "theta_deg",
        "theta_change_deg",
    ] {
        assert_eq!(numbers(&v, key).len(), 3, "{key}");
    }
    let dl = numbers(&v, "leg_length_change_mm");
    assert!((dl[1] - -11.16).abs() <= 0.005, "Fig. 2.5(b) d2 {dl:?}");
}

#[test]
fn ik_takes_negative_values() {
    let v = stdout_json(&twin(&["ik", "--pose", "-100,0,0,0,0,0", "--json"]));
    assert!(
        numbers(&v, "leg_length_change_mm")[1] > 0.0,
        "moving away from B2 lengthens leg 2"
    );
}

#[test]
fn fk_inverts_ik() {
    let ik = stdout_json(&twin(&["ik", "--pose", "10,-20,30,2,-3,4", "--json"]));
    let dl = numbers(&ik, "leg_length_change_mm");
    let dt = numbers(&ik, "theta_change_deg");
    let joints = format!(
        "{},{},{},{},{},{}",
        dl[0], dl[1], dl[2], dt[0], dt[1], dt[2]
    );
    let fk = stdout_json(&twin(&["fk", "--joints", &joints, "--json"]));
    let pose = numbers(&fk, "pose");
    for (got, want) in pose.iter().zip([10.0, -20.0, 30.0, 2.0, -3.0, 4.0]) {
        assert!((got - want).abs() < 1e-6, "{pose:?}");
    }
    assert!(fk["residual"].as_f64().unwrap() < 1e-12);
}

#[test]
fn calibrate_prints_the_fit_and_every_residual() {
    let out = twin(&["calibrate", "assets/thesis/ik_cases.toml", "--json"]);
    let v = stdout_json(&out);
    // What the fit determines, as the README states it (R is the URDF's, kept): R − r =
    // 101.988 mm and h = 460.420 mm, to the µm; 8 of the 12 printed values matched, 4
    // rejected.
    let mm = |key: &str| v[key].as_f64().unwrap() * 1e3;
    assert!((mm("radial_offset_m") - 101.988).abs() <= 0.0005, "{v}");
    assert!((mm("home_height_m") - 460.420).abs() <= 0.0005, "{v}");
    let residuals = v["residuals"].as_array().unwrap();
    assert_eq!(residuals.len(), 12);
    let rejected = residuals.iter().filter(|r| r["rejected"] == true).count();
    assert_eq!(rejected, 4, "{v}");
    // Every one kept within its printed rounding (half a unit of its last digit).
    for r in residuals.iter().filter(|r| r["rejected"] == false) {
        assert!(r["residual_half_units"].as_f64().unwrap() <= 1.0, "{r}");
    }
}

#[test]
fn regress_passes_and_prints_a_table() {
    let out = twin(&["regress"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("Fig. 2.5(b)")
            && text.contains("documented deviation")
            && !text.contains("FAIL")
    );
    let rows = stdout_json(&twin(&["regress", "--json"]));
    assert!(rows.as_array().unwrap().len() >= 15);
}

#[test]
fn a_pose_with_five_numbers_is_refused() {
    let err = one_line_error(&twin(&["ik", "--pose", "1,2,3,4,5"]));
    assert!(
        err.contains("expected 6 comma-separated numbers") && err.contains("got 5"),
        "{err}"
    );
}

#[test]
fn a_nan_in_the_pose_is_refused() {
    let err = one_line_error(&twin(&["ik", "--pose", "0,0,NaN,0,0,0"]));
    assert!(
        err.contains("item 3 \"NaN\" is not a finite number"),
        "{err}"
    );
}

#[test]
fn an_unreachable_pose_names_leg_joint_value_and_limit() {
    let err = one_line_error(&twin(&["ik", "--pose", "0,0,-200,0,0,0"]));
    assert!(
        err.contains("unreachable")
            && err.contains("leg 1")
            && err.contains("leg1_prismatic")
            && err.contains("[-0.125000, 0.125000] m"),
        "{err}"
    );
}

#[test]
fn unreachable_joints_are_refused() {
    let err = one_line_error(&twin(&["fk", "--joints", "200,200,200,0,0,0"]));
    assert!(err.contains("leg1_prismatic"), "{err}");
}

#[test]
fn an_unreadable_model_is_refused_naming_the_file() {
    let err = one_line_error(&twin(&["--model", "models/none.urdf", "regress"]));
    assert!(err.contains("models/none.urdf: cannot read"), "{err}");
}

#[test]
fn regress_exits_non_zero_when_a_check_fails() {
    // The chapter-3 model is not the SP-100D: the Fig. 2.5 numbers must fail with it.
    let out = twin(&["--model", "models/thesis_ch3.urdf", "regress"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("FAIL"));
}

const TOO_FAR: &str = "schema = 1\nname = \"too_far\"\n[profile]\nduration_s = 1.0\n[profile.accel_mm_s2]\nz = \"10000*cos(10*t)\"\n";

fn scratch(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("twin-cli-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn check_passes_the_thesis_scenarios() {
    let out = twin(&["check", "scenarios/mixed6.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("limits: none broken"));
}

#[test]
fn check_lists_broken_limits_and_exits_non_zero() {
    let dir = scratch("check");
    let path = dir.join("too_far.toml");
    std::fs::write(&path, TOO_FAR).unwrap();
    let out = twin(&["check", path.to_str().unwrap()]);
    assert!(!out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("limits: 18 broken") && text.contains("leg 2 `leg2_prismatic` position"),
        "{text}"
    );
}

#[test]
fn export_writes_the_table_and_refuses_a_profile_past_a_limit() {
    let dir = scratch("export");
    let table = dir.join("mixed6.csv");
    let out = twin(&[
        "export",
        "scenarios/mixed6.toml",
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&table).unwrap().lines().count(),
        1 + 190,
        "header and 1.89 s of set-points at 10 ms"
    );

    let path = dir.join("too_far.toml");
    std::fs::write(&path, TOO_FAR).unwrap();
    let refused = dir.join("too_far.csv");
    let err = one_line_error(&twin(&[
        "export",
        path.to_str().unwrap(),
        "--out",
        refused.to_str().unwrap(),
    ]));
    assert!(
        err.contains("refused to export")
            && err.contains("leg 1 `leg1_prismatic`")
            && err.contains("at t = "),
        "{err}"
    );
    let partial = std::fs::read_dir(&dir).unwrap().any(|e| {
        e.unwrap()
            .file_name()
            .to_string_lossy()
            .ends_with(".partial")
    });
    assert!(!refused.exists() && !partial, "nothing is written");
}

#[test]
fn sim_prints_the_fidelity_of_the_mixed_run() {
    let out = twin(&["sim", "scenarios/mixed6.toml"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("loop-closure gap")
            && text.contains("FK of encoders")
            && text.contains("saturation: none"),
        "{text}"
    );
}

#[test]
fn sim_refuses_a_profile_past_a_limit() {
    let dir = scratch("sim");
    let path = dir.join("too_far.toml");
    std::fs::write(&path, TOO_FAR).unwrap();
    let err = one_line_error(&twin(&["sim", path.to_str().unwrap()]));
    assert!(
        err.contains("refused to simulate") && err.contains("leg 1"),
        "{err}"
    );
}

#[test]
fn scenario_writes_the_record_the_expectations_and_the_report() {
    let dir = scratch("scenario");
    let out = twin(&[
        "scenario",
        "scenarios/mixed6.toml",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let imu = std::fs::read_to_string(dir.join("imu.csv")).unwrap();
    assert!(imu.starts_with("time_s,ax_m_s2,ay_m_s2,az_m_s2,wx_rad_s,wy_rad_s,wz_rad_s,"));
    assert_eq!(imu.lines().count(), 1 + 1_890, "header and 1.89 s at 1 kHz");
    let expected = std::fs::read_to_string(dir.join("expected.csv")).unwrap();
    assert!(expected.starts_with("time_s,thesis_ax_m_s2") && expected.contains("physics_wz_rad_s"));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    for axis in ["ax", "ay", "az", "wx", "wy", "wz"] {
        for key in [
            "rms_error_vs_thesis",
            "rms_error_vs_physics",
            "amplitude_ratio",
            "phase_lag_deg",
        ] {
            assert!(report["axes"][axis][key].is_number(), "axes.{axis}.{key}");
        }
    }
    for path in [
        ["fidelity", "loop_closure_max_m"],
        ["fidelity", "plate_tracking_rms_m"],
        ["timing", "wall_s"],
        ["timing", "physics_steps"],
        ["timing", "physics_wall_s"],
        ["timing", "runs_summed_s"],
        ["timing", "step_mean_us"],
    ] {
        assert!(report[path[0]][path[1]].is_number(), "{path:?}");
    }
    // Each timing is what its key says: the record steps, timed around each step, are
    // a part of the full run's wall time (which also holds the build and the settle,
    // whose steps are cheaper, so the per-step means are not ordered); the parallel
    // runs' sum exceeds the full run's.
    let timing = &report["timing"];
    let number = |key: &str| timing[key].as_f64().unwrap();
    let record_steps_s = number("step_mean_us") * 1e-6 * number("record_steps");
    assert!(number("step_mean_us") > 0.0, "{timing}");
    assert!(number("record_steps") < number("physics_steps"), "{timing}");
    assert!(record_steps_s < number("physics_wall_s"), "{timing}");
    assert!(
        number("runs_summed_s") > number("physics_wall_s"),
        "{timing}"
    );
    for source in [
        "gravity_projection",
        "lever_arm",
        "servo_tracking",
        "contour_clock",
        "sensor_filter",
        "noise",
    ] {
        for axis in ["ax", "ay", "az", "wx", "wy", "wz"] {
            assert!(
                report["budget"][source][axis].is_number(),
                "budget.{source}.{axis}"
            );
        }
    }
    for axis in ["ax", "ay", "az", "wx", "wy", "wz"] {
        let sentence = report["conclusion"][axis].as_str().unwrap();
        assert!(
            sentence.starts_with(axis) && sentence.contains("dominates"),
            "{sentence}"
        );
    }
    assert!(report["budget_combination"]["how"].is_string());
    assert_eq!(report["seed"], 1);
    assert_eq!(report["scenario"], "mixed6");
    // The same scenario and seed give the same record.
    let again = scratch("scenario-again");
    assert!(
        twin(&[
            "scenario",
            "scenarios/mixed6.toml",
            "--out",
            again.to_str().unwrap()
        ])
        .status
        .success()
    );
    assert_eq!(std::fs::read_to_string(again.join("imu.csv")).unwrap(), imu);
}

#[test]
fn scenario_without_a_sensor_is_refused() {
    let dir = scratch("nosensor");
    let path = dir.join("bare.toml");
    std::fs::write(
        &path,
        "schema = 1\nname = \"bare\"\n[profile]\nduration_s = 1.0\n[profile.accel_mm_s2]\nx = \"500*cos(10*t)\"\n",
    )
    .unwrap();
    let err = one_line_error(&twin(&[
        "scenario",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]));
    assert!(err.contains("no [sensor]"), "{err}");
}

#[test]
fn scenario_writes_a_recording_and_says_when_no_viewer_can_open_it() {
    let dir = scratch("rrd");
    let file = dir.join("mixed6.rrd");
    let out = twin(&[
        "scenario",
        "scenarios/mixed6.toml",
        "--out",
        dir.to_str().unwrap(),
        "--rrd",
        file.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // README: "the file is 2.2 MB (target < 20 MB)", at the digit it states (the bytes
    // differ by a few hundred between runs: rerun's ids are random).
    let size_mb = std::fs::metadata(&file).unwrap().len() as f64 * 1e-6;
    let readme = std::fs::read_to_string(common::repo_path("README.md")).unwrap();
    assert!(readme.contains("the file is 2.2 MB (target < 20 MB"));
    assert!((size_mb - 2.2).abs() <= 0.05, "{size_mb} MB");
    // No viewer on PATH: one clear line, a non-zero exit, and everything still written.
    let spawn_dir = scratch("spawn");
    let out = Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(["scenario", "scenarios/mixed6.toml", "--out"])
        .arg(&spawn_dir)
        .arg("--spawn")
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("PATH", "/nonexistent")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no rerun viewer on PATH") && err.contains("pip install rerun-sdk==0.36.3"),
        "{err}"
    );
    for name in ["recording.rrd", "imu.csv", "report.json"] {
        assert!(spawn_dir.join(name).exists(), "{name}");
    }
}

#[test]
fn rehearse_plays_the_sample_flight_and_says_what_it_verifies() {
    let dir = scratch("rehearse");
    let out = twin(&[
        "rehearse",
        "assets/flights/sample_openrocket.csv",
        "--out",
        dir.to_str().unwrap(),
        "--plots",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["flight"]["format"], "OpenRocket");
    // Chosen from the flight (no cueing.window_s in scenarios/rehearse.toml): 0.5 s
    // before lift-off (0.022 s), clamped to the file's start, to 1 s after burnout.
    assert_eq!(report["window"]["flight_start_s"], 0.0);
    let chosen = report["window"]["window_chosen"].as_str().unwrap();
    assert!(
        chosen.contains("lift-off at 0.022 s (the LIFTOFF event)")
            && chosen.contains("burnout at 2.5 s (the BURNOUT event)"),
        "{chosen}"
    );
    for axis in ["ax", "ay", "az", "wx", "wy", "wz"] {
        for key in ["follow_fraction", "flight_peak", "rig_peak"] {
            assert!(report["axes"][axis][key].is_number(), "axes.{axis}.{key}");
        }
    }
    let verdict = report["verdict"].as_str().unwrap();
    assert!(
        verdict.contains("verifies")
            && verdict.contains("cannot reproduce")
            && verdict.contains("BURNOUT"),
        "{verdict}"
    );
    assert!(report["bounds"].as_array().is_some_and(|b| !b.is_empty()));
    // The README's numbers for this flight, each to the digit it states: the cue scaled
    // by 0.467, bound by leg 3's stroke at 3.386 s; az and wz follow the cue at 0.95 and
    // 0.97; the rig's range 1.40 m/s² and 7.8 °/s; the flight's 14.2 g (1.14 g on the
    // rig) and 1017 °/s (9.9 °/s).
    let at = |v: &serde_json::Value, stated: f64, half_unit: f64| {
        let v = v.as_f64().unwrap();
        assert!(
            (v - stated).abs() <= half_unit * (1.0 + 1e-9),
            "{v} against the README's {stated}"
        );
    };
    at(&report["cue"]["scale"], 0.467, 0.0005);
    let bound = report["cue"]["bound_by"]["limit"].as_str().unwrap();
    assert!(
        bound.contains("`leg3_prismatic`") && bound.contains("at t = 3.386 s"),
        "{bound}"
    );
    at(&report["axes"]["az"]["correlation_vs_cue"], 0.95, 0.005);
    at(&report["axes"]["wz"]["correlation_vs_cue"], 0.97, 0.005);
    for (stated, text) in [
        ("up to 1.40 m/s² and 7.8 °/s", "the rig's range"),
        ("the flight's 14.2 g", "the flight's peak"),
        ("the rig reaches 1.14 g", "the rig's peak"),
        ("its 1017 °/s spin (the rig reaches 9.9 °/s)", "the spin"),
    ] {
        assert!(verdict.contains(stated), "{text}: {verdict}");
    }
    for name in [
        "imu.csv",
        "expected.csv",
        "flight.csv",
        "cue.csv",
        "rehearsal_az.png",
    ] {
        assert!(dir.join(name).exists(), "{name}");
    }
}

#[test]
fn rehearse_refuses_a_bad_flight_naming_the_line() {
    let dir = scratch("rehearse-bad");
    let path = dir.join("bad.csv");
    std::fs::write(
        &path,
        "time (s),fx (m/s²),fy (m/s²),fz (m/s²),wx (rad/s),wy (rad/s),wz (rad/s)\n0,9.8,0,0,0,0,0\n1,9.8,0,x,0,0,0\n",
    )
    .unwrap();
    let err = one_line_error(&twin(&[
        "rehearse",
        path.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
    ]));
    assert!(
        err.contains("bad.csv:3: column `fz (m/s²)`") || err.contains("bad.csv:3: column `fz`"),
        "{err}"
    );
    assert!(!dir.join("report.json").exists(), "nothing is written");
}

/// A reader that closes the pipe early (`twin ik … | head -1`) ends `twin` quietly, by
/// SIGPIPE as any Unix tool, not with a panic in `println!` (issue #15: no panic on
/// any input).
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_twin_without_a_panic() {
    use std::io::Read;
    use std::os::fd::FromRawFd;
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    // A pipe whose reading end is closed before twin starts, so that its first write
    // meets the closed pipe whatever the timing (closing it after the spawn raced the
    // child's write, which then went into the pipe's buffer).
    let mut fds = [0; 2];
    assert_eq!(unsafe { libc::pipe(fds.as_mut_ptr()) }, 0);
    unsafe { libc::close(fds[0]) };
    let write_end = unsafe { std::os::fd::OwnedFd::from_raw_fd(fds[1]) };
    let mut child = Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(["ik", "--pose", "100,0,0,0,0,0"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::from(write_end))
        .stderr(Stdio::piped())
        .spawn()
        .expect("the twin binary runs");
    let mut err = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!err.contains("panicked"), "{err}");
    assert_eq!(status.signal(), Some(libc::SIGPIPE), "{status:?}: {err}");
}
