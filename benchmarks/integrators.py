#!/usr/bin/env python3
"""The integrator study of docs/real_plant.md (table 5): convergence orders and a tumble.

Usage::

    python benchmarks/integrators.py [--json FILE]

``--json benchmarks/integrators.json`` writes what ``benchmarks/docs_tables.py`` turns into
table 5 of docs/real_plant.md. Prints Markdown: (a) a torque-free tumbling body at
10 rad/s, h = 1 ms, 1 s: the speed, energy and angular momentum drift of the former
LOCAL-twist step, of the semi-implicit Euler with the base's linear velocity in W, and
of RK4; (b) the open-loop convergence (joint torques and base wrench held over each 2 ms
control step) on the planar 4-DOF arm and the hextilt; (c) the closed-loop convergence
of the full plant at a fixed 500 Hz control rate (planar 4-DOF arm and hextilt,
pseudoinverse, joint friction off so that RK4 is stable on the hextilt).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from test_integrators import SPIN, TUMBLE, _open_loop, _tumble  # noqa: E402

import pinuam  # noqa: E402
from pinuam.sim.full_plant import FullPlant  # noqa: E402
from pinuam.trajectories import Waypoints  # noqa: E402

#: The physics steps of the open-loop (b) and closed-loop (c) tables [s].
H_OPEN = [2e-3 / 2**i for i in range(4)]
H_CLOSED = [1e-3 / 2**i for i in range(4)]


def tumble_table() -> tuple[str, list]:
    out = [
        "| step | motion | speed drift | energy drift | angular momentum drift |",
        "|---|---|---|---|---|",
    ]
    rows = []
    for method in ("explicit-local", "euler", "rk4"):
        for name, v0 in (("spin about z", SPIN), ("tumble", TUMBLE)):
            (s0, E0, L0), (s1, E1, L1) = _tumble(method, v0)
            d = (s1 / s0 - 1, E1 / E0 - 1, float(np.linalg.norm(L1 - L0) / np.linalg.norm(L0)))
            out.append(f"| {method} | {name} | {d[0]:.2e} | {d[1]:.2e} | {d[2]:.2e} |")
            rows.append({"method": method, "motion": name, "speed": d[0], "energy": d[1],
                         "momentum": d[2]})  # fmt: skip
    return "\n".join(out), rows


def open_loop_table() -> tuple[str, list]:
    out = [
        "| robot | integrator | error at h = 2, 1, 0.5, 0.25 ms | observed orders |",
        "|---|---|---|---|",
    ]
    rows = []
    for robot in ("planar-4", "hextilt_flying_arm_5"):
        uam = (
            pinuam.UAM.planar(4)
            if robot == "planar-4"
            else pinuam.UAM.from_example_robot_data(robot)
        )
        ref = _open_loop(uam, "rk4", 2e-3 / 64)
        for method in ("euler", "rk4"):
            errs = [float(np.linalg.norm(_open_loop(uam, method, h) - ref)) for h in H_OPEN]
            orders = [float(np.log2(errs[i] / errs[i + 1])) for i in range(len(errs) - 1)]
            out.append(f"| {robot} | {method} | {', '.join(f'{e:.2e}' for e in errs)} | "
                       f"{', '.join(f'{p:.2f}' for p in orders)} |")  # fmt: skip
            rows.append({"robot": robot, "method": method, "h_s": H_OPEN, "errors": errs,
                         "orders": orders})  # fmt: skip
    return "\n".join(out), rows


def closed_loop_table() -> tuple[str, list]:
    out = [
        "| robot | integrator | error at h = 1, 0.5, 0.25, 0.125 ms (vs RK4 at 2 ms / 128) "
        "| observed orders |",
        "|---|---|---|---|",
    ]
    rows = []
    for robot in ("planar-4", "hextilt_flying_arm_5"):
        planar = robot == "planar-4"
        uam = pinuam.UAM.planar(4) if planar else pinuam.UAM.from_example_robot_data(robot)
        end = [[0.0, 0.0], [0.03, 0.02]] if planar else [[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]]
        traj = Waypoints(end, durations=(1.5,), ta=0.5)

        def final(h: float, method: str, uam=uam, traj=traj) -> np.ndarray:
            plant = FullPlant(
                physics_dt=h, control_dt=2e-3, integrator=method, joint_friction=False
            )
            r = pinuam.simulate(uam, traj, "pseudoinverse", plant=plant)
            return np.concatenate([r.W_p_B[-1], r.q[-1]])

        ref = final(2e-3 / 128, "rk4")
        for method in ("euler", "rk4"):
            errs = [float(np.linalg.norm(final(h, method) - ref)) for h in H_CLOSED]
            orders = [float(np.log2(errs[i] / errs[i + 1])) for i in range(len(errs) - 1)]
            out.append(f"| {robot} | {method} | {', '.join(f'{e:.2e}' for e in errs)} | "
                       f"{', '.join(f'{p:.2f}' for p in orders)} |")  # fmt: skip
            rows.append({"robot": robot, "method": method, "h_s": H_CLOSED, "errors": errs,
                         "orders": orders})  # fmt: skip
    return "\n".join(out), rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", default=None)
    args = ap.parse_args()
    data = {}
    for title, fn in (("(a) torque-free tumble, h = 1 ms, 1 s", tumble_table),
                      ("(b) open loop, inputs held over 2 ms", open_loop_table),
                      ("(c) closed loop, 500 Hz control", closed_loop_table)):  # fmt: skip
        text, rows = fn()
        print(f"#### {title}\n\n{text}\n", flush=True)
        data[fn.__name__] = rows
    if args.json:
        Path(args.json).write_text(json.dumps(data, indent=1) + "\n")


if __name__ == "__main__":
    main()
