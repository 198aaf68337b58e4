"""``pinuam simulate``: one run of the Section 3.2 loop."""

from __future__ import annotations

import argparse
import io
import sys
from pathlib import Path

import numpy as np

from ..control.base import IKController
from ..control.limits import JointLimits
from ..control.objectives import OBJECTIVES, make_objective
from ..control.registry import CONTROLLERS, USES_OBJECTIVE, canonical_controller
from ..enums import GradientMode
from ..errors import ParameterError, RunInterrupted, TrajectoryError
from ..fileio import check_output_path
from ..model import UAM
from ..result import Result, format_comparison, metric_reductions
from ..sim import simulate
from ..sim.setup import build_controller
from ..trajectories import PAPER_TA, TRAJECTORIES, Trajectory, Waypoints
from .common import (
    EXIT_INTERRUPTED,
    add_loop_arguments,
    add_plant_arguments,
    add_robot_arguments,
    parse_list,
    plant_from_args,
    print_json,
    report_run,
    uam_from_args,
)

__all__ = ["parse_task_axes", "parse_waypoints", "register", "run", "trajectory_from_args"]

_AXES = {"x": 0, "y": 1, "z": 2}
#: ``--controller both``: these two runs, the second compared with the first.
BOTH = "both"
_PAIR = ("pseudoinverse", "nullspace")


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
    _add_waypoint_arguments(p)
    _add_task_arguments(p)
    _add_limit_arguments(p)
    add_plant_arguments(p)
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--output", "-o", metavar="FILE.npz", help="write the run to this .npz file")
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
        help=f"{' | '.join(CONTROLLERS)} | {BOTH} (default nullspace); {BOTH}: pseudoinverse "
        "and nullspace side by side with the nullspace's reductions (--k0, --objective and "
        "--gradient apply to the nullspace run; --output NAME.npz writes "
        "NAME.pseudoinverse.npz and NAME.nullspace.npz)",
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
    add_loop_arguments(p)


class _DefaultTrajectory(str):
    """The default of ``--trajectory``, told apart from the same name given explicitly."""

    __slots__ = ()


_DEFAULT_TRAJECTORY = _DefaultTrajectory("horizontal-line")


def _add_waypoint_arguments(p: argparse.ArgumentParser) -> None:
    """The ``your own path`` group: ``--waypoints``, ``--durations``, ``--ta``."""
    g = p.add_argument_group("your own path (instead of --trajectory)")
    g.add_argument(
        "--waypoints",
        default=None,
        metavar="X,Z;X,Z;...",
        help="straight stages through these EE displacements from the start [m], x,z or "
        "x,y,z per point, e.g. '0.05,0;0.05,0.05;0,0' (not with --trajectory)",
    )
    g.add_argument(
        "--durations",
        default=None,
        metavar="T,T,...",
        help="duration of each stage [s], one per waypoint, e.g. 3,3,4 (with --waypoints)",
    )
    g.add_argument(
        "--ta",
        type=float,
        default=None,
        help=f"acceleration time of every stage [s] (default {PAPER_TA}; with --waypoints)",
    )
    p.set_defaults(trajectory=_DEFAULT_TRAJECTORY)


def parse_waypoints(text: str) -> list[list[float]]:
    """``"0.05,0;0.05,0.05;0,0"`` → ``[[0.05, 0.0], [0.05, 0.05], [0.0, 0.0]]`` [m].

    Raises:
        TrajectoryError: a bad number, or points of different sizes or not 2 or 3.
    """
    try:
        points = [parse_list(item, float, "waypoint coordinate")
                  for item in str(text).split(";") if item.strip()]  # fmt: skip
    except ValueError as exc:
        raise TrajectoryError(f"--waypoints: {exc}") from None
    sizes = {len(pt) for pt in points}
    if not points or len(sizes) != 1 or sizes.pop() not in (2, 3):
        raise TrajectoryError(
            "--waypoints must be points of 2 (x,z) or 3 (x,y,z) numbers separated by ';', "
            f"got {text!r}"
        )
    return points


def trajectory_from_args(args: argparse.Namespace) -> str | Trajectory:
    """The trajectory of ``--trajectory`` or of ``--waypoints``/``--durations``/``--ta``.

    Raises:
        ParameterError: ``--waypoints`` beside ``--trajectory``, ``--durations`` or
            ``--ta`` without ``--waypoints``, or ``--waypoints`` without ``--durations``.
        TrajectoryError: bad waypoints or durations.
    """
    if isinstance(args.trajectory, Trajectory):
        return args.trajectory
    explicit = args.trajectory is not _DEFAULT_TRAJECTORY
    if getattr(args, "waypoints", None) is None:
        extra = (("--durations", args.durations), ("--ta", args.ta))
        given = [flag for flag, v in extra if v is not None]
        if given:
            verb = "go" if len(given) > 1 else "goes"
            raise ParameterError(f"{', '.join(given)} {verb} with --waypoints")
        return str(args.trajectory)
    if explicit:
        raise ParameterError("give --trajectory or --waypoints, not both")
    if args.durations is None:
        raise ParameterError("--waypoints needs --durations (one per stage) [s]")
    try:
        durations = parse_list(args.durations, float, "stage duration")
    except ValueError as exc:
        raise TrajectoryError(f"--durations: {exc}") from None
    points = np.array(parse_waypoints(args.waypoints))
    if args.ta is None:
        return Waypoints(points, durations=durations)
    return Waypoints(points, durations=durations, ta=args.ta)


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
        help="3D UAV: z, roll, pitch, yaw PID (--plant full: the SE(3) controller), CoG "
        "objective on x and y (default for URDF robots)",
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
    """Run one simulation from the parsed arguments; the exit status.

    0, or 3 when a run is not :attr:`~pinuam.result.Result.ok` (one ``error:`` line on
    stderr each), or 130 on Ctrl-C (the rows so far written to ``--output``).
    """
    args.trajectory = trajectory_from_args(args)
    if args.output is not None:
        check_output_path(args.output, "--output", (".npz",))
    uam = uam_from_args(args)
    planar = uam.is_planar if args.planar is None else args.planar
    task_axes = parse_task_axes(args.task_axes) if args.task_axes is not None else None
    both = str(args.controller).strip().lower() == BOTH
    names = _PAIR if both else (args.controller,)
    ctrls = {n: _controller(_args_for(args, n, both), uam, planar) for n in names}
    plant = plant_from_args(args)
    q0 = parse_list(args.q0, float, "joint angle") if args.q0 is not None else None
    results: dict[str, Result] = {}
    for name, ctrl in ctrls.items():
        try:
            results[name] = simulate(
                uam,
                args.trajectory,
                ctrl,
                plant=plant,
                dt=args.dt,
                q0=q0,
                eq17=args.eq17,
                engine=args.engine,
                t_max=args.t_max,
                planar=planar,
                task_axes=task_axes,
            )
        except RunInterrupted as stop:
            return _interrupted(args, results, name if both else None, stop.result)
    return _report(args, uam, results, both)


def _output_path(args: argparse.Namespace, name: str | None) -> Path:
    """Where ``--output`` puts the run of controller ``name`` (``None``: the only run)."""
    return Path(args.output) if name is None else Path(args.output).with_suffix(f".{name}.npz")


def _interrupted(
    args: argparse.Namespace, done: dict[str, Result], name: str | None, result: Result
) -> int:
    """Ctrl-C: write the partial run to ``--output`` (stop reason ``interrupted``); 130.

    One line on stderr says where the rows went and how many (or that none were kept,
    without ``--output``). The run of ``--controller both`` that had finished before
    is written too (its own ``wrote`` line).
    """
    rows = f"{len(result.t)} rows (t = 0 to {result.t[-1]:.4g} s)"
    who = f"{name}: " if name else ""
    if args.output is not None:
        for other, res in done.items():
            print(f"wrote {res.save(_output_path(args, other))}", file=sys.stderr)
    if args.output is None:
        print(f"interrupted: {who}{rows} computed, not written (no --output)", file=sys.stderr)
    else:
        path = result.save(_output_path(args, name))
        print(f"interrupted: {who}wrote {rows} to {path}", file=sys.stderr)
    return EXIT_INTERRUPTED


def _args_for(args: argparse.Namespace, name: str, both: bool) -> argparse.Namespace:
    """The arguments of one run of ``--controller both`` (null-space options: nullspace only)."""
    if not both:
        return args
    if name in USES_OBJECTIVE:
        return argparse.Namespace(**{**vars(args), "controller": name})
    return argparse.Namespace(
        **{**vars(args), "controller": name, "k0": None, "objective": None, "gradient": None}
    )


def _report(args: argparse.Namespace, uam: UAM, results: dict[str, Result], both: bool) -> int:
    """Write, print and warn about the runs; the exit status (3 when one is not ok)."""
    if args.output is not None:
        for name, result in results.items():
            out = _output_path(args, name if both else None)
            print(f"wrote {result.save(out)}", file=sys.stderr)
    first = next(iter(results.values()))
    if not both:
        if args.json:
            print_json(first.metrics().as_dict())
        else:
            print(f"{uam.name} · {args.trajectory} · {first.meta.controller} · {first.meta.plant}")
            print(first.summary())
        return report_run(first, args.trajectory)
    (na, a), (nb, b) = ((n, r.metrics()) for n, r in results.items())
    if args.json:
        reduction = metric_reductions(a, b)
        print_json({na: a.as_dict(), nb: b.as_dict(), "reduction": reduction})
    else:
        print(f"{uam.name} · {args.trajectory} · {na} vs {nb} · {first.meta.plant}")
        print(format_comparison((na, a), (nb, b)))
    status = 0
    for i, (name, result) in enumerate(results.items()):
        buf = io.StringIO()
        traj = args.trajectory if i == 0 else None
        status = max(status, report_run(result, traj, buf))
        for line in buf.getvalue().splitlines():
            keep = i == 0 and "trajectory" in line
            print(line if keep else f"{name}: {line}", file=sys.stderr)
    return status
