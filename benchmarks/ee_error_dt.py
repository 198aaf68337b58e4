#!/usr/bin/env python3
r"""Max EE error against the time step: every controller's error is O(dt).

Usage::

    python benchmarks/ee_error_dt.py [--json out.json] [--quick]
        [--dts 2,1,0.5,0.25,0.125] [--controllers pseudoinverse,nullspace,...]
        [--robot hextilt_flying_arm_5] [--trajectory horizontal-line] [--t-max T]

Runs each controller at each time step (in ms) on one robot and trajectory with the
public API (``pinuam.simulate(uam, trajectory, controller, dt=...)``) and prints a
Markdown table of the max EE error [mm] with the stop reason, plus the range of the
ratios ``e(dt) / e(dt/2)`` over the finished halvings. A ratio of 2 means the error is
proportional to dt (first order): the generalized Jacobian's smaller error is then a
smaller constant, i.e. a latency of one step, not a higher order.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import pinuam

#: The four IK controllers, in the order of the table.
CONTROLLERS = (
    "pseudoinverse",
    "nullspace",
    "generalized-jacobian",
    "generalized-jacobian-nullspace",
)

#: Default time steps [ms]; each one halves the previous from 1 ms on.
DTS_MS = (2.0, 1.0, 0.5, 0.25, 0.125)

#: Stop reasons of a run that went as far as asked (the whole trajectory or ``t_max``).
FINISHED = ("completed", "time_cap")

#: ``--quick``: two halvings on the first 4 s of the trajectory.
QUICK_DTS_MS = (0.5, 0.25, 0.125)
QUICK_T_MAX = 4.0


def ee_error_table(
    controllers: Sequence[str] = CONTROLLERS,
    dts_ms: Sequence[float] = DTS_MS,
    robot: str = "hextilt_flying_arm_5",
    trajectory: str = "horizontal-line",
    t_max: float | None = None,
) -> list[dict]:
    """Simulate every controller at every time step and collect the EE errors.

    Args:
        controllers: Controller names of :func:`pinuam.simulate`.
        dts_ms: Time steps [ms].
        robot: An example-robot-data aerial manipulator
            (:meth:`pinuam.UAM.from_example_robot_data`).
        trajectory: A trajectory name of :func:`pinuam.simulate`.
        t_max: Simulated-time cap [s]; ``None`` runs the whole trajectory.

    Returns:
        One row per (controller, dt): ``controller``, ``dt_ms``, ``max_ee_error_mm``,
        ``stop_reason``, ``sim_time_s`` (where the run stopped) and ``wall_time_s``.
    """
    uam = pinuam.UAM.from_example_robot_data(robot)
    rows = []
    for controller in controllers:
        for dt_ms in dts_ms:
            res = pinuam.simulate(uam, trajectory, controller, dt=dt_ms * 1e-3, t_max=t_max)
            m = _metrics_dict(res)
            rows.append(
                {
                    "controller": controller,
                    "dt_ms": float(dt_ms),
                    "max_ee_error_mm": float(m["max_ee_error_m"]) * 1e3,
                    "stop_reason": str(m["stop_reason"]),
                    "sim_time_s": float(m["sim_time_s"]),
                    "wall_time_s": float(m["wall_time_s"]),
                }
            )
    return rows


def _metrics_dict(res: Any) -> dict[str, Any]:
    """``res.metrics()`` as a dict, whether it returns a mapping or a ``Metrics`` object."""
    m = res.metrics()
    return m.as_dict() if hasattr(m, "as_dict") else dict(m)


def halving_ratios(rows: Sequence[dict]) -> dict[str, list[float]]:
    r"""Ratios ``e(dt) / e(dt/2)`` per controller over the finished runs.

    Args:
        rows: The rows of :func:`ee_error_table`.

    Returns:
        ``{controller: [ratio, ...]}`` for every pair of finished runs whose time
        steps differ by a factor of two (2 for an error :math:`\propto dt`).
    """
    ratios: dict[str, list[float]] = {}
    for controller in dict.fromkeys(r["controller"] for r in rows):
        done = {
            r["dt_ms"]: r["max_ee_error_mm"]
            for r in rows
            if r["controller"] == controller and r["stop_reason"] in FINISHED
        }
        ratios[controller] = [
            done[dt] / done[dt / 2]
            for dt in sorted(done, reverse=True)
            if dt / 2 in done and done[dt / 2] > 0
        ]
    return ratios


def _cell(row: dict) -> str:
    """Table cell of one run: the error, or where the run stopped early."""
    if row["stop_reason"] in FINISHED:
        return f"{row['max_ee_error_mm']:.3g}"
    return f"{row['stop_reason']} at {row['sim_time_s']:.2f} s"


def format_table(rows: Sequence[dict]) -> str:
    """Markdown table: controllers × time steps, max EE error [mm] or the stop.

    Args:
        rows: The rows of :func:`ee_error_table`.

    Returns:
        The table, with a last column of the range of the halving ratios
        (:func:`halving_ratios`).
    """
    dts = list(dict.fromkeys(r["dt_ms"] for r in rows))
    ratios = halving_ratios(rows)
    head = "| controller | " + " | ".join(f"dt = {dt:g} ms" for dt in dts)
    lines = [head + " | e(dt) / e(dt/2) |", "|---" * (len(dts) + 2) + "|"]
    for controller, rs in ratios.items():
        by_dt = {r["dt_ms"]: r for r in rows if r["controller"] == controller}
        cells = [_cell(by_dt[dt]) if dt in by_dt else "" for dt in dts]
        lo, hi = (f"{min(rs):.2f}", f"{max(rs):.2f}") if rs else ("n/a", "n/a")
        ratio = lo if lo == hi else f"{lo}-{hi}"
        lines.append(f"| {controller} | " + " | ".join(cells) + f" | {ratio} |")
    return "\n".join(lines)


def _floats(text: str) -> tuple[float, ...]:
    """Parse a comma-separated list of positive numbers (argparse type)."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers like 1,0.5, got {text!r}") from None
    if not values or not all(v > 0 and math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"time steps must be positive, got {text!r}")
    return values


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point: run the grid, print the table, optionally write JSON.

    Args:
        argv: Arguments (default ``sys.argv[1:]``).

    Returns:
        The exit status, 0.
    """
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--json", type=Path, metavar="FILE", help="write the results here")
    ap.add_argument("--quick", action="store_true", help=f"dt = {QUICK_DTS_MS} ms, t <= 4 s")
    ap.add_argument("--dts", type=_floats, help=f"time steps [ms] (default {DTS_MS})")
    ap.add_argument("--controllers", default=",".join(CONTROLLERS))
    ap.add_argument("--robot", default="hextilt_flying_arm_5")
    ap.add_argument("--trajectory", default="horizontal-line")
    ap.add_argument("--t-max", type=float, help="simulated-time cap [s]")
    args = ap.parse_args(argv)
    dts = args.dts or (QUICK_DTS_MS if args.quick else DTS_MS)
    t_max = args.t_max if args.t_max is not None else (QUICK_T_MAX if args.quick else None)
    controllers = tuple(c.strip() for c in args.controllers.split(",") if c.strip())
    rows = ee_error_table(controllers, dts, args.robot, args.trajectory, t_max)
    span = "whole trajectory" if t_max is None else f"first {t_max:g} s"
    print(f"{args.robot}, {args.trajectory} ({span}), max EE error [mm]:\n")
    print(format_table(rows))
    if args.json:
        out = {
            "robot": args.robot,
            "trajectory": args.trajectory,
            "t_max_s": t_max,
            "pinuam_version": getattr(pinuam, "__version__", None),
            "rows": rows,
            "halving_ratios": halving_ratios(rows),
        }
        args.json.write_text(json.dumps(out, indent=2) + "\n")
        print(f"\nwrote {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
