//! The flight window a rehearsal plays, chosen from the flight where the scenario names
//! none (from before lift-off through burnout and the spin's peak), and the taper that
//! fades the cue in and out at its edges.

use super::Flight;
use crate::units::STANDARD_GRAVITY;

/// The default of `cueing.taper_s` (flight s): a quarter second, short against a boost
/// and long against the card's 10 ms.
pub const DEFAULT_TAPER_S: f64 = 0.25;
/// Without `cueing.window_s` the window opens this long before lift-off (flight s) ...
pub const BEFORE_LIFTOFF_S: f64 = 0.5;
/// ... and closes this long after burnout or the spin's peak, whichever is later
/// (flight s).
pub const AFTER_BURNOUT_S: f64 = 1.0;
/// Lift-off where the file has no LIFTOFF event: the specific force along the rocket
/// first past this (g), thrust beyond the rocket's weight.
pub const LIFTOFF_G: f64 = 1.5;

/// The flight window a rehearsal plays (flight s) and how it was chosen, in words.
#[derive(Clone, Debug, PartialEq)]
pub struct Window {
    /// Start (flight s).
    pub start_s: f64,
    /// End (flight s).
    pub end_s: f64,
    /// `cueing.window_s`, or what in the flight set it.
    pub chosen: String,
    /// Whether `cueing.window_s` set it.
    pub from_key: bool,
}

/// The window `window_s` names (`cueing.window_s`), or, without it, the one the flight calls
/// for: from [`BEFORE_LIFTOFF_S`] before lift-off (the LIFTOFF event, or the specific
/// force along the rocket first past [`LIFTOFF_G`]) to [`AFTER_BURNOUT_S`] after burnout
/// (the BURNOUT event, or the specific force along the rocket first down to zero after
/// lift-off, drag beyond thrust) or after the spin's peak before it, whichever is later;
/// within the file. A flight without a lift-off is played whole.
pub fn choose(flight: &Flight, window_s: Option<[f64; 2]>) -> Window {
    let t = &flight.time_s;
    let (first, last) = (t[0], t[t.len() - 1]);
    if let Some([start_s, end_s]) = window_s {
        return Window {
            start_s,
            end_s,
            chosen: format!("cueing.window_s = [{start_s}, {end_s}]"),
            from_key: true,
        };
    }
    let g = STANDARD_GRAVITY;
    let event = |name: &str, after: f64| {
        flight
            .events
            .iter()
            .find(|(n, at)| n == name && *at >= after)
            .map(|(_, at)| *at)
    };
    let force_x = |k: usize| flight.specific_force_m_s2[k].x;
    let liftoff = event("LIFTOFF", first)
        .map(|at| (at, "the LIFTOFF event".to_string()))
        .or_else(|| {
            (0..t.len())
                .find(|&k| force_x(k) >= LIFTOFF_G * g)
                .map(|k| {
                    (
                        t[k],
                        format!("the specific force along the rocket first past {LIFTOFF_G} g"),
                    )
                })
        });
    let Some((liftoff_s, liftoff_how)) = liftoff else {
        return Window {
            start_s: first,
            end_s: last,
            chosen: format!(
                "the whole flight: no LIFTOFF event and the specific force along the rocket never past {LIFTOFF_G} g"
            ),
            from_key: false,
        };
    };
    let burnout = event("BURNOUT", liftoff_s)
        .map(|at| (at, "the BURNOUT event".to_string()))
        .or_else(|| {
            (0..t.len())
                .find(|&k| t[k] > liftoff_s && force_x(k) <= 0.0)
                .map(|k| {
                    (
                        t[k],
                        "the specific force along the rocket first down to zero after lift-off"
                            .to_string(),
                    )
                })
        });
    let (burnout_s, burnout_how) = burnout.unwrap_or((last, "the file's end".to_string()));
    let spin = (0..t.len())
        .filter(|&k| t[k] >= liftoff_s && t[k] <= burnout_s)
        .filter(|&k| !flight.rate_rad_s[k].x.is_nan())
        .max_by(|&a, &b| {
            flight.rate_rad_s[a]
                .x
                .abs()
                .total_cmp(&flight.rate_rad_s[b].x.abs())
        })
        .map_or(burnout_s, |k| t[k]);
    let start_s = (liftoff_s - BEFORE_LIFTOFF_S).max(first);
    let end_s = (burnout_s.max(spin) + AFTER_BURNOUT_S).min(last);
    Window {
        start_s,
        end_s,
        chosen: format!(
            "chosen from the flight: {BEFORE_LIFTOFF_S} s before lift-off at {liftoff_s} s ({liftoff_how}) to {AFTER_BURNOUT_S} s after burnout at {burnout_s} s ({burnout_how}), the spin peaking at {spin} s"
        ),
        from_key: false,
    }
}

/// The taper's weight at rig time `t` of a cue `duration` long with edges `taper` long
/// (rig s): 0 at the ends, ½(1 − cos(π t/taper)) over the edges, 1 between.
pub fn taper_weight(t: f64, duration: f64, taper: f64) -> f64 {
    let edge = t.min(duration - t);
    if taper <= 0.0 || edge >= taper {
        1.0
    } else {
        0.5 * (1.0 - (std::f64::consts::PI * edge.max(0.0) / taper).cos())
    }
}
