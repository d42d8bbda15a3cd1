//! Inputs that ran for minutes, aborted on an allocation or ran silently wrong
//! (issue #15), refused before anything runs with one line that names the file, the
//! key, the value and what was expected; resource bounds with the run's estimate.

mod common;

use common::{one_line_error, twin};

/// A shipped scenario with `replace` applied, written to the temporary folder with its
/// preset's path made absolute.
fn variant_of(file: &str, name: &str, replace: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(common::repo_path(file))
        .unwrap()
        .replace(
            "\"../assets/",
            &format!("\"{}/", common::repo_path("assets")),
        );
    for (from, to) in replace {
        assert!(text.contains(from), "{from}");
        text = text.replacen(from, to, 1);
    }
    let path =
        std::env::temp_dir().join(format!("twin-hostile-{name}-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path.display().to_string()
}

fn variant(name: &str, replace: &[(&str, &str)]) -> String {
    variant_of("scenarios/mixed6.toml", name, replace)
}

fn out_dir(name: &str) -> String {
    std::env::temp_dir()
        .join(format!("twin-hostile-{name}-{}", std::process::id()))
        .display()
        .to_string()
}

/// A run that would not fit in memory is refused at once with the estimate and the
/// keys that set it, before any folder is touched; `check` and `export` too.
#[test]
fn a_run_too_large_for_the_machine_is_refused_with_its_estimate() {
    let path = variant("huge", &[("duration_s = 1.89", "duration_s = 1e7")]);
    let out = out_dir("huge");
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains(
            "profile.duration_s = 10000000 at simulation.dt_ms = 1: the run would need about"
        ) && err.contains("physics steps in 3 motion(s), about")
            && err.contains("half of this machine's"),
        "{err}"
    );
    assert!(!std::path::Path::new(&out).exists());
    let path = variant("huge-dt", &[("duration_s = 1.89", "duration_s = 1e7")]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("profile.duration_s = 10000000 at profile.sample_interval_ms = 1: the run would need about"),
        "{err}"
    );
}

/// The estimate scales with what sets a run's size: a step a thousand times finer, or
/// a rehearsal played a million times slower.
#[test]
fn the_estimate_follows_the_step_and_the_time_scale() {
    let path = variant(
        "fine",
        &[("[sensor]", "[simulation]\ndt_ms = 0.000001\n\n[sensor]")],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("fine")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("at simulation.dt_ms = 0.000001: the run would need about"),
        "{err}"
    );
    let path = variant_of(
        "scenarios/rehearse.toml",
        "slow",
        &[("time_scale = 1.0", "time_scale = 1e6")],
    );
    let err = one_line_error(&twin(&[
        "rehearse",
        "assets/flights/sample_openrocket.csv",
        "--scenario",
        &path,
        "--out",
        &out_dir("slow"),
    ]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("the window [0, 3.5] chosen from the flight at cueing.time_scale = 1000000: 3500000 s of rig time: the run would need about"),
        "{err}"
    );
}

/// The estimate's physics steps are the ones the study takes, so that the progress bar
/// ends at 100 %; its wall time and memory were measured against runs with
/// `/usr/bin/time` (README, "Long runs"), not here: a timed test would measure the
/// machine.
#[test]
fn the_estimate_counts_every_physics_step_the_study_takes() {
    let model = common::sp100d();
    let scenario =
        twin::scenario::Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let options = twin::study::Options::default();
    let cost = twin::study::cost::estimate(&model, &scenario, scenario.profile.duration_s, options);
    let before = twin::physics::steps_taken();
    let study = twin::study::run(&model, &scenario, 10.0, options).unwrap();
    let steps = twin::physics::steps_taken() - before;
    // Every physics step counted is one the estimate foresaw (the perfect-servo
    // variants take none): three motions, which start from one settle of the rig. The
    // estimate counts the settle in full; it ends where the rig is at rest, before.
    let settle = (twin::physics::SETTLE_S / scenario.simulation.dt_s).round() as u64;
    let record = study.record_steps as u64;
    assert_eq!(cost.physics_steps, 3 * record + settle, "{cost}");
    let settled = steps - 3 * record;
    assert!(settled > 0 && settled < settle, "{settled} of {settle}");
    assert_eq!(study.physics_steps as u64, record + settled);
    // The README's estimates of the mixed test stretched to 189 s and 1890 s: 17 s and
    // 663 MB, 3 min and 6.4 GB (their measured runs, 15 s and 643 MB, 178 s and 6.3 GB,
    // were measured once with /usr/bin/time). The wall time is this machine's cores'.
    let stretched = |seconds: f64| {
        let mut s = scenario.clone();
        s.profile.duration_s = seconds;
        twin::study::cost::estimate(&model, &s, seconds, options)
    };
    let (short, long) = (stretched(189.0), stretched(1890.0));
    eprintln!("189 s: {short}; 1890 s: {long}");
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if cores == 2 {
        assert!((short.wall_s - 17.0).abs() <= 0.5, "{short}");
        assert!((long.wall_s / 60.0 - 3.0).abs() <= 0.5, "{long}");
    }
    assert!((short.memory_bytes / 1e6 - 663.0).abs() <= 0.5, "{short}");
    assert!((long.memory_bytes / 1e9 - 6.4).abs() <= 0.05, "{long}");
}

/// A sensor metres off the plate (metres typed for millimetres) would put a lever arm
/// of metres into every reading: refused naming the key.
#[test]
fn a_sensor_off_the_plate_is_refused() {
    let path = variant(
        "far",
        &[(
            "position_mm = [80.0, 50.0, 30.0]",
            "position_mm = [8000.0, 50.0, 30.0]",
        )],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("far")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("sensor.position_mm = [8000, 50, 30]: 8000 mm from the plate's centre; expected a sensor on the plate, within 496 mm"),
        "{err}"
    );
}

/// A generated 100 000-term expression took gigabytes to compile: refused by length.
#[test]
fn an_expression_of_generated_size_is_refused() {
    let long = format!("\"{}\"", vec!["1"; 50_000].join("+"));
    let path = variant("long", &[("\"1000*cos(10*t)\"", &long)]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("profile.accel_mm_s2.x = \"1+1+1+1+1+1+1+1+1+1+1+1+…\" (99999 characters): expected an expression of at most 2000 characters"),
        "{err}"
    );
}

/// toml's own message draws a snippet over several lines; twin's is one line with the
/// line, the column and the line's text.
#[test]
fn a_toml_syntax_error_is_one_line_with_its_line_and_column() {
    let path = variant("syntax", &[("duration_s = 1.89", "duration_s = \"1.89")]);
    let err = one_line_error(&twin(&["check", &path]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("syntax-")
            && err.contains(
                ".toml: line 11, column 19 (`duration_s = \"1.89`): invalid basic string"
            ),
        "{err}"
    );
}

/// A DAQ too slow to sample the test (fewer than ten samples over it) is refused naming
/// the key, instead of writing a record of nothing (issue #27's leftovers).
#[test]
fn a_daq_rate_that_gives_fewer_than_ten_samples_is_refused() {
    let path = variant(
        "slow-daq",
        &[(
            "rotation_deg = [0.0, 0.0, 0.0]",
            "rotation_deg = [0.0, 0.0, 0.0]\ndaq = { sample_rate_hz = 0.5 }",
        )],
    );
    let err = one_line_error(&twin(&["scenario", &path, "--out", &out_dir("slow-daq")]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains("sensor.daq.sample_rate_hz = 0.5")
            && err.contains("at least 10 samples over the test (profile.duration_s = 1.89 s gives 0.945 at this rate)"),
        "{err}"
    );
}

/// `twin fk` of joints past their limit says which limit, not "singular".
#[test]
fn fk_of_joints_past_their_limit_names_the_limit() {
    let err = one_line_error(&twin(&["fk", "--joints", "0,0,0,360,0,0"]));
    assert!(err.contains("are unreachable"), "{err}");
    assert!(err.contains("leg1_active"), "{err}");
    assert!(!err.contains("singular"), "{err}");
}

/// `twin sim` of a long run says its estimate before it starts, as `twin scenario`
/// does (the run itself is not waited for: the first line is read, then it is stopped).
#[test]
fn twin_sim_gives_its_estimate_before_a_long_run() {
    use std::io::BufRead;
    let path = variant(
        "sim-fine",
        &[("[sensor]", "[simulation]\ndt_ms = 0.001\n\n[sensor]")],
    );
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args(["sim", &path])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = String::new();
    std::io::BufReader::new(child.stderr.take().unwrap())
        .read_line(&mut first)
        .unwrap();
    child.kill().ok();
    child.wait().ok();
    std::fs::remove_file(&path).ok();
    assert!(
        first.contains("profile.duration_s = 1.89 at simulation.dt_ms = 0.001: estimated"),
        "{first}"
    );
}

/// A TDMS lead-in: tag, table of contents, version, next-segment offset, raw-data offset
/// (NI, "TDMS File Format Internal Structure").
fn lead_in(toc: u32, next: u64, raw: u64) -> Vec<u8> {
    let mut b = b"TDSm".to_vec();
    b.extend(toc.to_le_bytes());
    b.extend(4713u32.to_le_bytes());
    b.extend(next.to_le_bytes());
    b.extend(raw.to_le_bytes());
    b
}

/// Runs `twin compare FILE` on `bytes` as a `.tdms` file, with a watchdog: the one
/// line of its refusal, and that it wrote nothing.
fn compare_tdms(name: &str, bytes: &[u8]) -> (String, String) {
    use std::process::Stdio;
    use std::time::{Duration, Instant};
    let path =
        std::env::temp_dir().join(format!("twin-hostile-{name}-{}.tdms", std::process::id()));
    std::fs::write(&path, bytes).unwrap();
    let out = out_dir(name);
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_twin"))
        .args([
            "compare",
            path.to_str().unwrap(),
            "--scenario",
            "scenarios/mixed6.toml",
            "--out",
            &out,
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > Duration::from_secs(20) {
            child.kill().ok();
            child.wait().ok();
            panic!(
                "twin compare of a {}-byte TDMS file still running after 20 s",
                bytes.len()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let err = one_line_error(&child.wait_with_output().unwrap());
    assert!(
        !std::path::Path::new(&out).exists(),
        "{name}: something was written"
    );
    std::fs::remove_file(&path).ok();
    (err, path.display().to_string())
}

/// A TDMS segment whose next-segment offset is 2⁶⁴ − 28 "ends" where it begins: the
/// `tdms` crate read it again for ever, growing by 150 MB/s (36 bytes; found by probing
/// the reader). Refused at once naming the file and the segment; so are a segment
/// running past the file, one whose length the writer never set, and one whose raw
/// data would start past its own end.
#[test]
fn a_tdms_segment_chain_that_does_not_reach_the_files_end_is_refused() {
    let cases: [(&str, Vec<u8>, &str); 4] = [
        (
            "loop",
            lead_in(0, u64::MAX - 27, 0),
            "should end at byte 0 + 28 + 18446744073709551588, past 2⁶⁴",
        ),
        (
            "past",
            lead_in(0, 100, 0),
            "should end at byte 128, the file ends at 36",
        ),
        (
            "unset",
            lead_in(0, u64::MAX, 0),
            "should end at byte an unset length (the writer stopped inside it)",
        ),
        (
            "raw",
            lead_in(0, 8, 9),
            "puts its raw data at offset 9, past its own end (8)",
        ),
    ];
    for (name, mut bytes, expected) in cases {
        bytes.resize(36, 0);
        let (err, path) = compare_tdms(name, &bytes);
        assert!(
            err.starts_with(&format!("error: {path}: ")),
            "{name}: {err}"
        );
        assert!(err.contains(expected), "{name}: {err}");
    }
}

/// A TDMS segment as DAQmx logging writes it: one channel `/'AR10'/'Ax'` of four raw
/// I16 samples behind a format-changing scaler (raw-data index 0x00001269), with its
/// `wf_increment`; 172 bytes. `daqmx` false writes the same samples as a plain I16
/// channel (raw-data index 20: type, dimension, count).
fn i16_tdms(daqmx: bool) -> Vec<u8> {
    fn string(s: &str) -> Vec<u8> {
        let mut b = (s.len() as u32).to_le_bytes().to_vec();
        b.extend(s.as_bytes());
        b
    }
    let u32s = |v: &[u32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let mut meta = u32s(&[3]); // objects
    meta.extend(string("/"));
    meta.extend(u32s(&[0xFFFF_FFFF, 0])); // no raw data, no properties
    meta.extend(string("/'AR10'"));
    meta.extend(u32s(&[0xFFFF_FFFF, 0]));
    meta.extend(string("/'AR10'/'Ax'"));
    if daqmx {
        meta.extend(u32s(&[0x1269, 0xFFFF_FFFF, 1])); // DAQmx index, DAQmx raw type, dimension 1
        meta.extend(4u64.to_le_bytes()); // values
        meta.extend(u32s(&[1, 2, 0, 0, 0, 0])); // one scaler: I16, buffer 0, byte 0, bitmap 0, scale 0
        meta.extend(u32s(&[1, 2])); // one raw buffer, 2 bytes wide
    } else {
        meta.extend(u32s(&[20, 2, 1])); // index length, I16, dimension 1
        meta.extend(4u64.to_le_bytes()); // values
    }
    meta.extend(u32s(&[1])); // one property
    meta.extend(string("wf_increment"));
    meta.extend(u32s(&[10])); // double
    meta.extend(0.002f64.to_le_bytes());
    let raw: Vec<u8> = [0i16, 1, 2, 3]
        .iter()
        .flat_map(|v| v.to_le_bytes())
        .collect();
    // Metadata, new objects, raw data (and DAQmx raw data).
    let toc: u32 = (1 << 1) | (1 << 2) | (1 << 3) | if daqmx { 1 << 7 } else { 0 };
    let mut file = lead_in(toc, (meta.len() + raw.len()) as u64, meta.len() as u64);
    file.extend(meta);
    file.extend(raw);
    file
}

/// DAQmx raw data (what DAQmx logging writes, unscaled) is refused naming the file and
/// the channel, with how to convert it; an integer channel names its type as NI does.
#[test]
fn daqmx_raw_data_and_integer_channels_are_refused_with_how_to_convert_them() {
    const CONVERT: &str = "save it as scaled double-precision waveforms (LabVIEW's TDMS File Viewer or `TDMS Convert Format`, or npTDMS in Python), or export it to .lvm or .csv";
    let (err, path) = compare_tdms("daqmx", &i16_tdms(true));
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {path}: channel `Ax` holds DAQmx raw data, which the reader cannot scale; {CONVERT}"
        )
    );
    let (err, path) = compare_tdms("i16", &i16_tdms(false));
    assert_eq!(
        err.trim_end(),
        format!(
            "error: {path}: channel `Ax` holds I16 values; expected double or single floats; {CONVERT}"
        )
    );
}

/// A run estimated at more than a day is refused with its estimate: a sweep's runs add
/// up (its memory is per thread, so the memory bound does not catch it first; 10¹² runs
/// are more than a day on any number of cores), before any folder is touched; and the
/// bound itself, a day allowed and a day and a half refused.
#[test]
fn a_run_longer_than_a_day_is_refused_with_its_estimate() {
    let text =
        std::fs::read_to_string(common::repo_path("scenarios/sweeps/mixed6_tolerances.toml"))
            .unwrap()
            .replacen("runs = 1000\n", "runs = 1000000000000\n", 1)
            .replacen(
                "scenario = \"../mixed6.toml\"",
                &format!(
                    "scenario = \"{}\"",
                    common::repo_path("scenarios/mixed6.toml")
                ),
                1,
            );
    let path = std::env::temp_dir().join(format!("twin-hostile-day-{}.toml", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let out = out_dir("day");
    let err = one_line_error(&twin(&["sweep", path.to_str().unwrap(), "--out", &out]));
    std::fs::remove_file(&path).ok();
    assert!(
        err.contains(": 1000000000000 runs of mixed6: the run would take about ")
            && err.contains(" days (2.390e15 physics steps in 1 motion(s), about ")
            && err.trim_end().ends_with("; expected at most 24.0 h"),
        "{err}"
    );
    assert!(!std::path::Path::new(&out).exists());
    use twin::study::cost::{Cost, MAX_WALL_S};
    let cost = Cost {
        physics_steps: 1_000_000,
        motions: 1,
        wall_s: 1.5 * MAX_WALL_S,
        memory_bytes: 1e6,
    };
    assert_eq!(
        cost.check("long.toml: profile.duration_s = 1").unwrap_err(),
        "long.toml: profile.duration_s = 1: the run would take about 36.0 h (1.000e6 physics steps in 1 motion(s), about 36.0 h and 1 MB); expected at most 24.0 h"
    );
    assert!(
        Cost {
            wall_s: MAX_WALL_S,
            ..cost
        }
        .check("x")
        .is_ok()
    );
}
