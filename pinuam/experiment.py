"""Experiments without code: a TOML file names the robot, trajectory, controllers and plant.

:func:`load_experiment` reads the file (``tomllib``; ``tomli`` on Python 3.10) into a
frozen, typed :class:`Experiment`; every key is checked (an unknown key is a one-line
:class:`~pinuam.errors.ParameterError` naming it and the allowed keys) and every value
validated by the record that takes it (:class:`~pinuam.params.PaperParams`,
:class:`~pinuam.trajectories.Waypoints`, :class:`~pinuam.sim.SimOptions`, the wind,
noise and mismatch records). :func:`prepare` then builds the model, trajectory,
controllers and plants once, so that nothing runs before all of it is known to work;
:func:`run_experiment` runs every controller (and every seed) and :func:`write_outputs`
writes the ``.npz``, JSON, figures and meshcat page. ``pinuam run FILE`` is the CLI.

The format, every key with its type, unit and default, is in ``docs/experiments.md``;
``examples/*.toml`` are ready-made files.
"""

from __future__ import annotations

import json
import math
import os
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .actuation.rotors import RotorSet, default_rotors, hexa, octo, quad_plus, quad_x
from .control.base import IKController
from .control.limits import JointLimits
from .control.objectives import make_objective
from .control.registry import USES_OBJECTIVE, canonical_controller
from .enums import GradientMode, PlantKind, StrEnum, parse_enum
from .errors import ParameterError, RunInterrupted, TrajectoryError
from .fileio import check_output_path
from .model import UAM
from .params import PaperParams
from .posture import default_task_axes
from .result import Result
from .run_store import kept_run, manifest_path, save_run, spec_hash
from .sim import SimOptions, simulate
from .sim.disturbances import ModelMismatch, SensorNoise, Wind
from .sim.full_plant import FullPlant
from .sim.integrators import INTEGRATORS
from .sim.plant import Plant
from .sim.setup import build_controller, check_redundancy, default_dt, plan_run
from .trajectories import Trajectory, Waypoints, get_trajectory

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "COMPOSE_MOUNT",
    "MAX_FILE_BYTES",
    "MAX_NAME_BYTES",
    "MAX_NESTING",
    "MAX_RUN_STEPS",
    "ControllerChoice",
    "Experiment",
    "ExperimentRun",
    "OutputChoice",
    "PlantChoice",
    "Prepared",
    "RobotChoice",
    "RobotKind",
    "TrajectoryChoice",
    "load_experiment",
    "parse_experiment",
    "prepare",
    "run_experiment",
    "run_spec_hash",
    "write_outputs",
]

#: The default mount of a composed UAM: the arm root 0.1 m below the base, z down
#: (``(xyz [m], rpy [rad])``).
COMPOSE_MOUNT = ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0))

_TOP_KEYS = ("name", "description", "robot", "trajectory", "controllers", "plant", "options",
             "output")  # fmt: skip
_PARAM_KEYS = tuple(f.name for f in fields(PaperParams) if f.name != "n_dof")
_ROBOT_KEYS = ("dof", "name", "urdf", "ee", "compose", *_PARAM_KEYS)
_COMPOSE_KEYS = ("base", "arm", "mount", "ee", "name", "max_thrust")
_TRAJ_KEYS = ("name", "waypoints", "durations", "ta")
_CTRL_KEYS = ("name", "label", "k0", "objective", "gradient", "limits")
_LIMIT_KEYS = ("qd_max", "margin")
_PLANT_KEYS = (
    "kind",
    "physics_dt",
    "wind",
    "noise",
    "mismatch",
    "seed",
    "seeds",
    "rotors",
    "joint_friction",
    "joint_stops",
    "integrator",
    "servo_friction_ff",
)
_WIND_KEYS = ("mean", "gust_std", "gust_tau")
_NOISE_KEYS = ("position", "attitude", "velocity", "rate", "joint", "joint_rate")
_ROTOR_KEYS = ("layout", "arm_length", "thrust_max", "thrust_min", "height")
_OPTION_KEYS = ("dt", "t_max", "eq17", "ee_gain", "planar", "task_axes", "q0")
_OUTPUT_KEYS = ("dir", "npz", "json", "plot", "strobe_html")
_LAYOUTS: dict[str, Callable[..., RotorSet]] = {
    "quad_x": quad_x, "quad_plus": quad_plus, "hexa": hexa, "octo": octo,
}  # fmt: skip
_AXES = {"x": 0, "y": 1, "z": 2}

#: Deepest nesting of arrays and tables an experiment may have (the format needs 5:
#: the document, ``[robot]``, ``compose``, ``mount``, ``xyz``); a deeper file is refused
#: before it is parsed.
MAX_NESTING = 16
#: Largest experiment file [bytes] (1 MiB).
MAX_FILE_BYTES = 1 << 20
#: Most time steps one run of an experiment may take (a run records ~100 floats a step).
MAX_RUN_STEPS = 10**7
#: Longest output file name (``NAME_LABEL.npz``, ...) [bytes, UTF-8].
MAX_NAME_BYTES = 255
#: A TOML comment, a string of any of the four kinds (brackets and dots in them do not
#: nest), a bracket that opens or closes a level of nesting, a dot (of a dotted key),
#: or what ends a dotted key.
_TOML_TOKEN = re.compile(
    r'#[^\n]*|"""(?:\\.|[^\\])*?"""'
    r"|'''.*?'''"
    r'|"(?:\\.|[^"\\\n])*"'
    r"|'[^'\n]*'"
    r"|[\[\]{}.=,\n]",
    re.DOTALL,
)
#: Characters an experiment name or run label may not hold (they go into file names).
_NAME_FORBIDDEN = re.compile(r"[/\\\x00-\x1f\x7f]")


# ============================================================================ value checks
def _table(value: Any, where: str, allowed: Sequence[str]) -> dict[str, Any]:
    """``value`` as a table whose keys are all in ``allowed``.

    Raises:
        ParameterError: not a table, or a key not in ``allowed`` (named with the allowed).
    """
    if not isinstance(value, Mapping):
        raise ParameterError(f"{where} must be a table, got {type(value).__name__}")
    for key in value:
        if key not in allowed:
            raise ParameterError(
                f"{where}: unknown key {key!r}; allowed keys: {', '.join(allowed)}"
            )
    return dict(value)


def _num(value: Any, where: str) -> float:
    """A finite number (int or float, not bool)."""
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ParameterError(f"{where} must be a finite number, got {value!r}")
    return float(value)


def _int(value: Any, where: str) -> int:
    """An integer (not bool)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ParameterError(f"{where} must be an integer, got {value!r}")
    return value


def _bool(value: Any, where: str) -> bool:
    """A boolean."""
    if not isinstance(value, bool):
        raise ParameterError(f"{where} must be true or false, got {value!r}")
    return value


def _str(value: Any, where: str) -> str:
    """A non-empty string."""
    if not isinstance(value, str) or not value.strip():
        raise ParameterError(f"{where} must be a non-empty string, got {value!r}")
    return value.strip()


def _nums(value: Any, where: str, n: int | None = None) -> tuple[float, ...]:
    """A list of finite numbers (of length ``n`` when given)."""
    if not isinstance(value, list | tuple):
        raise ParameterError(f"{where} must be a list of numbers, got {value!r}")
    out = tuple(_num(v, f"{where}[{i}]") for i, v in enumerate(value))
    if n is not None and len(out) != n:
        raise ParameterError(f"{where} must hold {n} numbers, got {len(out)}")
    return out


def _opt(d: Mapping[str, Any], key: str, check: Callable[[Any, str], Any], where: str) -> Any:
    """``check(d[key])`` when the key is there, else ``None``."""
    return check(d[key], f"{where}.{key}") if key in d else None


# ============================================================================ robot
class RobotKind(StrEnum):
    """Where the robot of an experiment comes from."""

    PLANAR = "planar"
    EXAMPLE_ROBOT_DATA = "example-robot-data"
    URDF = "urdf"
    COMPOSE = "compose"


@dataclass(frozen=True)
class RobotChoice:
    """The robot of an experiment (``robot = ...`` or ``[robot]``).

    Attributes:
        kind: Where it comes from.
        name: The example-robot-data name, or the display name of a composed UAM.
        params: Table 1 parameters of a generated planar UAM.
        urdf: URDF file (``kind = urdf``), absolute.
        ee: End-effector frame (URDF, example-robot-data, composed arm).
        base: Composed UAM: the base (:data:`pinuam.compose.BASES` or a URDF path).
        arm: Composed UAM: the arm (:data:`pinuam.compose.ARMS` or a URDF path).
        mount_xyz: Composed UAM: arm root position in the base frame B [m].
        mount_rpy: Composed UAM: arm root roll, pitch, yaw in B [rad].
        max_thrust_N: Composed UAM: the rotors' total thrust for the mass budget [N].
    """

    kind: RobotKind
    name: str = ""
    params: PaperParams | None = None
    urdf: str | None = None
    ee: str | None = None
    base: str = ""
    arm: str = ""
    mount_xyz: tuple[float, ...] = COMPOSE_MOUNT[0]
    mount_rpy: tuple[float, ...] = COMPOSE_MOUNT[1]
    max_thrust_N: float | None = None

    def build(self) -> UAM:
        """Load or generate the UAM.

        Raises:
            ModelError: an unknown robot, part or frame, or a bad URDF.
            FileNotFoundError: a missing URDF file.
            ParameterError: the composed UAM is too heavy for ``max_thrust_N``.
        """
        if self.kind is RobotKind.PLANAR:
            return UAM.planar(params=self.params)
        if self.kind is RobotKind.EXAMPLE_ROBOT_DATA:
            return UAM.from_example_robot_data(self.name, self.ee)
        if self.kind is RobotKind.URDF:
            assert self.urdf is not None and self.ee is not None
            return UAM.from_urdf(self.urdf, self.ee)
        return UAM.compose(
            self.base, self.arm, (self.mount_xyz, self.mount_rpy), ee_frame=self.ee,
            name=self.name or None, max_thrust_N=self.max_thrust_N,
        )  # fmt: skip


def _robot_from_name(text: str) -> RobotChoice:
    """``"planar-4dof"``, ``"iris+so101"`` (default mount) or an example-robot-data name."""
    name = _str(text, "robot")
    low = name.lower()
    if low.startswith("planar-") and low.endswith("dof") and low[7:-3].isdigit():
        return RobotChoice(RobotKind.PLANAR, params=PaperParams(n_dof=int(low[7:-3])))
    if "+" in name:
        base, _, arm = name.partition("+")
        return RobotChoice(RobotKind.COMPOSE, base=base.strip(), arm=arm.strip())
    return RobotChoice(RobotKind.EXAMPLE_ROBOT_DATA, name=name)


def _robot(value: Any, folder: Path) -> RobotChoice:
    """The ``robot`` key: a name or a ``[robot]`` table (dof, name, urdf or compose)."""
    if isinstance(value, str):
        return _robot_from_name(value)
    d = _table(value, "[robot]", _ROBOT_KEYS)
    sources = [k for k in ("dof", "name", "urdf", "compose") if k in d]
    if len(sources) != 1:
        raise ParameterError(
            "[robot] needs exactly one of dof, name, urdf or compose, got "
            f"{', '.join(sources) or 'none'}"
        )
    params = [k for k in d if k in _PARAM_KEYS]
    if params and sources[0] != "dof":
        raise ParameterError(
            f"[robot]: {', '.join(params)} (Table 1 parameters) only apply with dof = N"
        )
    ee = _opt(d, "ee", _str, "robot")
    if "dof" in d:
        if ee is not None:
            raise ParameterError("[robot]: ee goes with name, urdf or compose, not dof")
        kw = {k: _num(d[k], f"robot.{k}") for k in params}
        return RobotChoice(
            RobotKind.PLANAR, params=PaperParams(n_dof=_int(d["dof"], "robot.dof"), **kw)
        )
    if "name" in d:
        return RobotChoice(RobotKind.EXAMPLE_ROBOT_DATA, name=_str(d["name"], "robot.name"), ee=ee)
    if "urdf" in d:
        if ee is None:
            raise ParameterError("[robot]: urdf needs ee = FRAME (the end-effector frame)")
        path = folder / os.path.expanduser(_str(d["urdf"], "robot.urdf"))
        if not path.is_file():
            raise FileNotFoundError(f"robot.urdf not found: {path}")
        return RobotChoice(RobotKind.URDF, urdf=str(path.resolve()), ee=ee)
    if ee is not None:
        raise ParameterError("[robot]: give the composed arm's ee in [robot.compose]")
    return _compose(d["compose"], folder)


def _compose(value: Any, folder: Path) -> RobotChoice:
    """The ``[robot.compose]`` table."""
    d = _table(value, "[robot.compose]", _COMPOSE_KEYS)
    for key in ("base", "arm"):
        if key not in d:
            raise ParameterError(f"[robot.compose] needs {key} = NAME or a URDF path")
    parts = []
    for key in ("base", "arm"):
        text = _str(d[key], f"robot.compose.{key}")
        local = folder / text
        parts.append(str(local.resolve()) if text.lower().endswith(".urdf") else text)
    xyz: tuple[float, ...] = COMPOSE_MOUNT[0]
    rpy: tuple[float, ...] = COMPOSE_MOUNT[1]
    if "mount" in d:
        m = _table(d["mount"], "robot.compose.mount", ("xyz", "rpy"))
        xyz = _nums(m.get("xyz", list(xyz)), "robot.compose.mount.xyz", 3)
        rpy = _nums(m.get("rpy", list(rpy)), "robot.compose.mount.rpy", 3)
    thrust = _opt(d, "max_thrust", _num, "robot.compose")
    return RobotChoice(
        RobotKind.COMPOSE, name=_opt(d, "name", _str, "robot.compose") or "",
        ee=_opt(d, "ee", _str, "robot.compose"), base=parts[0], arm=parts[1],
        mount_xyz=tuple(xyz), mount_rpy=tuple(rpy), max_thrust_N=thrust,
    )  # fmt: skip


# ============================================================================ trajectory
@dataclass(frozen=True)
class TrajectoryChoice:
    """The trajectory: a built-in name, or waypoints (displacements from the EE start).

    Attributes:
        name: A name of :data:`pinuam.trajectories.TRAJECTORIES` (``None`` for waypoints).
        waypoints: ``(x, z)`` or ``(x, y, z)`` displacements from the EE start [m].
        durations: Duration of each stage [s].
        ta: Acceleration time of every stage [s].
    """

    name: str | None = "horizontal-line"
    waypoints: tuple[tuple[float, ...], ...] = ()
    durations: tuple[float, ...] = ()
    ta: float | None = None

    def build(self) -> Trajectory:
        """The :class:`~pinuam.trajectories.Trajectory`.

        Raises:
            TrajectoryError: an unknown name or bad waypoints.
        """
        if self.name is not None:
            return get_trajectory(self.name)
        try:
            points = np.array(self.waypoints, dtype=float)
        except ValueError:
            raise TrajectoryError(
                "trajectory.waypoints must all be [x, z] or all [x, y, z] [m]"
            ) from None
        if self.ta is None:
            return Waypoints(points, durations=self.durations)
        return Waypoints(points, durations=self.durations, ta=self.ta)


def _trajectory(value: Any) -> TrajectoryChoice:
    """The ``trajectory`` key: a name or a ``[trajectory]`` table."""
    if isinstance(value, str):
        return TrajectoryChoice(_str(value, "trajectory"))
    d = _table(value, "[trajectory]", _TRAJ_KEYS)
    if "name" in d:
        others = [k for k in d if k != "name"]
        if others:
            raise ParameterError(f"[trajectory]: {', '.join(others)} go with waypoints, not name")
        return TrajectoryChoice(_str(d["name"], "trajectory.name"))
    if "waypoints" not in d or "durations" not in d:
        raise ParameterError(
            "[trajectory] needs name = NAME, or waypoints = [[x, z], ...] and durations"
        )
    raw = d["waypoints"]
    if not isinstance(raw, list) or not raw:
        raise TrajectoryError("trajectory.waypoints must be a list of [x, z] or [x, y, z] [m]")
    points = tuple(_nums(p, f"trajectory.waypoints[{i}]") for i, p in enumerate(raw))
    ta = _opt(d, "ta", _num, "trajectory")
    choice = TrajectoryChoice(None, points, _nums(d["durations"], "trajectory.durations"), ta)
    choice.build()  # the stages and durations, checked now
    return choice


# ============================================================================ controllers
@dataclass(frozen=True)
class ControllerChoice:
    """One controller of the experiment (an entry of ``controllers``).

    Attributes:
        name: Registry name (:data:`pinuam.control.registry.CONTROLLERS`).
        label: Its name in the outputs (default ``name``).
        k0: Null-space weight (null-space controllers; default 2e3).
        objective: Secondary objective spec, e.g. ``"cog:1,joint-limits:0.003"``.
        gradient: ``"analytic"`` or ``"finite-difference"`` (eq. 15) CoG gradient.
        limits: Respect the URDF joint limits.
        qd_max: Joint speed limit [rad/s] (with ``limits``).
        q_margin: Distance kept from the URDF position limits [rad] (with ``limits``).
    """

    name: str
    label: str = ""
    k0: float | None = None
    objective: str | None = None
    gradient: GradientMode | None = None
    limits: bool = False
    qd_max: float | None = None
    q_margin: float = 0.0

    def build(self, uam: UAM, planar: bool) -> IKController:
        """A fresh controller for ``uam``.

        Raises:
            ControllerError: an option the controller does not take, a bad objective.
        """
        objective = None
        if self.objective is not None:
            gradient = self.gradient or GradientMode.ANALYTIC
            objective = make_objective(self.objective, uam, planar=planar, gradient=gradient)
        limits = None
        if self.limits:
            limits = JointLimits.from_uam(uam, qd_max=self.qd_max, margin=self.q_margin)
        return build_controller(
            uam, self.name, planar=planar, k0=self.k0, objective=objective,
            gradient=None if objective is not None else self.gradient, limits=limits,
        )  # fmt: skip


def _controller(value: Any, where: str) -> ControllerChoice:
    """One entry of ``controllers``: a name or a table."""
    if isinstance(value, str):
        name = canonical_controller(_str(value, where))
        return ControllerChoice(name, name)
    d = _table(value, where, _CTRL_KEYS)
    if "name" not in d:
        raise ParameterError(f"{where} needs name = CONTROLLER")
    name = canonical_controller(_str(d["name"], f"{where}.name"))
    extra = [k for k in ("k0", "objective", "gradient") if k in d]
    if extra and name not in USES_OBJECTIVE:
        raise ParameterError(
            f"{where}: {', '.join(extra)} need a null-space controller "
            f"({', '.join(sorted(USES_OBJECTIVE))}), not {name}"
        )
    gradient = d.get("gradient")
    if gradient is not None:
        gradient = parse_enum(GradientMode, _str(gradient, f"{where}.gradient"), "gradient")
    limits, qd_max, margin = _limits(d.get("limits", False), f"{where}.limits")
    k0 = _opt(d, "k0", _num, where)
    return ControllerChoice(
        name, _opt(d, "label", _str, where) or name, k0, _opt(d, "objective", _str, where),
        gradient, limits, qd_max, margin,
    )  # fmt: skip


def _limits(value: Any, where: str) -> tuple[bool, float | None, float]:
    """``limits = true`` or ``limits = {qd_max = ..., margin = ...}``."""
    if isinstance(value, bool):
        return value, None, 0.0
    d = _table(value, where, _LIMIT_KEYS)
    qd_max = _opt(d, "qd_max", _num, where)
    if qd_max is not None and not qd_max > 0:
        raise ParameterError(f"{where}.qd_max must be positive [rad/s], got {qd_max}")
    margin = _opt(d, "margin", _num, where) or 0.0
    if margin < 0:
        raise ParameterError(f"{where}.margin must be non-negative [rad], got {margin}")
    return True, qd_max, margin


def _controllers(value: Any) -> tuple[ControllerChoice, ...]:
    """The ``controllers`` list (a single name or table is one controller)."""
    items = value if isinstance(value, list) else [value]
    if not items:
        raise ParameterError("controllers must name at least one controller")
    out = tuple(_controller(v, f"controllers[{i}]") for i, v in enumerate(items))
    labels = [c.label for c in out]
    dup = next((x for x in labels if labels.count(x) > 1), None)
    if dup is not None:
        raise ParameterError(f"controllers: label {dup!r} is used twice; give label = ...")
    return out


# ============================================================================ plant
@dataclass(frozen=True)
class PlantChoice:
    """The plant: the paper's ideal one, or the full plant with its disturbances.

    Attributes:
        kind: ``paper`` or ``full``.
        physics_dt: Physics step of the full plant [s] (default 1e-3).
        wind: A wind preset name (:data:`~pinuam.sim.disturbances.WIND_PRESETS`) or
            ``{"mean": [N, N, N], "gust_std": N, "gust_tau": s}``.
        noise: A noise preset name or the six standard deviations (SI).
        mismatch: Factors on the plant's masses, inertias, CoG offsets and joint friction.
        seeds: Seeds of the wind gusts and the noise; one run per seed.
        rotors: The rotor set (``None``: the model's default).
        joint_friction: The URDF joint damping and friction (default on).
        joint_stops: Physical stops at the URDF position limits (default on).
        integrator: ``euler`` (default) or ``rk4`` (:mod:`pinuam.sim.integrators`).
        servo_friction_ff: The servos' friction feed-forward (``None``: with the
            friction, :class:`~pinuam.sim.full_plant.FullPlant`).
    """

    kind: PlantKind = PlantKind.PAPER
    physics_dt: float | None = None
    wind: str | Mapping[str, Any] | None = None
    noise: str | Mapping[str, Any] | None = None
    mismatch: ModelMismatch | None = None
    seeds: tuple[int, ...] = (0,)
    rotors: RotorSet | None = None
    joint_friction: bool = True
    joint_stops: bool = True
    integrator: str = "euler"
    servo_friction_ff: bool | None = None

    def wind_for(self, seed: int) -> Wind | None:
        """The wind of the run with ``seed``."""
        if self.wind is None:
            return None
        if isinstance(self.wind, str):
            return Wind.preset(self.wind, seed)
        w = self.wind
        mean = tuple(w.get("mean", (0.0, 0.0, 0.0)))
        return Wind(mean, w.get("gust_std", 0.0), w.get("gust_tau", 1.0), seed)

    def noise_for(self, seed: int) -> SensorNoise | None:
        """The sensor noise of the run with ``seed``."""
        if self.noise is None:
            return None
        if isinstance(self.noise, str):
            return SensorNoise.preset(self.noise, seed)
        return SensorNoise(**dict(self.noise), seed=seed)

    def build(self, seed: int) -> Plant | str:
        """A fresh plant for the run with ``seed`` (``"paper"`` for the paper's)."""
        if self.kind is PlantKind.PAPER:
            return "paper"
        kw: dict[str, Any] = {"wind": self.wind_for(seed), "noise": self.noise_for(seed),
                              "mismatch": self.mismatch}  # fmt: skip
        if self.physics_dt is not None:
            kw["physics_dt"] = self.physics_dt
        kw.update(joint_friction=self.joint_friction, joint_stops=self.joint_stops,
                  integrator=self.integrator, servo_friction_ff=self.servo_friction_ff)  # fmt: skip
        return FullPlant(self.rotors, **kw)


def _plant(value: Any) -> PlantChoice:
    """The ``plant`` key: ``"paper"``, ``"full"`` or a ``[plant]`` table."""
    if isinstance(value, str):
        return PlantChoice(parse_enum(PlantKind, value, "plant"))
    d = _table(value, "[plant]", _PLANT_KEYS)
    kind = parse_enum(PlantKind, _str(d.get("kind", "paper"), "plant.kind"), "plant")
    full_only = [k for k in d if k not in ("kind",)]
    if kind is PlantKind.PAPER and full_only:
        raise ParameterError(f'[plant]: {", ".join(full_only)} only apply to kind = "full"')
    if "seed" in d and "seeds" in d:
        raise ParameterError("[plant]: give seed or seeds, not both")
    seeds: tuple[int, ...] = (_int(d["seed"], "plant.seed"),) if "seed" in d else (0,)
    if "seeds" in d:
        raw = d["seeds"]
        if not isinstance(raw, list) or not raw:
            raise ParameterError(f"plant.seeds must be a non-empty list of integers, got {raw!r}")
        seeds = tuple(_int(s, f"plant.seeds[{i}]") for i, s in enumerate(raw))
        if len(set(seeds)) != len(seeds):
            raise ParameterError(f"plant.seeds must be distinct, got {list(seeds)}")
    physics_dt = _opt(d, "physics_dt", _num, "plant")
    if physics_dt is not None and not physics_dt > 0:
        raise ParameterError(f"plant.physics_dt must be positive [s], got {physics_dt}")
    integrator = _str(d.get("integrator", "euler"), "plant.integrator")
    if integrator not in INTEGRATORS:
        raise ParameterError(
            f"plant.integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}"
        )
    mismatch = None
    if "mismatch" in d:
        m = _table(d["mismatch"], "plant.mismatch", ("mass", "inertia", "cog", "friction"))
        mismatch = ModelMismatch(**{k: _num(v, f"plant.mismatch.{k}") for k, v in m.items()})
    choice = PlantChoice(
        kind, physics_dt, _disturbance(d.get("wind"), "wind", _WIND_KEYS),
        _disturbance(d.get("noise"), "noise", _NOISE_KEYS), mismatch, seeds,
        _rotors(d["rotors"]) if "rotors" in d else None,
        _bool(d.get("joint_friction", True), "plant.joint_friction"),
        _bool(d.get("joint_stops", True), "plant.joint_stops"), integrator,
        None if "servo_friction_ff" not in d
        else _bool(d["servo_friction_ff"], "plant.servo_friction_ff"),
    )  # fmt: skip
    choice.wind_for(0), choice.noise_for(0)  # validate the presets and values now
    return choice


def _disturbance(value: Any, key: str, allowed: Sequence[str]) -> str | dict[str, Any] | None:
    """A preset name or a table of numbers (``mean`` a 3-list) of ``wind`` / ``noise``."""
    if value is None or isinstance(value, str):
        return value
    d = _table(value, f"plant.{key}", allowed)
    return {
        k: (list(_nums(v, f"plant.{key}.{k}", 3)) if k == "mean" else _num(v, f"plant.{key}.{k}"))
        for k, v in d.items()
    }


def _rotors(value: Any) -> RotorSet:
    """``rotors = {layout = "quad_x", arm_length = 0.25, thrust_max = 10.0, ...}``."""
    d = _table(value, "plant.rotors", _ROTOR_KEYS)
    layout = _str(d.get("layout", ""), "plant.rotors.layout") if "layout" in d else None
    if layout not in _LAYOUTS:
        raise ParameterError(
            f"plant.rotors.layout must be one of {', '.join(_LAYOUTS)}, got {layout!r}"
        )
    if "arm_length" not in d:
        raise ParameterError("plant.rotors needs arm_length [m]")
    kw = {k: _num(v, f"plant.rotors.{k}") for k, v in d.items() if k != "layout"}
    return _LAYOUTS[layout](**kw)


# ============================================================================ options, output
def _task_axes(value: Any) -> tuple[int, ...]:
    """``"xz"`` / ``"xyz"`` or ``[0, 2]``."""
    if isinstance(value, str):
        letters = value.strip().lower()
        if not letters or any(c not in _AXES for c in letters):
            raise ParameterError(f"options.task_axes must be letters of xyz, got {value!r}")
        return tuple(sorted(_AXES[c] for c in letters))
    return tuple(int(_num(v, "options.task_axes")) for v in _nums(value, "options.task_axes"))


def _options(value: Any) -> tuple[SimOptions, tuple[float, ...] | None]:
    """The ``[options]`` table: the :class:`SimOptions` and the initial joint angles."""
    d = _table(value, "[options]", _OPTION_KEYS)
    kw: dict[str, Any] = {k: _num(d[k], f"options.{k}") for k in ("dt", "t_max", "ee_gain")
                          if k in d}  # fmt: skip
    if "eq17" in d:
        kw["eq17"] = _str(d["eq17"], "options.eq17")
    if "planar" in d:
        kw["planar"] = _bool(d["planar"], "options.planar")
    if "task_axes" in d:
        kw["task_axes"] = _task_axes(d["task_axes"])
    q0 = _nums(d["q0"], "options.q0") if "q0" in d else None
    return SimOptions(**kw), q0


@dataclass(frozen=True)
class OutputChoice:
    """What to write, and where (``[output]``).

    Attributes:
        dir: Output folder (created), relative to the current directory.
        npz: One ``.npz`` per run (:meth:`pinuam.result.Result.save`).
        json: ``<name>.json``: the experiment and every run's metrics and violations.
        plot: ``<name>_timeseries.png`` and ``<name>_strobe.png`` (paper-style figures).
        strobe_html: ``<name>_strobe.html``: the meshcat strobe, offline.
    """

    dir: str = "out"
    npz: bool = True
    json: bool = True
    plot: bool = True
    strobe_html: bool = False


def _output(value: Any) -> OutputChoice:
    """The ``[output]`` table."""
    d = _table(value, "[output]", _OUTPUT_KEYS)
    kw: dict[str, Any] = {k: _bool(d[k], f"output.{k}") for k in _OUTPUT_KEYS[1:] if k in d}
    if "dir" in d:
        kw["dir"] = _str(d["dir"], "output.dir")
    return OutputChoice(**kw)


# ============================================================================ the experiment
@dataclass(frozen=True)
class Experiment:
    """One experiment file, parsed and validated (the records above).

    Attributes:
        name: Name of the experiment and prefix of its output files.
        robot: The robot.
        trajectory: The EE trajectory.
        controllers: The controllers, each run in turn.
        plant: The plant (and its seeds: one run per controller and seed).
        options: The run options (:class:`~pinuam.sim.SimOptions`).
        output: The outputs.
        q0: Initial joint angles [rad] (``None``: the robot's posture).
        description: Free text.
        source: The file it was read from (``None``: a dict).
    """

    name: str
    robot: RobotChoice
    trajectory: TrajectoryChoice = field(default_factory=TrajectoryChoice)
    controllers: tuple[ControllerChoice, ...] = (ControllerChoice("nullspace", "nullspace"),)
    plant: PlantChoice = field(default_factory=PlantChoice)
    options: SimOptions = field(default_factory=SimOptions)
    output: OutputChoice = field(default_factory=OutputChoice)
    q0: tuple[float, ...] | None = None
    description: str = ""
    source: str | None = None

    def with_options(self, **changes: Any) -> Experiment:
        """A copy with :class:`~pinuam.sim.SimOptions` fields changed, e.g. ``t_max=1.0``."""
        return replace(self, options=self.options.with_(**changes))

    def with_output(self, **changes: Any) -> Experiment:
        """A copy with :class:`OutputChoice` fields changed, e.g. ``dir="tmp"``."""
        return replace(self, output=replace(self.output, **changes))

    def output_files(self, out_dir: str | os.PathLike[str] | None = None) -> list[Path]:
        """The files :func:`write_outputs` writes, in order, in ``out_dir`` (``output.dir``)."""
        out = Path(out_dir if out_dir is not None else self.output.dir)
        files = [out / f"{self.name}_{label}.npz" for *_, label in self.run_labels()]
        files = files if self.output.npz else []
        files += [out / f"{self.name}.json"] if self.output.json else []
        if self.output.plot:
            files += [out / f"{self.name}_timeseries.png", out / f"{self.name}_strobe.png"]
        return files + ([out / f"{self.name}_strobe.html"] if self.output.strobe_html else [])

    def run_labels(self) -> list[tuple[ControllerChoice, int, str]]:
        """``(controller, seed, label)`` of every run, in order (``label-seedN`` with seeds)."""
        many = len(self.plant.seeds) > 1
        return [
            (c, s, f"{c.label}-seed{s}" if many else c.label)
            for c in self.controllers
            for s in self.plant.seeds
        ]


def parse_experiment(data: Mapping[str, Any], folder: str | os.PathLike[str] = ".",
                     name: str = "experiment") -> Experiment:  # fmt: skip
    """An :class:`Experiment` from the parsed TOML ``data``.

    Args:
        data: The TOML document as a dict.
        folder: Relative ``urdf`` paths are read from here (the file's folder).
        name: The name when ``data`` has none.

    Raises:
        ParameterError, TrajectoryError, ControllerError: an unknown key (named, with
            the allowed keys), a value of the wrong type, or one its record refuses;
            nesting deeper than :data:`MAX_NESTING`; a name or label that cannot be
            part of a file name (a slash or backslash, control characters, ``.``, ``..``, more
            than :data:`MAX_NAME_BYTES` in a file name) or two runs writing one file.
        FileNotFoundError: a URDF file that does not exist.
    """
    _check_nesting(_data_depth(data), "experiment")
    d = _table(data, "experiment", _TOP_KEYS)
    if "robot" not in d:
        raise ParameterError("the experiment needs robot = NAME or a [robot] table")
    options, q0 = _options(d.get("options", {}))
    exp = Experiment(
        name=_opt(d, "name", _str, "experiment") or name,
        robot=_robot(d["robot"], Path(folder)),
        trajectory=_trajectory(d.get("trajectory", "horizontal-line")),
        controllers=_controllers(d.get("controllers", "nullspace")),
        plant=_plant(d.get("plant", "paper")), options=options,
        output=_output(d.get("output", {})), q0=q0,
        description=_opt(d, "description", _str, "experiment") or "",
    )  # fmt: skip
    _check_output_names(exp)
    return exp


def load_experiment(path: str | os.PathLike[str]) -> Experiment:
    """Read and validate an experiment file (``docs/experiments.md``).

    Raises:
        FileNotFoundError: no such file.
        ParameterError: larger than :data:`MAX_FILE_BYTES`, not UTF-8, nested deeper than
            :data:`MAX_NESTING` (refused before parsing), not TOML (with the line), or
            as :func:`parse_experiment`.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"experiment file not found: {path}")
    exp = parse_experiment(_read_toml(path), path.parent, path.stem)
    return replace(exp, source=str(path))


def _read_toml(path: Path) -> dict[str, Any]:
    """The TOML document of ``path``, its size and nesting checked before it is parsed."""
    raw = path.read_bytes()
    if len(raw) > MAX_FILE_BYTES:
        raise ParameterError(f"{path}: {len(raw)} bytes, more than {MAX_FILE_BYTES} allowed")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ParameterError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    _check_nesting(_nesting_bound(text), str(path))
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML: {' '.join(str(exc).split())}") from None
    except RecursionError:  # a backstop: the depth check comes first
        raise ParameterError(f"{path}: nested too deeply to parse") from None


def _nesting_bound(text: str) -> int:
    """An upper bound of the nesting of TOML ``text``, read without parsing it.

    Counts the open ``[`` and ``{`` and the dots of a dotted key (``a.b.c = 1`` nests
    three tables), outside strings and comments.
    """
    depth = deepest = dots = 0
    for m in _TOML_TOKEN.finditer(text):
        c = m.group()
        if c == ".":
            dots += 1
            deepest = max(deepest, depth + dots)
            continue
        dots = 0
        if c in "[{":
            depth += 1
            deepest = max(deepest, depth)
        elif c in "]}":
            depth -= 1
    return deepest


def _data_depth(data: Any) -> int:
    """The nesting depth of parsed tables and arrays (the document is 1), without recursion."""
    deepest, stack = 0, [(data, 1)]
    while stack and deepest <= MAX_NESTING:
        value, depth = stack.pop()
        if isinstance(value, Mapping):
            children = list(value.values())
        elif isinstance(value, list | tuple):
            children = list(value)
        else:
            continue
        deepest = max(deepest, depth)
        stack.extend((c, depth + 1) for c in children)
    return deepest


def _check_nesting(depth: int, where: str) -> None:
    """Refuse nesting deeper than :data:`MAX_NESTING`."""
    if depth > MAX_NESTING:
        raise ParameterError(
            f"{where}: arrays and tables nested more than {MAX_NESTING} levels deep "
            f"(at most {MAX_NESTING} are allowed)"
        )


def _file_part(value: str, where: str) -> str:
    """``value`` (a name or label) when it can be part of a file name."""
    if value in (".", "..") or _NAME_FORBIDDEN.search(value):
        raise ParameterError(
            f"{where} {value!r} cannot be part of a file name: no /, \\, control "
            "characters, '.' or '..'"
        )
    return value


def _check_output_names(exp: Experiment) -> None:
    """The experiment's name and run labels make valid, distinct file names."""
    _file_part(exp.name, "name")
    for _, _, label in exp.run_labels():
        _file_part(label, "controllers: label")
    names = [p.name for p in exp.output_files(".")]
    long = next((n for n in names if len(n.encode("utf-8")) > MAX_NAME_BYTES), None)
    if long is not None:
        raise ParameterError(
            f"output file name {long[:40]!r}... is {len(long.encode('utf-8'))} bytes long; "
            f"at most {MAX_NAME_BYTES} (shorten name or the labels)"
        )
    folded = [n.casefold() for n in names]  # one file on a case-insensitive file system
    dup = next((n for n, f in zip(names, folded, strict=True) if folded.count(f) > 1), None)
    if dup is not None:
        raise ParameterError(f"two runs would write {dup!r}; give the controllers other labels")


# ============================================================================ running it
@dataclass(frozen=True)
class Prepared:
    """An experiment's model and trajectory, checked with every controller and plant.

    Attributes:
        experiment: The experiment.
        uam: Its robot, loaded.
        trajectory: Its trajectory.
        planar: The planar problem or the 3D one.
        task_axes: The EE task axes.
    """

    experiment: Experiment
    uam: UAM
    trajectory: Trajectory
    planar: bool
    task_axes: tuple[int, ...]


def prepare(exp: Experiment) -> Prepared:
    """Build everything an experiment needs and check it, before any run.

    Loads the robot, builds the trajectory, every controller (and checks the arm is
    redundant enough for it), the plant of every seed (and checks its rotors can lift
    the robot and the time steps divide), and creates the output folder.

    Raises:
        ParameterError, ModelError, TrajectoryError, ControllerError: whatever would
            fail in a run, found before the first one.
    """
    uam = exp.robot.build()
    traj = exp.trajectory.build()
    if not math.isfinite(traj.duration) and exp.options.t_max is None:
        raise TrajectoryError(f"trajectory {traj.name!r} is open-ended; set options.t_max")
    planar = uam.is_planar if exp.options.planar is None else bool(exp.options.planar)
    axes = exp.options.task_axes or ((0, 2) if planar else tuple(default_task_axes(uam)))
    if exp.q0 is not None and len(exp.q0) != uam.n_dof:
        raise ParameterError(f"options.q0 must hold {uam.n_dof} joint angles, got {len(exp.q0)}")
    for c in exp.controllers:
        check_redundancy(uam, c.build(uam, planar), axes)
    if exp.plant.kind is PlantKind.FULL:
        _check_full_plant(exp, uam)
    _check_run_length(exp, uam, traj)
    _prepare_outputs(exp)
    return Prepared(exp, uam, traj, planar, tuple(axes))


def _prepare_outputs(exp: Experiment) -> None:
    """Check every output name and path, and create the output folder, before any run.

    Raises:
        ParameterError: ``output.dir`` is a file, or a name or label cannot be a file name.
        IsADirectoryError: an output file's path is a folder.
        PermissionError: the output folder cannot be written.
    """
    _check_output_names(exp)  # again: --out and with_output() bypass the parser
    out = Path(exp.output.dir)
    if not str(exp.output.dir).strip():
        raise ParameterError("output.dir: empty folder name")
    if out.exists() and not out.is_dir():
        raise ParameterError(f"output.dir {str(out)!r} is a file, not a folder")
    files = exp.output_files()
    if not files:
        return
    out.mkdir(parents=True, exist_ok=True)
    if not os.access(out, os.W_OK | os.X_OK):
        raise PermissionError(f"output.dir {str(out)!r} is not writable")
    for path in files:
        check_output_path(path, "output file")


def _check_run_length(exp: Experiment, uam: UAM, traj: Trajectory) -> None:
    """The runs' time step fits the time to simulate, in at most :data:`MAX_RUN_STEPS` steps.

    Raises:
        ParameterError: ``dt`` longer than the run, or too many steps to record.
    """
    plant = exp.plant.build(exp.plant.seeds[0])
    plant_dt = None if isinstance(plant, str) else plant.default_dt(uam)
    dt = exp.options.dt if exp.options.dt is not None else plant_dt or default_dt(uam)
    T = traj.duration if exp.options.t_max is None else min(traj.duration, exp.options.t_max)
    if T / dt > MAX_RUN_STEPS:
        raise ParameterError(
            f"options: {T:g} s in steps of dt = {dt:g} s is {T / dt:.3g} steps; "
            f"at most {MAX_RUN_STEPS:.0e} (a larger dt or a smaller t_max)"
        )
    plan_run(uam, traj, exp.options, plant_dt)  # what simulate checks, before any run


def _check_full_plant(exp: Experiment, uam: UAM) -> None:
    """The rotors lift the robot and the control step is a multiple of the physics step."""
    rotors = exp.plant.rotors or default_rotors(uam)
    if rotors is None:
        raise ParameterError(
            f"{uam.name}: no rotor layout is known for this robot; give "
            '[plant] rotors = {layout = "quad_x", arm_length = ..., thrust_max = ...}'
        )
    rotors.check_hover(uam.m_total, uam.gravity)
    dt = exp.options.dt or FullPlant(control_dt=None).default_dt(uam) or 2e-3
    h = exp.plant.physics_dt or min(1e-3, dt)  # FullPlant.reset's rule
    n = round(dt / h)
    if n < 1 or abs(n * h - dt) > 1e-9 * dt:
        raise ParameterError(f"options.dt = {dt} s must be a whole multiple of physics_dt = {h} s")


@dataclass(frozen=True)
class ExperimentRun:
    """The runs of an experiment.

    Attributes:
        prepared: The experiment, its model and trajectory.
        results: ``label -> Result``, in run order.
        saved: ``label -> .npz`` already written, with its manifest, as the run
            finished or by an earlier call (:func:`run_experiment` with ``save=True``);
            :func:`write_outputs` does not write these again.
        kept: Labels of the runs read back from a complete, current ``.npz`` instead
            of run again.
    """

    prepared: Prepared
    results: dict[str, Result]
    saved: dict[str, Path] = field(default_factory=dict)
    kept: tuple[str, ...] = ()

    @property
    def failed(self) -> list[str]:
        """Labels of the runs that are not :attr:`~pinuam.result.Result.ok`."""
        return [k for k, r in self.results.items() if not r.ok]

    @property
    def diverged(self) -> list[str]:
        """Labels of the runs that diverged."""
        return [k for k, r in self.results.items() if str(r.stop_reason) == "diverged"]

    def metrics(self) -> dict[str, dict[str, Any]]:
        """``label -> metrics dict`` (:meth:`pinuam.result.Metrics.as_dict`)."""
        return {k: r.metrics().as_dict() for k, r in self.results.items()}

    def table(self) -> str:
        """The metrics of every run as an aligned text table (SI units, EE error in mm)."""
        head = ("run", "stop", "rot [rad]", "right [m]", "left [m]", "torque [N m]",
                "EE err [mm]", "qd max [rad/s]", "wall [s]")  # fmt: skip
        rows = [head]
        for label, r in self.results.items():
            m = r.metrics()
            stop = m.stop_reason if r.ok else f"{m.stop_reason} @ {m.sim_time_s:.3g} s"
            rows.append((label, stop, f"{m.max_rotation_rad:.4f}",
                         f"{m.max_translation_right_m:.4f}", f"{m.max_translation_left_m:.4f}",
                         f"{m.max_torque_Nm:.4f}", f"{1e3 * m.max_ee_error_m:.3f}",
                         f"{m.max_joint_speed_radps:.3f}", f"{m.wall_time_s:.2f}"))  # fmt: skip
        widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
        lines = ["  ".join(c.ljust(w) if i < 2 else c.rjust(w)
                           for i, (c, w) in enumerate(zip(row, widths, strict=True)))
                 for row in rows]  # fmt: skip
        return "\n".join(lines)


def run_spec_hash(prep: Prepared, ctrl: ControllerChoice, seed: int) -> str:
    """SHA-256 of everything that decides one run's rows (how a kept ``.npz`` is current).

    The model (:meth:`~pinuam.model.UAM.spec`, with a URDF's text), the controller's
    and the trajectory's descriptions, the ``[plant]`` table (rotors, wind, noise,
    mismatch, physics step, seeds), the options, ``q0``, the seed and the pinuam
    version, as canonical JSON (:func:`~pinuam.run_store.spec_hash`). Editing any of
    them in the experiment file (or the URDF it names) changes the hash.
    """
    from . import __version__

    e = prep.experiment
    spec = {
        "model": prep.uam.spec().to_dict(),
        "controller": ctrl.build(prep.uam, prep.planar).describe(),
        "trajectory": prep.trajectory.describe(),
        "plant": e.plant,
        "options": e.options.with_(planar=prep.planar, task_axes=prep.task_axes),
        "q0": None if e.q0 is None else list(e.q0),
        "seed": seed,
        "pinuam": __version__,
    }
    return spec_hash(spec)


def run_experiment(
    exp: Experiment | Prepared,
    progress: Callable[[str, Result], None] | None = None,
    save: bool = False,
) -> ExperimentRun:
    """Prepare (unless given prepared) and run every controller and seed of ``exp``.

    With ``save`` (and ``output.npz``), each run's ``.npz`` and its manifest
    (``.npz.run.json``, :mod:`pinuam.run_store`: the :func:`run_spec_hash` of the run
    and the SHA-256 of the file) are written as the run finishes, and a run whose
    ``.npz`` is complete and current is read back instead of run again: an
    interrupted command resumes.

    Args:
        exp: The experiment, or what :func:`prepare` made of it.
        progress: Called as ``progress(label, result)`` after each run (and each kept one).
        save: Write each run as it finishes, and keep the current ones.

    Raises:
        ParameterError, ModelError, TrajectoryError, ControllerError: as :func:`prepare`,
            before the first run.
        RunInterrupted: Ctrl-C; its ``results`` are the runs done (kept, finished), then,
            when Ctrl-C came inside a run's loop, that run's rows (stop reason
            ``interrupted``, also written to its ``.npz``, without a manifest).
    """
    prep = exp if isinstance(exp, Prepared) else prepare(exp)
    e = prep.experiment
    save = save and e.output.npz
    done = ExperimentRun(prep, {})
    kept: list[str] = []
    try:
        _run_all(prep, done, kept, progress, save)
    except RunInterrupted:
        raise
    except KeyboardInterrupt:  # between two runs, or before a run's loop started
        raise RunInterrupted(list(done.results.values())) from None
    return replace(done, kept=tuple(kept))


def _run_all(
    prep: Prepared, done: ExperimentRun, kept: list[str],
    progress: Callable[[str, Result], None] | None, save: bool,
) -> None:  # fmt: skip
    """The runs of :func:`run_experiment`, into ``done`` (kept labels into ``kept``)."""
    e = prep.experiment
    for ctrl, seed, label in e.run_labels():
        npz = Path(e.output.dir) / f"{e.name}_{label}.npz"
        spec = run_spec_hash(prep, ctrl, seed) if save else ""
        res = kept_run(npz, spec) if save else None
        if res is not None:
            kept.append(label)
            done.saved[label] = npz
        else:
            res = _run_one(prep, ctrl, seed, done, npz if save else None)
            if save:
                done.saved[label] = save_run(res, npz, spec)
        done.results[label] = res
        if progress is not None:
            progress(label, res)


def _run_one(
    prep: Prepared, ctrl: ControllerChoice, seed: int, done: ExperimentRun, npz: Path | None
) -> Result:
    """One run; on Ctrl-C its rows go to ``npz`` (no manifest) and :class:`RunInterrupted`."""
    e = prep.experiment
    if npz is not None:
        manifest_path(npz).unlink(missing_ok=True)  # stale until this run is written whole
    try:
        return simulate(
            prep.uam, prep.trajectory, ctrl.build(prep.uam, prep.planar),
            options=e.options.with_(planar=prep.planar, task_axes=prep.task_axes),
            plant=e.plant.build(seed), q0=e.q0,
        )  # fmt: skip
    except RunInterrupted as stop:
        partial = stop.result
        if npz is not None:
            partial.save(npz)
        raise RunInterrupted([*done.results.values(), partial]) from None


def _finite(obj: Any) -> Any:
    """``obj`` with non-finite floats as ``None`` (strict JSON)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


def _summary(run: ExperimentRun) -> dict[str, Any]:
    """The JSON document of an experiment: what ran and every run's metrics."""
    prep = run.prepared
    e = prep.experiment
    return {
        "experiment": e.name,
        "source": e.source,
        "description": e.description,
        "robot": prep.uam.name,
        "trajectory": prep.trajectory.name,
        "plant": str(e.plant.kind),
        "seeds": list(e.plant.seeds),
        "runs": {
            label: {
                "controller": r.meta.controller,
                "metrics": r.metrics().as_dict(),
                "ok": r.ok,
                "failure": r.failure(),
                "violations": [v.to_dict() for v in r.violations],
            }
            for label, r in run.results.items()
        },
    }


def write_outputs(run: ExperimentRun, out_dir: str | os.PathLike[str] | None = None) -> list[Path]:
    """Write what ``[output]`` asks for; the paths written.

    Args:
        run: The runs.
        out_dir: Overrides ``output.dir``.
    """
    from .fileio import write_text_atomic

    e = run.prepared.experiment
    out = Path(out_dir if out_dir is not None else e.output.dir)
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    if e.output.npz:
        for label, r in run.results.items():
            path = out / f"{e.name}_{label}.npz"
            saved = run.saved.get(label)
            written.append(path if saved is not None and saved == path else r.save(path))
    if e.output.json:
        text = json.dumps(_finite(_summary(run)), indent=2, allow_nan=False) + "\n"
        written.append(write_text_atomic(out / f"{e.name}.json", text))
    if e.output.plot:
        written += _write_plots(run, out)
    if e.output.strobe_html:
        from .viz import meshcat as mv

        vis = mv.offline_visualizer()
        mv.draw_strobe(vis, run.results, run.prepared.uam, mv.StrobeStyle(n_ghosts=8))
        written.append(mv.write_html(vis.static_html(), out / f"{e.name}_strobe.html"))
    return written


def _write_plots(run: ExperimentRun, out: Path) -> list[Path]:
    """The time series and the 2D strobe of every run (:mod:`pinuam.viz.plots`)."""
    from .viz import plots

    e, prep = run.prepared.experiment, run.prepared
    title = f"{prep.uam.name} · {prep.trajectory.name} · {e.plant.kind}"
    paths = [out / f"{e.name}_timeseries.png"]
    plots.plot_timeseries(run.results, path=paths[0], title=title)
    paths.append(out / f"{e.name}_strobe.png")
    plots.plot_strobe(run.results, prep.uam, path=paths[1], title=title)
    return paths
