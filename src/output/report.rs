//! What `twin scenario` writes: the DAQ record (`imu.csv`), the expected signals
//! (`expected.csv`) and the study with its error budget (`report.json`), the contract
//! for scripts that README.md lists.

use serde_json::{Map, Value, json};

use crate::scenario::Scenario;
use crate::study::{self, AXES, Source, Study};

fn join(values: &[f64]) -> String {
    values
        .iter()
        .map(|x| format!("{x:.9e}"))
        .collect::<Vec<_>>()
        .join(",")
}

/// `imu.csv`: what the DAQ recorded, in physical units (static 1 g included), then the
/// raw voltages.
pub fn imu_csv(study: &Study) -> String {
    let mut out = String::from(
        "time_s,ax_m_s2,ay_m_s2,az_m_s2,wx_rad_s,wy_rad_s,wz_rad_s,ax_v,ay_v,az_v,wx_v,wy_v,wz_v\n",
    );
    for r in &study.rows {
        out += &format!("{:.6},{},{}\n", r.time_s, join(&r.recorded), join(&r.volts));
    }
    out
}

/// `expected.csv`: the thesis's expectation (eqs. 6.2, 6.1) and full physics of the
/// command at the sensor point.
pub fn expected_csv(study: &Study) -> String {
    let mut out = String::from("time_s");
    for set in ["thesis", "physics"] {
        for (axis, unit) in AXES
            .iter()
            .zip(["m_s2", "m_s2", "m_s2", "rad_s", "rad_s", "rad_s"])
        {
            out += &format!(",{set}_{axis}_{unit}");
        }
    }
    out.push('\n');
    for r in &study.rows {
        out += &format!("{:.6},{},{}\n", r.time_s, join(&r.thesis), join(&r.physics));
    }
    out
}

/// `twin expected`'s table: what the sensor should read of the command on the DAQ's
/// time base, in physical units (gravity included) and in the DAQ's volts.
pub fn expected_daq_csv(rows: &[crate::study::ExpectedSample]) -> String {
    let mut out = String::from(
        "time_s,ax_m_s2,ay_m_s2,az_m_s2,wx_rad_s,wy_rad_s,wz_rad_s,ax_v,ay_v,az_v,wx_v,wy_v,wz_v\n",
    );
    for (t, values, volts) in rows {
        out += &format!("{t:.6},{},{}\n", join(values), join(volts));
    }
    out
}

/// Six values as a JSON object keyed by axis (`ax` … `wz`).
pub fn per_axis(values: &[f64; 6]) -> Value {
    Value::Object(
        AXES.iter()
            .zip(values)
            .map(|(a, v)| (a.to_string(), json!(v)))
            .collect(),
    )
}

/// `report.json`.
pub fn json(study: &Study, scenario: &Scenario) -> Value {
    let axes: Map<String, Value> = AXES
        .iter()
        .zip(&study.axes)
        .map(|(name, a)| {
            (
                name.to_string(),
                serde_json::to_value(a).unwrap_or_default(),
            )
        })
        .collect();
    let mut report = json!({
        "scenario": scenario.name,
        "seed": scenario.seed,
        "twin_version": env!("CARGO_PKG_VERSION"),
        "axes": axes,
        "fidelity": {
            "loop_closure_max_m": study.loop_closure_max_m,
            "plate_tracking_rms_m": study.plate_tracking_rms_m,
        },
        "timing": {
            "wall_s": study.wall_s,
            "runs": study.runs,
            "physics_steps": study.physics_steps,
            "physics_wall_s": study.physics_wall_s,
            "runs_summed_s": study.motions_summed_s,
            "record_steps": study.record_steps,
            "step_mean_us": study.physics_steps_wall_s * 1e6 / study.record_steps.max(1) as f64,
        },
    });
    if let Some(numerical) = &study.numerical_rms {
        report["fidelity"]["numerical_rms"] = per_axis(numerical);
        if let Some(spec) = &scenario.sensor {
            report["fidelity"]["numerical_above_noise"] = study
                .numerical_above_noise(spec)
                .iter()
                .map(|&c| crate::study::AXES[c])
                .collect();
        }
    }
    if let Some(b) = &study.budget {
        let budget: Map<String, Value> = Source::ALL
            .iter()
            .zip(&b.contributions)
            .map(|(s, c)| (s.key().to_string(), per_axis(c)))
            .collect();
        let dominant: Map<String, Value> = (0..6)
            .map(|c| (AXES[c].to_string(), json!(b.dominant(c).key())))
            .collect();
        let conclusion: Map<String, Value> = (0..6)
            .map(|c| (AXES[c].to_string(), json!(b.conclusion(c))))
            .collect();
        report["budget"] = Value::Object(budget);
        report["budget_combination"] = json!({
            "total_rms": per_axis(&b.total),
            "sum_of_contributions_rms": per_axis(&b.explained),
            "remainder_rms": per_axis(&b.remainder),
            "all_removed_rms": per_axis(&b.all_removed),
            "sensor_own_rms": per_axis(&b.sensor_own),
            "how": study::COMBINATION,
        });
        if let Some(e) = &study.budget_vs_expected {
            let mut against: Map<String, Value> = Source::ALL
                .iter()
                .zip(&e.contributions)
                .map(|(s, c)| (s.key().to_string(), per_axis(c)))
                .collect();
            for (key, values) in [
                ("total_rms", &e.total),
                ("sensor_own_rms", &e.sensor_own),
                ("remainder_rms", &e.remainder),
                ("all_removed_rms", &e.all_removed),
            ] {
                against.insert(key.to_string(), per_axis(values));
            }
            report["budget_vs_expected"] = Value::Object(against);
        }
        report["dominant"] = Value::Object(dominant);
        report["conclusion"] = Value::Object(conclusion);
    }
    report
}

/// `flight.csv` of a rehearsal: at each DAQ sample, the rig time, the flight time it
/// plays, and what the IMU in flight reads, in the rig sensor's axes (1 g on the pad).
pub fn flight_csv(r: &crate::rehearse::Rehearsal) -> String {
    let mut out = String::from("time_s,flight_time_s");
    for (axis, unit) in AXES
        .iter()
        .zip(["m_s2", "m_s2", "m_s2", "rad_s", "rad_s", "rad_s"])
    {
        out += &format!(",flight_{axis}_{unit}");
    }
    out.push('\n');
    let start = r.cue.samples.first().map_or(0.0, |s| s.flight_time_s);
    for (row, v) in r.study.rows.iter().zip(&r.flight_signal) {
        out += &format!(
            "{:.6},{:.6},{}\n",
            row.time_s,
            start + row.time_s / r.scenario.cueing.time_scale,
            join(v)
        );
    }
    out
}

/// `cue.csv` of a rehearsal: per profile sample, the tilt and which cueing limit bound.
pub fn cue_csv(r: &crate::rehearse::Rehearsal) -> String {
    let mut out = String::from(
        "time_s,flight_time_s,tilt_roll_deg,tilt_pitch_deg,force_clipped,rate_clipped,tilt_rate_limited,tilt_limited\n",
    );
    for s in &r.cue.samples {
        out += &format!(
            "{:.6},{:.6},{:.6},{:.6},{},{},{},{}\n",
            s.time_s,
            s.flight_time_s,
            s.tilt_rad[0].to_degrees(),
            s.tilt_rad[1].to_degrees(),
            u8::from(s.clipped_force),
            u8::from(s.clipped_rate),
            u8::from(s.tilt_rate_limited),
            u8::from(s.tilt_limited)
        );
    }
    out
}

/// `report.json` of a rehearsal.
pub fn rehearsal_json(r: &crate::rehearse::Rehearsal, base: &Scenario) -> Value {
    let axes: Map<String, Value> = AXES
        .iter()
        .zip(&r.axes)
        .map(|(name, a)| {
            (
                name.to_string(),
                serde_json::to_value(a).unwrap_or_default(),
            )
        })
        .collect();
    let start = r.cue.samples.first().map_or(0.0, |s| s.flight_time_s);
    json!({
        "flight": {
            "source": r.flight.source,
            "format": format!("{:?}", r.flight.format),
            "events": r.flight.events.iter().map(|(n, t)| json!({"name": n, "time_s": t})).collect::<Vec<_>>(),
            "repeated_times": {
                "rows_merged": r.flight.repeated_times.rows_merged,
                "stamps": r.flight.repeated_times.stamps,
                "first_line": r.flight.repeated_times.first_line,
                "kept": "the last row under each stamp",
            },
        },
        "window": {
            "window_chosen": r.cue.window.chosen,
            "taper_s": r.cue.taper_rig_s,
            "flight_start_s": start,
            "flight_end_s": start + r.cue.profile.duration_s / base.cueing.time_scale,
            "rig_duration_s": r.cue.profile.duration_s,
            "time_scale": base.cueing.time_scale,
        },
        "cue": {
            "scale": r.cue.scale,
            "bound_by": r.cue.bound_by.as_ref().map(|(why, from_s, to_s)| {
                json!({ "limit": why, "from_s": from_s, "to_s": to_s })
            }),
        },
        "axes": axes,
        "bounds": serde_json::to_value(&r.bounds).unwrap_or_default(),
        "events": r.events.iter().map(|(n, t, rig)| json!({"name": n, "flight_time_s": t, "rig_time_s": rig})).collect::<Vec<_>>(),
        "verdict": r.verdict,
        "fidelity": {
            "loop_closure_max_m": r.study.loop_closure_max_m,
            "plate_tracking_rms_m": r.study.plate_tracking_rms_m,
        },
        "timing": {
            "wall_s": r.study.wall_s,
            "physics_steps": r.study.physics_steps,
        },
        "base_scenario": base.name,
        "seed": base.seed,
        "twin_version": env!("CARGO_PKG_VERSION"),
    })
}
