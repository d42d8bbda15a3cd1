//! `twin compare`: a hardware record against the twin.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde_json::json;

use twin::identify::compare::{self, AxisComparison};
use twin::identify::design::{self, Design};
use twin::identify::{self, Identification, PARAMETERS, Problem};
use twin::model::RigModel;
use twin::output::run_dir::RunDir;
use twin::record::{self, AXES, CaptureToml};
use twin::scenario::Scenario;
use twin::study::{self, StudyError};

pub fn compare_cmd(
    model: &RigModel,
    record_path: &Path,
    scenario_path: &Path,
    map: Option<PathBuf>,
    out: &Path,
    plots: bool,
    rrd: Option<PathBuf>,
) -> Result<()> {
    let scenario = Scenario::load(scenario_path)?;
    let capture = match &map {
        Some(file) => CaptureToml::load(file).map_err(anyhow::Error::msg)?,
        None => scenario.capture.clone().unwrap_or_default(),
    };
    let channels = record::load(record_path, &capture)?;
    let mut run = RunDir::begin(out)?;
    let context = || {
        format!(
            "{} against {}",
            record_path.display(),
            scenario_path.display()
        )
    };
    let c = compare::compare(model, &scenario, &channels, 10.0).with_context(context)?;

    // 3. Identify.
    let target = run.target().join(IDENTIFY_FILE);
    let (problem, ident, designed) =
        identified(model, &scenario, scenario_path, &channels, &c, &target)
            .with_context(context)?;
    // The fitted twin at the comparison's samples, for the files and figures.
    let overlap: Vec<f64> = c.rows.iter().map(|r| r.0 + c.offset_s).collect();
    let fitted = problem
        .predict(&ident.theta, &overlap)
        .with_context(context)?;

    // 5. Learn: the overlay, and the fitted scenario it makes.
    run.write(
        "fitted.toml",
        &ident.overlay(
            &problem,
            &channels.source,
            &scenario_path.display().to_string(),
        ),
    )?;
    let fitted_scenario = Scenario::load_with(scenario_path, &[run.path().join("fitted.toml")])?;
    // 4. Explain: the fitted twin's budget beside what the record leaves.
    let fitted_study = study::run(model, &fitted_scenario, 10.0, study::Options::default())
        .context("the fitted twin's error budget")?;
    let spec = scenario.sensor.as_ref().context("no [sensor]")?;
    let noise = identify::predicted_noise(spec, c.record_rate_hz, scenario.simulation.dt_s);
    let noise_rms: [f64; 6] = std::array::from_fn(|k| noise[k].sigma);
    let budget = fitted_study
        .budget
        .as_ref()
        .context("the fitted twin's budget")?;
    let explanation = compare::explain(&c, budget, &ident, &noise_rms, c.record_rate_hz);

    // 6. Advise: the test that determines what this record does not.
    let advice = if ident.unidentified.is_empty() && ident.degenerate.is_empty() {
        None
    } else {
        let d = designed.context("designing the identification test")?;
        run.write(IDENTIFY_FILE, &d.text)?;
        Some(d)
    };

    run.write("aligned.csv", &aligned_csv(&c, &fitted))?;
    if plots {
        let figures = twin::output::plots::compare_figures(&c, &fitted, &scenario.name);
        super::write_figures(&mut run, &figures, std::io::stdout())?;
    }
    if let Some(file) = &rrd {
        let path = run.locate(file);
        write_recording(&path, &scenario, &c, &fitted, &explanation)?;
    }
    let report = compare_json(
        &channels,
        &scenario,
        &c,
        &ident,
        &explanation,
        advice.as_ref(),
    );
    run.write(
        "compare.json",
        &serde_json::to_string_pretty(&report).unwrap_or_default(),
    )?;
    let written = run.finish(json!({
        "command": "compare",
        "twin_version": env!("CARGO_PKG_VERSION"),
    }))?;
    println!("{}", c.search.sentence());
    print_summary(&channels, &scenario, &c, &problem, &ident, &explanation);
    if let Some(d) = &advice {
        println!(
            "this record leaves {} direction(s) undetermined and {} pair(s) degenerate: {} in {} is the test that determines them ({})",
            ident.unidentified.len(),
            ident.degenerate.len(),
            IDENTIFY_FILE,
            written.display(),
            if d.meets_tolerances {
                "its bound meets every tolerance"
            } else {
                "its bound does not meet every tolerance; see compare.json advice"
            }
        );
    }
    println!("wrote {}", written.display());
    Ok(())
}

/// The rig's unknowns from the record (`c` its comparison), and the identification
/// test's design, which does not depend on the record: designed beside the
/// identification (whose descent leaves a core idle at times), to be written at
/// `target` only where the record leaves something open.
fn identified<'a>(
    model: &'a RigModel,
    scenario: &Scenario,
    scenario_path: &Path,
    channels: &record::SensorChannels,
    c: &compare::Comparison,
    target: &Path,
) -> Result<(Problem<'a>, Identification, Result<Design, StudyError>)> {
    let data = compare::record_data(channels, scenario)?;
    let stretch = (scenario.controller.actual_interval_s
        / scenario.controller.planning_interval_s())
    .max(1.0);
    let problem = Problem::new(
        model,
        scenario,
        scenario.profile.duration_s * stretch * 1.02 + 0.1,
    )?
    .reading_encoders(data.encoders.iter().map(|e| e.joint).collect());
    let (ident, designed) = rayon::join(
        || identify::identify(&problem, &data, &c.search.best()),
        || design::design(model, scenario_path, target),
    );
    Ok((problem, ident?, designed))
}

/// `twin design-test SCENARIO --out DIR`: the identification test of the scenario's
/// rig, written to DIR/identify.toml, its bound printed and in DIR/report.json.
pub fn design_test_cmd(model: &RigModel, scenario_path: &Path, out: &Path) -> Result<()> {
    let mut run = RunDir::begin(out)?;
    let target = run.target().join(IDENTIFY_FILE);
    let d = design::design(model, scenario_path, &target)
        .with_context(|| scenario_path.display().to_string())?;
    run.write(IDENTIFY_FILE, &d.text)?;
    let written = run.finish(json!({
        "command": "design-test",
        "twin_version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario_path.display().to_string(),
        "design": design_json(&d, IDENTIFY_FILE),
    }))?;
    println!(
        "{}: {} s, each channel at its own frequency (rad/s: {}), amplitudes {:.0} % of {} mm/s² and {} °/s; its record would determine (1σ, from the bound):",
        target.display(),
        d.duration_s,
        d.omega_rad_s.map(|w| format!("{w:.3}")).join(", "),
        100.0 * d.amplitude_scale,
        design::ACCEL_MM_S2,
        design::RATE_DEG_S
    );
    println!("{:<28} {:>10} {:>10}", "parameter", "1σ", "tolerance");
    for (p, s) in PARAMETERS.iter().zip(&d.sigma) {
        let tolerance = p.tolerance_si * p.per_si;
        println!(
            "{:<28} {:>10.4} {:>10.4}{}",
            p.key,
            s,
            tolerance,
            if s * design::SIGMAS_WITHIN_TOLERANCE <= tolerance {
                ""
            } else {
                "  beyond a third of the tolerance"
            }
        );
    }
    println!(
        "{}",
        if d.meets_tolerances {
            "every parameter's 3σ is within its tolerance"
        } else {
            "not every parameter's 3σ is within its tolerance even at the longest duration tried"
        }
    );
    println!("wrote {}", written.display());
    Ok(())
}

/// The rerun recording: per axis the record beside the twin as assumed and as fitted,
/// the residual, and the sentences.
fn write_recording(
    path: &Path,
    scenario: &Scenario,
    c: &compare::Comparison,
    fitted: &[Vec<f64>],
    explanation: &[compare::AxisExplanation],
) -> Result<()> {
    let times: Vec<f64> = c.rows.iter().map(|r| r.0).collect();
    let record: [Vec<f64>; 6] = std::array::from_fn(|k| c.rows.iter().map(|r| r.1[k]).collect());
    let twin_before: [Vec<f64>; 6] =
        std::array::from_fn(|k| c.rows.iter().map(|r| r.2[k]).collect());
    let residual: [Vec<f64>; 6] = std::array::from_fn(|k| {
        record[k]
            .iter()
            .zip(&fitted[k])
            .map(|(a, b)| a - b)
            .collect()
    });
    let fitted: [Vec<f64>; 6] = std::array::from_fn(|k| fitted[k].clone());
    twin::output::recording::write_compare(
        path,
        scenario,
        &times,
        &[
            ("record", [80, 160, 255], &record),
            ("twin as assumed", [150, 150, 150], &twin_before),
            ("twin fitted", [255, 190, 0], &fitted),
        ],
        &residual,
        explanation
            .iter()
            .map(|e| format!("- {}\n", e.sentence))
            .collect(),
    )?;
    Ok(())
}

/// `compare.json`: every number of the comparison, the identification, the
/// explanation and the advice.
fn compare_json(
    channels: &record::SensorChannels,
    scenario: &Scenario,
    c: &compare::Comparison,
    ident: &Identification,
    explanation: &[compare::AxisExplanation],
    advice: Option<&Design>,
) -> serde_json::Value {
    json!({
        "twin_version": env!("CARGO_PKG_VERSION"),
        "record": {
            "file": channels.source,
            "format": format!("{:?}", channels.format),
            "channels": AXES.iter().zip(&channels.axes).map(|(a, (name, units, _))| (a.to_string(), json!({"channel": name, "units": format!("{units:?}")}))).collect::<serde_json::Map<_, _>>(),
            "sample_rate_hz": c.record_rate_hz,
            "samples": c.record_samples,
        },
        "scenario": scenario.name,
        "twin_rate_hz": c.twin_rate_hz,
        "alignment": {
            "offset_s": c.offset_s,
            "overlap_command_s": [c.overlap_s.0, c.overlap_s.1],
            "overlap_samples": c.overlap_samples,
            "rest_samples": c.rest_samples,
            "search": {
                "clocks": c.search.clocks,
                "span_fraction": twin::identify::search::SPAN,
                "start": minimum_json(&c.search.best()),
                "minima": c.search.minima.iter().map(minimum_json).collect::<Vec<_>>(),
                "chi2_spread": c.search.chi2_spread,
                "close": c.search.close().iter().map(minimum_json).collect::<Vec<_>>(),
                "sentence": c.search.sentence(),
            },
        },
        "vs_twin": per_axis(&c.vs_twin),
        "vs_thesis": per_axis(&c.vs_thesis),
        "joints": c.joints.iter().map(|j| (j.joint.to_string(), serde_json::to_value(j).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
        "identification": identification_json(ident),
        "explanation": AXES.iter().zip(explanation).map(|(a, e)| (a.to_string(), serde_json::to_value(e).unwrap_or_default())).collect::<serde_json::Map<_, _>>(),
        "advice": advice.map(|d| design_json(d, IDENTIFY_FILE)),
    })
}

fn minimum_json(m: &twin::identify::search::Minimum) -> serde_json::Value {
    json!({"interval_ms": m.interval_s * 1e3, "offset_s": m.offset_s, "chi2": m.chi2})
}

/// The identification test `twin compare` writes where the record leaves unknowns.
const IDENTIFY_FILE: &str = "identify.toml";

fn per_axis(v: &[AxisComparison]) -> serde_json::Map<String, serde_json::Value> {
    AXES.iter()
        .zip(v)
        .map(|(a, x)| (a.to_string(), serde_json::to_value(x).unwrap_or_default()))
        .collect()
}

/// `values` keyed by `channels`' names.
fn per_channel<T: serde::Serialize>(
    channels: &[&str],
    values: &[T],
) -> serde_json::Map<String, serde_json::Value> {
    channels
        .iter()
        .zip(values)
        .map(|(c, v)| (c.to_string(), json!(v)))
        .collect()
}

/// `compare.json`'s `identification`: per channel keyed by the sensor's axes and the
/// encoders' joints.
fn identification_json(ident: &Identification) -> serde_json::Value {
    let channels: Vec<&str> = AXES
        .iter()
        .copied()
        .chain(ident.encoders.iter().map(|e| record::JOINTS[e.joint]))
        .collect();
    let params: serde_json::Map<_, _> = ident
        .estimates
        .iter()
        .map(|e| {
            (
                e.key.to_string(),
                serde_json::to_value(e).unwrap_or_default(),
            )
        })
        .collect();
    json!({
        "parameters": params,
        "not_identifiable": ident.unidentified,
        "degenerate_pairs": ident.degenerate,
        "noise": per_channel(&channels, &ident.noise),
        "rms_before": per_channel(&channels, &ident.rms_before),
        "rms_after": per_channel(&channels, &ident.rms_after),
        "encoder_counts": ident.encoders.iter().map(|e| (record::JOINTS[e.joint].to_string(), json!(e.resolution))).collect::<serde_json::Map<_, _>>(),
        "chi2_per_dof": ident.chi2_per_dof,
        "chi2_per_dof_at_rest": ident.chi2_per_dof_at_rest,
        "rest_noise": ident.rest_noise.as_ref().map(|noise| per_channel(&channels, noise)),
        "model_error": ident.estimates.iter().flat_map(|e| e.model_error()).collect::<Vec<_>>(),
        "evaluations": [ident.evaluations.0, ident.evaluations.1],
        "physics_runs": ident.physics.0,
        "physics_wall_s": ident.physics.1,
        "wall_s": ident.wall_s,
    })
}

/// A designed identification test in JSON: the file, its frequencies, its bound.
pub fn design_json(d: &Design, file: &str) -> serde_json::Value {
    json!({
        "file": file,
        "duration_s": d.duration_s,
        "omega_rad_s": d.omega_rad_s,
        "amplitude_scale": d.amplitude_scale,
        "meets_tolerances": d.meets_tolerances,
        "bound": PARAMETERS.iter().zip(&d.sigma).map(|(p, s)| (p.key.to_string(), json!({"sigma": s, "tolerance": p.tolerance_si * p.per_si, "unit": p.unit}))).collect::<serde_json::Map<_, _>>(),
        "not_identifiable": d.unidentified,
    })
}

fn print_summary(
    channels: &record::SensorChannels,
    scenario: &Scenario,
    c: &compare::Comparison,
    problem: &Problem,
    ident: &Identification,
    explanation: &[compare::AxisExplanation],
) {
    println!(
        "{} ({:?}, {} samples at {:.1} Hz) against the twin's {} ({} Hz): the command starts at {:.4} s of the record; {} samples overlap it",
        channels.source,
        channels.format,
        c.record_samples,
        c.record_rate_hz,
        scenario.name,
        c.twin_rate_hz,
        c.offset_s,
        c.overlap_samples
    );
    println!(
        "{:<4} {:>12} {:>10} {:>10} {:>9}   {:>12} {:>10}   {:>12}",
        "axis", "RMS vs twin", "corr", "amp ratio", "lag deg", "RMS vs 6.x", "corr", "RMS fitted"
    );
    for (k, axis) in AXES.iter().enumerate() {
        let (t, h) = (&c.vs_twin[k], &c.vs_thesis[k]);
        println!(
            "{axis:<4} {:>12.4e} {:>10.4} {:>10.4} {:>9.3}   {:>12.4e} {:>10.4}   {:>12.4e}",
            t.rms_error,
            t.correlation,
            t.amplitude_ratio,
            t.phase_lag_deg,
            h.rms_error,
            h.correlation,
            ident.rms_after[k]
        );
    }
    for j in &c.joints {
        let (scale, unit) = if j.joint.ends_with("prismatic") {
            (1e3, "mm")
        } else {
            (180.0 / std::f64::consts::PI, "°")
        };
        println!(
            "{} ({:?} `{}`): RMS {:.4} {unit} from the twin's (correlation {:.4}), {:.4} {unit} from the card's set-point",
            j.joint,
            j.kind,
            j.channel,
            j.rms_vs_twin * scale,
            j.correlation,
            j.rms_vs_setpoint * scale
        );
    }
    print_identification(problem, ident);
    for e in explanation {
        println!("{}", e.sentence);
    }
}

/// The identification's table, what it leaves open, its χ², the encoders' fit and the
/// model's error.
fn print_identification(problem: &Problem, ident: &Identification) {
    println!(
        "identified ({} physics runs, {:.1} s of {:.1} s):",
        ident.physics.0, ident.physics.1, ident.wall_s
    );
    println!(
        "{:<28} {:>12} {:>12} {:>10} {:>10} {:>10} {:>10}",
        "parameter", "assumed", "fitted", "1σ", "1σ held", "model", "tolerance"
    );
    for (i, e) in ident.estimates.iter().enumerate() {
        // A parameter that does not act on the rig has no σ to show.
        let sigma = |s: f64| {
            if e.applies {
                significant(s)
            } else {
                "—".into()
            }
        };
        println!(
            "{:<28} {:>12.5} {:>12.5} {:>10} {:>10} {:>10} {:>10.4}{}",
            e.key,
            e.assumed,
            e.fitted,
            sigma(e.sigma),
            sigma(e.sigma_held),
            sigma(e.sigma_model),
            e.tolerance,
            match (e.identifiable, problem.why_not_fitted(i)) {
                (true, _) => String::new(),
                (false, None) => "  not identifiable: kept as assumed".into(),
                (false, Some(why)) => format!("  not fitted: {why}"),
            }
        );
    }
    for u in &ident.unidentified {
        let along: Vec<String> = u
            .along
            .iter()
            .map(|(k, w)| format!("{w:+.2} {k}"))
            .collect();
        println!(
            "not identifiable (σ {:.0} tolerances): {}",
            u.sigma_tolerances,
            along.join(" ")
        );
    }
    for d in &ident.degenerate {
        println!(
            "degenerate: {} and {} correlate {:+.4}",
            d.pair.0, d.pair.1, d.correlation
        );
    }
    match ident.chi2_per_dof_at_rest {
        Some(chi2) => println!(
            "χ²/dof {:.3} against the noise the record has at rest before the move ({:.3} against its own residual's)",
            chi2, ident.chi2_per_dof
        ),
        None => println!(
            "χ²/dof {:.3} against the residual's own noise (the record has no rest before the move to judge it by)",
            ident.chi2_per_dof
        ),
    }
    for (k, e) in ident.encoders.iter().enumerate() {
        let (per_unit, unit) = if record::JOINTS[e.joint].ends_with("prismatic") {
            (1e6, "µm")
        } else {
            (1e3 * 180.0 / std::f64::consts::PI, "mdeg")
        };
        println!(
            "{} encoder: the fitted twin follows its log to {} {unit} RMS (its count {} {unit})",
            record::JOINTS[e.joint],
            significant(ident.rms_after[6 + k] * per_unit),
            significant(e.resolution * per_unit),
        );
    }
    for sentence in ident.estimates.iter().flat_map(|e| e.model_error()) {
        println!("model error: {sentence}");
    }
}

/// `aligned.csv`: per overlap sample the command time, the record, the twin as
/// assumed, eq. 6.x and the fitted twin.
fn aligned_csv(c: &compare::Comparison, fitted: &[Vec<f64>]) -> String {
    let mut out = String::from("time_s");
    for prefix in ["record", "twin", "thesis", "fitted"] {
        for (k, axis) in AXES.iter().enumerate() {
            out += &format!(",{prefix}_{axis}_{}", if k < 3 { "m_s2" } else { "rad_s" });
        }
    }
    out.push('\n');
    for (k, (t, rec, twin, thesis)) in c.rows.iter().enumerate() {
        out += &format!("{t:.6}");
        for v in rec.iter().chain(twin).chain(thesis) {
            out += &format!(",{v:.6e}");
        }
        for axis in fitted {
            out += &format!(",{:.6e}", axis[k]);
        }
        out.push('\n');
    }
    out
}

/// `x` to three significant digits: fixed where that is short, else in e-notation.
fn significant(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return format!("{x}");
    }
    let magnitude = x.abs().log10().floor() as i32;
    if (-3..5).contains(&magnitude) {
        format!("{x:.*}", (2 - magnitude).max(0) as usize)
    } else {
        format!("{x:.2e}")
    }
}
