"""The result of one simulation: time series, metrics and the ``.npz`` schema.

Rows are samples ``k = 0..N`` at ``t_k = k dt``; row 0 is the initial hover
state. Row ``k`` holds the state reached at the end of loop step ``k`` and the
quantities computed during that step (``qd_k``, base acceleration, controls).

``.npz`` schema (:meth:`Result.save`), one row per time step:

===============  =========  ==================================================
key              shape      content
===============  =========  ==================================================
``t``            (N,)       time [s]
``base``         (N, 3)     planar base pose in W: x [m], z [m], phi [rad]
``q``, ``qd``    (N, n)     joint angles [rad] and rates [rad/s]
``ee``           (N, 2)     EE position in W: x, z [m]
``ee_des``       (N, 2)     desired EE position in W: x, z [m]
``torque``       (N,)       torque of the arm on the UAV about body y at the UAV CoG [N·m]
``meta``         ()         JSON string: schema, n_dof, controller, trajectory, dt, k0, ...
``W_p_B``        (N, 3)     base position in W [m]
``W_quat_B``     (N, 4)     base orientation, quaternion x, y, z, w
``B_nu_B``       (N, 6)     base twist in B: linear [m/s], angular [rad/s]
``B_a_B``        (N, 6)     base spatial acceleration in B [m/s², rad/s²]
``W_p_EE``       (N, 3)     EE position in W [m]
``W_p_EE_des``   (N, 3)     desired EE position in W [m]
``U``            (N, 4)     U1 [N], body torque x, y, z [N·m]
``B_w_arm``      (N, 6)     wrench of the arm on the UAV at its CoG in B [N, N·m]
``B_p_G``        (N, 3)     arm CoG relative to the UAV CoG in B [m]
===============  =========  ==================================================

The full plant (:class:`~pinuam.sim.full_plant.FullPlant`) adds, row ``k`` being the
state ``k`` and the inputs applied from it (``docs/real_plant.md``):

==========================  =========  ===============================================
key                         shape      content
==========================  =========  ===============================================
``rotor_thrust``            (N, r)     actual thrust of each rotor [N]
``rotor_thrust_cmd``        (N, r)     commanded thrust: the control wrench's demand [N]
``rotor_thrust_setpoint``   (N, r)     the allocation's thrusts within the limits [N]
``joint_torque``            (N, n)     joint torque that acted: the servo's (after
                                       saturation) plus the stop and friction [N·m]
``joint_servo_torque``      (N, n)     the servo's torque after saturation [N·m]
``joint_stop_torque``       (N, n)     the joint stops' torque [N·m]
``joint_friction_torque``   (N, n)     the joint damping and friction torque [N·m]
``B_f_ext``                 (N, 6)     other external wrench on the base (wind), at the
                                       base origin in B, force then torque [N, N·m]
``a``                       (N, nv)    generalized acceleration ABA computed from the
                                       row's state and inputs (Pinocchio LOCAL)
==========================  =========  ===============================================

``meta`` (:class:`RunMeta`, JSON) holds the model's :class:`~pinuam.model.ModelSpec`,
the controller, trajectory and options, the violations, and for the full plant
``plant_spec``: the rotor set (per rotor ``position_B``, ``axis_B``, ``spin``,
``k_torque``, ``thrust_min``, ``thrust_max``, ``tau_up``, ``tau_down``), gravity, the
physics and control steps, the servo gains and limits, the disturbances and the
model's URDF text: what another engine needs to re-simulate the run. ``meta["schema"]``
is the schema version (:data:`~pinuam.result_io.RESULT_SCHEMA`, 1; files written before
the key are version 1).

:meth:`Result.load` checks a file against this schema before trusting it
(:mod:`pinuam.result_io`: the zip directory, the declared sizes, every array's dtype,
shape and row count, finiteness, the meta); whatever is wrong is one
:class:`~pinuam.errors.ResultFileError` line naming the file and the problem.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .actuation.rotors import RotorSet
from .enums import StopReason
from .errors import ResultFileError
from .fileio import atomic_output, check_output_path
from .model import ModelKind, ModelSpec
from .params import PaperParams
from .result_io import MAX_RESULT_BYTES, RESULT_SCHEMA, read_result_file
from .violations import Violation

__all__ = [
    "METRIC_KEYS",
    "OK_STOP_REASONS",
    "REDUCTIONS",
    "STOP_REASONS",
    "Metrics",
    "Result",
    "RunMeta",
    "format_comparison",
    "format_sig",
    "metric_reductions",
    "quat_to_matrix",
]

#: Stop reasons a run can end with (the values of :class:`~pinuam.enums.StopReason`).
STOP_REASONS = StopReason.values()

#: The stop reasons of an :attr:`Result.ok` run: the end the user asked for.
OK_STOP_REASONS = frozenset({str(StopReason.COMPLETED), str(StopReason.TIME_CAP)})


@dataclass(frozen=True)
class Metrics:
    """The metrics of one run (``pinuam simulate --json``), SI units with the unit in the name.

    Attributes:
        max_rotation_rad: Largest tilt of the UAV from the vertical [rad].
        max_translation_right_m: Largest UAV displacement along +x from the start [m].
        max_translation_left_m: Largest UAV displacement along -x from the start [m].
        max_torque_Nm: Largest horizontal torque of the arm on the UAV at its CoG [N·m].
        max_ee_error_m: Largest EE position error [m].
        max_joint_speed_radps: Largest joint rate [rad/s].
        stop_reason: Why the run ended (:class:`~pinuam.enums.StopReason`).
        sim_time_s: Simulated time [s].
        wall_time_s: Wall-clock time of the loop [s].
    """

    max_rotation_rad: float
    max_translation_right_m: float
    max_translation_left_m: float
    max_torque_Nm: float
    max_ee_error_m: float
    max_joint_speed_radps: float
    stop_reason: str
    sim_time_s: float
    wall_time_s: float

    def as_dict(self) -> dict[str, Any]:
        """The metrics as a dict in :data:`METRIC_KEYS` order (JSON and CSV)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}

    @property
    def max_translation_m(self) -> float:
        """The larger of the two horizontal displacements [m]."""
        return max(self.max_translation_right_m, self.max_translation_left_m)

    def format(self) -> str:
        """The metrics for people: one per line, in the paper's units, 3 significant figures.

        Rotation in mrad, translations and EE error in mm, torque in N·m, joint speed
        in rad/s (:meth:`as_dict` keeps SI with the unit in each key).
        """
        width = max(len(label) for label, *_ in _DISPLAY)
        lines = []
        for label, key, scale, unit in _DISPLAY:
            value = getattr(self, key)
            text = str(value) if key == "stop_reason" else format_sig(value * scale)
            lines.append(f"{label:>{width}}: {text}{' ' + unit if unit else ''}")
        return "\n".join(lines)


#: How :meth:`Metrics.format` shows each metric: label, attribute, scale, unit.
_DISPLAY: tuple[tuple[str, str, float, str], ...] = (
    ("max rotation", "max_rotation_rad", 1e3, "mrad"),
    ("max translation right", "max_translation_right_m", 1e3, "mm"),
    ("max translation left", "max_translation_left_m", 1e3, "mm"),
    ("max torque", "max_torque_Nm", 1.0, "N·m"),
    ("max EE error", "max_ee_error_m", 1e3, "mm"),
    ("max joint speed", "max_joint_speed_radps", 1.0, "rad/s"),
    ("stop reason", "stop_reason", 1.0, ""),
    ("simulated time", "sim_time_s", 1.0, "s"),
    ("wall time", "wall_time_s", 1.0, "s"),
)

#: The reductions of :func:`metric_reductions`: name -> (label, attribute, scale, unit).
REDUCTIONS: dict[str, tuple[str, str, float, str]] = {
    "base_displacement": ("max base displacement", "max_translation_m", 1e3, "mm"),
    "rotation": ("max rotation", "max_rotation_rad", 1e3, "mrad"),
    "torque": ("max torque", "max_torque_Nm", 1.0, "N·m"),
    "ee_error": ("max EE error", "max_ee_error_m", 1e3, "mm"),
}


def format_sig(x: float, digits: int = 3) -> str:
    """``x`` to ``digits`` significant figures, without exponent between 1e-4 and 1e6.

    ``0.0123456 -> "0.0123"``, ``15.0 -> "15.0"``, ``12345.0 -> "12300"``.
    """
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if x == 0.0:
        return "0"
    exponent = math.floor(math.log10(abs(x)))
    if exponent < -4 or exponent >= 6:
        return f"{x:.{digits - 1}e}"
    decimals = digits - 1 - exponent
    if decimals <= 0:
        return f"{round(x, decimals):.0f}"
    return f"{x:.{decimals}f}"


def metric_reductions(reference: Metrics, other: Metrics) -> dict[str, float]:
    """Relative reductions ``(reference - other) / reference`` of :data:`REDUCTIONS`.

    Fractions (0.56 = 56 %), as in :func:`pinuam.paper.mean_reductions`: maximum
    horizontal base displacement ``max(right, left)``, rotation, torque and EE error;
    ``nan`` where the reference is 0.
    """
    out: dict[str, float] = {}
    for name, (_, attr, _, _) in REDUCTIONS.items():
        a, b = float(getattr(reference, attr)), float(getattr(other, attr))
        out[name] = (a - b) / a if a != 0.0 else float("nan")
    return out


def format_comparison(reference: tuple[str, Metrics], other: tuple[str, Metrics]) -> str:
    """Two runs' metrics side by side in the paper's units, with the reductions of ``other``.

    One row per metric (:meth:`Metrics.format`'s, plus the maximum horizontal base
    displacement); the last column is :func:`metric_reductions` in percent.

    Args:
        reference: ``(name, metrics)`` of the reference run (e.g. the pseudoinverse).
        other: ``(name, metrics)`` of the run compared with it (e.g. the null space).
    """
    (name_a, a), (name_b, b) = reference, other
    reduction = metric_reductions(a, b)
    by_attr = {attr: name for name, (_, attr, _, _) in REDUCTIONS.items()}
    display = list(_DISPLAY)
    display.insert(3, REDUCTIONS["base_displacement"])
    rows = [("", name_a, name_b, "reduction")]
    for label, key, scale, unit in display:
        head = f"{label} [{unit}]" if unit else label
        va, vb = getattr(a, key), getattr(b, key)
        if key != "stop_reason":
            va, vb = format_sig(va * scale), format_sig(vb * scale)
        red = f"{format_sig(100 * reduction[by_attr[key]])} %" if key in by_attr else ""
        rows.append((head, str(va), str(vb), red))
    w = [max(len(r[c]) for r in rows) for c in range(4)]
    return "\n".join(
        f"{r[0]:<{w[0]}}  {r[1]:>{w[1]}}  {r[2]:>{w[2]}}  {r[3]:>{w[3]}}".rstrip() for r in rows
    )


#: Metric keys printed by ``pinuam simulate --json`` (a public contract).
METRIC_KEYS = tuple(f.name for f in fields(Metrics))

_PLANAR_NAME = re.compile(r"planar-(\d+)dof$")


def _legacy_model(d: dict[str, Any]) -> ModelSpec | None:
    """The model of a result saved before ``meta.model`` existed (name, params, robot)."""
    from .robots import ROBOTS

    name, params = str(d.get("robot", "")), d.get("params")
    if params:
        p = PaperParams(**params)
        return ModelSpec(
            kind=ModelKind.GENERATED,
            name=name,
            ee_frame="ee",
            params=p,
            is_planar=True,
            source="generated",
        )
    m = _PLANAR_NAME.match(name)
    if m:
        p = PaperParams(n_dof=int(m.group(1)))
        return ModelSpec(
            kind=ModelKind.GENERATED,
            name=name,
            ee_frame="ee",
            params=p,
            is_planar=True,
            source="generated",
        )
    if name in ROBOTS:
        return ModelSpec(
            kind=ModelKind.EXAMPLE_ROBOT_DATA,
            name=name,
            ee_frame=ROBOTS[name].ee_frame,
            robot=name,
            source=f"example-robot-data:{name}",
        )
    return None


@dataclass(frozen=True, kw_only=True)
class RunMeta:
    """What a run was: model, controller, trajectory and options (round-trips through JSON).

    Attributes:
        model: The model's :class:`~pinuam.model.ModelSpec` (``None`` only for old
            files of a custom model); viewers rebuild the model from it.
        controller: Registry name of the IK controller.
        controller_spec: Its full description (limits, objective, ...).
        trajectory: Trajectory name.
        trajectory_spec: Its parameters (``Trajectory.describe()``).
        stages: Start and end times of the trajectory's stages [s].
        plant: The plant that advanced the state (:class:`~pinuam.enums.PlantKind`).
        plant_spec: Its description (for the full plant: rotors, gravity, rates, the
            model's URDF text, disturbances: what another engine needs to replay it).
        dt: Time step [s].
        k0: Null-space weight of eq. 11 (0 when unused).
        gradient: How the objective's gradient was computed.
        eq17: The eq. 17 variant.
        ee_gain: EE position feedback [1/s].
        planar: Planar problem (x, z task).
        task_axes: Axes of the EE position task.
        q0: Initial joint angles [rad].
        pinuam_version: The version that ran it.
        engine: What executed the loop: ``"python"`` or ``"compiled"``
            (:class:`~pinuam.enums.Engine`, same results to 1e-12).
    """

    model: ModelSpec | None
    controller: str
    trajectory: str
    dt: float
    controller_spec: dict[str, Any] = field(default_factory=dict)
    trajectory_spec: dict[str, Any] = field(default_factory=dict)
    stages: tuple[tuple[float, float], ...] = ()
    plant: str = "paper"
    plant_spec: dict[str, Any] = field(default_factory=dict)
    k0: float = 0.0
    gradient: str = "analytic"
    eq17: str = "full"
    ee_gain: float = 0.0
    planar: bool = True
    task_axes: tuple[int, ...] = (0, 2)
    q0: tuple[float, ...] = ()
    pinuam_version: str = ""
    engine: str = "python"

    @property
    def robot(self) -> str:
        """The model's display name."""
        return self.model.name if self.model is not None else ""

    @property
    def n_dof(self) -> int:
        """Number of arm joints."""
        return len(self.q0)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict, with the flat keys of earlier versions kept for readers."""
        d = asdict(self)
        d["model"] = self.model.to_dict() if self.model is not None else None
        d["stages"] = [list(s) for s in self.stages]
        d["task_axes"] = list(self.task_axes)
        d["q0"] = list(self.q0)
        params = self.model.params if self.model is not None else None
        d.update(
            n_dof=self.n_dof,
            robot=self.robot,
            robot_source=self.model.source if self.model is not None else "",
            params=params.to_dict() if params is not None else None,
        )
        return d

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> RunMeta:
        """Read :meth:`to_dict` back, including files written before the typed meta.

        Raises:
            TypeError: a field of the wrong type (a number that is text, ...).
            ValueError, ModelError: a value that cannot be read.
        """
        model = ModelSpec.from_dict(d["model"]) if d.get("model") else _legacy_model(d)
        names = {f.name for f in fields(cls)}
        kw = {k: v for k, v in d.items() if k in names and k != "model"}
        _check_meta_types(kw)
        kw["stages"] = tuple(tuple(float(x) for x in s) for s in kw.get("stages", ()))
        if any(len(s) != 2 for s in kw["stages"]):
            raise ValueError(f"stages must be [start, end] pairs [s], got {kw['stages']}")
        kw["task_axes"] = tuple(int(a) for a in kw.get("task_axes", (0, 2)))
        if not kw["task_axes"] or any(a not in (0, 1, 2) for a in kw["task_axes"]):
            raise ValueError(f"task_axes must be axes 0, 1, 2, got {kw['task_axes']}")
        kw["q0"] = tuple(float(x) for x in kw.get("q0", ()))
        kw.setdefault("controller", "run")
        kw.setdefault("trajectory", "trajectory")
        kw.setdefault("dt", float("nan"))
        return cls(model=model, **kw)


#: The type of each scalar field of :class:`RunMeta` in its JSON form.
_META_TYPES: dict[str, type | tuple[type, ...]] = {
    **dict.fromkeys(("dt", "k0", "ee_gain"), (int, float)),
    **dict.fromkeys(("controller", "trajectory", "plant", "gradient", "eq17",
                     "pinuam_version", "engine"), str),
    **dict.fromkeys(("controller_spec", "trajectory_spec", "plant_spec"), dict),
    **dict.fromkeys(("stages", "task_axes", "q0"), (list, tuple)),
    "planar": bool,
}  # fmt: skip


def _check_meta_types(kw: dict[str, Any]) -> None:
    """Refuse a :class:`RunMeta` field of the wrong JSON type (``dt = "fast"``, ...).

    Raises:
        TypeError: naming the field, the type found and the one expected.
    """
    for key, value in kw.items():
        expected = _META_TYPES.get(key)
        wrong_bool = isinstance(value, bool) and expected is not bool
        if expected is not None and (wrong_bool or not isinstance(value, expected)):
            names = expected if isinstance(expected, tuple) else (expected,)
            raise TypeError(
                f"meta {key} must be {' or '.join(t.__name__ for t in names)}, "
                f"got {type(value).__name__}"
            )


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrices (N, 3, 3) from quaternions (N, 4) in x, y, z, w order."""
    x, y, z, w = np.moveaxis(np.asarray(quat, float), -1, 0)
    R = np.empty((*x.shape, 3, 3))  # each entry written once (no stacking of temporaries)
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz, xw, yw, zw = x * y, x * z, y * z, x * w, y * w, z * w
    R[..., 0, 0] = 1 - 2 * (yy + zz)
    R[..., 0, 1] = 2 * (xy - zw)
    R[..., 0, 2] = 2 * (xz + yw)
    R[..., 1, 0] = 2 * (xy + zw)
    R[..., 1, 1] = 1 - 2 * (xx + zz)
    R[..., 1, 2] = 2 * (yz - xw)
    R[..., 2, 0] = 2 * (xz - yw)
    R[..., 2, 1] = 2 * (yz + xw)
    R[..., 2, 2] = 1 - 2 * (xx + yy)
    return R


@dataclass(repr=False)
class Result:
    """Time series and metrics of one run (see the module docstring for the rows).

    Attributes:
        meta: What the run was (:class:`RunMeta`).
        stop_reason: Why it ended (:class:`~pinuam.enums.StopReason`).
        wall_time_s: Wall-clock time of the loop [s].
        extras: Further per-row arrays a plant recorded (saved under their keys).
        violations: Every physical limit the run crossed
            (:func:`pinuam.violations.check_run`): the achieved joint position, speed
            and torque and rotor thrust, the saturated commands, divergence.
    """

    t: np.ndarray
    W_p_B: np.ndarray
    W_quat_B: np.ndarray
    B_nu_B: np.ndarray
    B_a_B: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    W_p_EE: np.ndarray
    W_p_EE_des: np.ndarray
    U: np.ndarray
    B_w_arm: np.ndarray
    B_p_G: np.ndarray
    stop_reason: str
    meta: RunMeta
    wall_time_s: float = float("nan")
    extras: dict[str, np.ndarray] = field(default_factory=dict)
    violations: tuple[Violation, ...] = ()

    def __repr__(self) -> str:
        """A one-line summary: what ran, how long, and how it ended."""
        m = self.meta
        return (
            f"Result({m.robot!r}, {m.trajectory!r}, {m.controller!r}, rows={len(self.t)}, "
            f"t={float(self.t[-1]):.3g} s, stop_reason={str(self.stop_reason)!r})"
        )

    @property
    def ok(self) -> bool:
        """Whether the run ended where it was asked to end: ``completed`` or ``time_cap``.

        Every other stop (a threshold, a singularity, a joint limit, divergence, Ctrl-C)
        is a failure. ``time_cap`` counts as ok: the run reached the ``t_max`` its user
        gave, the end they asked for. Violations do not make a run fail: they are
        warnings about a run that did end where it should (:attr:`violations`).
        """
        return str(self.stop_reason) in OK_STOP_REASONS

    def failure(self) -> str | None:
        """``None`` for an :attr:`ok` run, else one line: why and when it stopped.

        Example: ``stopped 'diverged' at t = 1.23 s of 15 s (row 1230)``.
        """
        if self.ok:
            return None
        stages = self.meta.stages
        of = f" of {format_sig(float(stages[-1][1]))} s" if stages else ""
        t = format_sig(float(self.t[-1]))
        return f"stopped {str(self.stop_reason)!r} at t = {t} s{of} (row {len(self.t) - 1})"

    # ------------------------------------------------------------------ derived series
    @property
    def n_steps(self) -> int:
        """Number of loop steps taken (rows - 1)."""
        return len(self.t) - 1

    @property
    def dt(self) -> float:
        """Time step [s]."""
        if math.isfinite(self.meta.dt):
            return float(self.meta.dt)
        return float(self.t[1] - self.t[0]) if len(self.t) > 1 else 0.0

    @property
    def W_R_B(self) -> np.ndarray:
        """Base orientation matrices (N, 3, 3)."""
        return quat_to_matrix(self.W_quat_B)

    @property
    def phi(self) -> np.ndarray:
        """Planar attitude: rotation about +y [rad], ``atan2(R02, R22)``."""
        R = self.W_R_B
        return np.arctan2(R[:, 0, 2], R[:, 2, 2])

    @property
    def tilt(self) -> np.ndarray:
        """Angle between the body z axis and the vertical [rad] (= |phi| when planar)."""
        x, y, z, w = np.moveaxis(np.asarray(self.W_quat_B, float), -1, 0)
        # the third column of quat_to_matrix, the same products
        R02, R12, R22 = 2 * (x * z + y * w), 2 * (y * z - x * w), 1 - 2 * (x * x + y * y)
        return np.arctan2(np.hypot(R02, R12), R22)

    @property
    def base(self) -> np.ndarray:
        """(N, 3): x [m], z [m], phi [rad] in W — the paper's planar base state."""
        return np.column_stack([self.W_p_B[:, 0], self.W_p_B[:, 2], self.phi])

    @property
    def torque(self) -> np.ndarray:
        """Torque of the arm on the UAV about body y through the UAV CoG [N·m]."""
        return self.B_w_arm[:, 4]

    @property
    def ee_error(self) -> np.ndarray:
        """EE position error ``|W_p_EE - W_p_EE_des|`` [m]."""
        return np.linalg.norm(self.W_p_EE - self.W_p_EE_des, axis=1)

    @property
    def translation(self) -> np.ndarray:
        """Horizontal displacement of the UAV CoG from its start, signed x [m]."""
        return self.W_p_B[:, 0] - self.W_p_B[0, 0]

    @property
    def horizontal_translation(self) -> np.ndarray:
        """Horizontal distance of the UAV from its start, ``hypot(dx, dy)`` [m]."""
        d = self.W_p_B[:, :2] - self.W_p_B[0, :2]
        return np.hypot(d[:, 0], d[:, 1])

    # ------------------------------------------------------------------ metrics
    def metrics(self) -> Metrics:
        """The metrics of ``pinuam simulate --json`` (:class:`Metrics`, SI units)."""
        dx = self.translation
        horizontal = self.B_w_arm[:, 3:5]
        return Metrics(
            max_rotation_rad=float(np.max(self.tilt)),
            max_translation_right_m=float(max(0.0, np.max(dx))),
            max_translation_left_m=float(max(0.0, -np.min(dx))),
            max_torque_Nm=float(np.max(np.hypot(horizontal[:, 0], horizontal[:, 1]))),
            max_ee_error_m=float(np.max(self.ee_error)),
            max_joint_speed_radps=float(np.max(np.abs(self.qd))) if self.qd.size else 0.0,
            stop_reason=str(self.stop_reason),
            sim_time_s=float(self.t[-1]),
            wall_time_s=float(self.wall_time_s),
        )

    def summary(self) -> str:
        """The metrics, one per line, in the paper's units (:meth:`Metrics.format`)."""
        return self.metrics().format()

    # ------------------------------------------------------------------ persistence
    def arrays(self) -> dict[str, np.ndarray]:
        """All arrays of the ``.npz`` schema (plus the plant's :attr:`extras`)."""
        return {
            **self.extras,
            "t": self.t,
            "base": self.base,
            "q": self.q,
            "qd": self.qd,
            "ee": self.W_p_EE[:, [0, 2]],
            "ee_des": self.W_p_EE_des[:, [0, 2]],
            "torque": self.torque,
            "W_p_B": self.W_p_B,
            "W_quat_B": self.W_quat_B,
            "B_nu_B": self.B_nu_B,
            "B_a_B": self.B_a_B,
            "W_p_EE": self.W_p_EE,
            "W_p_EE_des": self.W_p_EE_des,
            "U": self.U,
            "B_w_arm": self.B_w_arm,
            "B_p_G": self.B_p_G,
        }

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the ``.npz`` atomically (a temporary file renamed into place).

        Raises:
            ParameterError: ``path`` does not end in ``.npz`` (it is never changed), or is empty.
            FileNotFoundError: the output folder does not exist.
        """
        path = check_output_path(path, "result file", (".npz",))
        meta = self.meta.to_dict()
        meta.update(stop_reason=str(self.stop_reason), wall_time_s=self.wall_time_s)
        meta["violations"] = [v.to_dict() for v in self.violations]
        meta["schema"] = RESULT_SCHEMA
        arrays: dict[str, Any] = self.arrays()
        with atomic_output(path, suffix=".tmp.npz") as tmp:
            np.savez_compressed(tmp, meta=np.array(json.dumps(meta)), **arrays)
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str], max_bytes: int = MAX_RESULT_BYTES) -> Result:
        """Read a ``.npz`` written by :meth:`save`, checked (:mod:`pinuam.result_io`).

        Args:
            path: The file.
            max_bytes: Refuse a file whose zip directory declares more uncompressed
                bytes than this, before decompressing anything (default 1 GiB).

        Raises:
            FileNotFoundError: no such file.
            ResultFileError: the file is damaged or not a pinuam result (a bad zip or
                deflate stream, a missing, wrong-shaped or wrong-dtype array, rows that
                disagree, non-finite values in a run that did not diverge, an unknown
                schema version, too large), in one line naming the file and the problem.
        """
        meta, arrays = read_result_file(path, max_bytes)
        try:
            return cls._from_file(meta, arrays)
        except (KeyError, TypeError, AttributeError, ValueError, RecursionError) as exc:
            reason = " ".join(str(exc).split()) or type(exc).__name__
            raise ResultFileError(
                f"{path} is not a pinuam result file (bad meta: {reason})"
            ) from None

    @classmethod
    def _from_file(cls, meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> Result:
        """The result of :func:`~pinuam.result_io.read_result_file`'s checked content."""
        meta = dict(meta)
        meta.pop("schema", None)
        stop = meta.pop("stop_reason", "completed")
        if not isinstance(stop, str):
            raise TypeError(f"stop_reason must be a string, got {stop!r}")
        violations = tuple(Violation.from_dict(v) for v in meta.pop("violations", []))
        wall = meta.pop("wall_time_s", None)
        run_meta = RunMeta.from_dict(meta)
        rotors = run_meta.plant_spec.get("rotors")
        if rotors is not None:  # viewers draw them: checked as the plant would
            RotorSet.from_dict(rotors)
        if run_meta.q0 and len(run_meta.q0) != arrays["q"].shape[1]:
            raise ValueError(f"q0 holds {len(run_meta.q0)} angles, q {arrays['q'].shape[1]} joints")
        return cls(
            **{k: arrays[k] for k in _FIELD_KEYS},
            stop_reason=StopReason(stop) if stop in STOP_REASONS else stop,
            wall_time_s=float("nan") if wall is None else float(wall),
            meta=run_meta,
            extras={k: a for k, a in arrays.items() if k not in _SAVED_KEYS},
            violations=violations,
        )


#: Result fields stored under their own names in the ``.npz``.
_FIELD_KEYS = (
    "t",
    "W_p_B",
    "W_quat_B",
    "B_nu_B",
    "B_a_B",
    "q",
    "qd",
    "W_p_EE",
    "W_p_EE_des",
    "U",
    "B_w_arm",
    "B_p_G",
)
#: Every key the ``.npz`` schema defines (anything else is a plant's extra array).
_SAVED_KEYS = frozenset(("meta", "base", "ee", "ee_des", "torque", *_FIELD_KEYS))
