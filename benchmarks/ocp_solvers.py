"""Box-FDDP against mim-solvers' constrained SQP on the whole-body problem (docs/optimal.md).

Usage: python benchmarks/ocp_solvers.py [--json FILE] [--repeat 20]

mim-solvers is not a dependency of pinuam: run this with an interpreter that has it (a
private venv beside pinuam's; ``import crocoddyl`` first, it loads the libraries
mim-solvers links). Without it, only Box-FDDP is measured.

Problems (``pinuam.ocp.WholeBodyOCP`` with the control bounds also as constraints):

* ``offline``: the whole-body optimum of the hextilt and the planar 4-DOF UAM on the
  horizontal line, 3 s (150 knots of 20 ms) from the hover rollout, solved to convergence
  (at most 200 iterations; Box-FDDP ``th_stop = 1e-6``, CSQP ``termination_tolerance =
  1e-4``, each solver's own criterion);
* ``mpc``: the MPC's problem (20 knots, 0.5 s, ``MPC_WEIGHTS``) 0.5 s into the line, warm
  started from the hover rollout, 3 iterations, timed ``--repeat`` times (median).

Reported: the final cost of each (same problem, so comparable), iterations, wall time, and
the largest bound violation of the controls (CSQP's bounds are constraints it satisfies to
its tolerance; Box-FDDP's are exact).
"""

from __future__ import annotations

import argparse
import json
import time

import crocoddyl  # noqa: F401 (loads the libraries mim-solvers links)
import numpy as np

import pinuam
from pinuam.actuation.rotors import default_rotors
from pinuam.ocp import WholeBodyOCP, WholeBodyWeights
from pinuam.ocp.whole_body_mpc import MPC_WEIGHTS
from pinuam.sim.setup import initial_posture
from pinuam.trajectories import get_trajectory

try:
    import mim_solvers
except ImportError:  # pragma: no cover - optional
    mim_solvers = None


def _problem(name: str, weights: WholeBodyWeights, dts: np.ndarray, t0: float) -> WholeBodyOCP:
    uam = pinuam.UAM.planar(4) if name == "planar4" else pinuam.UAM.from_example_robot_data(name)
    q = uam.configuration(initial_posture(uam, None, uam.is_planar, (0, 1, 2)))
    x0 = np.concatenate([q, np.zeros(uam.model.nv)])
    ocp = WholeBodyOCP(uam, default_rotors(uam), x0, weights, dts, constraints=True)
    traj = get_trajectory("horizontal-line")
    ocp.set_targets(ocp.W_M_EE0.translation + traj.sample(t0 + ocp.t_knots)[0])
    return ocp


def _solve(ocp: WholeBodyOCP, kind: str, max_iter: int, repeat: int = 1) -> dict:
    us = [ocp.u_hover.copy() for _ in range(ocp.n_knots)]
    xs = ocp.rollout(us)
    times = []
    for _ in range(repeat):
        if kind == "box-fddp":
            s = crocoddyl.SolverBoxFDDP(ocp.problem)
            s.th_stop = 1e-6
        else:
            s = mim_solvers.SolverCSQP(ocp.problem)
            s.termination_tolerance = 1e-4
            s.with_callbacks = False
        wall = time.perf_counter()
        ok = s.solve(xs, us, max_iter, True)
        times.append(time.perf_counter() - wall)
    U = np.array(s.us)
    viol = float(max(np.max(ocp.u_lb - U), np.max(U - ocp.u_ub), 0.0))
    return {
        "solver": kind,
        "converged": bool(ok),
        "iterations": int(s.iter),
        "cost": float(s.cost),
        "wall_time_median_s": float(np.median(times)),
        "max_bound_violation": viol,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="also write the rows to this JSON file")
    ap.add_argument("--repeat", type=int, default=20)
    args = ap.parse_args()
    kinds = ["box-fddp"] + (["csqp"] if mim_solvers is not None else [])
    rows = []
    mpc_dts = np.array([0.01] * 10 + [0.04] * 10)
    for robot in ("hextilt_flying_arm_5", "planar4"):
        for case, w, dts, t0, it, rep in (
            ("offline", WholeBodyWeights(), np.full(150, 0.02), 0.0, 200, 1),
            ("mpc", MPC_WEIGHTS, mpc_dts, 0.5, 3, args.repeat),
        ):
            for kind in kinds:
                r = _solve(_problem(robot, w, dts, t0), kind, it, rep)
                r |= {"robot": robot, "case": case}
                rows.append(r)
                print(
                    f"{robot:>22} {case:>7} {kind:>8}: cost {r['cost']:.6g}, "
                    f"{r['iterations']} it, converged {r['converged']}, "
                    f"{1e3 * r['wall_time_median_s']:.2f} ms, bound violation "
                    f"{r['max_bound_violation']:.1e}",
                    flush=True,
                )
    if mim_solvers is None:
        print("mim-solvers is not importable here: only Box-FDDP measured")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
