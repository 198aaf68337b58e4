#!/usr/bin/env python3
"""Where the time of one loop step goes: a line profile of ``pinuam.simulate``.

Usage::

    pip install line_profiler      # not a pinuam dependency
    python benchmarks/profile_step.py [--dof 4] [--trajectory circle] [--controller nullspace]

Prints the per-line cost of the loop (line_profiler adds ~0.1-0.3 us to every
line, so read the shares, not the absolute sum) and a summary by category.
"""

from __future__ import annotations

import argparse
import sys

import pinuam
import pinuam.sim as sim
from pinuam.control import ik

# substrings of a loop line -> category of the summary
CATEGORIES = (
    (
        "pinocchio",
        (
            "joint_jacobians(",
            "frame_jacobian(",
            "frame_placement(",
            "subtree_jacobian(",
            "se3_of(",
            "crba(",
            "rnea(",
            "integrate(",
        ),
    ),
    ("IK controller (eq. 9-11)", ("ctrl.joint_velocity",)),
    ("eq. 17", ("B_v_e", "V_des_l", "rx, ry, rz", "vx, vy", "(r00", "r0", "v_l = ")),
    ("hover PID (eq. 4-5)", ("uav.update", "W_zdot", "f_ctrl[2:]")),
    ("records", ("EE[", "PG[", "Q[k]", "Vr[k]", "Ab[k]", "Fr[k]")),
)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dof", type=int, default=4)
    ap.add_argument("--trajectory", default="circle")
    ap.add_argument("--controller", default="nullspace")
    args = ap.parse_args(argv)
    try:
        from line_profiler import LineProfiler
    except ImportError:
        print("needs line_profiler: pip install line_profiler", file=sys.stderr)
        return 2
    uam = pinuam.UAM.planar(args.dof)
    lp = LineProfiler(sim.simulate, ik.NullSpace.joint_velocity, ik.min_norm_solution)
    res = lp.runcall(sim.simulate, uam, args.trajectory, args.controller)
    stats = lp.get_stats()
    lp.print_stats(output_unit=1e-6, stripzeros=True)
    # summary of the loop body by category
    import linecache

    totals: dict[str, float] = {}
    n = res.n_steps
    for (fname, _, func), lines in stats.timings.items():
        if func != "simulate":
            continue
        for lineno, hits, t in lines:
            if hits < n:
                continue  # outside the loop
            text = linecache.getline(fname, lineno)
            cat = next((c for c, keys in CATEGORIES if any(k in text for k in keys)), "other")
            totals[cat] = totals.get(cat, 0.0) + t * stats.unit / n * 1e6
    print(f"\nper step, by category (line-profiled, {n} steps) [us]:")
    for cat, us in sorted(totals.items(), key=lambda kv: -kv[1]):
        print(f"  {cat:<28s} {us:6.2f}")
    print(f"  {'total (profiled)':<28s} {sum(totals.values()):6.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
