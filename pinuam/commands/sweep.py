"""``pinuam sweep``: a cartesian product of parameters -> a tidy, resumable CSV of metrics."""

from __future__ import annotations

import argparse
import sys

from ..control.registry import CONTROLLERS
from ..fileio import check_output_path
from ..sweep import grid_from_strings, run_sweep
from .common import add_executor_arguments, print_json, progress_bar

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``sweep`` subcommand."""
    p = sub.add_parser(
        "sweep",
        help="run the cartesian product of parameter lists; one CSV row of metrics per run",
        description="Every combination of the comma-separated lists is one simulation of the "
        "generated planar UAM. Rows are appended as runs finish; rerunning the same command "
        "resumes from the output file without recomputing finished rows.",
    )
    p.add_argument("--k0", help="null-space weights, e.g. 0,500,2000,5000 (default 2000)")
    p.add_argument("--dof", help="arm joint counts, e.g. 3,4 (default 4)")
    p.add_argument(
        "--trajectory", help="horizontal-line, tilted-line, circle (default horizontal-line)"
    )
    p.add_argument("--controller", help=f"{', '.join(CONTROLLERS)} (default nullspace)")
    p.add_argument("--dt", help="time steps [s] (default 0.002)")
    p.add_argument("--link-mass", help="mass of one link [kg] (default 0.625)")
    p.add_argument(
        "--link-length",
        help="link length [m] (default 0.13; the CoG distance and inertias scale with it)",
    )
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap of a run [s]")
    p.add_argument(
        "--output",
        "-o",
        required=True,
        metavar="FILE.csv",
        help="CSV file (resumed when it exists)",
    )
    p.add_argument(
        "--restart", action="store_true", help="discard an existing output file and start over"
    )
    add_executor_arguments(p)
    p.add_argument("--json", action="store_true", help="print a summary as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the sweep from the parsed arguments and print its summary; 0 on success."""
    check_output_path(args.output, "--output", (".csv",))
    grid = grid_from_strings(
        k0=args.k0,
        dof=args.dof,
        trajectory=args.trajectory,
        controller=args.controller,
        dt=args.dt,
        link_mass=args.link_mass,
        link_length=args.link_length,
    )
    with progress_bar(args, len(grid), "sweep", unit="run") as bar:
        report = run_sweep(
            grid,
            args.output,
            t_max=args.t_max,
            restart=args.restart,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=bar,
        )
    counts = report.stop_counts()
    if args.json:
        print_json(report.to_dict())
    else:
        text = ", ".join(f"{k} {v}" for k, v in counts.items())
        print(
            f"wrote {report.path}: {len(report.rows)} runs ({report.computed} computed, "
            f"{report.resumed} resumed) in {report.wall_time_s:.1f} s; {text}"
        )
    failed = sum(v for k, v in counts.items() if k.startswith("error"))
    if failed:
        print(f"warning: {failed} runs failed (error rows; a second run retries them)",
              file=sys.stderr)  # fmt: skip
    if counts.get("diverged"):
        print(f"warning: {counts['diverged']} runs diverged", file=sys.stderr)
        return 3
    return 0
