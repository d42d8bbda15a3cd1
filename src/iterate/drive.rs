//! The drive a table was planned from, as a file (`drive.csv`): what `twin iterate`
//! writes beside each table and reads back with `--drive`, so that the next iteration
//! on the hardware starts from the drive the rig just played. One row per sample of the
//! scenario's profile: `time_s`, then the plate pose `x_mm`, `y_mm`, `z_mm` (from the
//! base's centre, base axes) and `roll_deg`, `pitch_deg`, `yaw_deg` (eq. 2.1's 3-2-1
//! angles).

use std::path::Path;

use nalgebra::Vector6;

use crate::model::Pose;
use crate::pipeline::profile::Trajectory;

/// The file's columns.
pub const COLUMNS: [&str; 7] = [
    "time_s",
    "x_mm",
    "y_mm",
    "z_mm",
    "roll_deg",
    "pitch_deg",
    "yaw_deg",
];

/// `drive` as `drive.csv`'s text.
pub fn to_csv(drive: &Trajectory) -> String {
    let mut text = COLUMNS.join(",") + "\n";
    for s in &drive.samples {
        let x = s.pose.to_vector();
        text += &format!(
            "{:.6},{:.9},{:.9},{:.9},{:.9},{:.9},{:.9}\n",
            s.time_s,
            x[0] * 1e3,
            x[1] * 1e3,
            x[2] * 1e3,
            x[3].to_degrees(),
            x[4].to_degrees(),
            x[5].to_degrees()
        );
    }
    text
}

/// Reads a drive written for `reference` (the scenario's command: the same samples at
/// the same times): its poses, and its velocities the reference's plus the central
/// difference of the change. Errors name the file, the line and the column.
pub fn read(path: &Path, reference: &Trajectory) -> Result<Trajectory, String> {
    let file = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("{file}: cannot read: {e}"))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    if header.trim() != COLUMNS.join(",") {
        return Err(format!(
            "{file}: line 1: header `{header}`; expected `{}` (the drive.csv `twin iterate` writes)",
            COLUMNS.join(",")
        ));
    }
    let mut poses = Vec::with_capacity(reference.samples.len());
    for (k, line) in lines.enumerate() {
        let at = k + 2;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != COLUMNS.len() {
            return Err(format!(
                "{file}: line {at}: {} values; expected {}",
                cells.len(),
                COLUMNS.len()
            ));
        }
        let mut v = [0.0; 7];
        for (c, cell) in cells.iter().enumerate() {
            v[c] = match cell.trim().parse::<f64>() {
                Ok(x) if x.is_finite() => x,
                _ => {
                    return Err(format!(
                        "{file}: line {at}: `{}` = \"{cell}\"; expected a finite number",
                        COLUMNS[c]
                    ));
                }
            };
        }
        let Some(sample) = reference.samples.get(k) else {
            return Err(format!(
                "{file}: line {at}: more samples than the scenario's {}",
                reference.samples.len()
            ));
        };
        if (v[0] - sample.time_s).abs() > 1e-6 {
            return Err(format!(
                "{file}: line {at}: time_s = {}; expected {:.6}, the scenario's sample {k}",
                v[0], sample.time_s
            ));
        }
        poses.push(Pose::change_from_mm_deg([
            v[1], v[2], v[3], v[4], v[5], v[6],
        ]));
    }
    if poses.len() != reference.samples.len() {
        return Err(format!(
            "{file}: {} samples; expected the scenario's {}",
            poses.len(),
            reference.samples.len()
        ));
    }
    let change: Vec<Vector6<f64>> = poses
        .iter()
        .zip(&reference.samples)
        .map(|(p, s)| p - s.pose.to_vector())
        .collect();
    let h = reference.sample_interval_s;
    let n = change.len();
    let mut drive = reference.clone();
    for (k, s) in drive.samples.iter_mut().enumerate() {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let rate = if b > a {
            (change[b] - change[a]) / ((b - a) as f64 * h)
        } else {
            Vector6::zeros()
        };
        s.pose = Pose::from_vector(&poses[k]);
        s.velocity += rate;
    }
    Ok(drive)
}
