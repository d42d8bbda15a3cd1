#!/usr/bin/env python3
"""The Cramér–Rao bound of the independent rig's record (issue #25, item 3), computed
here without the twin: how well `foreign_mixed6_1khz.csv` can determine each of the
twin's 20 identified parameters at best, from its exact noise.

The record is make_foreign.py's: the MuJoCo rig of foreign_mixed6_truth.json read at the
DAQ's samples, turned into the sensor's axes, scaled and biased. Its sensitivities to
each parameter, at the truth:
- the card's interval, the servo gain, the DAQ's start and the sensor's position by
  MuJoCo runs (central differences for the first three, one-sided for the position,
  on which the reading is linear);
- the rotation (a rotation vector v in sensor axes after the mounting, as the twin's:
  x' = exp(-[v]) x, so dx/dv_i = x × e_i), the biases and the scale factors in closed
  form, through the scale matrix m = I + diag(s) + cross-axis.
Its noise, per channel: white noise through the 50 Hz pole sampled at the DAQ's rate,
an AR(1) of spread N sqrt(pi f_c / 2) and rho = exp(-2 pi f_c / f_DAQ), plus the 16-bit
codes' quantisation, white of variance LSB^2 / 12 in the channel's units (the record's
sample times in the move, as the twin's fit takes them: 0 <= t - start <= the command's
duration). The information sum_c J_c^T (Sigma_AR + q^2 I)^-1 J_c, inverted: each
parameter's sigma with every parameter fitted together (the twin's `sigma`), written to
foreign_mixed6_bound.json in the twin's display units.

    python3 tests/reference/mujoco/make_bound.py     # ~5 min on one core (13 MuJoCo runs)
"""

import json
import math

import numpy as np
from scipy.linalg import cho_factor, cho_solve

import make_cards as cards
import make_foreign as foreign

HERE = foreign.HERE
DURATION_S = 1.89  # scenarios/mixed6.toml [profile] duration_s
TABLE = HERE / "cards_mixed6_setpoints.csv"

# The twin's parameters (src/identify/parameters.rs), in its order: key, display units
# per SI unit.
KEYS = (
    ["actual_interval_ms", "servo_gain_scale", "command_start_in_record_s"]
    + [f"sensor_position_{a}_mm" for a in "xyz"]
    + [f"sensor_rotation_{a}_deg" for a in "xyz"]
    + [f"accel_bias_{a}_mg" for a in "xyz"]
    + [f"gyro_bias_{a}_deg_s" for a in "xyz"]
    + [f"accel_scale_{a}_percent" for a in "xyz"]
    + [f"gyro_scale_{a}_percent" for a in "xyz"]
)
PER_SI = (
    [1e3, 1.0, 1.0]
    + [1e3] * 3
    + [math.degrees(1.0)] * 3
    + [1e3 / foreign.G] * 3
    + [math.degrees(1.0)] * 3
    + [100.0] * 3
    + [100.0] * 3
)


def scale_matrices(t):
    return [
        np.eye(3) + np.diag(np.array([t[f"accel_scale_{a}_percent"] for a in "xyz"]) / 100.0)
        + foreign.ACCEL_CROSS,
        np.eye(3) + np.diag(np.array([t[f"gyro_scale_{a}_percent"] for a in "xyz"]) / 100.0)
        + foreign.GYRO_CROSS,
    ]


def sensed(t, n=None):
    """The noiseless reading of the rig with secrets `t` at `n` DAQ samples (default:
    the record's), physical units, n x 6, in sensor axes before the scales, and the
    samples the fit takes."""
    times, since, moving, signal, _ = foreign.played(t, {}, TABLE, n)
    turn = foreign.rz(t["sensor_rotation_z_deg"])
    x = np.hstack([signal[:, :3] @ turn, signal[:, 3:] @ turn])
    ma, mg = scale_matrices(t)
    bias = np.array([t[f"accel_bias_{a}_mg"] * 1e-3 * foreign.G for a in "xyz"]
                    + [math.radians(t[f"gyro_bias_{a}_deg_s"]) for a in "xyz"])
    y = np.hstack([x[:, :3] @ ma.T, x[:, 3:] @ mg.T]) + bias
    start = t["command_start_in_record_s"]
    inside = (times - start >= 0.0) & (times - start <= DURATION_S)
    return y, x, inside


def main():
    truth = dict(foreign.TRUTH)
    y0, x0, inside = sensed(truth)
    n = len(y0)
    columns = []

    def central(key, delta):
        up, down = dict(truth), dict(truth)
        up[key] += delta
        down[key] -= delta
        return (sensed(up, n)[0] - sensed(down, n)[0]) / (2 * delta)

    # Per display unit of each key, then converted to SI below.
    columns.append(central("actual_interval_ms", 0.002))
    columns.append(central("servo_gain_scale", 0.01))
    columns.append(central("command_start_in_record_s", 1e-4))
    for a in "xyz":
        key = f"sensor_position_{a}_mm"
        moved = dict(truth)
        moved[key] += 1.0
        columns.append(sensed(moved, n)[0] - y0)
    ma, mg = scale_matrices(truth)
    for i in range(3):  # rotation: per radian, then per degree
        e = np.zeros(3)
        e[i] = 1.0
        d = np.hstack([np.cross(x0[:, :3], e) @ ma.T, np.cross(x0[:, 3:], e) @ mg.T])
        columns.append(d * math.radians(1.0))
    for k in range(6):  # biases: per mg, per deg/s
        d = np.zeros((n, 6))
        d[:, k] = 1e-3 * foreign.G if k < 3 else math.radians(1.0)
        columns.append(d)
    for k in range(6):  # scales: per percent
        d = np.zeros((n, 6))
        d[:, k] = x0[:, k] / 100.0
        columns.append(d)
    # Per SI unit: d/d(si) = d/d(display) * (display per si).
    jac = np.stack([c[inside] * p for c, p in zip(columns, PER_SI)], axis=2)  # m x 6 x 20
    m = jac.shape[0]
    rho = math.exp(-2 * math.pi * cards.BANDWIDTH_HZ / foreign.DAQ_HZ)
    info = np.zeros((len(KEYS), len(KEYS)))
    lsb = [foreign.LSB_V / foreign.ACCEL_V_PER_UNIT] * 3 + [foreign.LSB_V / foreign.GYRO_V_PER_UNIT] * 3
    lags = np.abs(np.subtract.outer(np.arange(m), np.arange(m)))
    for c in range(6):
        density = foreign.ACCEL_NOISE if c < 3 else foreign.GYRO_NOISE
        spread = density * math.sqrt(math.pi * cards.BANDWIDTH_HZ / 2)
        cov = spread**2 * rho**lags + np.eye(m) * lsb[c] ** 2 / 12.0
        f = cho_factor(cov)
        jc = jac[:, c, :]
        info += jc.T @ cho_solve(f, jc)
    cov = np.linalg.inv(info)
    sigma_si = np.sqrt(np.diag(cov))
    bound = {k: s * p for k, s, p in zip(KEYS, sigma_si, PER_SI)}
    out = {
        "record": "foreign_mixed6_1khz.csv",
        "samples": int(m),
        "noise": "AR(1) through the 50 Hz pole at the DAQ's rate, plus the 16-bit codes' LSB^2/12",
        "sigma": bound,
    }
    (HERE / "foreign_mixed6_bound.json").write_text(json.dumps(out, indent=2) + "\n")
    for k in KEYS:
        print(f"{k:28} {bound[k]:.4e}")


if __name__ == "__main__":
    main()
