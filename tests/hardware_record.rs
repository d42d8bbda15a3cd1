//! A hardware record of a test read back into the twin (issue #13, steps 1 and 2): the
//! AR10's six outputs as LabVIEW writes them (CSV, `.lvm`, NI's `.tdms`, here written by
//! `tests/fixtures/records/make_records.py` with npTDMS and NI's LVM layout, not by this
//! project), aligned with the twin's prediction and compared; bad records refused naming
//! the file, the channel and the line.

mod common;

use std::path::Path;

use twin::identify::compare;
use twin::record::{self, CaptureToml, Format};
use twin::scenario::Scenario;

fn fixture(name: &str) -> String {
    common::repo_path(&format!("tests/fixtures/records/{name}"))
}

/// The record's times and values as each format holds them: LVM and CSV print 6
/// decimals of a volt, single floats carry 7 digits.
/// How many times the record's accelerometer error against eq. 6.2 exceeds its error
/// against the assumed twin, at least.
const THESIS_ERROR_OVER_TWINS: f64 = 3.0;
const SAME_VOLTS: f64 = 1e-6;

#[test]
fn every_format_reads_the_same_record() {
    let capture = CaptureToml::default();
    let csv = record::load(Path::new(&fixture("mixed6_500hz.csv")), &capture).unwrap();
    assert_eq!(csv.format, Format::Csv);
    assert_eq!(csv.axes[0].1, record::Units::Volts);
    assert_eq!(csv.axes[0].2.len(), 1195);
    assert!((csv.interval_s - 0.002).abs() < 1e-12);
    for name in [
        "mixed6_500hz.lvm",
        "mixed6_500hz_nox_comma.lvm",
        "mixed6_500hz.tdms",
        "mixed6_500hz_f32.tdms",
    ] {
        let other = record::load(Path::new(&fixture(name)), &capture).unwrap();
        assert!((other.interval_s - csv.interval_s).abs() < 1e-9, "{name}");
        assert!((other.start_s - csv.start_s).abs() < 1e-9, "{name}");
        for (a, b) in csv.axes.iter().zip(&other.axes) {
            assert_eq!(a.2.len(), b.2.len(), "{name} {}", b.0);
            let worst =
                a.2.iter()
                    .zip(&b.2)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            assert!(worst <= SAME_VOLTS * 3.0, "{name} {}: {worst}", b.0);
        }
    }
}

/// Before the fit the DAQ's start is found to within this: the rig's card plays its
/// points at 10.09 ms, the twin's assumed card at 10.12, so the two drift 0.3 % apart
/// over the record and the alignment settles between them (1.9 ms early). The fit
/// finds it to 0.2 ms (`tests/identification.rs`).
const ALIGNED_S: f64 = 2.5e-3;
/// The record follows the twin's prediction on every axis at least this closely.
const FOLLOWS: f64 = 0.99;

#[test]
fn the_record_is_aligned_with_the_twin_and_compared() {
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("truth.json")).unwrap()).unwrap();
    // The record's time of the twin's first sample, less that sample's time: the
    // record's time of the command's start.
    let offset = truth["record_time_minus_twin_time_s"].as_f64().unwrap();
    let model = common::sp100d();
    let scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    for name in ["mixed6_500hz.csv", "mixed6_500hz.tdms"] {
        let channels = record::load(Path::new(&fixture(name)), &CaptureToml::default()).unwrap();
        let c = compare::compare(&model, &scenario, &channels, 10.0).unwrap();
        assert!(
            (c.offset_s - offset).abs() <= ALIGNED_S,
            "{name}: {} s",
            c.offset_s
        );
        assert_eq!(
            (c.record_rate_hz.round(), c.twin_rate_hz.round()),
            (500.0, 1000.0)
        );
        assert!(c.overlap_samples >= 940, "{}", c.overlap_samples);
        assert!(
            c.rest_samples >= 140,
            "the rest before the move: {}",
            c.rest_samples
        );
        for (k, a) in c.vs_twin.iter().enumerate() {
            assert!(a.correlation >= FOLLOWS, "{name} axis {k}: {a:?}");
        }
        // Against eq. 6.2 the accelerometer errs as in Fig. 6.2, far more than against the
        // twin, which knows gravity and the lever arm; what the assumed twin leaves is
        // mostly the record's own biases (10, −8, 12 mg), which only the fit finds
        // (measured: ax 0.45 against 0.12 m/s², ay 0.34 against 0.08).
        for k in 0..2 {
            assert!(
                c.vs_thesis[k].rms_error > THESIS_ERROR_OVER_TWINS * c.vs_twin[k].rms_error,
                "{k}: {:?} against {:?}",
                c.vs_thesis[k],
                c.vs_twin[k]
            );
        }
    }
}

#[test]
fn a_channel_map_names_signs_and_units() {
    let dir = std::env::temp_dir().join(format!("twin-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let map = dir.join("map.toml");
    std::fs::write(
        &map,
        "[capture]\nsample_rate_hz = 500.0\n[capture.channels]\nax = { channel = \"AR10 Ax (V)\", sign = -1 }\nay = \"AR10 Ay (V)\"\n",
    )
    .unwrap();
    let capture = CaptureToml::load(&map).unwrap();
    let plain = record::load(
        Path::new(&fixture("mixed6_500hz.csv")),
        &CaptureToml::default(),
    )
    .unwrap();
    let mapped = record::load(Path::new(&fixture("mixed6_500hz.csv")), &capture).unwrap();
    assert_eq!(mapped.axes[0].2[0], -plain.axes[0].2[0]);
    // A rate the file contradicts is refused.
    std::fs::write(&map, "[capture]\nsample_rate_hz = 1000.0\n").unwrap();
    let capture = CaptureToml::load(&map).unwrap();
    let err = record::load(Path::new(&fixture("mixed6_500hz.csv")), &capture).unwrap_err();
    assert!(
        err.to_string().contains("capture.sample_rate_hz = 1000"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_records_are_refused_naming_the_file_channel_and_line() {
    for (name, says) in [
        ("bad_nan.csv", "line 122, channel `AR10 Ay (V)`"),
        ("bad_nonincreasing_time.csv", "line 52: time"),
        ("bad_nonuniform_time.csv", "line 102: time"),
        ("bad_missing_channel.csv", "no channel for the sensor's wz"),
        ("truncated.tdms", "truncated"),
    ] {
        let out_dir = std::env::temp_dir().join(format!("twin-bad-{}-{name}", std::process::id()));
        let err = common::one_line_error(&common::twin(&[
            "compare",
            &fixture(name),
            "--scenario",
            "scenarios/mixed6.toml",
            "--out",
            out_dir.to_str().unwrap(),
        ]));
        assert!(err.contains(name), "{err}");
        assert!(err.contains(says), "{name}: {err}");
        assert!(!out_dir.exists(), "{name}: nothing written");
    }
}

#[test]
fn twin_compare_writes_its_numbers_the_aligned_record_and_figures() {
    let out_dir = std::env::temp_dir().join(format!("twin-compare-{}", std::process::id()));
    let out = common::twin(&[
        "compare",
        &fixture("mixed6_500hz_nox_comma.lvm"),
        "--scenario",
        "scenarios/mixed6.toml",
        "--out",
        out_dir.to_str().unwrap(),
        "--plots",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("compare.json")).unwrap())
            .unwrap();
    assert_eq!(numbers["record"]["format"], "Lvm");
    assert_eq!(numbers["record"]["channels"]["wz"]["channel"], "Wz");
    assert!(numbers["vs_twin"]["ax"]["correlation"].as_f64().unwrap() > FOLLOWS);
    let aligned = std::fs::read_to_string(out_dir.join("aligned.csv")).unwrap();
    assert!(
        aligned.starts_with("time_s,record_ax_m_s2"),
        "{}",
        &aligned[..80]
    );
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("report.json")).unwrap())
            .unwrap();
    let files: Vec<&str> = manifest["files"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    for axis in record::AXES {
        let name = format!("compare_{axis}.png");
        assert!(files.contains(&name.as_str()), "{files:?}");
        assert!(out_dir.join(&name).exists());
    }
    std::fs::remove_dir_all(&out_dir).ok();
}

/// The motion card's encoder log beside the sensor's channels: mapped by
/// `[capture.joints]`, compared with the twin's encoder and the card's set-point.
/// The log here is the rig's own (its twin, with the rig's truth: the card at 10.09 ms,
/// softer servos) at the record's times, in millimetres from home.
#[test]
fn an_encoder_log_is_compared_with_the_twins() {
    use twin::study;
    let model = common::sp100d();
    let rig = Scenario::load(fixture("mixed6_rig.toml")).unwrap();
    let options = study::Options {
        budget: false,
        ..Default::default()
    };
    let run = study::run(&model, &rig, 10.0, options).unwrap();
    let trace = &run.trace;
    let text = std::fs::read_to_string(fixture("mixed6_500hz.csv")).unwrap();
    let mut lines = text.lines();
    let mut csv = format!("{},Enc leg1 (mm)\n", lines.next().unwrap());
    let start = 0.299;
    for line in lines {
        let t: f64 = line.split(',').next().unwrap().parse().unwrap();
        // The encoder at the end of the physics step nearest the record's time.
        let k = (((t - start) / 1e-3).round() as i64 - 1).clamp(0, trace.len() as i64 - 1);
        csv += &format!("{line},{:.6}\n", trace[k as usize].report.position[0] * 1e3);
    }
    let dir = std::env::temp_dir().join(format!("twin-encoder-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("with_encoder.csv");
    std::fs::write(&file, csv).unwrap();
    let map = dir.join("map.toml");
    std::fs::write(
        &map,
        "[capture.joints.leg1_prismatic]\nchannel = \"Enc leg1 (mm)\"\nunits = \"mm\"\n",
    )
    .unwrap();
    let capture = CaptureToml::load(&map).unwrap();
    let channels = record::load(&file, &capture).unwrap();
    assert_eq!(channels.joints.len(), 1);
    let scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let c = compare::compare(&model, &scenario, &channels, 10.0).unwrap();
    let j = &c.joints[0];
    assert_eq!(j.joint, "leg1_prismatic");
    let travel: f64 = {
        let v: Vec<f64> = trace.iter().map(|s| s.report.position[0]).collect();
        let m = v.iter().sum::<f64>() / v.len() as f64;
        (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    assert!(j.correlation > 0.999, "{j:?}");
    assert!(j.rms_vs_twin < 0.05 * travel, "{j:?} against {travel}");
    // Against the card's set-point the log shows the rig's servo lag: the rig's own
    // encoder less its own set-point in the trace, to the difference the assumed card's
    // 10.12 ms clock (the rig's is 10.09 ms) makes.
    let lag = {
        let d: Vec<f64> = trace
            .iter()
            .map(|s| s.report.position[0] - s.setpoint[0])
            .collect();
        (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt()
    };
    println!(
        "rms vs set-point {:e}, the rig's own lag {lag:e}",
        j.rms_vs_setpoint
    );
    assert!(
        (0.5..=2.0).contains(&(j.rms_vs_setpoint / lag)),
        "{j:?} against the rig's lag {lag}"
    );
    // A joint the rig does not have, and a channel the file lacks, are refused.
    for (text, says) in [
        (
            "[capture.joints.leg4_prismatic]\nchannel = \"x\"\nunits = \"mm\"\n",
            "capture.joints.leg4_prismatic",
        ),
        (
            "[capture.joints.leg1_active]\nchannel = \"Enc 9\"\nunits = \"deg\"\n",
            "capture.joints.leg1_active.channel = \"Enc 9\"",
        ),
    ] {
        std::fs::write(&map, text).unwrap();
        let capture = CaptureToml::load(&map).unwrap();
        let err = record::load(&file, &capture).unwrap_err().to_string();
        assert!(
            err.contains(says) && err.contains("with_encoder.csv"),
            "{err}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The burst added to a record's ay in [`a_transient_the_twin_lacks_is_named_not_fitted`]:
/// 0.5 m/s² at 30 Hz decaying over 30 ms, from 1.2 s of the record (as a rig's stick-slip
/// or a loose mount would ring): 0.14 m/s² RMS over its 100 ms, five times the noise.
const BURST_M_S2: f64 = 0.5;
const BURST_START_S: f64 = 1.2;
/// χ²/dof against the noise at rest that a record the twin explains stays within (the
/// noise measured apart from the fit, before the move: a model error shows above, a
/// rest quieter than the move below; measured 0.985 on the foreign record).
const CHI2_AT_REST: std::ops::RangeInclusive<f64> = 0.9..=1.1;
/// What the burst adds to χ²/dof at rest, at least: its energy whitened (the AR(1)
/// filter passes a 30 Hz ringing at a fifth of its power) over six channels, 0.05.
const CHI2_OF_THE_BURST: f64 = 0.03;

#[test]
fn a_transient_the_twin_lacks_is_named_not_fitted() {
    // Issue #25: where in time the residual sits (its RMS per 100 ms window) tells a
    // record with something the twin does not model from a record that is only noisy,
    // and so does χ² against the noise the record has at rest before the move. The
    // record is the independent one (`tests/reference/mujoco/make_foreign.py`), whose
    // rest is the sensor's own.
    let foreign = common::repo_path("tests/reference/mujoco/foreign_mixed6_1khz.csv");
    let original = std::fs::read_to_string(&foreign).unwrap();
    let volts_per_m_s2 = 0.2 / 9.80665;
    let mut burst = String::new();
    for (k, line) in original.lines().enumerate() {
        if k == 0 {
            burst += line;
        } else {
            let mut cells: Vec<String> = line.split(',').map(str::to_string).collect();
            let t: f64 = cells[0].parse().unwrap();
            let since = t - BURST_START_S;
            if since >= 0.0 {
                let a = BURST_M_S2
                    * (-since / 0.03).exp()
                    * (2.0 * std::f64::consts::PI * 30.0 * since).sin();
                let v: f64 = cells[2].parse().unwrap();
                cells[2] = format!("{:.6}", v + a * volts_per_m_s2);
            }
            burst += &cells.join(",");
        }
        burst += "\n";
    }
    let dir = std::env::temp_dir().join(format!("twin-burst-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let record = dir.join("mixed6_burst.csv");
    std::fs::write(&record, burst).unwrap();
    let explanation = |record: &str, out: &str| {
        let out_dir = dir.join(out);
        let run = common::twin(&[
            "compare",
            record,
            "--scenario",
            "scenarios/mixed6.toml",
            "--out",
            out_dir.to_str().unwrap(),
        ]);
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
        let numbers: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out_dir.join("compare.json")).unwrap())
                .unwrap();
        (
            numbers["explanation"].clone(),
            numbers["identification"]["chi2_per_dof_at_rest"]
                .as_f64()
                .unwrap(),
        )
    };
    let (with_burst, chi2_burst) = explanation(record.to_str().unwrap(), "burst");
    let ay = &with_burst["ay"];
    let at = ay["residual_worst_window_s"].as_f64().unwrap();
    let sentence = ay["sentence"].as_str().unwrap();
    assert!(
        (BURST_START_S - compare::WINDOW_S..=BURST_START_S + 0.5 * compare::WINDOW_S).contains(&at),
        "worst window at {at} s: {ay}"
    );
    assert!(
        sentence.contains("the twin does not model that part of the record"),
        "{sentence}"
    );
    let (plain, chi2) = explanation(&foreign, "plain");
    assert!(CHI2_AT_REST.contains(&chi2), "χ²/dof at rest {chi2}");
    assert!(
        chi2_burst >= chi2 + CHI2_OF_THE_BURST,
        "χ²/dof at rest {chi2_burst} with the burst, {chi2} without"
    );
    for axis in record::AXES {
        let sentence = plain[axis]["sentence"].as_str().unwrap();
        assert!(!sentence.contains("does not model"), "{axis}: {sentence}");
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// How near the alignment's offset (FFT cross-correlation over every offset, then the
/// parabola) must lie to the least misfit found offset by offset (s): the same minimum,
/// to round-off.
const SAME_OFFSET_S: f64 = 1e-9;

#[test]
fn the_alignment_is_the_least_misfit_of_every_offset() {
    // `compare::offset_of` computes the misfit at every offset at once; here it is
    // computed offset by offset, as its definition says: per channel the residual
    // record − twin (the twin linear between its samples, held at its ends), its mean
    // removed, its sum of squares weighed by the twin's spread plus the preset's
    // stated noise; least on the record's grid, then the parabola through the best and
    // its neighbours.
    let model = common::sp100d();
    let scenario = Scenario::load(common::repo_path("scenarios/mixed6.toml")).unwrap();
    let channels = record::load(
        Path::new(&fixture("mixed6_500hz.csv")),
        &CaptureToml::default(),
    )
    .unwrap();
    let mut quiet = scenario.clone();
    let spec = quiet.sensor.as_ref().unwrap().without_noise();
    quiet.sensor = Some(spec);
    let options = twin::study::Options {
        budget: false,
        frames_per_s: 0.0,
        convergence: false,
    };
    let rows = twin::study::run(&model, &quiet, 10.0, options)
        .unwrap()
        .rows;
    let found = compare::offset_of(&channels, &scenario, &rows).unwrap();

    let values = compare::physical(&channels, &scenario).unwrap();
    let (n, dt, start) = (values[0].len(), channels.interval_s, channels.start_s);
    let times: Vec<f64> = (0..n).map(|k| start + k as f64 * dt).collect();
    let (t0, h) = (rows[0].time_s, rows[1].time_s - rows[0].time_s);
    let twin = |c: usize, t: f64| {
        let x = ((t - t0) / h).clamp(0.0, (rows.len() - 1) as f64);
        let k = (x.floor() as usize).min(rows.len() - 2);
        let u = x - k as f64;
        rows[k].recorded[c] + u * (rows[k + 1].recorded[c] - rows[k].recorded[c])
    };
    let stated = twin::identify::predicted_noise(
        scenario.sensor.as_ref().unwrap(),
        1.0 / dt,
        scenario.simulation.dt_s,
    );
    let weight: Vec<f64> = (0..6)
        .map(|c| {
            let v: Vec<f64> = rows.iter().map(|r| r.recorded[c]).collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let spread = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / v.len() as f64;
            1.0 / (spread + stated[c].sigma.powi(2))
        })
        .collect();
    let misfit = |tau: f64| -> f64 {
        (0..6)
            .map(|c| {
                let r: Vec<f64> = (0..n)
                    .map(|k| values[c][k] - twin(c, times[k] - tau))
                    .collect();
                let mean = r.iter().sum::<f64>() / n as f64;
                r.iter().map(|x| (x - mean).powi(2)).sum::<f64>() * weight[c]
            })
            .sum()
    };
    let duration = scenario.profile.duration_s;
    let half = 0.5 * duration.min(times[n - 1] - start);
    let (first, last) = (
        ((half - duration) / dt).floor() as i64,
        ((times[n - 1] - half - start) / dt).ceil() as i64,
    );
    let tau = |k: i64| start + k as f64 * dt;
    let best = (first..=last)
        .min_by(|&a, &b| misfit(tau(a)).total_cmp(&misfit(tau(b))))
        .unwrap();
    let (c0, c1, c2) = (
        misfit(tau(best - 1)),
        misfit(tau(best)),
        misfit(tau(best + 1)),
    );
    let shift = (0.5 * (c0 - c2) / (c0 - 2.0 * c1 + c2)).clamp(-0.5, 0.5);
    let expected = tau(best) + shift * dt;
    assert!(
        (found - expected).abs() <= SAME_OFFSET_S,
        "the alignment {found} s, the least misfit offset by offset {expected} s"
    );
}

/// A record with the card's encoder log, as a user runs it (issue #25 item 5):
/// `twin --model RIG compare RECORD --map MAP`, the rig with joint friction and MuJoCo's
/// record of it with the encoders (`tests/reference/mujoco/foreign_friction_encoders.csv`).
/// The encoder logs are fitted (their counts read from the log: 0.5 µm and 0.001°), the
/// damping with them, `fitted.toml` carries both friction scales, and the fitted twin
/// plays it (`twin scenario --overlay fitted.toml`).
#[test]
fn twin_compare_fits_the_encoder_log_and_its_overlay_plays() {
    let base = std::env::temp_dir().join(format!("twin-compare-encoders-{}", std::process::id()));
    let (fit, play) = (base.join("fit"), base.join("play"));
    let urdf = "tests/reference/mujoco/sp100d_friction.urdf";
    let out = common::twin(&[
        "--model",
        urdf,
        "compare",
        "tests/reference/mujoco/foreign_friction_encoders.csv",
        "--scenario",
        "scenarios/mixed6.toml",
        "--map",
        "tests/reference/mujoco/foreign_encoders_map.toml",
        "--out",
        fit.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("leg1_prismatic encoder: the fitted twin follows its log to")
            && stdout.contains("(its count 0.500 µm)")
            && stdout.contains("leg3_active encoder: the fitted twin follows its log to"),
        "{stdout}"
    );
    let numbers: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(fit.join("compare.json")).unwrap()).unwrap();
    let ident = &numbers["identification"];
    let count = ident["encoder_counts"]["leg2_prismatic"].as_f64().unwrap();
    assert!((count - 0.5e-6).abs() < 1e-12, "{count}");
    assert!(ident["noise"]["leg3_active"]["sigma"].as_f64().unwrap() > 0.0);
    let damping = &ident["parameters"]["joint_damping_scale"];
    assert_eq!(damping["identifiable"], true, "{damping}");
    let fitted = std::fs::read_to_string(fit.join("fitted.toml")).unwrap();
    assert!(
        fitted.contains("joint_friction_scale = ") && fitted.contains("joint_damping_scale = "),
        "{fitted}"
    );
    let out = common::twin(&[
        "--model",
        urdf,
        "scenario",
        "scenarios/mixed6.toml",
        "--overlay",
        fit.join("fitted.toml").to_str().unwrap(),
        "--out",
        play.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(play.join("imu.csv").exists());
    std::fs::remove_dir_all(&base).ok();
}
