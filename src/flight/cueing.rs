//! Motion cueing: which part of a flight the rig plays, by the classical washout of
//! flight simulators (Nahon & Reid, "Simulator motion-drive algorithms: a designer's
//! perspective", J. Guidance 13(2), 1990; Reid & Nahon, UTIAS report 307, 1985).
//!
//! Per sample of the flight window, in the plate's axes (the sensor's, through its
//! mounting; the rocket's axis along the plate's z, so the pad's 1 g is the rig's):
//! 1. scale and limit: the specific force less the pad's 1 g, and the body rates, are
//!    scaled and clipped per axis;
//! 2. translational channel: a high-pass of the scaled specific force gives the
//!    plate's acceleration: second order s²/(s² + 2ζωs + ω²), times s/(s + ω_b) for the
//!    third order that also returns the plate's position to neutral after a sustained
//!    input;
//! 3. tilt coordination: a low-pass (second order) of the lateral specific force is
//!    held by tilting the plate so that gravity supplies it (β = −asin(f_x/g),
//!    α = asin(f_y/(g cos β))), the tilt limited in angle and in rate so that the rig's
//!    rotation stays slow;
//! 4. rotational channel: a first-order high-pass of the scaled body rates, turned into
//!    Euler-angle rates at the plate's attitude (the inverse of eq. 6.1), plus the tilt's
//!    rates.
//!
//! The filters are biquads (the `biquad` crate, discretised by the bilinear transform
//! with prewarping at the corner); a first-order high-pass is 1 − its low-pass. What the
//! cue produces is a profile of plate accelerations and Euler rates, which goes through
//! the pipeline's limit check like any other: [`cue`] scales the whole cue down until
//! no limit breaks, and says which limit bound it.

use nalgebra::{Rotation3, Vector3};
use serde::Deserialize;

use super::Flight;
pub use super::filters::{Filter, HighPass1};
pub use super::window::{
    AFTER_BURNOUT_S, BEFORE_LIFTOFF_S, DEFAULT_TAPER_S, LIFTOFF_G, Window, taper_weight,
};
use crate::config::{self, Invalid};
use crate::model::RigModel;
use crate::pipeline::channel::Channel;
use crate::pipeline::profile::{self, Profile};
use crate::pipeline::setpoints;
use crate::units::STANDARD_GRAVITY;

/// The washout's parameters (SI inside; the scenario's `[cueing]` keys name their units).
#[derive(Clone, Debug, PartialEq)]
pub struct Params {
    /// The flight time window played (s), start and end; without it, [`window`]
    /// chooses it from the flight.
    pub window_s: Option<[f64; 2]>,
    /// How long the cue fades in and out at the window's edges (flight s): a
    /// raised-cosine taper, so that no window opens or closes with a step.
    pub taper_s: f64,
    /// Whether rates the flight has no value for (OpenRocket's under a recovery device)
    /// are played as zero; if not, a window that reaches them is refused.
    pub zero_missing_rates: bool,
    /// Rig seconds per flight second (> 1 plays the flight slower).
    pub time_scale: f64,
    /// Scale of the specific force less 1 g, per plate axis.
    pub specific_force_scale: Vector3<f64>,
    /// Limit of the scaled specific force, per plate axis (m/s²).
    pub specific_force_limit_m_s2: Vector3<f64>,
    /// Scale of the body rates, per plate axis.
    pub rate_scale: Vector3<f64>,
    /// Limit of the scaled rates, per plate axis (rad/s).
    pub rate_limit_rad_s: Vector3<f64>,
    /// Translational high-pass corner (Hz) and damping ratio.
    pub translational_hp_hz: f64,
    /// Damping ratio of the translational high-pass.
    pub translational_damping: f64,
    /// The third order's extra first-order corner (Hz); 0 for second order.
    pub translational_third_order_hz: f64,
    /// Rotational first-order high-pass corner (Hz).
    pub rotational_hp_hz: f64,
    /// Tilt-coordination low-pass corner (Hz).
    pub tilt_lp_hz: f64,
    /// Damping ratio of the tilt low-pass.
    pub tilt_damping: f64,
    /// Largest tilt rate (rad/s).
    pub tilt_rate_limit_rad_s: f64,
    /// Largest tilt (rad).
    pub tilt_limit_rad: f64,
    /// A rig reading within this of the flight's follows it (m/s²).
    pub follow_tolerance_m_s2: f64,
    /// ... and within this for the rates (rad/s).
    pub follow_tolerance_rad_s: f64,
}

/// The scenario's `[cueing]` table: a preset and any of its values replaced.
#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct ParamsToml {
    preset: Option<String>,
    #[serde(default, deserialize_with = "config::maybe_numbers")]
    window_s: Option<[f64; 2]>,
    taper_s: Option<f64>,
    missing_rates: Option<String>,
    time_scale: Option<f64>,
    #[serde(default, deserialize_with = "config::maybe_numbers")]
    specific_force_scale: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "config::maybe_numbers")]
    specific_force_limit_m_s2: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "config::maybe_numbers")]
    rate_scale: Option<[f64; 3]>,
    #[serde(default, deserialize_with = "config::maybe_numbers")]
    rate_limit_deg_s: Option<[f64; 3]>,
    translational_hp_hz: Option<f64>,
    translational_damping: Option<f64>,
    translational_third_order_hz: Option<f64>,
    rotational_hp_hz: Option<f64>,
    tilt_lp_hz: Option<f64>,
    tilt_damping: Option<f64>,
    tilt_rate_limit_deg_s: Option<f64>,
    tilt_limit_deg: Option<f64>,
    follow_tolerance_m_s2: Option<f64>,
    follow_tolerance_deg_s: Option<f64>,
}

/// The presets: `classical` (the washout as Reid & Nahon tune it, scaled to a rig that
/// moves centimetres and degrees) and `gentle` (half the gains, slower tilt).
pub const PRESETS: [&str; 2] = ["classical", "gentle"];

impl Params {
    /// A preset by name.
    pub fn preset(name: &str) -> Option<Self> {
        let classical = Self {
            window_s: None,
            taper_s: DEFAULT_TAPER_S,
            zero_missing_rates: false,
            time_scale: 1.0,
            specific_force_scale: Vector3::new(0.1, 0.1, 0.1),
            specific_force_limit_m_s2: Vector3::new(3.0, 3.0, 3.0),
            rate_scale: Vector3::new(0.5, 0.5, 0.05),
            rate_limit_rad_s: Vector3::repeat(30f64.to_radians()),
            translational_hp_hz: 0.5,
            translational_damping: 1.0,
            translational_third_order_hz: 0.1,
            rotational_hp_hz: 0.2,
            tilt_lp_hz: 0.5,
            tilt_damping: 1.0,
            tilt_rate_limit_rad_s: 3f64.to_radians(),
            tilt_limit_rad: 10f64.to_radians(),
            follow_tolerance_m_s2: 0.5,
            follow_tolerance_rad_s: 5f64.to_radians(),
        };
        match name {
            "classical" => Some(classical),
            "gentle" => Some(Self {
                specific_force_scale: classical.specific_force_scale * 0.5,
                rate_scale: classical.rate_scale * 0.5,
                tilt_rate_limit_rad_s: 1.5f64.to_radians(),
                ..classical
            }),
            _ => None,
        }
    }

    /// From the scenario's `[cueing]` table; errors name the key, the value and what
    /// was expected.
    pub fn from_toml(raw: &ParamsToml) -> Result<Self, Invalid> {
        let name = raw.preset.as_deref().unwrap_or("classical");
        let mut p = Self::preset(name).ok_or_else(|| {
            Invalid::new(
                "preset",
                format!("\"{name}\""),
                format!("one of {PRESETS:?}"),
            )
        })?;
        let bad = Invalid::new;
        let positive = config::positive;
        let non_negative = config::non_negative;
        let triple = |key: &str, v: [f64; 3], factor: f64| -> Result<Vector3<f64>, _> {
            if v.iter().all(|x| x.is_finite() && *x >= 0.0) {
                Ok(Vector3::from(v) * factor)
            } else {
                Err(bad(key, format!("{v:?}"), "three finite numbers ≥ 0"))
            }
        };
        let deg = 1f64.to_radians();
        if let Some(w) = raw.window_s {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] >= 0.0 && w[1] > w[0]) {
                return Err(bad(
                    "window_s",
                    format!("{w:?}"),
                    "[start, end] with 0 ≤ start < end",
                ));
            }
            p.window_s = Some(w);
        }
        if let Some(v) = raw.taper_s {
            p.taper_s = non_negative("taper_s", v)?;
        }
        if let Some(v) = &raw.missing_rates {
            p.zero_missing_rates = match v.as_str() {
                "refuse" => false,
                "zero" => true,
                _ => {
                    return Err(bad(
                        "missing_rates",
                        format!("\"{v}\""),
                        "\"refuse\" or \"zero\"",
                    ));
                }
            };
        }
        if let Some(v) = raw.time_scale {
            p.time_scale = positive("time_scale", v)?;
        }
        if let Some(v) = raw.specific_force_scale {
            p.specific_force_scale = triple("specific_force_scale", v, 1.0)?;
        }
        if let Some(v) = raw.specific_force_limit_m_s2 {
            p.specific_force_limit_m_s2 = triple("specific_force_limit_m_s2", v, 1.0)?;
        }
        if let Some(v) = raw.rate_scale {
            p.rate_scale = triple("rate_scale", v, 1.0)?;
        }
        if let Some(v) = raw.rate_limit_deg_s {
            p.rate_limit_rad_s = triple("rate_limit_deg_s", v, deg)?;
        }
        if let Some(v) = raw.translational_hp_hz {
            p.translational_hp_hz = positive("translational_hp_hz", v)?;
        }
        if let Some(v) = raw.translational_damping {
            p.translational_damping = positive("translational_damping", v)?;
        }
        if let Some(v) = raw.translational_third_order_hz {
            p.translational_third_order_hz = non_negative("translational_third_order_hz", v)?;
        }
        if let Some(v) = raw.rotational_hp_hz {
            p.rotational_hp_hz = positive("rotational_hp_hz", v)?;
        }
        if let Some(v) = raw.tilt_lp_hz {
            p.tilt_lp_hz = positive("tilt_lp_hz", v)?;
        }
        if let Some(v) = raw.tilt_damping {
            p.tilt_damping = positive("tilt_damping", v)?;
        }
        if let Some(v) = raw.tilt_rate_limit_deg_s {
            p.tilt_rate_limit_rad_s = non_negative("tilt_rate_limit_deg_s", v)? * deg;
        }
        if let Some(v) = raw.tilt_limit_deg {
            p.tilt_limit_rad = non_negative("tilt_limit_deg", v)? * deg;
        }
        if let Some(v) = raw.follow_tolerance_m_s2 {
            p.follow_tolerance_m_s2 = positive("follow_tolerance_m_s2", v)?;
        }
        if let Some(v) = raw.follow_tolerance_deg_s {
            p.follow_tolerance_rad_s = positive("follow_tolerance_deg_s", v)? * deg;
        }
        Ok(p)
    }
}

/// The window `params` name (`cueing.window_s`), or the one the flight calls for
/// ([`super::window::choose`]).
pub fn window(flight: &Flight, params: &Params) -> Window {
    super::window::choose(flight, params.window_s)
}

/// What the cue did at one rig sample.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CueSample {
    /// Rig time (s).
    pub time_s: f64,
    /// The flight time it plays (s).
    pub flight_time_s: f64,
    /// The scaled specific force was clipped on some axis.
    pub clipped_force: bool,
    /// The scaled rate was clipped on some axis.
    pub clipped_rate: bool,
    /// The tilt rate was at its limit.
    pub tilt_rate_limited: bool,
    /// The tilt was at its limit.
    pub tilt_limited: bool,
    /// The tilt (roll α, pitch β) (rad).
    pub tilt_rad: [f64; 2],
}

/// A cued flight: the profile the rig plays and what the cue did.
#[derive(Clone, Debug)]
pub struct Cue {
    /// Accelerations and Euler rates for the pipeline.
    pub profile: Profile,
    /// Per profile sample.
    pub samples: Vec<CueSample>,
    /// The factor the whole cue was scaled by so that no limit breaks (1 if none bound).
    pub scale: f64,
    /// The limit that bound the cue at a slightly larger scale, as the pipeline words
    /// it, and the stretch of rig time it broke over (s).
    pub bound_by: Option<(String, f64, f64)>,
    /// The flight window played and how it was chosen.
    pub window: Window,
    /// The taper's length at each edge, in rig time (s): the cue is whole between
    /// `taper_rig_s` and the profile's duration less it.
    pub taper_rig_s: f64,
}

/// Rocket body axes (x along the axis) to plate axes (z up): (x, y, z) → (z, x, y), so
/// that the rocket's axis on the pad is the plate's vertical.
pub fn rocket_to_plate(v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(v.y, v.z, v.x)
}

/// Euler-angle rates from body rates at attitude (α, β): the inverse of eq. 6.1.
fn euler_rates(alpha: f64, beta: f64, w: &Vector3<f64>) -> Vector3<f64> {
    let (sa, ca) = alpha.sin_cos();
    let cb = beta.cos().max(1e-6);
    let s = w.y * sa + w.z * ca;
    Vector3::new(w.x + s * beta.tan(), w.y * ca - w.z * sa, s / cb)
}

/// The washout of `flight` with `params`, every gain multiplied by `gain`, sampled at
/// `dt_s`; `plate_from_sensor` turns the sensor's axes into the plate's.
fn washout(
    flight: &Flight,
    params: &Params,
    gain: f64,
    dt_s: f64,
    contour_interval_s: f64,
    plate_from_sensor: &Rotation3<f64>,
) -> (Profile, Vec<CueSample>) {
    let g = STANDARD_GRAVITY;
    let fs = 1.0 / dt_s;
    let window = window(flight, params);
    let (start, end) = (window.start_s, window.end_s);
    // A whole number of the card's intervals, so that its last point ends the profile.
    let duration =
        ((end - start) * params.time_scale / contour_interval_s).floor() * contour_interval_s;
    let taper = taper_rig_s(params, duration);
    let n = (duration / dt_s).round() as usize + 1;
    let mut hp2 =
        [Filter::high_pass_2(fs, params.translational_hp_hz, params.translational_damping); 3];
    let third = params.translational_third_order_hz > 0.0;
    let mut hp1 = [HighPass1::new(fs, params.translational_third_order_hz.max(1e-9)); 3];
    let mut lp = [Filter::low_pass_2(fs, params.tilt_lp_hz, params.tilt_damping); 2];
    let mut rot = [HighPass1::new(fs, params.rotational_hp_hz); 3];
    let (mut tilt, mut yaw) = ([0.0f64; 2], 0.0f64);
    let mut rows = Vec::with_capacity(n);
    let mut samples = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt_s;
        let flight_t = start + t / params.time_scale;
        let (f_body, mut w_body) = flight.at(flight_t);
        if params.zero_missing_rates {
            w_body
                .iter_mut()
                .filter(|x| x.is_nan())
                .for_each(|x| *x = 0.0);
        }
        let fade = taper_weight(t, duration, taper);
        let f = (plate_from_sensor * rocket_to_plate(&f_body) - Vector3::new(0.0, 0.0, g)) * fade;
        let w = plate_from_sensor * rocket_to_plate(&w_body) * fade;
        let mut sample = CueSample {
            time_s: t,
            flight_time_s: flight_t,
            ..Default::default()
        };
        let mut scaled_f = Vector3::zeros();
        let mut scaled_w = Vector3::zeros();
        for i in 0..3 {
            let (lim_f, lim_w) = (
                params.specific_force_limit_m_s2[i] * gain,
                params.rate_limit_rad_s[i] * gain,
            );
            let sf = gain * params.specific_force_scale[i] * f[i];
            let sw = gain * params.rate_scale[i] * w[i];
            sample.clipped_force |= sf.abs() > lim_f;
            sample.clipped_rate |= sw.abs() > lim_w;
            scaled_f[i] = sf.clamp(-lim_f, lim_f);
            scaled_w[i] = sw.clamp(-lim_w, lim_w);
        }
        // Translational channel: high-passed specific force is the plate's acceleration.
        let mut accel = Vector3::zeros();
        for i in 0..3 {
            let a = hp2[i].run(scaled_f[i]);
            accel[i] = if third { hp1[i].run(a) } else { a };
        }
        // Tilt coordination: gravity holds the low-frequency lateral specific force.
        let low = [lp[0].run(scaled_f.x), lp[1].run(scaled_f.y)];
        let limit = params.tilt_limit_rad * gain.min(1.0);
        let beta_target = (-low[0] / g).clamp(-1.0, 1.0).asin();
        let alpha_target = (low[1] / (g * beta_target.cos())).clamp(-1.0, 1.0).asin();
        let mut tilt_rate = [0.0; 2];
        for (j, target) in [alpha_target, beta_target].into_iter().enumerate() {
            let target = if target.abs() > limit {
                sample.tilt_limited = true;
                target.clamp(-limit, limit)
            } else {
                target
            };
            let wanted = (target - tilt[j]) / dt_s;
            let max = params.tilt_rate_limit_rad_s;
            if wanted.abs() > max {
                sample.tilt_rate_limited = true;
            }
            tilt_rate[j] = wanted.clamp(-max, max);
            tilt[j] += tilt_rate[j] * dt_s;
        }
        sample.tilt_rad = tilt;
        // Rotational channel, with the tilt's own rates.
        let w_hp = Vector3::new(
            rot[0].run(scaled_w.x),
            rot[1].run(scaled_w.y),
            rot[2].run(scaled_w.z),
        );
        let mut rates = euler_rates(tilt[0], tilt[1], &w_hp);
        rates.x += tilt_rate[0];
        rates.y += tilt_rate[1];
        yaw += rates.z * dt_s;
        let attitude = Rotation3::from_euler_angles(tilt[0], tilt[1], yaw);
        rows.push((t, attitude * accel, rates));
        samples.push(sample);
    }
    (cued_profile(&rows, duration, dt_s), samples)
}

/// The profile of the cue's rows (time, plate acceleration, Euler rates), from rest at home.
fn cued_profile(rows: &[Row], duration: f64, dt_s: f64) -> Profile {
    let times: Vec<f64> = rows.iter().map(|r| r.0).collect();
    let channel = |label: &str, f: &dyn Fn(&Row) -> f64| {
        Channel::table(
            format!("cued flight, {label}"),
            times.clone(),
            rows.iter().map(f).collect(),
        )
    };
    Profile {
        duration_s: duration,
        sample_interval_s: dt_s,
        accel: [
            channel("P̈x", &|r| r.1.x),
            channel("P̈y", &|r| r.1.y),
            channel("P̈z", &|r| r.1.z),
        ],
        rate: [
            channel("α̇", &|r| r.2.x),
            channel("β̇", &|r| r.2.y),
            channel("γ̇", &|r| r.2.z),
        ],
        initial_position_m: Vector3::zeros(),
        initial_attitude_rad: Vector3::zeros(),
        initial_velocity_m_s: Vector3::zeros(),
    }
}

/// One cue sample: rig time, plate acceleration (world axes), Euler rates.
type Row = (f64, Vector3<f64>, Vector3<f64>);

/// How many times [`cue`] halves its search for the largest scale that keeps the rig
/// within its limits (to 1/16384 of the full cue).
pub const BISECTION_STEPS: usize = 14;

/// Cues `flight` onto `model`: the washout with `params`, scaled down (by bisection on
/// one factor for every gain and limit) until stages 1–3 of the pipeline find no limit
/// broken and no parts clashing. `contour_interval_s` is the card's interval.
pub fn cue(
    model: &RigModel,
    flight: &Flight,
    params: &Params,
    dt_s: f64,
    contour_interval_s: f64,
    plate_from_sensor: &Rotation3<f64>,
) -> Result<Cue, String> {
    check_window(flight, params, dt_s, contour_interval_s)?;
    type Broken = Option<(String, f64, f64)>;
    let check = |gain: f64| -> Result<(Profile, Vec<CueSample>, Broken), String> {
        let (profile, samples) = washout(
            flight,
            params,
            gain,
            dt_s,
            contour_interval_s,
            plate_from_sensor,
        );
        let trajectory =
            profile::integrate(&profile, &model.geometry.home).map_err(|e| e.to_string())?;
        let plan = setpoints::plan(model, &trajectory, contour_interval_s);
        let broken = plan
            .violations
            .first()
            .map(|v| (v.to_string(), v.from_s, v.to_s))
            .or_else(|| {
                plan.clashes
                    .first()
                    .map(|c| (c.to_string(), c.from_s, c.to_s))
            });
        Ok((profile, samples, broken))
    };
    let (profile, samples, broken) = check(1.0)?;
    if broken.is_none() {
        let taper_rig_s = taper_rig_s(params, profile.duration_s);
        return Ok(Cue {
            profile,
            samples,
            scale: 1.0,
            bound_by: None,
            window: window(flight, params),
            taper_rig_s,
        });
    }
    // Bisection on the scale, keeping the best cue that passed; scale 0 is the rig at
    // rest at home, which passes unless the home pose itself breaks something.
    let (mut ok, mut bad, mut bound) = (0.0, 1.0, broken);
    let mut best = None;
    for _ in 0..BISECTION_STEPS {
        let mid = 0.5 * (ok + bad);
        let (profile, samples, broken) = check(mid)?;
        match broken {
            None => {
                ok = mid;
                best = Some((profile, samples));
            }
            Some(why) => {
                bad = mid;
                bound = Some(why);
            }
        }
    }
    let (profile, samples) = match best {
        Some(found) => found,
        None => match check(0.0)? {
            (profile, samples, None) => (profile, samples),
            (_, _, Some((why, _, _))) => {
                return Err(format!(
                    "no scale of the cue keeps the rig within its limits: {why}"
                ));
            }
        },
    };
    let taper_rig_s = taper_rig_s(params, profile.duration_s);
    Ok(Cue {
        profile,
        samples,
        scale: ok,
        bound_by: bound,
        window: window(flight, params),
        taper_rig_s,
    })
}

/// The taper's length in rig time for a cue `duration_s` long: `cueing.taper_s` at the
/// time scale, at most half the cue.
fn taper_rig_s(params: &Params, duration_s: f64) -> f64 {
    (params.taper_s * params.time_scale).min(0.5 * duration_s)
}

/// Refuses a window the flight does not cover, or one too short to play: at least one
/// of the card's intervals and [`profile::MIN_SAMPLES`] samples of rig time.
fn check_window(
    flight: &Flight,
    params: &Params,
    dt_s: f64,
    contour_interval_s: f64,
) -> Result<(), String> {
    let (first, last) = (
        flight.time_s[0],
        *flight.time_s.last().expect("at least two rows"),
    );
    let window = window(flight, params);
    let (start, end) = (window.start_s, window.end_s);
    let named = if window.from_key {
        window.chosen.clone()
    } else {
        format!("the window [{start}, {end}] {}", window.chosen)
    };
    if start < first || end > last {
        return Err(format!(
            "{named}: expected a window inside the flight, which runs from {first} s to {last} s"
        ));
    }
    let rig_s = (end - start) * params.time_scale;
    let shortest_s = contour_interval_s.max((profile::MIN_SAMPLES - 1) as f64 * dt_s);
    if rig_s < shortest_s {
        return Err(format!(
            "{named}: {:.3} ms of rig time (at time_scale {}); expected at least {:.3} ms, one of the card's intervals",
            rig_s * 1e3,
            params.time_scale,
            shortest_s * 1e3
        ));
    }
    flight.check_window(start, end, params.zero_missing_rates)
}
