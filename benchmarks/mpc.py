"""The receding-horizon MPCController beside the null-space controller (docs/optimal.md).

Usage: python benchmarks/mpc.py [--json FILE] [--dof 4] [--trajectory horizontal-line]
    [--t-max T] [--horizon 0.5] [--knot-dt 0.05] [--rate 20] [--max-iter 2]
Prints the time per solve (median, max), the number of solves, whether the solves fit
in 1/rate, and both runs' metrics.
"""

from __future__ import annotations

import argparse
import json

import pinuam
from pinuam.ocp.mpc import MPCController


def run(args: argparse.Namespace) -> dict:
    uam = pinuam.UAM.planar(args.dof)
    mpc = MPCController(
        args.trajectory,
        horizon=args.horizon,
        knot_dt=args.knot_dt,
        rate=args.rate,
        max_iter=args.max_iter,
    )
    res = pinuam.simulate(uam, args.trajectory, mpc, t_max=args.t_max)
    ns = pinuam.simulate(uam, args.trajectory, "nullspace", t_max=args.t_max)
    return {
        "dof": args.dof,
        "trajectory": args.trajectory,
        "controller": mpc.describe(),
        "timing": mpc.timing(),
        "metrics": {"mpc": res.metrics().as_dict(), "nullspace": ns.metrics().as_dict()},
        "max_translation_m": {
            "mpc": res.metrics().max_translation_m,
            "nullspace": ns.metrics().max_translation_m,
        },
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="also write the report to this JSON file")
    ap.add_argument("--dof", type=int, default=4)
    ap.add_argument("--trajectory", default="horizontal-line")
    ap.add_argument("--t-max", type=float, default=None)
    ap.add_argument("--horizon", type=float, default=0.5)
    ap.add_argument("--knot-dt", type=float, default=0.05)
    ap.add_argument("--rate", type=float, default=20.0)
    ap.add_argument("--max-iter", type=int, default=2)
    args = ap.parse_args()
    d = run(args)
    t, m = d["timing"], d["metrics"]
    print(
        f"MPC {d['dof']} DOF {d['trajectory']}: {t['solves']} solves, median "
        f"{1e3 * t['solve_time_median_s']:.1f} ms, max {1e3 * t['solve_time_max_s']:.1f} ms, "
        f"budget {1e3 * t['budget_s']:.1f} ms (real time: median {t['real_time_median']}, "
        f"max {t['real_time_max']})"
    )
    for k in ("mpc", "nullspace"):
        x = m[k]
        print(
            f"  {k:>9}: max translation {1e3 * d['max_translation_m'][k]:.2f} mm, rotation "
            f"{1e3 * x['max_rotation_rad']:.3f} mrad, arm torque {x['max_torque_Nm']:.4f} N·m, "
            f"EE error {1e3 * x['max_ee_error_m']:.3f} mm, {x['stop_reason']}"
        )
    if args.json:
        with open(args.json, "w") as f:
            json.dump(d, f, indent=1)


if __name__ == "__main__":
    main()
