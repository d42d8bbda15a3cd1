//! How each axis of a rehearsal fared, the limits and the verdict: what bounds the cue (the rig's stroke, speed and
//! the washout's gains) and the plain-words verdict on how far the record follows the
//! flight.

use serde::Serialize;

use crate::flight::Flight;
use crate::flight::cueing::{self, Cue};
use crate::study::AXES;
use crate::units::STANDARD_GRAVITY;

/// How one sensor axis fares.
#[derive(Clone, Debug, Serialize)]
pub struct AxisRehearsal {
    /// Correlation of the rig's record with the flight's signal (`None` where the
    /// flight's signal is constant).
    pub correlation: Option<f64>,
    /// RMS of the rig's record over the flight's, both less the pad's reading (`None`
    /// where the flight's signal is zero).
    pub rms_ratio: Option<f64>,
    /// Fraction of the window in which the record is within the tolerance of the flight.
    pub follow_fraction: f64,
    /// Correlation of the record with what the rig is commanded to produce at the
    /// sensor (full physics of the cue): how well the sensor reads the rig's own motion.
    pub correlation_vs_cue: Option<f64>,
    /// Largest |cue at the sensor − rest|: the range the rig exercises the axis over.
    pub cue_peak: f64,
    /// Largest |flight − pad| (m/s² or rad/s).
    pub flight_peak: f64,
    /// Largest |record − rest| on the rig.
    pub rig_peak: f64,
}

/// A limit that bound the cue, and when.
#[derive(Clone, Debug, Serialize)]
pub struct Bound {
    /// Which limit, in a word or two (for a legend).
    pub name: &'static str,
    /// Which limit, with its value and key.
    pub limit: String,
    /// Rig time it first bound (s).
    pub from_s: f64,
    /// Rig time it last bound (s).
    pub to_s: f64,
    /// Fraction of the window it bound.
    pub fraction: f64,
    /// The stretches in which it bound, [from, to] in rig time (s).
    pub stretches: Vec<[f64; 2]>,
}

/// The limits that bound the cue, each with the stretch of rig time it was active, in
/// the order of the first time they did.
pub(super) fn bounds(cue: &Cue, params: &cueing::Params) -> Vec<Bound> {
    let mut bounds = Vec::new();
    let window = cue.samples.len().max(1) as f64;
    let mut note =
        |name: &'static str, limit: String, flag: &dyn Fn(&cueing::CueSample) -> bool| {
            let mut stretches: Vec<[f64; 2]> = Vec::new();
            let mut hits = 0usize;
            let mut previous = false;
            for s in &cue.samples {
                let bound = flag(s);
                match (bound, previous, stretches.last_mut()) {
                    (true, true, Some(last)) => last[1] = s.time_s,
                    (true, _, _) => stretches.push([s.time_s, s.time_s]),
                    _ => {}
                }
                hits += usize::from(bound);
                previous = bound;
            }
            if let (Some(first), Some(last)) = (stretches.first(), stretches.last()) {
                bounds.push(Bound {
                    name,
                    limit,
                    from_s: first[0],
                    to_s: last[1],
                    fraction: hits as f64 / window,
                    stretches,
                });
            }
        };
    note(
        "tilt rate limit",
        format!(
            "tilt rate {:.1} °/s (cueing.tilt_rate_limit_deg_s)",
            params.tilt_rate_limit_rad_s.to_degrees()
        ),
        &|s| s.tilt_rate_limited,
    );
    note(
        "tilt limit",
        format!(
            "tilt {:.1}° (cueing.tilt_limit_deg)",
            params.tilt_limit_rad.to_degrees()
        ),
        &|s| s.tilt_limited,
    );
    note(
        "force clip",
        "scaled specific force (cueing.specific_force_limit_m_s2)".into(),
        &|s| s.clipped_force,
    );
    note(
        "rate clip",
        "scaled rate (cueing.rate_limit_deg_s)".into(),
        &|s| s.clipped_rate,
    );
    if let Some((why, from_s, to_s)) = &cue.bound_by {
        bounds.push(Bound {
            name: "rig's limit",
            limit: format!(
                "the rig's own limit: the cue is scaled by {:.3}, above which {why}",
                cue.scale
            ),
            from_s: *from_s,
            to_s: *to_s,
            fraction: (to_s - from_s) / cue.profile.duration_s.max(f64::MIN_POSITIVE),
            stretches: vec![[*from_s, *to_s]],
        });
    }
    bounds.sort_by(|a, b| a.from_s.total_cmp(&b.from_s));
    bounds
}

/// Correlation at least this: the record follows the flight's shape and sign.
pub const FOLLOWS_CORRELATION: f64 = 0.5;
/// Correlation with the cue at least this: the sensor reads the rig's motion on that
/// axis faithfully (sign, mapping, timing and scale can be checked against the cue).
pub const VERIFIES_CORRELATION: f64 = 0.9;

/// One paragraph: what this rehearsal verifies about the sensor and what it cannot.
pub(super) fn verdict(
    flight: &Flight,
    axes: &[AxisRehearsal],
    cue: &Cue,
    start: f64,
    end: f64,
) -> String {
    let names = |pick: &dyn Fn(&AxisRehearsal) -> bool| -> Vec<&str> {
        (0..6)
            .filter(|&c| pick(&axes[c]))
            .map(|c| AXES[c])
            .collect()
    };
    let list = |v: &[&str]| {
        if v.is_empty() {
            "no axis".to_string()
        } else {
            v.join(", ")
        }
    };
    let verified = names(&|a| {
        a.flight_peak > 0.0
            && a.correlation_vs_cue
                .is_some_and(|r| r >= VERIFIES_CORRELATION)
    });
    let followed = names(&|a| a.correlation.is_some_and(|r| r >= FOLLOWS_CORRELATION));
    let g = STANDARD_GRAVITY;
    let (axial, spin) = (&axes[2], &axes[5]);
    let mut text = format!(
        "Over flight time {start:.2}–{end:.2} s, the cue scaled by {:.3} to keep the rig within its limits, the rig moves the sensor on {} in the flight's sense and the record follows that motion (correlation ≥ {VERIFIES_CORRELATION} with the cue): there this rehearsal verifies the sensor's axis mapping and sign, its timing against the card's clock, and its scale factor over the rig's range (up to {:.2} m/s² and {:.1} °/s). ",
        cue.scale,
        list(&verified),
        axes[..3].iter().map(|a| a.cue_peak).fold(0.0, f64::max),
        axes[3..]
            .iter()
            .map(|a| a.cue_peak)
            .fold(0.0, f64::max)
            .to_degrees(),
    );
    text += &format!(
        "The record follows the flight's own signal (correlation ≥ {FOLLOWS_CORRELATION}) on {}. It cannot reproduce the flight's {:.1} g along the rocket's axis (the rig reaches {:.2} g; a washout plays only the onsets of a sustained force) nor its {:.0} °/s spin (the rig reaches {:.1} °/s): those the sensor meets only in flight.",
        list(&followed),
        (axial.flight_peak + g) / g,
        (axial.rig_peak + g) / g,
        spin.flight_peak.to_degrees(),
        spin.rig_peak.to_degrees(),
    );
    let inside: Vec<String> = flight
        .events
        .iter()
        .filter(|(_, t)| *t >= start && *t <= end)
        .map(|(n, t)| format!("{n} at {t:.2} s"))
        .collect();
    if !inside.is_empty() {
        text += &format!(" Events in the window: {}.", inside.join(", "));
    }
    text
}
