"""``pinuam simulate``: one run of the Section 3.2 loop."""

from __future__ import annotations

import argparse
import sys

from ..control.base import IKController
from ..control.limits import JointLimits
from ..control.objectives import OBJECTIVES, make_objective
from ..control.registry import CONTROLLERS, USES_OBJECTIVE, canonical_controller
from ..enums import Eq17Variant, GradientMode
from ..errors import ParameterError
from ..fileio import check_output_path
from ..model import UAM
from ..sim import simulate
from ..sim.setup import build_controller
from ..trajectories import TRAJECTORIES
from .common import (
    add_plant_arguments,
    add_robot_arguments,
    parse_list,
    plant_from_args,
    print_json,
    report_run,
    uam_from_args,
)

__all__ = ["parse_task_axes", "register", "run"]

_AXES = {"x": 0, "y": 1, "z": 2}


def parse_task_axes(text: str) -> tuple[int, ...]:
    """``"xz"``, ``"x,z"``, ``"xyz"`` or ``"0,2"`` → ``(0, 2)`` / ``(0, 1, 2)``.

    Raises:
        ParameterError: an unknown or repeated axis.
    """
    t = str(text).strip().lower().replace(" ", "")
    items = t.split(",") if "," in t else (list(t) if t.isalpha() else [t])
    axes: list[int] = []
    for item in items:
        if item in _AXES:
            axes.append(_AXES[item])
        elif item in ("0", "1", "2"):
            axes.append(int(item))
        else:
            raise ParameterError(f"bad task axis {item!r} in {text!r}; use x, y, z (e.g. xz)")
    if not axes or len(set(axes)) != len(axes):
        raise ParameterError(f"task axes must be distinct, got {text!r}")
    return tuple(sorted(axes))


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``simulate`` subcommand."""
    p = sub.add_parser("simulate", help="simulate one trajectory")
    add_robot_arguments(p)
    _add_run_arguments(p)
    _add_task_arguments(p)
    _add_limit_arguments(p)
    add_plant_arguments(p)
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--output", "-o", help="write the run to this .npz file")
    p.set_defaults(func=run)


def _add_run_arguments(p: argparse.ArgumentParser) -> None:
    """Trajectory, controller, time step, null-space weight, objective and eq. 17 variant."""
    p.add_argument(
        "--trajectory",
        default="horizontal-line",
        help=f"one of {', '.join(TRAJECTORIES)} (default horizontal-line)",
    )
    p.add_argument(
        "--controller",
        default="nullspace",
        help=f"{' | '.join(CONTROLLERS)} (default nullspace)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        help="time step [s] (default 2e-3; the robot's for --robot, e.g. 5e-4 for the hextilt)",
    )
    p.add_argument(
        "--k0",
        type=float,
        default=None,
        help="null-space weight of the null-space controllers (default 2e3)",
    )
    p.add_argument(
        "--gradient",
        default=None,
        choices=GradientMode.values(),
        help="CoG gradient (default analytic; eq. 15 = finite-difference)",
    )
    p.add_argument(
        "--objective",
        default=None,
        help=f"secondary objective: {', '.join(OBJECTIVES)}, or weighted, e.g. "
        "'cog:1,joint-limits:0.003' (default cog)",
    )
    p.add_argument(
        "--eq17",
        default="full",
        choices=Eq17Variant.values(),
        help="eq. 17 variant (reproduction study; default the paper's)",
    )


def _add_task_arguments(p: argparse.ArgumentParser) -> None:
    """The ``3D path and task`` group: planar or 3D UAV, task axes, initial posture."""
    g = p.add_argument_group("3D path and task")
    mode = g.add_mutually_exclusive_group()
    mode.add_argument(
        "--planar",
        dest="planar",
        action="store_true",
        default=None,
        help="planar UAV: z and pitch PID, CoG objective on x",
    )
    mode.add_argument(
        "--3d",
        dest="planar",
        action="store_false",
        default=None,
        help="3D UAV: z, roll, pitch, yaw PID, CoG objective on x and y (default for URDF robots)",
    )
    g.add_argument(
        "--task-axes",
        default=None,
        help="EE position axes of the task, e.g. xz or xyz (default: the robot's; "
        "xz for the planar and 2-joint arms, else xyz)",
    )
    g.add_argument(
        "--q0",
        default=None,
        help="initial joint angles [rad], comma separated (default: the robot's balanced posture)",
    )


def _add_limit_arguments(p: argparse.ArgumentParser) -> None:
    """The ``joint limits`` group: ``--limits``, ``--qd-max``, ``--q-margin``."""
    lim = p.add_argument_group("joint limits")
    lim.add_argument(
        "--limits",
        action="store_true",
        help="respect the URDF joint position and speed limits (stops with "
        "joint_limit when the task cannot be met)",
    )
    lim.add_argument(
        "--qd-max", type=float, default=None, help="joint speed limit [rad/s] (implies --limits)"
    )
    lim.add_argument(
        "--q-margin",
        type=float,
        default=0.0,
        help="keep this far from the URDF position limits [rad] (with --limits)",
    )


def _controller(args: argparse.Namespace, uam: UAM, planar: bool) -> IKController:
    """The IK controller of the arguments (objective, limits, k0, gradient)."""
    name = canonical_controller(args.controller)
    objective = None
    if args.objective is not None:
        if name not in USES_OBJECTIVE:
            raise ParameterError(f"--objective needs a null-space controller, not {name}")
        objective = make_objective(
            args.objective, uam, planar=planar, gradient=args.gradient or GradientMode.ANALYTIC
        )
    limits = None
    if args.limits or args.qd_max is not None:
        limits = JointLimits.from_uam(uam, qd_max=args.qd_max, margin=args.q_margin)
    elif args.q_margin:
        raise ParameterError("--q-margin needs --limits (or --qd-max)")
    return build_controller(
        uam,
        name,
        planar=planar,
        k0=args.k0,
        objective=objective,
        gradient=None if objective is not None else args.gradient,
        limits=limits,
    )


def run(args: argparse.Namespace) -> int:
    """Run one simulation from the parsed arguments; 0, or 3 when the run diverged."""
    if args.output:
        check_output_path(args.output, "--output")
    uam = uam_from_args(args)
    planar = uam.is_planar if args.planar is None else args.planar
    task_axes = parse_task_axes(args.task_axes) if args.task_axes is not None else None
    ctrl = _controller(args, uam, planar)
    plant = plant_from_args(args)
    q0 = parse_list(args.q0, float, "joint angle") if args.q0 is not None else None
    result = simulate(
        uam,
        args.trajectory,
        ctrl,
        plant=plant,
        dt=args.dt,
        q0=q0,
        eq17=args.eq17,
        t_max=args.t_max,
        planar=planar,
        task_axes=task_axes,
    )
    if args.output:
        path = result.save(args.output)
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(result.metrics().as_dict())
    else:
        print(f"{uam.name} · {args.trajectory} · {result.meta.controller} · {result.meta.plant}")
        print(result.summary())
    return report_run(result, args.trajectory)
