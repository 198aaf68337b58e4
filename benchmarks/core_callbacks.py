#!/usr/bin/env python3
"""Python parts inside the compiled loop (issue 18): what a callback costs, what it buys.

Usage::

    python benchmarks/core_callbacks.py [--runs 5] [--json benchmarks/core_callbacks.json]

Times, in one process (same-machine ratios), the median of ``--runs`` whole runs after a
warm-up:

1. a user-written Python ``IKController`` on the 4-DOF circle (15 s, paper plant) in the
   all-Python loop and in the compiled loop that calls it back; a controller that returns
   zeros isolates the loop's own cost from the controller's;
2. ``hextilt_flying_arm_5`` on the full plant (SE(3) controller, now compiled) with each of
   its controllers, both engines: the real-time factor of the loop and of the whole call.

Figures: ``us_per_step`` is the loop's wall time (``Result.wall_time_s``) per step;
``whole_call_s`` the ``pinuam.simulate`` call with its set-up and post-processing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time

import numpy as np
import pinocchio as pin

import pinuam
from pinuam.control.base import IKController


class GramIK(IKController):
    """Eq. 9 in numpy, as a user would write it: J^T (J J^T)^-1 b."""

    name = "user-gram"

    def joint_velocity(self, kin, B_v_task):
        J = kin.B_J_task
        return J.T @ np.linalg.solve(J @ J.T, B_v_task)


class ZeroIK(IKController):
    """The cheapest controller: what the loop costs around a Python call."""

    name = "user-zero"

    def joint_velocity(self, kin, B_v_task):
        return np.zeros(kin.uam.n_dof)


def timed(runs: int, fn) -> dict:
    fn()  # warm-up (builds and caches the compiled loop)
    walls, calls = [], []
    for _ in range(runs):
        t0 = time.perf_counter()
        r = fn()
        calls.append(time.perf_counter() - t0)
        walls.append(r.wall_time_s)
    wall = statistics.median(walls)
    T = float(r.t[r.n_steps])
    return {
        "stop": str(r.stop_reason),
        "engine": r.meta.engine,
        "steps": int(r.n_steps),
        "simulated_s": T,
        "loop_s": wall,
        "us_per_step": 1e6 * wall / max(1, r.n_steps),
        "realtime_factor": T / wall,
        "whole_call_s": statistics.median(calls),
        "whole_call_realtime_factor": T / statistics.median(calls),
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    out: dict = {
        "machine": {
            "python": platform.python_version(),
            "pinocchio": pin.__version__,
            "numpy": np.__version__,
            "cores": os.cpu_count(),
            "load_at_start": os.getloadavg()[0],
        },
        "user_ik": {},
        "hextilt_full_plant": {},
    }
    uam = pinuam.UAM.planar(4)
    for C in (GramIK, ZeroIK):
        row = {}
        for engine in ("python", "compiled"):
            row[engine] = timed(
                args.runs, lambda e=engine, C=C: pinuam.simulate(uam, "circle", C(), engine=e)
            )
        row["speedup"] = row["python"]["loop_s"] / row["compiled"]["loop_s"]
        out["user_ik"][C.name] = row
        print(f"{C.name}: python {row['python']['us_per_step']:.2f} us/step, compiled "
              f"{row['compiled']['us_per_step']:.2f} us/step, {row['speedup']:.2f}x")  # fmt: skip
    hx = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    for ctrl in ("pseudoinverse", "nullspace", "generalized-jacobian"):
        row = {}
        for engine in ("python", "compiled"):
            fn = lambda e=engine, c=ctrl: pinuam.simulate(  # noqa: E731
                hx, "horizontal-line", c, plant="full", engine=e
            )
            row[engine] = timed(args.runs, fn)
        row["speedup"] = row["python"]["loop_s"] / row["compiled"]["loop_s"]
        out["hextilt_full_plant"][ctrl] = row
        c = row["compiled"]
        print(f"hextilt {ctrl}: python {row['python']['realtime_factor']:.1f}x real time, "
              f"compiled {c['realtime_factor']:.1f}x ({c['us_per_step']:.1f} us/step, whole call "
              f"{c['whole_call_realtime_factor']:.1f}x), stop {c['stop']}")  # fmt: skip
    if args.json:
        from pinuam.fileio import write_text_atomic

        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")


if __name__ == "__main__":
    main()
