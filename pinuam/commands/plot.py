"""``pinuam plot``: paper-style figures (time series or 2D strobe) of runs, as PNG/SVG/PDF."""

from __future__ import annotations

import sys

from ..errors import ParameterError
from ..fileio import FIGURE_SUFFIXES, check_output_path
from .view import add_run_arguments, runs_from_args

KINDS = ("timeseries", "strobe")


def register(sub) -> None:
    """Add the ``plot`` sub-command to the CLI's sub-parsers ``sub``."""
    p = sub.add_parser(
        "plot",
        help="paper-style figures: time series (Fig. 8) or 2D strobe (Fig. 7)",
        description="Joint angles, UAV x/z/phi, arm torque and EE error over time (timeseries), "
        "or the arm in the xz plane at instants of each stage (strobe); both controllers "
        "side by side by default.",
    )
    add_run_arguments(p)
    p.add_argument(
        "--kind", default="timeseries", choices=KINDS, help="timeseries (default) or strobe"
    )
    p.add_argument(
        "--per-stage",
        type=int,
        default=4,
        metavar="N",
        help="strobe: poses drawn per trajectory stage (default 4)",
    )
    p.add_argument(
        "--out",
        "-o",
        metavar="FILE",
        help="output image, format from the suffix (default <kind>_<trajectory>_<robot>.png)",
    )
    p.add_argument("--dpi", type=int, default=150, help="resolution (default 150)")
    p.set_defaults(func=run)


def run(args) -> int:
    """Run ``pinuam plot``: draw the figure and write it; the exit code."""
    from ..viz import plots
    from ..viz.runs import run_robot, run_trajectory

    if args.dpi <= 0:
        raise ParameterError(f"--dpi must be positive, got {args.dpi}")
    if args.out is not None:
        check_output_path(args.out, "--out", FIGURE_SUFFIXES)
    uam, runs = runs_from_args(args)
    first = next(iter(runs.values()))
    out = args.out or f"{args.kind}_{run_trajectory(first, 'run')}_{run_robot(first, 'uam')}.png"
    # names every run's robot and trajectory (once when they all share them)
    title, _ = plots.run_captions(list(runs.items()))
    if args.kind == "strobe":
        fig = plots.plot_strobe(runs, uam, per_stage=args.per_stage, title=title)
    else:
        fig = plots.plot_timeseries(runs, title=title)
    path = plots.save_figure(fig, out, args.dpi)
    print(f"wrote {path}", file=sys.stderr)
    return 0
