"""``pinuam workspace``: the Section 5 ray scan, its stop counts, area and Figure 19."""

from __future__ import annotations

import argparse
import math
import sys

from ..control.registry import CONTROLLERS
from ..fileio import FIGURE_SUFFIXES, check_output_path
from ..params import check_rays
from ..workspace import (
    DEFAULT_T_CAP,
    PAPER_RAYS,
    SECTION5_EE_ERROR,
    SECTION5_JOINT_SPEED,
    SECTION5_UAV_TRANSLATION,
    scan,
)
from .common import (
    add_executor_arguments,
    add_loop_arguments,
    add_robot_arguments,
    print_json,
    progress_bar,
    uam_from_args,
)

__all__ = ["register", "run"]


def _threshold(text: str) -> float:
    """A positive threshold, or ``inf``/``off``/``none`` to disable it."""
    if str(text).strip().lower() in ("inf", "off", "none"):
        return math.inf
    return float(text)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``workspace`` subcommand."""
    p = sub.add_parser(
        "workspace",
        help="scan the workspace with EE rays in every direction (Section 5, Figure 19)",
        description="Drive the EE along straight rays (constant acceleration, then constant "
        "speed) in RAYS equally spaced directions of the xz plane until a joint speed, UAV "
        "translation or EE error threshold, or the time cap, is reached.",
    )
    add_robot_arguments(p)
    p.add_argument(
        "--rays", type=int, default=PAPER_RAYS, help=f"number of directions (default {PAPER_RAYS})"
    )
    p.add_argument(
        "--controller",
        default="nullspace",
        help=f"one of {', '.join(CONTROLLERS)} (default nullspace)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        help="time step [s] (default: the robot's, 2e-3 for the paper's arms)",
    )
    p.add_argument("--k0", type=float, default=2e3, help="null-space weight (default 2e3)")
    p.add_argument(
        "--t-cap",
        type=float,
        default=DEFAULT_T_CAP,
        help=f"simulated-time cap of one ray [s] (default {DEFAULT_T_CAP:g})",
    )
    p.add_argument(
        "--max-joint-speed",
        type=_threshold,
        default=SECTION5_JOINT_SPEED,
        help=f"joint speed threshold [rad/s] (default {SECTION5_JOINT_SPEED:g}; 'off' disables)",
    )
    p.add_argument(
        "--max-uav-translation",
        type=_threshold,
        default=SECTION5_UAV_TRANSLATION,
        help=f"UAV horizontal translation threshold [m] (default "
        f"{SECTION5_UAV_TRANSLATION:g}; 'off' disables)",
    )
    p.add_argument(
        "--max-ee-error",
        type=_threshold,
        default=SECTION5_EE_ERROR,
        help=f"EE position error threshold [m] (default {SECTION5_EE_ERROR:g}; 'off' disables)",
    )
    p.add_argument(
        "--ta", type=float, default=0.79, help="acceleration time of a ray [s] (default 0.79)"
    )
    speed = p.add_mutually_exclusive_group()
    speed.add_argument(
        "--speed",
        type=float,
        default=None,
        help="ray speed after the acceleration [m/s] (default 0.0316)",
    )
    speed.add_argument(
        "--acceleration",
        type=float,
        default=None,
        help="ray acceleration [m/s^2] (speed = acceleration * ta)",
    )
    add_loop_arguments(p)
    add_executor_arguments(p)
    _add_output_arguments(p)
    p.set_defaults(func=run)


def _add_output_arguments(p: argparse.ArgumentParser) -> None:
    """``--plot``, ``--output`` (resumable CSV), ``--restart``, ``--json``, ``--rays-json``."""
    p.add_argument("--plot", metavar="FILE", help="write the Figure 19-like plot (PNG/SVG/PDF)")
    p.add_argument(
        "--output",
        "-o",
        metavar="FILE.csv",
        help="append the CSV rows of each batch of rays as it finishes; rerunning the same "
        "command resumes from this file",
    )
    p.add_argument(
        "--restart",
        action="store_true",
        help="discard an existing --output file (one with other settings is refused otherwise)",
    )
    p.add_argument("--json", action="store_true", help="print the summary as one JSON object")
    p.add_argument(
        "--rays-json", action="store_true", help="with --json, include every ray's result"
    )


def run(args: argparse.Namespace) -> int:
    """Run the workspace scan from the parsed arguments and print its summary; 0 on success."""
    # before a long scan, not after it
    check_rays(args.rays)  # pinuam.params.MAX_RAYS
    if args.output is not None:
        check_output_path(args.output, "--output", (".csv",))
    if args.plot is not None:
        check_output_path(args.plot, "--plot", FIGURE_SUFFIXES)
    uam = uam_from_args(args)
    bar = progress_bar(args, args.rays, f"workspace {uam.name}", unit="ray")
    try:
        result = scan(
            uam,
            args.rays,
            args.controller,
            dt=args.dt,
            k0=args.k0,
            t_cap=args.t_cap,
            max_joint_speed=args.max_joint_speed,
            max_uav_translation=args.max_uav_translation,
            max_ee_error=args.max_ee_error,
            ta=args.ta,
            speed=args.speed,
            acceleration=args.acceleration,
            eq17=args.eq17,
            engine=args.engine,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=bar,
            output=args.output,
            restart=args.restart,
        )
    except KeyboardInterrupt:
        bar.close()
        if args.output is not None:
            print(
                f"pinuam workspace: the finished rays are in {args.output}; run the same "
                "command again to resume",
                file=sys.stderr,
            )
        raise
    finally:
        bar.close()
    if args.output is not None:
        print(f"wrote {args.output} ({result.resumed} rays resumed)", file=sys.stderr)
    if args.plot:
        from ..viz.workspace_plot import plot_workspace

        plot_workspace(result, args.plot, uam=uam)
        print(f"wrote {args.plot}", file=sys.stderr)
    if args.json:
        print_json(result.to_dict(include_rays=args.rays_json))
        return 0
    print(
        f"{uam.name} · {result.settings.controller} · {len(result.rays)} rays · "
        f"{result.executor} x{result.workers} · {result.wall_time_s:.1f} s"
    )
    for reason, count in result.stop_counts().items():
        print(f"{reason:>26}: {count}")
    print(f"{'area':>26}: {result.area_m2:.5f} m^2")
    ext = result.extent()
    print(
        f"{'reach from start':>26}: x {ext['x_min_m']:+.3f} .. {ext['x_max_m']:+.3f} m, "
        f"z {ext['z_min_m']:+.3f} .. {ext['z_max_m']:+.3f} m"
    )
    return 0
