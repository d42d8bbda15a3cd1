#!/usr/bin/env python3
"""A hardware-like record of a rig with secret parameters, written without the twin
(issue #25): what `twin compare` must fit as it would a real rig's.

The rig is MuJoCo's (make_reference.py's MJCF from models/sp100d.urdf, RK4 on a grid
through every point of the card, make_cards.py), playing `twin export`'s 10 ms points of
the mixed test at the secret interval, with the secret servo gains, the sensor at its
secret place and turn. The record is the AR10's chain written here from its preset's
numbers (assets/sensors/ar10.toml): the 50 Hz pole (make_cards.py), the secret scale
factors (the preset's cross-axis), the secret biases, white noise through the pole
sampled at the DAQ's rate (an AR(1) with rho = exp(-2 pi 50 Hz / f_DAQ), its stationary
spread N sqrt(pi f_c / 2)), the output V = V0 + k x, the 16-bit codes over +-10 V. The
DAQ is started by hand before the move (the rig at rest on the first point for its
settle and after) and stopped after it. Columns as LabVIEW's CSV export of the six
channels: `Time (s),AR10 Ax (V),...`.

    python3 tests/reference/mujoco/make_foreign.py     # ~40 s on one core
    python3 tests/reference/mujoco/make_foreign.py --seed 26   # the same rig, other noise:
                                                               # foreign_mixed6_1khz_seed26.csv
    python3 tests/reference/mujoco/make_foreign.py --setpoints TABLE.csv --name STEM --seed N
        # the same rig playing another table (twin iterate's table.csv): STEM.csv
    ... --ideal   # also STEM_ideal.csv: the reading without the sensor's own error (its
                  # pole alone, at its place and turn), to split a record's error
    ... --encoders  # also the card's encoder log: six more columns, `Enc leg1_prismatic
                    # (mm)` ... `Enc leg3_active (deg)`, the actuated joints' changes from
                    # home in whole counts (ENCODER_COUNT_MM, ENCODER_COUNT_DEG)
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_cards as cards  # noqa: E402
import make_reference as ref  # noqa: E402

HERE = ref.HERE
G = 9.80665
DAQ_HZ = 1000.0
SEED = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 25
QUIET = "--quiet" in sys.argv  # no noise, no codes: what the fit would see without them

# The secret rig, in the fit's parameters' display units (src/identify/parameters.rs).
TRUTH = {
    "actual_interval_ms": 10.09,
    "servo_gain_scale": 0.8,
    "command_start_in_record_s": 0.7312,
    "sensor_position_x_mm": 83.0,
    "sensor_position_y_mm": 47.0,
    "sensor_position_z_mm": 32.0,
    "sensor_rotation_x_deg": 0.0,
    "sensor_rotation_y_deg": 0.0,
    "sensor_rotation_z_deg": 2.0,
    "accel_bias_x_mg": 10.0,
    "accel_bias_y_mg": -8.0,
    "accel_bias_z_mg": 12.0,
    "gyro_bias_x_deg_s": 0.8,
    "gyro_bias_y_deg_s": -0.6,
    "gyro_bias_z_deg_s": 0.2,
    "accel_scale_x_percent": 1.2,
    "accel_scale_y_percent": -0.1,
    "accel_scale_z_percent": 0.15,
    "gyro_scale_x_percent": 0.3,
    "gyro_scale_y_percent": -0.2,
    "gyro_scale_z_percent": 1.1,
    # The joints' Coulomb friction and damping as the rig's URDF declares them (none
    # on sp100d.urdf).
    "joint_friction_scale": 1.0,
    "joint_damping_scale": 1.0,
}
AFTER_S = 0.5  # the DAQ stopped this long after the card's last point
# Other rigs (not committed; `--case NAME --out DIR`): what changes from the one above.
CASES = {
    "stiff500": {"servo_gain_scale": 1.1, "rate_hz": 500.0},
    "linear": {"interpolation": "linear"},
    "c2": {"interpolation": "c2_cubic"},
    "designed": {"setpoints": "cards_identify_setpoints.csv"},
    # The rig with joint friction (make_cards.py's sp100d_friction.urdf, issue #25 item 5).
    "friction": {"urdf": "sp100d_friction.urdf"},
}

# assets/sensors/ar10.toml
ACCEL_CROSS = np.array([[0.0, 0.004, -0.003], [0.002, 0.0, 0.005], [-0.004, 0.003, 0.0]])
GYRO_CROSS = np.array([[0.0, 0.003, -0.002], [0.004, 0.0, 0.002], [-0.003, 0.002, 0.0]])
ACCEL_NOISE = 300e-6 * G  # m/s^2 per sqrt(Hz)
GYRO_NOISE = math.radians(0.063)  # rad/s per sqrt(Hz)
ACCEL_V_PER_UNIT = 0.2 / G
GYRO_V_PER_UNIT = 1.6667e-3 / math.radians(1.0)
ZERO_V = 2.5
LSB_V = 20.0 / 65536
# The card's encoders (assumed; the thesis gives no resolution): a 0.5 um count on the
# legs (a 5 mm ball-screw lead over 10 000 counts a turn), 0.001 deg on the active joints.
ENCODER_COUNT_MM = 0.0005
ENCODER_COUNT_DEG = 0.001
ENCODER_COLUMNS = [f"Enc leg{i}_prismatic (mm)" for i in (1, 2, 3)] + [
    f"Enc leg{i}_active (deg)" for i in (1, 2, 3)]


def rz(deg):
    c, s = math.cos(math.radians(deg)), math.sin(math.radians(deg))
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def played(t, extra, table, n=None):
    """The rig of the secrets `t` (and the case's `extra`) playing `table`, read at the
    DAQ's samples (`n` of them, default to AFTER_S past the card's last point): (times
    from the DAQ's start, time from the card's start, whether the card has started, the
    filtered reading in plate axes n x 6, the rig)."""
    ref.SENSOR_P = np.array([t[f"sensor_position_{a}_mm"] for a in "xyz"]) * 1e-3
    links, joints, balls = ref.parse_urdf(HERE / extra["urdf"] if "urdf" in extra else ref.URDF)
    interval, pts = ref.read_setpoints(table)
    card = cards.Card(extra.get("interpolation", "cubic"), t["actual_interval_ms"] * 1e-3, pts)
    rig = cards.CardRig(links, joints, balls, ref.REF_DT, t["servo_gain_scale"])
    # The DAQ's samples: before the move the rig rests on the first point; the reference
    # is read at each sample's own time on the card's clock.
    start = t["command_start_in_record_s"]
    end = card.t_end + AFTER_S
    n = n or int(round((start + end) * DAQ_HZ)) + 1
    times = np.arange(n) / DAQ_HZ
    since = times - start  # time from the card's start
    moving = since > 1e-12
    rows = rig.record(card, ref.REF_DT, ticks=since[moving])
    signal = np.empty((n, 6))
    signal[~moving] = rig.rest  # the filtered reading at rest before the move
    signal[moving] = rows[:, 1:7]
    return times, since, moving, signal, rig


def main():
    t = dict(TRUTH)
    case = sys.argv[sys.argv.index("--case") + 1] if "--case" in sys.argv else None
    out_dir = Path(sys.argv[sys.argv.index("--out") + 1]) if "--out" in sys.argv else HERE
    extra = CASES.get(case, {})
    t.update({k: v for k, v in extra.items() if k in TRUTH})
    global DAQ_HZ
    DAQ_HZ = extra.get("rate_hz", DAQ_HZ)
    table = HERE / extra.get("setpoints", "cards_mixed6_setpoints.csv")
    if "--setpoints" in sys.argv:  # another table on the same rig (`twin iterate`'s)
        table = Path(sys.argv[sys.argv.index("--setpoints") + 1])
    times, since, moving, signal, rig = played(t, extra, table)
    start = t["command_start_in_record_s"]
    n = len(times)
    encoders = np.empty((n, 6))  # the actuated joints, mm and deg, in whole counts
    encoders[~moving] = rig.rest_q
    encoders[moving] = np.array(rig.joints)
    encoders[:, :3] = np.round(encoders[:, :3] * 1e3 / ENCODER_COUNT_MM) * ENCODER_COUNT_MM
    encoders[:, 3:] = np.round(np.degrees(encoders[:, 3:]) / ENCODER_COUNT_DEG) * ENCODER_COUNT_DEG
    encoders += 0.0  # no "-0.0000"
    with_encoders = "--encoders" in sys.argv
    # Sensor axes: turned from the plate's by the secret rotation.
    turn = rz(t["sensor_rotation_z_deg"])
    f = signal[:, :3] @ turn  # rows: R^T f
    w = signal[:, 3:] @ turn
    rng = np.random.default_rng(SEED)
    out = np.empty((n, 6))
    ideal = np.empty((n, 6))  # the sensor's pole alone, at its place and turn: `--ideal`
    for k, (x, cross, scale, bias, density, per_unit) in enumerate(
        [
            (f, ACCEL_CROSS, [t[f"accel_scale_{a}_percent"] for a in "xyz"],
             [t[f"accel_bias_{a}_mg"] * 1e-3 * G for a in "xyz"], ACCEL_NOISE, ACCEL_V_PER_UNIT),
            (w, GYRO_CROSS, [t[f"gyro_scale_{a}_percent"] for a in "xyz"],
             [math.radians(t[f"gyro_bias_{a}_deg_s"]) for a in "xyz"], GYRO_NOISE, GYRO_V_PER_UNIT),
        ]
    ):
        m = np.eye(3) + np.diag(np.array(scale) / 100.0) + cross
        sensed = x @ m.T + np.array(bias)
        ideal[:, 3 * k: 3 * k + 3] = ZERO_V + per_unit * x
        rho = math.exp(-2 * math.pi * cards.BANDWIDTH_HZ / DAQ_HZ)
        spread = density * math.sqrt(math.pi * cards.BANDWIDTH_HZ / 2)
        noise = np.empty((n, 3))
        noise[0] = spread * rng.standard_normal(3)
        kick = spread * math.sqrt(1 - rho * rho)
        for i in range(1, n):
            noise[i] = rho * noise[i - 1] + kick * rng.standard_normal(3)
        if QUIET:
            out[:, 3 * k: 3 * k + 3] = ZERO_V + per_unit * sensed
            continue
        volts = ZERO_V + per_unit * (sensed + noise)
        out[:, 3 * k: 3 * k + 3] = np.clip(np.round(volts / LSB_V), -32768, 32767) * LSB_V
    stem = "foreign_mixed6_1khz" if SEED == 25 else f"foreign_mixed6_1khz_seed{SEED}"
    name = f"{stem}_quiet.csv" if QUIET else f"{stem}.csv"
    if case:
        name = f"foreign_{case}.csv"
    if "--name" in sys.argv:
        name = sys.argv[sys.argv.index("--name") + 1] + ".csv"
    with open(out_dir / name, "w") as fh:
        fh.write("Time (s),AR10 Ax (V),AR10 Ay (V),AR10 Az (V),AR10 Wx (V),AR10 Wy (V),AR10 Wz (V)"
                 + "".join("," + c for c in ENCODER_COLUMNS if with_encoders) + "\n")
        for i in range(n):
            enc = "".join(f",{v:.4f}" for v in encoders[i]) if with_encoders else ""
            fh.write(f"{times[i]:.6f}," + ",".join(f"{v:.9f}" if QUIET else f"{v:.6f}" for v in out[i])
                     + enc + "\n")
    truth = {
        "record": name,
        "assumed_scenario": "scenarios/mixed6.toml",
        "rig": extra.get("urdf", "models/sp100d.urdf"),
        "sample_rate_hz": DAQ_HZ,
        "seed": SEED,
        "samples": n,
        "parameters": t,
    }
    if "--ideal" in sys.argv:  # beside it, what the sensor would read without its own error
        with open(out_dir / name.replace(".csv", "_ideal.csv"), "w") as fh:
            fh.write("Time (s),AR10 Ax (V),AR10 Ay (V),AR10 Az (V),AR10 Wx (V),AR10 Wy (V),AR10 Wz (V)\n")
            for i in range(n):
                fh.write(f"{times[i]:.6f}," + ",".join(f"{v:.9f}" for v in ideal[i]) + "\n")
    if QUIET or "--name" in sys.argv:
        return
    truth_name = f"foreign_{case}_truth.json" if case else (
        "foreign_mixed6_truth.json" if SEED == 25 else f"{stem}_truth.json")
    (out_dir / truth_name).write_text(json.dumps(truth, indent=2) + "\n")
    print(f"{name}: {n} samples at {DAQ_HZ:g} Hz, the card starting at {start} s")


if __name__ == "__main__":
    main()
