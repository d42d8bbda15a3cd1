#!/usr/bin/env python3
"""MuJoCo reference run of the SP-100D rig on the mixed6 set-points (see README.md here).

Builds an MJCF model from models/sp100d.urdf (tree + two <twin:ball_constraint> loop
closures), drives the six actuated joints with the twin's servo law
f = Kp (q_sp - q) + Kd (qdot_sp - qdot) (clamped to the URDF effort) on a uniform
Catmull-Rom spline through the 1 ms set-points, settles 0.5 s at the first set-point,
then runs 1.89 s and writes the state at the end of each 1 ms tick:

  mixed6_reference.csv          RK4 at 0.05 ms (the reference)
  mixed6_mujoco_euler_1ms.csv   MuJoCo's default (semi-implicit) Euler at 1 ms

and prints the checks (home assembly, settle, convergence 0.05 vs 0.025 ms, Euler
deviations, accelerometer vs finite difference, static efforts, step timings).

Usage (from the repository root):
    python3 tests/reference/mujoco/make_reference.py [--setpoints CSV] [--quick]

--setpoints CSV   read the set-points from CSV (as `twin export` writes it) and copy it to
                  tests/reference/mujoco/mixed6_1ms_setpoints.csv; default: that copy.
--quick           skip the 0.025 ms convergence run.
"""

import argparse
import math
import shutil
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[2]
URDF = ROOT / "models" / "sp100d.urdf"
SETPOINTS = HERE / "mixed6_1ms_setpoints.csv"
OUT_REF = HERE / "mixed6_reference.csv"
OUT_EULER = HERE / "mixed6_mujoco_euler_1ms.csv"

TWIN_NS = "urn:twin:urdf"
GRAVITY = np.array([0.0, 0.0, -9.81])
SENSOR_P = np.array([0.080, 0.050, 0.030])  # plate frame (m); sensor axes = plate axes

# Servo gains (src/pipeline/card.rs ServoGains::default).
KP_PRISMATIC, KD_PRISMATIC = 47600.0, 530.0  # N/m, N·s/m
KP_REVOLUTE, KD_REVOLUTE = 12700.0, 140.0  # N·m/rad, N·m·s/rad

# Loop closures (MJCF connect): time constant 0.5 ms, critical damping, impedance at
# MuJoCo's maximum 0.9999 whatever the violation (hard as MuJoCo's soft constraints go).
CONNECT_SOLREF = "0.0005 1"
CONNECT_SOLIMP = "0.9999 0.9999 0.001 0.5 2"
# Joint friction (MJCF frictionloss): a 0.1 ms time constant, twice the reference's step
# (MuJoCo's least), the impedance as the closures'.
FRICTION_SOLREF = "0.0001 1"

SETTLE_S = 0.5
RUN_S = 1.89
TICK_S = 0.001
REF_DT = 5e-5
FINE_DT = 2.5e-5
EULER_DT = 1e-3

ACTUATED = [f"leg{i}_prismatic" for i in (1, 2, 3)] + [f"leg{i}_active" for i in (1, 2, 3)]
LEG2_BALL = ["leg2_ball_twist", "leg2_ball_tilt", "leg2_ball_roll"]
COLUMNS = (
    ["time_s"]
    + [f"leg{i}_prismatic_m" for i in (1, 2, 3)]
    + [f"leg{i}_active_rad" for i in (1, 2, 3)]
    + ["px_m", "py_m", "pz_m", "roll_rad", "pitch_rad", "yaw_rad"]
    + ["ax_m_s2", "ay_m_s2", "az_m_s2", "wx_rad_s", "wy_rad_s", "wz_rad_s"]
)


# --------------------------------------------------------------------------- URDF


def vec(s, n=3):
    v = [float(x) for x in s.split()] if s else [0.0] * n
    assert len(v) == n, s
    return np.array(v)


def rpy_matrix(rpy):
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def origin_of(elem):
    """(xyz, R) of an element's <origin> child (identity when absent)."""
    o = elem.find("origin") if elem is not None else None
    if o is None:
        return np.zeros(3), np.eye(3)
    return vec(o.get("xyz")), rpy_matrix(vec(o.get("rpy")))


def parse_urdf(path):
    root = ET.parse(path).getroot()
    links = {}
    for link in root.findall("link"):
        inertial = link.find("inertial")
        if inertial is None:
            links[link.get("name")] = None
            continue
        xyz, rot = origin_of(inertial)
        i = inertial.find("inertia")
        g = {k: float(i.get(k)) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        tensor = np.array(
            [[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]]
        )
        links[link.get("name")] = {
            "mass": float(inertial.find("mass").get("value")),
            "com": xyz,
            # The tensor is about the COM in the inertial frame; MJCF fullinertia is given
            # in the body frame (with pos = COM), so rotate it: I_body = R I R^T.
            "inertia": rot @ tensor @ rot.T,
        }
    joints = {}
    for j in root.findall("joint"):
        xyz, rot = origin_of(j)
        limit = j.find("limit")
        axis = j.find("axis")
        joints[j.get("name")] = {
            "type": j.get("type"),
            "parent": j.find("parent").get("link"),
            "child": j.find("child").get("link"),
            "xyz": xyz,
            "rot": rot,
            "axis": vec(axis.get("xyz")) if axis is not None else np.array([1.0, 0, 0]),
            "effort": float(limit.get("effort")) if limit is not None else 0.0,
            # <dynamics friction damping> (zero where absent): MuJoCo's frictionloss, a
            # constraint (hard as its soft constraints go, FRICTION_SOLREF), and its
            # joint damping.
            "friction": float(dyn.get("friction", 0.0)) if (dyn := j.find("dynamics")) is not None else 0.0,
            "damping": float(dyn.get("damping", 0.0)) if dyn is not None else 0.0,
        }
    balls = []
    for b in root.findall(f"{{{TWIN_NS}}}ball_constraint"):
        a = b.find(f"{{{TWIN_NS}}}body_a")
        c = b.find(f"{{{TWIN_NS}}}body_b")
        balls.append(
            {
                "name": b.get("name"),
                "body_a": a.get("link"),
                "xyz_a": vec(a.get("xyz")),
                "body_b": c.get("link"),
                "xyz_b": vec(c.get("xyz")),
            }
        )
    return links, joints, balls


def fmt(v):
    return " ".join(f"{x:.17g}" for x in v)


def quat_of(rot):
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(rot).reshape(9))
    return q


def build_mjcf(links, joints, balls, dt, integrator, solref=CONNECT_SOLREF):
    """MJCF text of the rig, and facts about the conversion for the checks."""
    children = {}
    for name, j in joints.items():
        children.setdefault(j["parent"], []).append(name)

    # Leg 2's spherical joint: three revolutes with zero-mass links between them, axes
    # meeting at one point. Collapse into one ball joint on the plate body at that point.
    tw, ti, ro = (joints[n] for n in LEG2_BALL)
    assert tw["parent"] == "leg2_rod" and tw["child"] == ti["parent"] and ti["child"] == ro["parent"]
    assert ro["child"] == "top_plate"
    for n in LEG2_BALL[:-1]:
        assert links[joints[n]["child"]] is None, "the links inside the spherical joint must be massless"
    # rod -> plate at zero angles
    rot_rp = tw["rot"] @ ti["rot"] @ ro["rot"]
    pos_rp = tw["xyz"] + tw["rot"] @ (ti["xyz"] + ti["rot"] @ ro["xyz"])
    centre_rod = tw["xyz"]  # twist axis passes through its joint origin
    assert np.allclose(ti["xyz"], 0.0), "tilt axis must pass through the twist joint origin"
    centre_plate = rot_rp.T @ (centre_rod - pos_rp)  # ball centre in the plate frame
    # the roll axis (through the plate frame origin, along its axis) must pass through it
    roll_axis = ro["axis"] / np.linalg.norm(ro["axis"])
    miss = np.linalg.norm(np.cross(centre_plate, roll_axis))
    facts = {"ball_centre_plate": centre_plate, "roll_axis_miss_m": miss, "rod_to_plate": (pos_rp, rot_rp)}

    def body(link, xyz, rot, joint_xml, indent):
        sp = "  " * indent
        out = [f'{sp}<body name="{link}" pos="{fmt(xyz)}" quat="{fmt(quat_of(rot))}">']
        inertial = links[link]
        I = inertial["inertia"]
        out.append(
            f'{sp}  <inertial pos="{fmt(inertial["com"])}" mass="{inertial["mass"]:.17g}" '
            f'fullinertia="{fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>'
        )
        out += [f"{sp}  {x}" for x in joint_xml]
        if link == "top_plate":
            out.append(f'{sp}  <site name="imu" pos="{fmt(SENSOR_P)}"/>')
        for jn in children.get(link, []):
            if jn in LEG2_BALL:
                continue
            j = joints[jn]
            kind = {"revolute": "hinge", "continuous": "hinge", "prismatic": "slide"}[j["type"]]
            friction = (f' frictionloss="{j["friction"]!r}" solreffriction="{FRICTION_SOLREF}"'
                        f' solimpfriction="{CONNECT_SOLIMP}"' if j["friction"] else "")
            jx = [f'<joint name="{jn}" type="{kind}" pos="0 0 0" axis="{fmt(j["axis"])}" '
                  f'damping="{fmt([j["damping"]])}" armature="0"{friction}/>']
            out += body(j["child"], j["xyz"], j["rot"], jx, indent + 1)
        if link == "leg2_rod":
            jx = [f'<joint name="leg2_ball" type="ball" pos="{fmt(centre_plate)}" damping="0" armature="0"/>']
            out += body("top_plate", pos_rp, rot_rp, jx, indent + 1)
        out.append(f"{sp}</body>")
        return out

    # base_link is fixed to the world: a body with no joint.
    tree = body("base_link", np.zeros(3), np.eye(3), [], 2)
    eq = [
        f'    <connect name="{b["name"]}" body1="{b["body_a"]}" body2="{b["body_b"]}" '
        f'anchor="{fmt(b["xyz_a"])}" solref="{solref}" solimp="{CONNECT_SOLIMP}"/>'
        for b in balls
    ]
    xml = "\n".join(
        [
            '<mujoco model="sp100d">',
            '  <compiler angle="radian" inertiafromgeom="false" autolimits="false"/>',
            f'  <option timestep="{dt!r}" integrator="{integrator}" gravity="{fmt(GRAVITY)}"'
            ' solver="Newton" tolerance="1e-15" iterations="100" ls_iterations="50" jacobian="dense">',
            '    <flag contact="disable"/>',
            "  </option>",
            '  <default><geom contype="0" conaffinity="0"/></default>',
            "  <worldbody>",
            *tree,
            "  </worldbody>",
            "  <equality>",
            *eq,
            "  </equality>",
            "</mujoco>",
        ]
    )
    return xml, facts


# --------------------------------------------------------------------------- set-points


def read_setpoints(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    want = ["time_s"] + [f"leg{i}_prismatic_mm" for i in (1, 2, 3)] + [f"leg{i}_active_deg" for i in (1, 2, 3)]
    if header != want:
        sys.exit(f"{path}: header {header}, expected {want}")
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    t = data[:, 0]
    interval = t[1] - t[0]
    if not np.allclose(np.diff(t), interval, atol=1e-9) or abs(t[0]) > 1e-12:
        sys.exit(f"{path}: times are not k * {interval}")
    pts = np.empty((len(t), 6))
    pts[:, :3] = data[:, 1:4] * 1e-3
    pts[:, 3:] = np.radians(data[:, 4:7])
    return interval, pts


class CatmullRom:
    """Uniform Catmull-Rom through points at k * h, ends extended linearly; held after the last."""

    def __init__(self, h, pts):
        n = len(pts)
        e = np.vstack([2 * pts[0] - pts[1], pts, 2 * pts[-1] - pts[-2]])
        p0, p1, p2, p3 = e[:-3], e[1:-2], e[2:-1], e[3:]
        self.c = np.stack(
            [p1, 0.5 * (p2 - p0), p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3, 0.5 * (-p0 + 3 * p1 - 3 * p2 + p3)], axis=1
        )  # (n-1 segments, 4, 6)
        self.h, self.n, self.last = h, n, pts[-1].copy()
        self.t_end = (n - 1) * h

    def __call__(self, t):
        """(value, time derivative) at t; at t = t_end exactly the spline's left limit."""
        if t > self.t_end + 1e-12:
            return self.last, np.zeros(6)
        s = max(t, 0.0) / self.h
        k = min(int(s), self.n - 2)
        u = s - k
        c0, c1, c2, c3 = self.c[k]
        return c0 + u * (c1 + u * (c2 + u * c3)), (c1 + u * (2 * c2 + 3 * u * c3)) / self.h


# --------------------------------------------------------------------------- simulation


class Rig:
    def __init__(self, links, joints, balls, dt, integrator, solref=CONNECT_SOLREF):
        self.xml, self.facts = build_mjcf(links, joints, balls, dt, integrator, solref)
        self.m = mujoco.MjModel.from_xml_string(self.xml)
        self.d = mujoco.MjData(self.m)
        m = self.m
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in ACTUATED]
        self.qadr = np.array([m.jnt_qposadr[j] for j in jid])
        self.dadr = np.array([m.jnt_dofadr[j] for j in jid])
        self.kp = np.array([KP_PRISMATIC] * 3 + [KP_REVOLUTE] * 3)
        self.kd = np.array([KD_PRISMATIC] * 3 + [KD_REVOLUTE] * 3)
        self.effort = np.array([joints[n]["effort"] for n in ACTUATED])
        self.plate = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "top_plate")
        self.site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "imu")
        self.balls = balls
        self.body_a = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b["body_a"]) for b in balls]
        self.body_b = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, b["body_b"]) for b in balls]
        self.hold = np.zeros(6)
        self.spline = None  # None: hold self.hold with zero velocity
        self.saturated = np.zeros(6, dtype=int)
        self.last_effort = np.zeros(6)
        self.peak_effort = np.zeros(6)  # the largest |f| of each servo so far

    def setpoint(self, d):
        """The set-point and its rate at d.time."""
        if self.spline is None:
            return self.hold, np.zeros(6)
        return self.spline(d.time)

    def control(self, m, d):
        """The servo law, evaluated at every force evaluation (each RK4 stage)."""
        qsp, vsp = self.setpoint(d)
        f = self.kp * (qsp - d.qpos[self.qadr]) + self.kd * (vsp - d.qvel[self.dadr])
        sat = np.abs(f) > self.effort
        if sat.any():
            self.saturated += sat
            f = np.clip(f, -self.effort, self.effort)
        d.qfrc_applied[self.dadr] = f
        self.last_effort = f
        self.peak_effort = np.maximum(self.peak_effort, np.abs(f))

    def closure_gaps(self):
        d = self.d
        gaps = []
        for k, b in enumerate(self.balls):
            pa = d.xpos[self.body_a[k]] + d.xmat[self.body_a[k]].reshape(3, 3) @ b["xyz_a"]
            pb = d.xpos[self.body_b[k]] + d.xmat[self.body_b[k]].reshape(3, 3) @ b["xyz_b"]
            gaps.append(np.linalg.norm(pa - pb))
        return np.array(gaps)

    def outputs(self, t):
        """One output row at the current state (forward already computed)."""
        d, m = self.d, self.m
        mujoco.mj_rnePostConstraint(m, d)
        acc = np.zeros(6)
        mujoco.mj_objectAcceleration(m, d, mujoco.mjtObj.mjOBJ_SITE, self.site, acc, 0)
        vel = np.zeros(6)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, self.site, vel, 0)
        R = d.xmat[self.plate].reshape(3, 3).copy()
        # cacc (so mj_objectAcceleration) has the world accelerating at -g (MuJoCo's
        # convention, as its accelerometer uses): lin = a_p - g. Kept explicit here:
        a_p = acc[3:] + GRAVITY
        f = R.T @ (a_p - GRAVITY)
        w = R.T @ vel[:3]
        roll = math.atan2(R[2, 1], R[2, 2])  # nalgebra euler_angles (R = Rz Ry Rx)
        pitch = -math.asin(max(-1.0, min(1.0, R[2, 0])))
        yaw = math.atan2(R[1, 0], R[0, 0])
        row = np.concatenate(
            [[t], d.qpos[self.qadr], d.xpos[self.plate], [roll, pitch, yaw], f, w]
        )
        return row, a_p, d.site_xpos[self.site].copy(), R

    def run(self, pts, spline, record_fd=False):
        """Settle 0.5 s at pts[0], reset the clock, follow the spline for RUN_S."""
        m, d = self.m, self.d
        dt = m.opt.timestep
        sub = round(TICK_S / dt)
        assert abs(sub * dt - TICK_S) < 1e-15
        mujoco.mj_resetData(m, d)  # qpos0: all joints 0 = the URDF home
        mujoco.set_mjcb_control(self.control)
        try:
            mujoco.mj_forward(m, d)
            res = {"home_gap": self.closure_gaps(), "home_plate": d.xpos[self.plate].copy()}
            # settle
            self.hold, self.spline = pts[0].copy(), None
            n_settle = round(SETTLE_S / dt)
            for j in range(n_settle):
                d.time = j * dt
                mujoco.mj_step(m, d)
            mujoco.mj_forward(m, d)
            res["settle_plate"] = d.xpos[self.plate].copy()
            res["settle_R"] = d.xmat[self.plate].reshape(3, 3).copy()
            res["settle_gap"] = self.closure_gaps()
            res["settle_effort"] = self.last_effort.copy()
            res["settle_row"] = self.outputs(0.0)[0]
            res["settle_q"] = d.qpos[self.qadr].copy()
            res["settle_qvel_max"] = np.abs(d.qvel).max()
            res["static_effort"] = self.static_efforts()
            res["settle_saturated"] = self.saturated.copy()
            self.saturated[:] = 0
            # run
            d.time = 0.0
            self.spline = spline
            n_ticks = round(RUN_S / TICK_S)
            rows, acc_world, acc_mid, gap_max = [], [], [], 0.0
            fd_pos = [d.site_xpos[self.site].copy()] if record_fd else None
            fd_R = [d.xmat[self.plate].reshape(3, 3).copy()] if record_fd else None
            step_wall = 0.0
            for k in range(n_ticks):
                for s in range(sub):
                    d.time = (k * sub + s) * dt
                    w0 = time.perf_counter()
                    mujoco.mj_step(m, d)
                    step_wall += time.perf_counter() - w0
                    if record_fd:
                        mujoco.mj_kinematics(m, d)
                        fd_pos.append(d.site_xpos[self.site].copy())
                        fd_R.append(d.xmat[self.plate].reshape(3, 3).copy())
                        if s == sub // 2 - 1:  # mid-tick, between two set-point knots
                            d.time = (k * sub + s + 1) * dt
                            mujoco.mj_forward(m, d)
                            acc_mid.append(self.outputs(d.time)[1])
                d.time = (k + 1) * sub * dt
                mujoco.mj_forward(m, d)  # the state at the end of the tick, at its time
                row, a_p, _, _ = self.outputs(d.time)
                rows.append(row)
                acc_world.append(a_p)
                gap_max = max(gap_max, self.closure_gaps().max())
            res["rows"] = np.array(rows)
            res["acc_world"] = np.array(acc_world)
            res["run_gap_max"] = gap_max
            res["run_saturated"] = self.saturated.copy()
            res["steps"] = n_ticks * sub
            res["step_us_with_servo"] = step_wall / (n_ticks * sub) * 1e6
            if record_fd:
                res["fd_pos"] = np.array(fd_pos)
                res["fd_R"] = np.array(fd_R)
                res["acc_mid"] = np.array(acc_mid)
        finally:
            mujoco.set_mjcb_control(None)
        return res

    def static_efforts(self):
        """Efforts that hold the current configuration at rest, by virtual work.

        At rest M qacc = qfrc_applied - qfrc_bias + J^T lambda = 0 with J the loop-closure
        Jacobian; on the null space N of J (the rig's 6 free motions) the constraint
        forces vanish: N_act^T f = N^T qfrc_bias.
        """
        m, d = self.m, self.d
        saved = d.qvel.copy()
        d.qvel[:] = 0
        cb = mujoco.get_mjcb_control()
        mujoco.set_mjcb_control(None)
        mujoco.mj_forward(m, d)
        assert mujoco.mj_isSparse(m) == 0 and d.nefc == 6
        J = np.array(d.efc_J).reshape(d.nefc, m.nv)
        _, sv, vt = np.linalg.svd(J)
        N = vt[np.sum(sv > 1e-10 * sv[0]):].T  # nv x (nv - rank)
        f = np.linalg.solve(N[self.dadr].T, N.T @ d.qfrc_bias)
        d.qvel[:] = saved
        mujoco.set_mjcb_control(cb)
        mujoco.mj_forward(m, d)
        return f

    def time_bare_steps(self, n):
        """Mean wall µs of mj_step with no Python in the loop (forces frozen at their last
        values, so the rig holds its settled pose; the work per step does not depend on
        the state in this model: no contacts, a fixed set of 6 equality rows)."""
        mujoco.set_mjcb_control(None)
        m, d = self.m, self.d
        w0 = time.perf_counter()
        for _ in range(n):
            mujoco.mj_step(m, d)
        return (time.perf_counter() - w0) / n * 1e6


# --------------------------------------------------------------------------- reporting


def write_csv(path, rows):
    with open(path, "w") as f:
        f.write(",".join(COLUMNS) + "\n")
        for r in rows:
            f.write(f"{r[0]:.3f}," + ",".join(f"{x:.10g}" for x in r[1:]) + "\n")


def urdf_fk_plate(joints):
    """Plate pose at all joints 0 by chaining the URDF origins (independent of MuJoCo)."""
    chain, link = [], "top_plate"
    by_child = {j["child"]: j for j in joints.values()}
    while link in by_child:
        j = by_child[link]
        chain.append(j)
        link = j["parent"]
    p, R = np.zeros(3), np.eye(3)
    for j in reversed(chain):
        p, R = p + R @ j["xyz"], R @ j["rot"]
    return p, R


def fd_check(r, dt):
    """Accelerometer and gyro against central differences of the run's own trajectory."""
    P, RR, sub = r["fd_pos"], r["fd_R"], round(TICK_S / dt)
    idx = np.arange(1, len(r["rows"])) * sub  # ticks 1 .. n-1 (the last has no step after it)
    a_fd = (P[idx + 1] - 2 * P[idx] + P[idx - 1]) / dt**2
    a_mj = r["acc_world"][:-1]
    err = np.abs(a_fd - a_mj)
    rms_a = np.sqrt(np.mean((a_mj - a_mj.mean(0)) ** 2, axis=0))
    print(f"accelerometer (point acceleration a_p, world axes) vs 2nd central difference of the "
          f"site position, h = {dt * 1e3:g} ms:")
    print(f"  at tick 1 (1 ms; the first knot after the start): |diff| {err[0]} m/s²")
    print(f"  ticks 2..n-1: max |diff| {err[1:].max(0)} m/s², RMS diff {np.sqrt((err[1:] ** 2).mean(0))}")
    print(f"  signal RMS about its mean {rms_a} m/s²")
    mid = np.arange(len(r["rows"])) * sub + sub // 2
    a_fd_mid = (P[mid + 1] - 2 * P[mid] + P[mid - 1]) / dt**2
    e_mid = np.abs(a_fd_mid - r["acc_mid"])
    print(f"  mid-tick (t = k + 0.5 ms, where the set-point spline is smooth): max |diff| {e_mid.max(0)} m/s², "
          f"RMS diff {np.sqrt((e_mid ** 2).mean(0))}")
    raw = a_mj - GRAVITY  # what mj_objectAcceleration returned
    print(f"  raw mj_objectAcceleration linear part minus FD, mean: {(raw - a_fd).mean(0)} "
          f"(= -g: cacc carries the world's -g)")
    w_fd = []
    for i in idx:
        ang = np.zeros(3)
        mujoco.mju_quat2Vel(ang, quat_of(RR[i + 1] @ RR[i - 1].T), 2 * dt)  # world axes
        w_fd.append(RR[i].T @ ang)  # body axes
    werr = np.abs(np.array(w_fd) - r["rows"][:-1, 16:19])
    print(f"gyro (body axes) vs central difference of the plate rotation: max |diff| {werr.max(0)} rad/s")


def sensitivity(links, joints, balls, pts, r):
    """How much two modelling inputs move the reference (RK4, 0.05 ms)."""
    def report(label, rows):
        d = np.abs(rows - r["rows"]).max(0)
        rms = np.sqrt(np.mean((r["rows"] - r["settle_row"]) ** 2, axis=0))
        print(f"{label}: max |diff| per column (and % of the channel's RMS about its settled value)")
        for c in range(1, len(COLUMNS)):
            print(f"  {COLUMNS[c]:<20} {d[c]:.3e}  ({100 * d[c] / rms[c]:.4f} %)")

    print("\n== sensitivity: connect time constant 0.25 ms instead of 0.5 ms")
    soft = Rig(links, joints, balls, REF_DT, "RK4", solref="0.00025 1")
    report("solref 0.00025 1", soft.run(pts, CatmullRom(TICK_S, pts))["rows"])
    print("\n== sensitivity: set-points perturbed by the CSV's rounding (uniform ±0.5e-6 mm, ±0.5e-6 deg)")
    rng = np.random.default_rng(1)
    lsb = np.array([1e-9] * 3 + [math.radians(1e-6)] * 3)
    noisy = pts + (rng.random(pts.shape) - 0.5) * lsb
    q = Rig(links, joints, balls, REF_DT, "RK4")
    report("rounded set-points", q.run(noisy, CatmullRom(TICK_S, noisy))["rows"])


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--setpoints", type=Path)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--sensitivity", action="store_true")
    args = ap.parse_args()
    if args.setpoints:
        shutil.copyfile(args.setpoints, SETPOINTS)
        print(f"copied {args.setpoints} -> {SETPOINTS}")
    np.set_printoptions(linewidth=140)
    print(f"mujoco {mujoco.__version__}, numpy {np.__version__}")

    links, joints, balls = parse_urdf(URDF)
    h, pts = read_setpoints(SETPOINTS)
    assert abs(h - TICK_S) < 1e-12, h
    spline = CatmullRom(h, pts)
    print(f"set-points: {len(pts)} points every {h * 1e3:g} ms, first point {pts[0]}")
    assert round(RUN_S / h) == len(pts) - 1

    ref = Rig(links, joints, balls, REF_DT, "RK4")
    (HERE / "sp100d.xml").write_text(ref.xml + "\n")
    f = ref.facts
    print(f"model: nq={ref.m.nq} nv={ref.m.nv} nbody={ref.m.nbody}; leg 2 ball centre in plate frame "
          f"{f['ball_centre_plate']}, roll axis misses it by {f['roll_axis_miss_m']:.2e} m")
    for k, b in enumerate(balls):
        mj_b = ref.m.eq_data[k, 3:6]
        print(f"{b['name']}: MuJoCo's body2 point from qpos0 {mj_b} vs URDF {b['xyz_b']}: "
              f"{np.linalg.norm(mj_b - b['xyz_b']):.2e} m")
    p_home, R_home = urdf_fk_plate(joints)

    print("\n== RK4, dt = 0.05 ms (reference)")
    w0 = time.perf_counter()
    r = ref.run(pts, spline, record_fd=True)
    wall_ref = time.perf_counter() - w0
    print(f"at qpos0 (home): plate {r['home_plate']} (URDF chain FK {p_home}, "
          f"diff {np.linalg.norm(r['home_plate'] - p_home):.2e} m); closure gaps {r['home_gap']} m")
    print(f"end of settle: plate {r['settle_plate']}, minus home {r['settle_plate'] - p_home} "
          f"(|.| = {np.linalg.norm(r['settle_plate'] - p_home):.3e} m)")
    print(f"  closure gaps {r['settle_gap']} m; max |qvel| {r['settle_qvel_max']:.2e}")
    print(f"  encoders q - q_sp {r['settle_q'] - pts[0]}")
    print(f"  servo efforts (N, N, N, N·m, N·m, N·m)        {r['settle_effort']}")
    print(f"  virtual-work static efforts at that pose      {r['static_effort']}")
    print(f"  servo sag predicted -f/Kp                      {-r['settle_effort'] / ref.kp}")
    # the static efforts at the exact home pose (all joints 0)
    mujoco.mj_resetData(ref.m, ref.d)
    mujoco.mj_forward(ref.m, ref.d)
    f_home = ref.static_efforts()
    print(f"  virtual-work static efforts at the URDF home  {f_home}")
    print(f"run: closure gap max {r['run_gap_max']:.2e} m; effort-saturated steps {r['run_saturated']}")
    write_csv(OUT_REF, r["rows"])
    print(f"wrote {OUT_REF} ({OUT_REF.stat().st_size} bytes)")

    fd_check(r, REF_DT)
    if not args.quick:
        print("\n== RK4, dt = 0.025 ms (convergence)")
        fine = Rig(links, joints, balls, FINE_DT, "RK4")
        rf = fine.run(pts, spline, record_fd=True)
        diff = np.abs(rf["rows"] - r["rows"]).max(0)
        print("max |RK4 0.05 ms - RK4 0.025 ms| per column:")
        for c in range(1, len(COLUMNS)):
            print(f"  {COLUMNS[c]:<20} {diff[c]:.3e}")
        fd_check(rf, FINE_DT)
        print(f"  settled efforts diff {np.abs(rf['settle_effort'] - r['settle_effort']).max():.2e}")

    print("\n== MuJoCo Euler, dt = 1 ms")
    eul = Rig(links, joints, balls, EULER_DT, "Euler")
    re = eul.run(pts, spline)
    write_csv(OUT_EULER, re["rows"])
    print(f"wrote {OUT_EULER} ({OUT_EULER.stat().st_size} bytes)")
    print(f"end of settle: plate minus RK4's {re['settle_plate'] - r['settle_plate']}, closure gaps {re['settle_gap']}")
    print(f"  servo efforts {re['settle_effort']}")
    print(f"run: closure gap max {re['run_gap_max']:.2e} m; effort-saturated steps {re['run_saturated']}")
    print(f"{'column':<20} {'max|diff|':>11} {'RMS diff':>11} {'RMS(ref)':>11} {'RMS(ref-ref0)':>13} "
          f"{'max%RMS':>8} {'rms%RMS':>8} {'max%ac':>8} {'rms%ac':>8}")
    # "ac": about the channel's value at the end of the settle (the rig at rest before the
    # motion), which for pz and az is most of their RMS.
    ref0 = r["settle_row"]
    for c in range(1, len(COLUMNS)):
        x, y = r["rows"][:, c], re["rows"][:, c]
        rms = np.sqrt(np.mean(x**2))
        rms_ac = np.sqrt(np.mean((x - ref0[c]) ** 2))
        mx, rd = np.abs(y - x).max(), np.sqrt(np.mean((y - x) ** 2))
        print(f"{COLUMNS[c]:<20} {mx:11.3e} {rd:11.3e} {rms:11.4e} {rms_ac:13.4e} "
              f"{100 * mx / rms:8.3f} {100 * rd / rms:8.3f} {100 * mx / rms_ac:8.3f} {100 * rd / rms_ac:8.3f}")

    if args.sensitivity:
        sensitivity(links, joints, balls, pts, r)

    print("\n== step timings (mean wall µs per mj_step)")
    print(f"RK4 0.05 ms run: {r['step_us_with_servo']:.1f} µs with the Python servo callback "
          f"(called at 4 force evaluations per step); whole reference run {wall_ref:.1f} s wall")
    print(f"Euler 1 ms run:  {re['step_us_with_servo']:.1f} µs with the Python servo callback (1 evaluation)")
    for rig, label in ((ref, "RK4"), (eul, "Euler")):
        us = min(rig.time_bare_steps(5000) for _ in range(3))
        print(f"{label}: {us:.2f} µs per bare mj_step (no callback, best of 3 x 5000)")


if __name__ == "__main__":
    main()
