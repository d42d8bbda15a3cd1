#!/usr/bin/env python3
"""MuJoCo reference of the sensor's record where the card has corners (issue #25).

`make_reference.py` plays a 1 ms Catmull-Rom card at 1 ms, whose knots sit on every
tick. A real card plays 10 ms points at another interval (10.12 ms), and wherever its
curve has a corner the servos' velocity feed-forward Kd q_sp' jumps: at the card's start
and its last point for every interpolation, and at every point for straight lines. There
the plate's acceleration jumps, and there a record says most about the card's clock.

This script integrates the same MJCF (built by make_reference.py from models/sp100d.urdf)
with RK4 at <= 0.05 ms on a grid that contains every knot of the card, the servo law
evaluated on the knot's segment (the left limit at a step's end, the right limit at its
start), and the sensor's one-pole filter (the AR10's 50 Hz, assets/sensors/ar10.toml)
integrated exactly over each fine step from the right limit at its start to the left
limit at its end. It writes, every 1 ms tick, the filtered specific force and body rate
at the sensor point: the noiseless record of an ideal-scale AR10 that the twin must
reproduce (tests/physics_reference.rs).

Independent of the twin: the card's curves are written here (Catmull-Rom by its
coefficients, straight lines, scipy's C2 CubicSpline with a zero start slope and
not-a-knot at the end), the filter is the closed form of the RC pole, the physics is
MuJoCo's. Only the set-point table comes from `twin export` (10 ms points, mm and deg).

    pip install mujoco==3.3.7 numpy scipy
    python3 tests/reference/mujoco/make_cards.py            # all cases, ~4 min on one core
    python3 tests/reference/mujoco/make_cards.py --check    # also at 0.025 ms: convergence
"""

import argparse
import math
import sys
from pathlib import Path

import mujoco
import numpy as np
from scipy.interpolate import CubicSpline

sys.path.insert(0, str(Path(__file__).resolve().parent))
import make_reference as ref  # noqa: E402

HERE = ref.HERE
BANDWIDTH_HZ = 50.0  # assets/sensors/ar10.toml, both triads
TAU_S = 1.0 / (2.0 * math.pi * BANDWIDTH_HZ)
SETTLE_S = 0.5
TICK_S = 1e-3
AFTER_LAST_S = 0.1  # recorded past the card's last point

# (file, set-point table, interpolation, actual interval (s), servo gain scale)
CASES = [
    ("cards_mixed6_cubic_soft.csv", "cards_mixed6_setpoints.csv", "cubic", 10.12e-3, 0.8),
    ("cards_mixed6_linear_stiff.csv", "cards_mixed6_setpoints.csv", "linear", 10.12e-3, 1.1),
    ("cards_mixed6_c2_soft.csv", "cards_mixed6_setpoints.csv", "c2_cubic", 10.09e-3, 0.8),
    ("cards_identify_cubic_stiff.csv", "cards_identify_setpoints.csv", "cubic", 10.12e-3, 1.1),
    ("cards_mixed6_cubic_friction.csv", "cards_mixed6_setpoints.csv", "cubic", 10.12e-3, 0.8,
     "sp100d_friction.urdf"),
]
# A rig with joint friction (issue #25 item 5): models/sp100d.urdf with a <dynamics> on
# each actuated joint, Coulomb and viscous, about 3 % of the mixed test's peak efforts
# (41 N on the legs, 3.0–6.0 N·m on the active joints, MuJoCo's run of the soft servos
# prints them) and 2–3 % of the soft servos' damping.
FRICTION_URDF = "sp100d_friction.urdf"
FRICTION = {"prismatic": 'damping="10" friction="1.5"', "active": 'damping="3" friction="0.15"'}


def write_friction_urdf():
    """HERE/FRICTION_URDF: models/sp100d.urdf with FRICTION on the actuated joints."""
    # After each actuated joint's <limit .../> line.
    lines, joint = ref.URDF.read_text().splitlines(keepends=True), None
    out = []
    for line in lines:
        out.append(line)
        if line.strip().startswith("<joint "):
            joint = line.split('name="')[1].split('"')[0]
        kind = joint.split("_", 1)[1] if joint and joint.startswith("leg") and "_" in joint else None
        if line.strip().startswith("<limit") and kind in FRICTION:
            indent = line[: len(line) - len(line.lstrip())]
            out.append(f"{indent}<dynamics {FRICTION[kind]}/>\n")
    (HERE / FRICTION_URDF).write_text("".join(out))


COLUMNS = ["time_s", "ax_m_s2", "ay_m_s2", "az_m_s2", "wx_rad_s", "wy_rad_s", "wz_rad_s"]


class Card:
    """The card's curve through points at k * T: per segment a polynomial, held before
    the first point and after the last (segment -1 and n - 1)."""

    def __init__(self, kind, interval, pts):
        self.kind, self.T, self.pts, self.n = kind, interval, pts, len(pts)
        self.t_end = (self.n - 1) * interval
        if kind == "cubic":
            self.cr = ref.CatmullRom(interval, pts)
        elif kind == "c2_cubic":
            x = np.arange(self.n) * interval
            self.cs = CubicSpline(x, pts, axis=0, bc_type=((1, np.zeros(6)), "not-a-knot"))
        elif kind != "linear":
            raise ValueError(kind)

    def knots(self):
        return np.arange(self.n) * self.T

    def segment(self, t):
        if t < 0.0:
            return -1
        return min(int(t / self.T), self.n - 1)

    def eval(self, k, t):
        """(q_sp, q_sp') of segment k at t."""
        if k < 0:
            return self.pts[0], np.zeros(6)
        if k >= self.n - 1:
            return self.pts[-1], np.zeros(6)
        u = t / self.T - k
        if self.kind == "linear":
            a, b = self.pts[k], self.pts[k + 1]
            return a + u * (b - a), (b - a) / self.T
        if self.kind == "cubic":
            c0, c1, c2, c3 = self.cr.c[k]
            return c0 + u * (c1 + u * (c2 + u * c3)), (c1 + u * (2 * c2 + 3 * u * c3)) / self.T
        c = self.cs.c[:, k, :]  # (4, 6), in powers of (t - x_k), highest first
        s = t - k * self.T
        q = ((c[0] * s + c[1]) * s + c[2]) * s + c[3]
        v = (3 * c[0] * s + 2 * c[1]) * s + c[2]
        return q, v


class CardRig(ref.Rig):
    """The rig of make_reference.py, its servos following one segment of a card at a time."""

    def __init__(self, links, joints, balls, dt, gain_scale):
        super().__init__(links, joints, balls, dt, "RK4")
        self.kp = self.kp * gain_scale
        self.kd = self.kd * gain_scale
        self.card, self.seg = None, -1

    def setpoint(self, d):
        """The card's set-point and rate at d.time on the current segment."""
        if self.card is None:
            return self.hold, np.zeros(6)
        return self.card.eval(self.seg, d.time)

    def sensed(self, t):
        """Forward at time t (the current segment's law), then specific force and body
        rate at the sensor point, sensor = plate axes."""
        self.d.time = t
        mujoco.mj_forward(self.m, self.d)
        return self.outputs(t)[0][13:19]

    def record(self, card, fine_dt, ticks=None):
        """Settle, then follow `card`; the filtered reading at each of `ticks` (s from the
        card's start, default every 1 ms to AFTER_LAST_S past its last point), and in
        self.joints the actuated joints' positions there (self.rest_q at rest)."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        mujoco.set_mjcb_control(self.control)
        try:
            self.card, self.hold = None, card.pts[0].copy()
            m.opt.timestep = fine_dt
            for j in range(round(SETTLE_S / fine_dt)):
                d.time = j * fine_dt
                mujoco.mj_step(m, d)
            y = self.sensed(0.0)  # the filter settled on the plate at rest
            self.rest = y.copy()
            self.rest_q = d.qpos[self.qadr].copy()  # the actuated joints at rest
            self.joints = []  # the actuated joints at each tick (changes from home)
            self.card = card
            if ticks is None:
                count = int((card.t_end + AFTER_LAST_S) / TICK_S)
                ticks = np.arange(1, count + 1) * TICK_S
                steps = round(count * TICK_S / fine_dt)
                grid = np.union1d(np.arange(0, steps + 1) * fine_dt, card.knots())
            else:
                steps = int(math.ceil(ticks[-1] / fine_dt - 1e-9))
                grid = np.union1d(np.arange(0, steps + 1) * fine_dt, card.knots())
                grid = np.union1d(grid[grid <= ticks[-1] + 1e-12], ticks)
            grid = grid[np.concatenate([[True], np.diff(grid) > 1e-12])]
            knots = set(np.round(card.knots() / 1e-12).astype(np.int64))
            self.seg = card.segment(0.5 * (grid[0] + grid[1]))
            x0 = self.sensed(0.0)  # the right limit at the card's start
            rows, tick = [], 0
            for a, b in zip(grid[:-1], grid[1:]):
                seg = card.segment(0.5 * (a + b))
                if seg != self.seg or int(round(a / 1e-12)) in knots:
                    self.seg = seg
                    x0 = self.sensed(a)  # the right limit at a knot
                h = b - a
                m.opt.timestep = h
                d.time = a
                mujoco.mj_step(m, d)
                x1 = self.sensed(b)  # the left limit at b
                e = math.exp(-h / TAU_S)
                c = TAU_S * (1.0 - e) / h
                y = e * y + (1.0 - c) * x1 + (c - e) * x0
                x0 = x1
                while tick < len(ticks) and abs(b - ticks[tick]) < 1e-12:
                    rows.append(np.concatenate([[ticks[tick]], y]))
                    self.joints.append(d.qpos[self.qadr].copy())
                    tick += 1
            assert tick == len(ticks), (tick, len(ticks))
            assert not self.saturated.any(), self.saturated
        finally:
            mujoco.set_mjcb_control(None)
        return np.array(rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--check", action="store_true", help="also run at 0.025 ms and compare")
    ap.add_argument("--only", help="run only the case whose file name contains this")
    args = ap.parse_args()
    write_friction_urdf()
    for name, table, kind, actual, scale, *urdf in CASES:
        if args.only and args.only not in name:
            continue
        links, joints, balls = ref.parse_urdf(HERE / urdf[0] if urdf else ref.URDF)
        interval, pts = ref.read_setpoints(HERE / table)
        card = Card(kind, actual, pts)
        rig = CardRig(links, joints, balls, ref.REF_DT, scale)
        rows = rig.record(card, ref.REF_DT)
        with open(HERE / name, "w") as f:
            f.write(",".join(COLUMNS) + "\n")
            for r in rows:
                f.write(",".join(f"{v:.9g}" for v in r) + "\n")
        print(f"{name}: {kind} card of {len(pts)} points of {interval * 1e3:g} ms played at "
              f"{actual * 1e3:g} ms, servos x{scale}: {len(rows)} ticks; peak efforts "
              + " ".join(f"{v:.4g}" for v in rig.peak_effort))
        if args.check:
            fine = CardRig(links, joints, balls, ref.FINE_DT, scale).record(card, ref.FINE_DT)
            diff = np.abs(fine[:, 1:] - rows[:, 1:]).max(axis=0)
            print("  0.05 ms against 0.025 ms, max |difference| per channel:",
                  " ".join(f"{v:.2e}" for v in diff))


if __name__ == "__main__":
    main()
