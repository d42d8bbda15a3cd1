#!/usr/bin/env python3
"""MuJoCo's step on the reference model, timed for comparison with the Rust twin's.

Loads `sp100d.xml` (written by `make_reference.py`), switches it to MuJoCo's default
semi-implicit Euler at 1 ms (the twin's default step), and steps it from home with no
actuator forces and no Python in the loop (the rig sags under gravity; this model's work
per step does not depend on the state: no contacts, always the same 6 equality rows).
It prints the mean wall time of `mj_step` over `--steps` steps, best of `--repeat`. The
servo law, which the twin's step includes, is not in it.

Run it right after `cargo bench --bench physics`, in one shell, so that both see the
same machine load:

    cargo bench --bench physics && python3 tests/reference/mujoco/time_step.py
"""

import argparse
import time
from pathlib import Path

import mujoco

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    m = mujoco.MjModel.from_xml_path(str(HERE / "sp100d.xml"))
    m.opt.timestep = 1e-3
    m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    best = float("inf")
    for _ in range(args.repeat):
        mujoco.mj_resetData(m, d)
        w0 = time.perf_counter()
        for _ in range(args.steps):
            mujoco.mj_step(m, d)
        best = min(best, (time.perf_counter() - w0) / args.steps * 1e6)
    print(
        f"mujoco {mujoco.__version__} mj_step, Euler 1 ms, nq={m.nq} nv={m.nv}: "
        f"{best:.2f} µs (best of {args.repeat} × {args.steps} steps)"
    )


if __name__ == "__main__":
    main()
