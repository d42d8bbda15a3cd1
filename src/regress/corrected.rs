//! The corrected procedure's regression: the mixed test with the fixes of the corrected
//! procedure turned on one after another, each row the error left.

use super::rows::{Row, Verdict};
use crate::model::RigModel;

/// The corrected procedure's promise: the error against the corrected expectation is the
/// sensor's own (noise, bias, scale, alignment) within this fraction on every axis.
pub const SENSOR_OWN_WITHIN: f64 = 0.10;
/// No fix may make an axis's error worse than the row before by more than this fraction
/// of it: the rows share the runs' seeds, so what is left between them is the fixes'
/// own interplay with the noise (measured: +0.3 % at most, the feed-forward's on wz).
pub const FIX_NOT_WORSE: f64 = 0.01;

/// The fixes of the corrected procedure, added in turn to the mixed test as the thesis
/// ran it (`mixed6.toml`) up to `mixed6_corrected.toml`: a label and what each changes.
pub const CORRECTIONS: [&str; 4] = [
    "against the corrected expectation",
    "+ table re-timed for 10.12 ms",
    "+ C² spline between points",
    "+ servos' model feed-forward",
];

/// The before/after table of the mixed test: the RMS error per axis against eq. 6.2 as
/// the thesis ran it, then against the corrected expectation with each fix of the
/// corrected procedure added in turn. The last row must leave the sensor's own error
/// within [`SENSOR_OWN_WITHIN`] on every axis.
pub fn corrected_mixed(
    model: &RigModel,
    scenarios_dir: &std::path::Path,
) -> Result<Vec<Row>, String> {
    use crate::pipeline::card::Interpolation;
    let path = scenarios_dir.join("mixed6.toml");
    let base = crate::scenario::Scenario::load(&path).map_err(|e| e.to_string())?;
    let study = |s: &crate::scenario::Scenario| {
        crate::study::run(model, s, 10.0, crate::study::Options::default())
            .map_err(|e| format!("{}: {e}", path.display()))
    };
    let axes = |v: &[f64; 6]| {
        format!(
            "{:.3} {:.3} {:.3} | {:.4} {:.4} {:.4}",
            v[0], v[1], v[2], v[3], v[4], v[5]
        )
    };
    let as_run = study(&base)?;
    let thesis: [f64; 6] = std::array::from_fn(|c| as_run.axes[c].rms_error_vs_thesis);
    let relative = |c: usize| thesis[c] / as_run.axes[c].rms_thesis;
    let large = (0..2).all(|c| relative(c) >= super::chapter6::LARGE_ERROR_FRACTION);
    let mut rows = vec![Row {
        figure: "Fig. 6.2, corrected".into(),
        quantity: "mixed6 RMS error vs eq. 6.2 as run (m/s² | rad/s)".into(),
        thesis: "large Ax, Ay".into(),
        twin: axes(&thesis),
        deviation: format!(
            "ax {:.0} %, ay {:.0} % of eq. 6.2's RMS (large: ≥ {:.0} %)",
            100.0 * relative(0),
            100.0 * relative(1),
            100.0 * super::chapter6::LARGE_ERROR_FRACTION
        ),
        verdict: if large { Verdict::Pass } else { Verdict::Fail },
        reason: if large {
            String::new()
        } else {
            format!(
                "expected ax and ay at least {:.0} % of eq. 6.2's RMS",
                100.0 * super::chapter6::LARGE_ERROR_FRACTION
            )
        },
    }];
    let mut scenario = base.clone();
    let mut before = thesis;
    for (k, label) in CORRECTIONS.iter().enumerate() {
        match k {
            1 => scenario.controller.retime = true,
            2 => scenario.controller.interpolation = Interpolation::C2Cubic,
            3 => scenario.controller.model_feedforward = true,
            _ => {}
        }
        let s = if k == 0 { &as_run } else { &study(&scenario)? };
        let budget = s.budget_vs_expected.as_ref().ok_or("no budget")?;
        rows.push(fix_row(
            label,
            budget,
            &before,
            k + 1 == CORRECTIONS.len(),
            &axes,
        ));
        before = budget.total;
    }
    Ok(rows)
}

/// The row of one fix: its error per axis, which must be no worse than the row
/// `before` beyond [`FIX_NOT_WORSE`], and for the `last` fix the sensor's own within
/// [`SENSOR_OWN_WITHIN`].
fn fix_row(
    label: &str,
    budget: &crate::study::Budget,
    before: &[f64; 6],
    last: bool,
    axes: &dyn Fn(&[f64; 6]) -> String,
) -> Row {
    let worse: Vec<&str> = (0..6)
        .filter(|&c| budget.total[c] > before[c] * (1.0 + FIX_NOT_WORSE))
        .map(|c| crate::study::AXES[c])
        .collect();
    let change = (0..6)
        .map(|c| budget.total[c] / before[c] - 1.0)
        .fold(f64::NEG_INFINITY, f64::max);
    let worst = (0..6)
        .map(|c| (budget.total[c] / budget.sensor_own[c] - 1.0).abs())
        .fold(0.0, f64::max);
    let own = !last || worst <= SENSOR_OWN_WITHIN;
    let ok = own && worse.is_empty();
    let mut reason = Vec::new();
    if !worse.is_empty() {
        reason.push(format!(
            "the fix made {} worse than the row before by more than {:.0} %",
            worse.join(", "),
            100.0 * FIX_NOT_WORSE
        ));
    }
    if !own {
        reason.push(format!(
            "with every fix the error should be the sensor's own within {:.0} %",
            100.0 * SENSOR_OWN_WITHIN
        ));
    }
    Row {
        figure: "Fig. 6.2, corrected".into(),
        quantity: format!("mixed6 RMS error {label}"),
        thesis: "—".into(),
        twin: axes(&budget.total),
        deviation: format!(
            "worst axis {:.2} × the sensor's own; against the row before {:+.1} % at most (≤ +{:.0} %)",
            1.0 + worst,
            100.0 * change,
            100.0 * FIX_NOT_WORSE
        ),
        verdict: if ok { Verdict::Pass } else { Verdict::Fail },
        reason: reason.join("; "),
    }
}
