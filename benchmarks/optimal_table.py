"""The redundancy plan and the whole-body optimum beside the paper's controllers (docs/optimal.md).

Usage: python benchmarks/optimal_table.py [--json FILE] [--max-iter N] [--wb-max-iter N]
Prints a markdown table; one row per (trajectory, DOF) pair and method.

The redundancy plan is the best plan FDDP found from the null-space warm start (a local
optimum when it converged, else "not converged"); every figure is the flown plan's (the
paper loop at 2 ms), not the knots'. The null-space controller is compared to it as the
share of the plan's reduction of the max base translation (from the pseudoinverse's)
that it achieves.
"""

from __future__ import annotations

import argparse
import json
import time

import pinuam
from pinuam.ocp import SolverSettings, WholeBodySettings, redundancy_plan, whole_body_optimum
from pinuam.paper import DOFS, TRAJECTORY_NAMES

METHODS = ("pseudoinverse", "nullspace", "generalized-jacobian")


def run(max_iter: int, wb_iter: int) -> list[dict]:
    rows = []
    for traj in TRAJECTORY_NAMES:
        for dof in DOFS:
            uam = pinuam.UAM.planar(dof)
            res = {m: pinuam.simulate(uam, traj, m) for m in METHODS}
            t0 = time.perf_counter()
            ocp = redundancy_plan(
                uam, traj, warm=res["nullspace"], settings=SolverSettings(max_iter=max_iter)
            )
            total = time.perf_counter() - t0
            res["redundancy-plan"] = ocp.result
            wb = whole_body_optimum(uam, traj, settings=WholeBodySettings(max_iter=wb_iter))
            res["whole-body"] = wb.result
            wbd = wb.describe()
            m = {k: r.metrics() for k, r in res.items()}
            rb = m["redundancy-plan"].max_translation_m
            ns = m["nullspace"].max_translation_m
            rows.append(
                {
                    "trajectory": traj,
                    "dof": dof,
                    "metrics": {
                        k: v.as_dict() | {"max_translation_m": v.max_translation_m}
                        for k, v in m.items()
                    },
                    "nullspace_share_of_plan_reduction": ocp.reduction_share(
                        res["nullspace"], res["pseudoinverse"]
                    ),
                    "solve_time_s": ocp.solve_time_s,
                    "total_time_s": total,
                    "iterations": ocp.iterations,
                    "converged": ocp.converged,
                    "status": ocp.status,
                    "max_iter": max_iter,
                    "cost": ocp.cost,
                    "warm_start_cost": ocp.cost0,
                    "plan_le_nullspace": rb <= ns,
                    "plan_ee_le_1mm": m["redundancy-plan"].max_ee_error_m <= 1e-3,
                    "whole_body": {
                        "solve_time_s": wb.solve_time_s,
                        "iterations": wb.iterations,
                        "converged": wb.converged,
                        "cost": wb.cost,
                        "warm_start_cost": wb.cost0,
                        "rotor_thrust_range_N": wbd["rotor_thrust_range_N"],
                        "max_abs_joint_torque_Nm": wbd["max_abs_joint_torque_Nm"],
                        "violations": len(wb.result.violations),
                    },
                }
            )
            print(
                f"# {traj} {dof}dof: {ocp.iterations} it ({ocp.status}), {ocp.solve_time_s:.1f} s; "
                f"whole body "
                f"{wb.iterations} it, {wb.solve_time_s:.1f} s",
                flush=True,
            )
    return rows


def markdown(rows: list[dict]) -> str:
    head = (
        "| trajectory | DOF | method | max translation [mm] | max rotation [mrad] | "
        "max arm torque [N·m] | max EE error [mm] |"
    )
    out = [head, "|---|---|---|---|---|---|---|"]
    for r in rows:
        for k, m in r["metrics"].items():
            out.append(
                f"| {r['trajectory']} | {r['dof']} | {k} | {1e3 * m['max_translation_m']:.2f} | "
                f"{1e3 * m['max_rotation_rad']:.3f} | {m['max_torque_Nm']:.4f} | "
                f"{1e3 * m['max_ee_error_m']:.3f} |"
            )
    out += [
        "",
        "| trajectory | DOF | null space achieves, of the best plan's reduction | FDDP "
        "iterations | status | cost (warm → plan) | solve time [s] | plan ≤ null space | "
        "EE ≤ 1 mm |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['trajectory']} | {r['dof']} | "
            f"{100 * r['nullspace_share_of_plan_reduction']:.1f} % | "
            f"{r['iterations']} | {r['status']} | "
            f"{r['warm_start_cost']:.3g} → {r['cost']:.3g} | "
            f"{r['solve_time_s']:.1f} | {r['plan_le_nullspace']} | {r['plan_ee_le_1mm']} |"
        )
    out += [
        "",
        "| trajectory | DOF | whole body: max translation [mm] | max rotation [mrad] | "
        "max arm torque [N·m] | max EE error [mm] | thrusts [N] | max joint torque [N·m] | "
        "solve time [s] | Box-FDDP iterations | converged |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m, w = r["metrics"]["whole-body"], r["whole_body"]
        lo, hi = w["rotor_thrust_range_N"]
        out.append(
            f"| {r['trajectory']} | {r['dof']} | {1e3 * m['max_translation_m']:.2f} | "
            f"{1e3 * m['max_rotation_rad']:.3f} | {m['max_torque_Nm']:.4f} | "
            f"{1e3 * m['max_ee_error_m']:.3f} | {lo:.2f}-{hi:.2f} | "
            f"{w['max_abs_joint_torque_Nm']:.3f} | {w['solve_time_s']:.1f} | "
            f"{w['iterations']} | {'converged' if w['converged'] else 'not converged'} |"
        )
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="also write the rows to this JSON file")
    ap.add_argument("--max-iter", type=int, default=SolverSettings().max_iter)
    ap.add_argument("--wb-max-iter", type=int, default=WholeBodySettings().max_iter)
    args = ap.parse_args()
    rows = run(args.max_iter, args.wb_max_iter)
    print(markdown(rows))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
