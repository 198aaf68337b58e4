#!/usr/bin/env python3
"""The runs behind the controller tables of docs/controllers.md, written as JSON.

Usage::

    python benchmarks/controllers_table.py [--json FILE]

Runs every row of the three tables (the 12 paper cases under the four IK controllers, the
example-robot-data robots on the three trajectories, their circles with ``--limits``) as the
``pinuam simulate ... --json`` command the doc shows, in this process, and writes each row's
command (``argv``), exit status, metrics, stop and warning lines to
``benchmarks/controllers.json`` (default). ``benchmarks/docs_tables.py`` writes the tables.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import pinuam
from pinuam.cli import main as cli_main
from pinuam.fileio import write_text_atomic

HERE = Path(__file__).resolve().parent
DEFAULT_JSON = HERE / "controllers.json"

CONTROLLERS = (
    "pseudoinverse",
    "nullspace",
    "generalized-jacobian",
    "generalized-jacobian-nullspace",
)
TRAJECTORIES = ("horizontal-line", "tilted-line", "circle")
ROBOTS = ("hextilt_flying_arm_5", "borinot_flying_arm_2")
#: The borinot's 2 joints are not redundant for its 2-D task: only the first refusal is shown.
NOT_REDUNDANT = ("borinot_flying_arm_2", ("nullspace", "generalized-jacobian-nullspace"))


def run_argv(argv: list[str]) -> dict[str, Any]:
    """``pinuam`` on ``argv`` (with ``--json``) in this process: exit status, JSON, stderr."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = cli_main([*argv, "--json"])
    text = out.getvalue().strip()
    row: dict[str, Any] = {"argv": argv, "exit": code, "stderr": err.getvalue().splitlines()}
    if text:
        row.update(json.loads(text))
    return row


def paper_rows() -> list[tuple[str, list[str]]]:
    return [
        (f"{n} DOF {t}", ["simulate", "--dof", str(n), "--trajectory", t, "--controller", c])
        for n in (3, 4) for t in TRAJECTORIES for c in CONTROLLERS
    ]  # fmt: skip


def robot_rows() -> list[tuple[str, list[str]]]:
    out = []
    for r in ROBOTS:
        for t in TRAJECTORIES:
            for c in CONTROLLERS:
                if r == NOT_REDUNDANT[0] and c in NOT_REDUNDANT[1]:
                    if (t, c) != (TRAJECTORIES[0], NOT_REDUNDANT[1][0]):
                        continue  # one refusal shown
                case = f"{r.split('_')[0]} {t}"
                out.append((case, ["simulate", "--robot", r, "--trajectory", t, "--controller", c]))
    return out


def limit_rows() -> list[tuple[str, list[str]]]:
    out = []
    for r in ROBOTS:
        for c in CONTROLLERS:
            if r == NOT_REDUNDANT[0] and c in NOT_REDUNDANT[1]:
                continue
            argv = ["simulate", "--robot", r, "--trajectory", "circle", "--controller", c]
            out.append((f"{r.split('_')[0]} circle", [*argv, "--limits"]))
    return out


SECTIONS = (("paper_cases", paper_rows), ("robots", robot_rows), ("robots_limits", limit_rows))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", metavar="FILE", default=str(DEFAULT_JSON))
    args = ap.parse_args()
    t0 = time.perf_counter()
    out: dict[str, Any] = {
        "command": "python benchmarks/controllers_table.py",
        "pinuam_version": pinuam.__version__,
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
    }
    for key, fn in SECTIONS:
        rows = []
        for case, argv in fn():
            row = {"case": case, "controller": argv[argv.index("--controller") + 1]}
            rows.append({**row, **run_argv(argv)})
            print(f"  pinuam {' '.join(argv)}: exit {rows[-1]['exit']}", flush=True)
        out[key] = rows
    out["runtime_s"] = time.perf_counter() - t0
    write_text_atomic(args.json, json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {args.json} in {out['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
