//! Chapter 6's regressions: Fig. 6.1, the single-axis tests (amplitude, and the lag per
//! period the card's 10.12 ms clock causes), and Fig. 6.2, the mixed six-axis test and
//! its error budget.

use std::f64::consts::PI;

use super::rows::{Row, Verdict};
use crate::model::RigModel;

/// The single-axis tests of Fig. 6.1 (DIGEST §7), one scenario each.
pub const FIG_6_1_SCENARIOS: [(&str, &str); 6] = [
    ("Fig. 6.1(a)", "fig6_1a_px"),
    ("Fig. 6.1(b)", "fig6_1b_py"),
    ("Fig. 6.1(c)", "fig6_1c_pz"),
    ("Fig. 6.1(d)", "fig6_1d_roll"),
    ("Fig. 6.1(e)", "fig6_1e_pitch"),
    ("Fig. 6.1(f)", "fig6_1f_yaw"),
];

/// The thesis's figure for the lag the slow card adds each period (deg, §6.1).
pub const THESIS_LAG_PER_PERIOD_DEG: &str = "4.26";
/// How closely the lag derived from the simulation must match 2π(T_actual/T_commanded − 1).
pub const LAG_TOLERANCE_DEG: f64 = 0.05;
/// How closely the simulated amplitude ratio of Fig. 6.1 must match the servos' closed
/// loop linearised at the start pose ([`crate::pipeline::feedforward::servo_response`]):
/// what the linearisation leaves out (gravity's stiffness, the start's transient in the
/// fit, the card's interpolation, the rig's nonlinearity at 5°) is below it (measured:
/// 0.0014 at most, on roll and pitch; 0.0001–0.001 on the translations and yaw).
pub const AMPLITUDE_VS_LOOP: f64 = 0.002;

/// What a single-axis run shows: the phase the simulated encoder loses per period of
/// its own motion against the command, and the plate's amplitude against the command's.
#[derive(Clone, Debug)]
pub struct SingleAxisResult {
    /// Phase lost per played period, from the simulation (deg).
    pub lag_per_period_deg: f64,
    /// 2π(T_actual/T_commanded − 1) (deg).
    pub expected_lag_deg: f64,
    /// Plate oscillation amplitude over commanded amplitude, in the moving coordinate.
    pub amplitude_ratio: f64,
    /// The same ratio from the servos' closed loop linearised at the start pose
    /// ([`crate::pipeline::feedforward::servo_response`]) at the played frequency.
    pub predicted_amplitude_ratio: f64,
    /// The encoder the lag was read from.
    pub joint: String,
}

/// [`crate::study::fit_sinusoid`] over `(t, y)` pairs.
pub(super) fn fit_sinusoid(samples: &[(f64, f64)], omega: f64) -> (f64, f64) {
    let (t, y): (Vec<f64>, Vec<f64>) = samples.iter().copied().unzip();
    crate::study::fit_sinusoid(&t, &y, omega)
}

/// Runs one single-axis scenario on the physics twin and reads the lag period by period:
/// in consecutive windows one played period long, the encoder with the largest motion is
/// fitted with the command's frequency; the phase grows by the lag per period.
pub fn single_axis(
    model: &RigModel,
    scenario: &crate::scenario::Scenario,
) -> Result<SingleAxisResult, String> {
    use crate::physics;
    use crate::pipeline::{profile, setpoints};
    const OMEGA: f64 = 10.0;
    let trajectory =
        profile::integrate(&scenario.profile, &model.geometry.home).map_err(|e| e.to_string())?;
    let plan = setpoints::plan(
        model,
        &trajectory,
        scenario.controller.planning_interval_s(),
    );
    if let Some(v) = plan.violations.first() {
        return Err(v.to_string());
    }
    let card = scenario.card(model, &trajectory, &plan.setpoints);
    let mut rig = physics::SimRig::new(model, &trajectory.samples[0].pose, scenario.simulation)
        .map_err(|e| e.to_string())?;
    let run = physics::simulate(&mut rig, &card, card.duration_s());
    if let Some(e) = run.error {
        return Err(e.to_string());
    }
    // The encoder that moves most, angles weighed by the plate radius.
    let weight = |c: usize| {
        if c < 3 {
            1.0
        } else {
            model.geometry.characteristic_length_m
        }
    };
    let joint = (0..6)
        .max_by(|&a, &b| {
            let amp = |c: usize| {
                run.samples
                    .iter()
                    .map(|s| s.report.position[c].abs() * weight(c))
                    .fold(0.0, f64::max)
            };
            amp(a).total_cmp(&amp(b))
        })
        .unwrap_or(0);
    // How much slower than planned the card plays: 10.12/10, or 1 for a re-timed table.
    let stretch = scenario.controller.actual_interval_s / scenario.controller.planning_interval_s();
    let played_period = 2.0 * PI / OMEGA * stretch;
    let windows = (card.duration_s() / played_period).floor() as usize;
    let mut phases = Vec::new();
    for w in 0..windows {
        let (from, to) = (w as f64 * played_period, (w + 1) as f64 * played_period);
        let window: Vec<(f64, f64)> = run
            .samples
            .iter()
            .filter(|s| s.time_s >= from && s.time_s < to)
            .map(|s| (s.time_s, s.report.position[joint]))
            .collect();
        phases.push(fit_sinusoid(&window, OMEGA).1);
    }
    let mut increments: Vec<f64> = phases
        .windows(2)
        .map(|p| (p[1] - p[0]).rem_euclid(2.0 * PI))
        .collect();
    // Phases wrap: an increment near 2π is a small negative one.
    for d in &mut increments {
        if *d > PI {
            *d -= 2.0 * PI;
        }
    }
    // The first period carries the start-up transient of the servos.
    let used = &increments[increments.len().min(1)..];
    let lag = used.iter().sum::<f64>() / used.len().max(1) as f64;
    // Amplitude: the moving pose coordinate, simulated plate against the command.
    let coordinate = (0..6)
        .max_by(|&a, &b| {
            let spread = |c: usize| {
                trajectory
                    .samples
                    .iter()
                    .map(|s| (s.pose.to_vector()[c] - model.geometry.home.to_vector()[c]).abs())
                    .fold(0.0, f64::max)
            };
            spread(a).total_cmp(&spread(b))
        })
        .unwrap_or(0);
    let command: Vec<(f64, f64)> = trajectory
        .samples
        .iter()
        .map(|s| (s.time_s, s.pose.to_vector()[coordinate]))
        .collect();
    let played: Vec<(f64, f64)> = run
        .samples
        .iter()
        .map(|s| (s.time_s / stretch, s.plate.to_vector()[coordinate]))
        .collect();
    let amplitude_ratio = fit_sinusoid(&played, OMEGA).0 / fit_sinusoid(&command, OMEGA).0;
    let response = crate::pipeline::feedforward::servo_response(
        model,
        &trajectory.samples[0].pose,
        &scenario.simulation.gains.per_actuator(),
        OMEGA / stretch,
    )
    .ok_or("the start pose is singular")?;
    Ok(SingleAxisResult {
        predicted_amplitude_ratio: response[(coordinate, coordinate)].norm(),
        lag_per_period_deg: lag.to_degrees(),
        expected_lag_deg: (2.0 * PI * (stretch - 1.0)).to_degrees(),
        amplitude_ratio,
        joint: plan.setpoints.joints[joint].clone(),
    })
}

/// The Fig. 6.1 rows: for each single-axis scenario in `scenarios_dir`, the lag per
/// period derived from the simulation against 2π(10.12/10 − 1), and the amplitude ratio;
/// plus a control run of Fig. 6.1(a) with the card at its commanded 10.00 ms, which must
/// show no lag.
pub fn chapter6_single_axis(
    model: &RigModel,
    scenarios_dir: &std::path::Path,
) -> Result<Vec<Row>, String> {
    use crate::scenario::Scenario;
    let mut rows = Vec::new();
    for (k, (figure, name)) in FIG_6_1_SCENARIOS.iter().enumerate() {
        let path = scenarios_dir.join(format!("{name}.toml"));
        let mut scenario = Scenario::load(&path).map_err(|e| e.to_string())?;
        let r = single_axis(model, &scenario).map_err(|e| format!("{}: {e}", path.display()))?;
        let consistent = (r.lag_per_period_deg - r.expected_lag_deg).abs() <= LAG_TOLERANCE_DEG;
        rows.push(Row {
            figure: format!("{figure}, (g–i)"),
            quantity: format!("{name} lag per period, encoder {} (deg)", r.joint),
            thesis: THESIS_LAG_PER_PERIOD_DEG.into(),
            twin: format!("{:.3}", r.lag_per_period_deg),
            deviation: format!("{:+.3} (2π(10.12/10 − 1) = {:.3})", r.lag_per_period_deg - 4.26, r.expected_lag_deg),
            verdict: if consistent { Verdict::DocumentedDeviation } else { Verdict::Fail },
            reason: if consistent {
                "the thesis counts a 628 ms period as 62 whole points (7.44 ms late); the card's stretch gives 2π(10.12/10 − 1) per period".into()
            } else {
                format!("the simulated lag is not 2π(10.12/10 − 1) = {:.3}° within ±{LAG_TOLERANCE_DEG}°", r.expected_lag_deg)
            },
        });
        let off = r.amplitude_ratio - r.predicted_amplitude_ratio;
        let loop_holds = off.abs() <= AMPLITUDE_VS_LOOP;
        rows.push(Row {
            figure: figure.to_string(),
            quantity: format!("{name} plate amplitude / command"),
            thesis: "falls short".into(),
            twin: format!("{:.4}", r.amplitude_ratio),
            deviation: format!(
                "{:+.2} % (the servo loop linearised: {:+.2} %, within ±{:.2} %)",
                (r.amplitude_ratio - 1.0) * 100.0,
                (r.predicted_amplitude_ratio - 1.0) * 100.0,
                AMPLITUDE_VS_LOOP * 100.0
            ),
            verdict: match (loop_holds, r.amplitude_ratio < 1.0) {
                (false, _) => Verdict::Fail,
                (true, true) => Verdict::Pass,
                (true, false) => Verdict::DocumentedDeviation,
            },
            reason: if !loop_holds {
                format!(
                    "the simulated amplitude is not the servo loop's linearised response {:.4} within ±{AMPLITUDE_VS_LOOP}",
                    r.predicted_amplitude_ratio
                )
            } else if r.amplitude_ratio < 1.0 {
                String::new()
            } else {
                "the twin's servos are ideal PD loops (no friction, backlash or current limit): at 10 rad/s the loop on the rig's inertia amplifies, |(Kp + jωKd)/(Kp − ω²M + jωKd)| > 1, instead of falling short".into()
            },
        });
        if k == 0 {
            scenario.controller.actual_interval_s = scenario.controller.contour_interval_s;
            let control = single_axis(model, &scenario)?;
            rows.push(Row {
                figure: figure.to_string(),
                quantity: format!("{name} lag per period with the card at 10.00 ms (deg)"),
                thesis: "0 (no stretch)".into(),
                twin: format!("{:.3}", control.lag_per_period_deg),
                deviation: format!("{:+.3}", control.lag_per_period_deg),
                verdict: if control.lag_per_period_deg.abs() <= LAG_TOLERANCE_DEG {
                    Verdict::Pass
                } else {
                    Verdict::Fail
                },
                reason: String::new(),
            });
            rows.push(retimed_row(model, scenarios_dir, figure, name)?);
        }
    }
    Ok(rows)
}

/// The Fig. 6.1(a) row of the corrected procedure: `<name>_corrected.toml`, the table
/// re-timed for the card's 10.12 ms, shows no lag per period.
pub(super) fn retimed_row(
    model: &RigModel,
    scenarios_dir: &std::path::Path,
    figure: &str,
    name: &str,
) -> Result<Row, String> {
    let path = scenarios_dir.join(format!("{name}_corrected.toml"));
    let scenario = crate::scenario::Scenario::load(&path).map_err(|e| e.to_string())?;
    let r = single_axis(model, &scenario).map_err(|e| format!("{}: {e}", path.display()))?;
    let ok = r.lag_per_period_deg.abs() <= LAG_TOLERANCE_DEG;
    Ok(Row {
        figure: format!("{figure}, corrected"),
        quantity: format!("{name}_corrected lag per period, table re-timed (deg)"),
        thesis: format!("{THESIS_LAG_PER_PERIOD_DEG} (not re-timed)"),
        twin: format!("{:.3}", r.lag_per_period_deg),
        deviation: format!("{:+.3}", r.lag_per_period_deg),
        verdict: if ok { Verdict::Pass } else { Verdict::Fail },
        reason: if ok {
            String::new()
        } else {
            format!(
                "expected at most ±{LAG_TOLERANCE_DEG}° with the table re-timed for the card's interval"
            )
        },
    })
}

/// Fig. 6.2(a)–(f): the mixed six-axis test, one figure per sensor axis.
pub const FIG_6_2: [&str; 6] = [
    "Fig. 6.2(a)",
    "Fig. 6.2(b)",
    "Fig. 6.2(c)",
    "Fig. 6.2(d)",
    "Fig. 6.2(e)",
    "Fig. 6.2(f)",
];
/// "The angular rates agree well" (§6.2): the record's correlation with eq. 6.1 at least this.
pub const RATE_CORRELATION: f64 = 0.95;
/// ... and its amplitude within this fraction of eq. 6.1's.
pub const RATE_AMPLITUDE: f64 = 0.10;
/// "Ax and Ay show large errors": RMS error against eq. 6.2 at least this fraction of
/// eq. 6.2's own RMS.
pub const LARGE_ERROR_FRACTION: f64 = 0.25;
/// "Az much smaller": Az's relative error at most this fraction of the smaller of Ax's and Ay's.
pub const SMALLER_FRACTION: f64 = 0.5;
/// The budget explains an axis's error when its dominant source alone carries at least
/// this fraction of the error's RMS.
pub const EXPLAINED_FRACTION: f64 = 0.5;

/// The Fig. 6.2 rows from a study of `scenarios_dir/mixed6.toml`: the thesis's
/// observation (rates close to eq. 6.1; Ax and Ay far from eq. 6.2, Az much closer)
/// reproduced from the simulation, and the large errors explained by the budget.
pub fn chapter6_mixed(
    model: &RigModel,
    scenarios_dir: &std::path::Path,
) -> Result<Vec<Row>, String> {
    let path = scenarios_dir.join("mixed6.toml");
    let scenario = crate::scenario::Scenario::load(&path).map_err(|e| e.to_string())?;
    let study = crate::study::run(model, &scenario, 10.0, crate::study::Options::default())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(mixed_rows(&study))
}

/// The Fig. 6.2 rows of a mixed six-axis study.
pub fn mixed_rows(study: &crate::study::Study) -> Vec<Row> {
    use crate::study::AXES;
    let relative = |c: usize| study.axes[c].rms_error_vs_thesis / study.axes[c].rms_thesis;
    let verdict = |ok: bool| if ok { Verdict::Pass } else { Verdict::Fail };
    let mut rows = Vec::new();
    for c in 3..6 {
        let a = &study.axes[c];
        let ok = a.correlation_vs_thesis >= RATE_CORRELATION
            && (a.amplitude_ratio - 1.0).abs() <= RATE_AMPLITUDE;
        rows.push(Row {
            figure: FIG_6_2[c].into(),
            quantity: format!("{} against eq. 6.1: correlation, amplitude ratio", AXES[c]),
            thesis: "agree well".into(),
            twin: format!("{:.4}, {:.4}", a.correlation_vs_thesis, a.amplitude_ratio),
            deviation: format!("RMS error {:.1} % of the signal", 100.0 * relative(c)),
            verdict: verdict(ok),
            reason: if ok {
                String::new()
            } else {
                format!(
                    "expected correlation ≥ {RATE_CORRELATION} and amplitude within ±{:.0} %",
                    RATE_AMPLITUDE * 100.0
                )
            },
        });
    }
    for c in 0..2 {
        let ok = relative(c) >= LARGE_ERROR_FRACTION;
        rows.push(Row {
            figure: FIG_6_2[c].into(),
            quantity: format!("{} RMS error against eq. 6.2 / its RMS", AXES[c]),
            thesis: "large".into(),
            twin: format!("{:.1} %", 100.0 * relative(c)),
            deviation: format!("{:.4} m/s² RMS", study.axes[c].rms_error_vs_thesis),
            verdict: verdict(ok),
            reason: if ok {
                String::new()
            } else {
                format!("expected at least {:.0} %", LARGE_ERROR_FRACTION * 100.0)
            },
        });
    }
    let az = relative(2);
    let smaller = relative(0).min(relative(1));
    rows.push(Row {
        figure: FIG_6_2[2].into(),
        quantity: "az RMS error against eq. 6.2 / its RMS".into(),
        thesis: "much smaller than Ax, Ay".into(),
        twin: format!("{:.1} %", 100.0 * az),
        deviation: format!("{:.2} of the smaller of Ax, Ay", az / smaller),
        verdict: verdict(az <= SMALLER_FRACTION * smaller),
        reason: if az <= SMALLER_FRACTION * smaller {
            String::new()
        } else {
            format!("expected at most {SMALLER_FRACTION} of theirs")
        },
    });
    let Some(budget) = &study.budget else {
        return rows;
    };
    for c in 0..3 {
        let source = budget.dominant(c);
        let share = budget.contributions[source as usize][c] / budget.total[c];
        let ok = share >= EXPLAINED_FRACTION;
        rows.push(Row {
            figure: FIG_6_2[c].into(),
            quantity: format!("{} error's dominant source (error budget)", AXES[c]),
            thesis: if c < 2 {
                "unexplained (suspects offset mounting)"
            } else {
                "—"
            }
            .into(),
            twin: source.key().into(),
            deviation: format!(
                "{:.3} of the {:.3} m/s² RMS error",
                budget.contributions[source as usize][c], budget.total[c]
            ),
            verdict: verdict(ok),
            reason: if ok {
                budget.conclusion(c)
            } else {
                format!(
                    "no source carries {:.0} % of the error: {}",
                    EXPLAINED_FRACTION * 100.0,
                    budget.conclusion(c)
                )
            },
        });
    }
    rows
}
