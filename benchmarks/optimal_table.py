"""The redundancy plan and the whole-body optimum beside the paper's controllers (docs/optimal.md).

Usage: python benchmarks/optimal_table.py [--json FILE] [--max-iter N] [--wb-max-iter N]
       python benchmarks/optimal_table.py --whole-body-only [--json FILE] [--wb-max-iter N]
Prints a markdown table; one row per (trajectory, DOF) pair and method. With
``--whole-body-only``: the whole-body optimum alone (Crocoddyl's multibody models) on the
paper's 6 pairs and on the example-robot-data robots with rotors, full paths.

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


ROBOTS = (
    ("hextilt_flying_arm_5", TRAJECTORY_NAMES),
    ("borinot_flying_arm_2", ("horizontal-line",)),
)


def whole_body_rows(wb_iter: int) -> list[dict]:
    """The whole-body optimum on the planar pairs and the robots with rotors (full paths)."""
    cases = [
        (f"planar {dof} DOF", pinuam.UAM.planar(dof), t) for t in TRAJECTORY_NAMES for dof in DOFS
    ]
    for name, trajs in ROBOTS:
        uam = pinuam.UAM.from_example_robot_data(name)
        cases += [(name, uam, t) for t in trajs]
    rows = []
    for label, uam, traj in cases:
        wb = whole_body_optimum(uam, traj, settings=WholeBodySettings(max_iter=wb_iter))
        d, m = wb.describe(), wb.result.metrics()
        rows.append(
            {
                "robot": label, "trajectory": traj, "iterations": wb.iterations,
                "converged": wb.converged, "cost": wb.cost, "warm_start_cost": wb.cost0,
                "solve_time_s": wb.solve_time_s, "knots": d["knots"],
                "max_translation_m": m.max_translation_m, "max_rotation_rad": m.max_rotation_rad,
                "max_ee_error_m": m.max_ee_error_m, "max_torque_Nm": m.max_torque_Nm,
                "rotor_thrust_range_N": d["rotor_thrust_range_N"],
                "max_abs_joint_torque_Nm": d["max_abs_joint_torque_Nm"],
                "violations": len(wb.result.violations),
            }
        )  # fmt: skip
        print(f"# {label} {traj}: {wb.iterations} it, {wb.solve_time_s:.2f} s", flush=True)
    return rows


def whole_body_markdown(rows: list[dict]) -> str:
    """The whole-body-only table."""
    out = [
        "| robot | trajectory | max translation [mm] | max rotation [mrad] | max EE error [mm] "
        "| thrusts [N] | max joint torque [N·m] | Box-FDDP iterations | status | solve time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lo, hi = r["rotor_thrust_range_N"]
        out.append(
            f"| {r['robot']} | {r['trajectory']} | {1e3 * r['max_translation_m']:.2f} | "
            f"{1e3 * r['max_rotation_rad']:.3f} | {1e3 * r['max_ee_error_m']:.3f} | "
            f"{lo:.2f}-{hi:.2f} | {r['max_abs_joint_torque_Nm']:.3f} | {r['iterations']} | "
            f"{'converged' if r['converged'] else 'not converged'} | {r['solve_time_s']:.2f} |"
        )
    return "\n".join(out)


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
    ap.add_argument("--whole-body-only", action="store_true", help="the whole-body rows only")
    args = ap.parse_args()
    if args.whole_body_only:
        rows = whole_body_rows(args.wb_max_iter)
        print(whole_body_markdown(rows))
    else:
        rows = run(args.max_iter, args.wb_max_iter)
        print(markdown(rows))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
