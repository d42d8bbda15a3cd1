//! Chapter 3's regression (Fig. 3.3): the forward dynamics of the thesis's chapter-3
//! model under its published inputs.

use nalgebra::{Vector3, Vector6};

use super::rows::{Row, Verdict};
use crate::model::RigModel;
use crate::model::kinematics;

/// The chapter-3 forward-dynamics cases (Fig. 3.3(c–r), DIGEST §5) on the chapter-3
/// model: a force of 10 N on prismatic leg 1, leg 2, leg 3, and 10 sin(t) N on all
/// three.
///
/// "All other inputs zero" is read as a perturbation about static equilibrium: every
/// actuator holds its virtual-work static force (so the rig does not simply fall under
/// gravity), and the case's force is added. The trend is the sign of each plate-centre
/// coordinate's change over the first [`CH3_WINDOW_S`] (cases 1–3) or
/// [`CH3_SINE_WINDOW_S`] (case 4); a change below [`CH3_UNCHANGED`] of the largest is
/// "unchanged".
pub fn chapter3(model: &RigModel) -> Result<Vec<Row>, crate::physics::PhysicsError> {
    let mut rows = Vec::new();
    for case in chapter3_cases(model)? {
        let last = case.samples.last().map_or(Vector3::zeros(), |s| s.1);
        let largest = last.amax();
        let z_velocity_reversed = case.samples.windows(2).any(|w| w[1].1.z < w[0].1.z - 1e-12);
        for (axis, label) in ["Px", "Py", "Pz"].iter().enumerate() {
            let d = last[axis];
            let twin = if d.abs() <= CH3_UNCHANGED * largest {
                "unchanged"
            } else if d > 0.0 {
                "increases"
            } else {
                "decreases"
            };
            let (verdict, reason) = match (case.thesis[axis], twin) {
                (t, w) if t == w => (Verdict::Pass, String::new()),
                ("periodic", "unchanged") => (
                    Verdict::DocumentedDeviation,
                    "three equal leg forces on the symmetric rig push the plate straight up: Px stays 0 by symmetry".to_string(),
                ),
                ("periodic", "increases") if !z_velocity_reversed => (
                    Verdict::DocumentedDeviation,
                    "a 10 sin t force from rest never reverses the plate's velocity (ż ∝ 1 − cos t ≥ 0): Pz climbs instead of oscillating".to_string(),
                ),
                _ => (Verdict::Fail, format!("the twin's trend is `{twin}`")),
            };
            rows.push(Row {
                figure: case.figure.into(),
                quantity: format!("{} {label} trend over {} s (mm)", case.name, case.window_s),
                thesis: case.thesis[axis].into(),
                twin: format!("{twin} ({:+.3})", d * 1e3),
                deviation: String::new(),
                verdict,
                reason,
            });
        }
    }
    Ok(rows)
}

/// One chapter-3 case simulated: the plate centre's change from home over the window.
#[derive(Clone, Debug)]
pub struct Chapter3Case {
    /// "Case 1" … "Case 4".
    pub name: &'static str,
    /// The thesis's figures, e.g. "Fig. 3.3(c–f)".
    pub figure: &'static str,
    /// The figure letters of the case's result, Px, Py and Pz plots.
    pub letters: [char; 4],
    /// What the leg forces are, in words.
    pub input: &'static str,
    /// The trend window (s).
    pub window_s: f64,
    /// The thesis's trend of Px, Py, Pz.
    pub thesis: [&'static str; 3],
    /// (time (s), plate-centre change from home (m)) at every step.
    pub samples: Vec<(f64, Vector3<f64>)>,
}

/// Simulates the four chapter-3 cases (see [`chapter3`]).
pub fn chapter3_cases(model: &RigModel) -> Result<Vec<Chapter3Case>, crate::physics::PhysicsError> {
    use crate::physics::{SimOptions, SimRig};
    const G: f64 = -9.81;
    let home = model.geometry.home;
    let hold = kinematics::static_actuator_forces(model, &home, G).unwrap_or_else(Vector6::zeros);
    /// A case: the thesis's description, then the extra leg forces at time t (N).
    struct Spec(Chapter3Case, fn(f64) -> [f64; 3]);
    let case = |name, figure, letters, input, window_s, thesis| Chapter3Case {
        name,
        figure,
        letters,
        input,
        window_s,
        thesis,
        samples: Vec::new(),
    };
    let cases = [
        Spec(
            case(
                "Case 1",
                "Fig. 3.3(c–f)",
                ['c', 'd', 'e', 'f'],
                "10 N on leg 1",
                CH3_WINDOW_S,
                ["increases", "decreases", "increases"],
            ),
            |_| [10.0, 0.0, 0.0],
        ),
        Spec(
            case(
                "Case 2",
                "Fig. 3.3(g–j)",
                ['g', 'h', 'i', 'j'],
                "10 N on leg 2",
                CH3_WINDOW_S,
                ["decreases", "unchanged", "increases"],
            ),
            |_| [0.0, 10.0, 0.0],
        ),
        Spec(
            case(
                "Case 3",
                "Fig. 3.3(k–n)",
                ['k', 'l', 'm', 'n'],
                "10 N on leg 3",
                CH3_WINDOW_S,
                ["increases", "increases", "increases"],
            ),
            |_| [0.0, 0.0, 10.0],
        ),
        Spec(
            case(
                "Case 4",
                "Fig. 3.3(o–r)",
                ['o', 'p', 'q', 'r'],
                "10 sin t N on all three legs",
                CH3_SINE_WINDOW_S,
                ["periodic", "unchanged", "periodic"],
            ),
            |t| [10.0 * t.sin(); 3],
        ),
    ];
    let mut out = Vec::new();
    for Spec(mut case, input) in cases {
        let options = SimOptions {
            gravity_m_s2: G,
            ..Default::default()
        };
        let mut rig = SimRig::new(model, &home, options)?;
        let steps = (case.window_s / options.dt_s).round() as usize;
        for _ in 0..steps {
            let extra = input(rig.time_s);
            let effort: [f64; 6] =
                std::array::from_fn(|c| hold[c] + if c < 3 { extra[c] } else { 0.0 });
            rig.step_with_efforts(&effort)?;
            case.samples
                .push((rig.time_s, rig.plate_pose().position_m - home.position_m));
        }
        out.push(case);
    }
    Ok(out)
}

/// Window over which the constant-force cases' trends are read (s).
pub const CH3_WINDOW_S: f64 = 0.1;
/// Window of the sine case (s): long enough for the sine to act, short enough that the
/// light chapter-3 rig stays near home.
pub const CH3_SINE_WINDOW_S: f64 = 0.3;
/// A change smaller than this fraction of the largest is "unchanged".
pub const CH3_UNCHANGED: f64 = 0.01;
