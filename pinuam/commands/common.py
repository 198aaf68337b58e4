"""Arguments shared by several subcommands and the helpers that turn them into objects."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any, TextIO

from ..errors import ParameterError
from ..model import UAM
from ..params import check_dof

__all__ = [
    "EXIT_FAILED_RUN",
    "EXIT_INTERRUPTED",
    "add_plant_arguments",
    "plant_from_args",
    "report_run",
    "add_executor_arguments",
    "add_progress_arguments",
    "add_robot_arguments",
    "json_safe",
    "parse_list",
    "print_json",
    "progress_bar",
    "uam_from_args",
]


def add_robot_arguments(p: argparse.ArgumentParser, default_dof: int = 4) -> None:
    """``--dof N`` (generated planar UAM), ``--robot NAME`` or ``--urdf FILE --ee FRAME``."""
    g = p.add_argument_group("robot")
    g.add_argument(
        "--dof",
        type=int,
        default=None,
        help=f"arm joints of the generated planar UAM (default {default_dof}; not with "
        "--robot or --urdf)",
    )
    p.set_defaults(default_dof=default_dof)
    g.add_argument(
        "--robot",
        help="an example-robot-data aerial manipulator, "
        "e.g. hextilt_flying_arm_5, borinot_flying_arm_2",
    )
    g.add_argument("--urdf", help="any URDF file (root link = UAV); needs --ee")
    g.add_argument("--ee", help="end-effector frame of --urdf / --robot")


def add_progress_arguments(p: argparse.ArgumentParser) -> None:
    """``--quiet`` (no progress display) and ``--progress`` (one even when stderr is no terminal).

    Both set ``args.progress`` (``False`` / ``True``; default ``None``: a bar only on a
    terminal). ``--no-progress`` stays as a hidden, deprecated alias of ``--quiet``.
    """
    g = p.add_mutually_exclusive_group()
    g.add_argument(
        "--quiet",
        "-q",
        dest="progress",
        action="store_const",
        const=False,
        default=None,
        help="no progress display (default: a progress bar when stderr is a terminal)",
    )
    g.add_argument(
        "--progress",
        dest="progress",
        action="store_const",
        const=True,
        help="draw the progress bar even when stderr is not a terminal",
    )
    p.add_argument(
        "--no-progress", dest="progress", action="store_const", const=False, help=argparse.SUPPRESS
    )


def progress_bar(args: argparse.Namespace, total: int, label: str, unit: str = "it") -> Any:
    """The :class:`~pinuam.executors.ProgressBar` of :func:`add_progress_arguments`' flags."""
    from ..executors import ProgressBar

    return ProgressBar(total, label, enabled=getattr(args, "progress", None), unit=unit)


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    """``--workers N``, ``--scheduler tcp://HOST:PORT`` and the progress flags (many runs)."""
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        help="local worker processes (default: all cores; 1 = in-process)",
    )
    p.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing Dask distributed cluster (pip install 'pinuam[dask]')",
    )
    add_progress_arguments(p)


def uam_from_args(args: argparse.Namespace) -> UAM:
    """The UAM selected by :func:`add_robot_arguments`.

    Raises:
        ParameterError: ``--dof`` beside ``--robot`` or ``--urdf``, ``--urdf`` and
            ``--robot`` together, ``--urdf`` without ``--ee``, or ``--ee`` alone.
    """
    urdf, robot, dof = getattr(args, "urdf", None), getattr(args, "robot", None), args.dof
    if urdf and robot:
        raise ParameterError("give --robot or --urdf, not both")
    if dof is not None and (urdf or robot):
        raise ParameterError(
            f"--dof is for the generated planar UAM; {'--urdf' if urdf else '--robot'} sets "
            "its own joints"
        )
    if urdf:
        if not args.ee:
            raise ParameterError("--urdf needs --ee FRAME (the end-effector frame name)")
        return UAM.from_urdf(urdf, args.ee)
    if robot:
        return UAM.from_example_robot_data(robot, args.ee)
    if getattr(args, "ee", None):
        raise ParameterError("--ee goes with --robot or --urdf")
    if dof is not None:
        return UAM.planar(check_dof(dof, "--dof"))
    return UAM.planar(getattr(args, "default_dof", 4))


def json_safe(obj: Any) -> Any:
    """``obj`` with every non-finite float (inf, nan) as ``None``: strict JSON has neither."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: json_safe(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [json_safe(v) for v in obj]
    return obj


def print_json(obj: Any) -> None:
    """Print ``obj`` as strict JSON (non-finite numbers become ``null``)."""
    json.dump(json_safe(obj), sys.stdout, indent=2, sort_keys=False, allow_nan=False)
    sys.stdout.write("\n")


def parse_list(text: str, cast: Callable[[str], Any] = float, name: str = "value") -> list[Any]:
    """``"0,500,2000"`` → ``[0.0, 500.0, 2000.0]`` with a one-line error on bad items.

    Raises:
        ValueError: an item ``cast`` rejects, or no item at all.
    """
    out: list[Any] = []
    for item in str(text).split(","):
        item = item.strip()
        if not item:
            continue
        try:
            out.append(cast(item))
        except ValueError:
            raise ValueError(f"bad {name} {item!r} in {text!r}") from None
    if not out:
        raise ValueError(f"empty list of {name}s")
    return out


def add_loop_arguments(
    p: argparse.ArgumentParser,
    eq17_help: str = "eq. 17 variant (reproduction study; default the paper's)",
) -> None:
    """``--eq17`` (:class:`~pinuam.enums.Eq17Variant`) and ``--engine auto|python|compiled``."""
    from ..enums import Engine, Eq17Variant

    p.add_argument("--eq17", default="full", choices=Eq17Variant.values(), help=eq17_help)
    p.add_argument(
        "--engine",
        default="auto",
        choices=Engine.values(),
        help="what runs the loop: auto (the compiled loop where it applies), python (the "
        "reference implementation) or compiled (an error where it does not apply); same "
        "results to 1e-12",
    )


def add_plant_arguments(p: argparse.ArgumentParser) -> None:
    """The ``plant`` group: ``--plant``, ``--physics-dt``, ``--wind``, ``--noise``, ...."""
    from ..enums import PlantKind
    from ..sim.disturbances import NOISE_PRESETS, WIND_PRESETS

    g = p.add_argument_group("plant (docs/real_plant.md)")
    g.add_argument(
        "--plant",
        default="paper",
        choices=PlantKind.values(),
        help="paper: the paper's ideal UAV and prescribed joints (default); full: "
        "rotors with limits and lag, joint servos, Pinocchio's forward dynamics",
    )
    g.add_argument(
        "--physics-dt",
        type=float,
        default=None,
        help="physics step of the full plant [s] (default 1e-3)",
    )
    g.add_argument(
        "--wind", default=None, help=f"wind on the UAV (full plant): {', '.join(WIND_PRESETS)}"
    )
    g.add_argument(
        "--noise", default=None, help=f"sensor noise (full plant): {', '.join(NOISE_PRESETS)}"
    )
    g.add_argument(
        "--mismatch",
        default=None,
        metavar="mass=F,inertia=F,cog=F,friction=F",
        help="plant bodies and joint friction differ from the controllers' model by these factors",
    )
    g.add_argument("--seed", type=int, default=None, help="seed of the wind gusts and noise")
    g.add_argument(
        "--no-joint-friction",
        dest="joint_friction",
        action="store_false",
        default=None,
        help="full plant: drop the URDF joint damping and friction (on by default)",
    )
    g.add_argument(
        "--no-servo-friction-ff",
        dest="servo_friction_ff",
        action="store_false",
        default=None,
        help="full plant: no friction feed-forward in the joint servos (on with the friction)",
    )
    g.add_argument(
        "--no-joint-stops",
        dest="joint_stops",
        action="store_false",
        default=None,
        help="full plant: no physical stops at the URDF position limits (on by default)",
    )
    g.add_argument(
        "--integrator",
        choices=("euler", "rk4"),
        default=None,
        help="full plant's physics integrator: euler (semi-implicit, default) or rk4",
    )


def plant_from_args(args: argparse.Namespace) -> Any:
    """The plant of :func:`add_plant_arguments` (a name or a configured FullPlant).

    Raises:
        ParameterError: full-plant options with ``--plant paper``, or bad names/values.
    """
    from ..enums import PlantKind, parse_enum
    from ..sim.disturbances import ModelMismatch, SensorNoise, Wind
    from ..sim.full_plant import FullPlant

    kind = parse_enum(PlantKind, args.plant, "plant")
    extra = {"--physics-dt": args.physics_dt, "--wind": args.wind, "--noise": args.noise,
             "--mismatch": args.mismatch, "--integrator": args.integrator,
             "--no-joint-friction": args.joint_friction,
             "--no-joint-stops": args.joint_stops,
             "--no-servo-friction-ff": args.servo_friction_ff}  # fmt: skip
    given = [k for k, v in extra.items() if v is not None]
    if args.seed is not None and args.wind is None and args.noise is None:
        raise ParameterError("--seed seeds --wind gusts and --noise: give one of them")
    if kind is PlantKind.PAPER:
        if given:
            raise ParameterError(f"{', '.join(given)} only apply to --plant full")
        return "paper"
    kw: dict[str, Any] = {}
    if args.physics_dt is not None:
        kw["physics_dt"] = args.physics_dt
    if args.wind is not None:
        kw["wind"] = Wind.preset(args.wind, args.seed or 0)
    if args.noise is not None:
        kw["noise"] = SensorNoise.preset(args.noise, args.seed or 0)
    if args.mismatch is not None:
        kw["mismatch"] = ModelMismatch.parse(args.mismatch)
    for key in ("joint_friction", "joint_stops", "integrator", "servo_friction_ff"):
        if getattr(args, key) is not None:
            kw[key] = getattr(args, key)
    return FullPlant(**kw)


#: Exit status of a command one of whose runs did not end where it was asked to.
EXIT_FAILED_RUN = 3
#: Exit status of a command stopped by Ctrl-C (128 + SIGINT, the shell's convention).
EXIT_INTERRUPTED = 130


def report_run(
    result: Any, trajectory: Any = None, stream: TextIO | None = None, label: str | None = None
) -> int:
    """Warn on stderr of every kind of limit the run crossed, and say if it failed.

    One ``warning:`` line per kind of violation (:func:`pinuam.violations.summary_lines`),
    one for a trajectory that does not start at rest, and for a run that is not
    :attr:`~pinuam.result.Result.ok` one ``error:`` line saying why and when it stopped
    (``error: nullspace: stopped 'diverged' at t = 1.23 s of 15 s (row 1230)``).

    Returns:
        The exit status: :data:`EXIT_FAILED_RUN` (3) for a run that is not ok, else 0.
    """
    from ..trajectories import get_trajectory
    from ..violations import summary_lines, trajectory_start_warning

    out = stream if stream is not None else sys.stderr
    if trajectory is not None:
        line = trajectory_start_warning(get_trajectory(trajectory), result.dt)
        if line:
            print(line if line.startswith("warning") else f"warning: {line}", file=out)
    for line in summary_lines(result.violations):
        print(line, file=out)
    failure = result.failure()
    if failure is None:
        return 0
    print(f"error: {label + ': ' if label else ''}{failure}", file=out)
    return EXIT_FAILED_RUN
