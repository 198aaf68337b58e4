"""Options of one run: :class:`SimOptions` (frozen, keyword-only) and :class:`StopCriteria`.

Closed sets of values are str-valued enums (:mod:`pinuam.enums`), so the CLI strings
work wherever an enum is expected: ``SimOptions(eq17="no-omega")`` stores
``Eq17Variant.NO_OMEGA``. Every field is validated when the options are made, so a bad
value fails before any work with a one-line :class:`~pinuam.errors.ParameterError`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from ..enums import Engine, Eq17Variant, StopReason, parse_enum
from ..errors import ParameterError, require_nonnegative, require_positive
from ..params import check_magnitude

__all__ = ["Engine", "Eq17Variant", "SimOptions", "StopCriteria", "StopReason"]


@dataclass(frozen=True)
class StopCriteria:
    """Thresholds that end a run early (Section 5), all in SI units; ``inf`` disables.

    Attributes:
        max_joint_speed: Any ``|qd_i|`` above it stops with ``"joint_speed"`` [rad/s].
        max_uav_translation: Horizontal UAV translation from the start above it stops
            with ``"uav_translation"`` [m].
        max_ee_error: EE position error above it stops with ``"ee_error"`` [m].
        max_tilt: Tilt of the UAV above it (or any non-finite state) stops with
            ``"diverged"`` [rad], in (0, pi]; ``inf`` means pi (only a non-finite state
            or a UAV upside down stops the run).
    """

    max_joint_speed: float = math.inf
    max_uav_translation: float = math.inf
    max_ee_error: float = math.inf
    max_tilt: float = 1.0

    def __post_init__(self) -> None:
        """Validate the thresholds (positive; ``max_tilt`` at most pi)."""
        for name in ("max_joint_speed", "max_uav_translation", "max_ee_error", "max_tilt"):
            v = float(getattr(self, name))
            if not v > 0:
                raise ParameterError(f"{name} must be positive, got {v}")
            object.__setattr__(self, name, v)
        if math.isinf(self.max_tilt):
            object.__setattr__(self, "max_tilt", math.pi)
        elif self.max_tilt > math.pi:
            raise ParameterError(f"max_tilt must be at most pi rad, got {self.max_tilt}")

    @classmethod
    def workspace(
        cls, joint_speed: float = 2.0, uav_translation: float = 0.02, ee_error: float = 0.005
    ) -> StopCriteria:
        """The thresholds of Section 5: 2 rad/s, 0.02 m, 5 mm."""
        return cls(joint_speed, uav_translation, ee_error)

    def to_dict(self) -> dict[str, float | None]:
        """JSON-ready thresholds (``None`` for a disabled one)."""
        return {
            f.name: (None if math.isinf(getattr(self, f.name)) else getattr(self, f.name))
            for f in fields(self)
        }


def _flag(name: str, value: Any) -> bool:
    """``value`` as a bool; anything but ``True``/``False`` (``"no"`` was true) is refused."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    raise ParameterError(f"{name} must be True, False or None, got {value!r}")


def _task_axes(axes: Any) -> tuple[int, ...]:
    try:
        out = tuple(int(i) for i in axes)
    except (TypeError, ValueError):
        raise ParameterError(
            f"task_axes must be distinct axes among 0, 1, 2; got {axes!r}"
        ) from None
    if not out or len(set(out)) != len(out) or any(i not in (0, 1, 2) for i in out):
        raise ParameterError(f"task_axes must be distinct axes among 0, 1, 2; got {axes!r}")
    return out


@dataclass(frozen=True, kw_only=True)
class SimOptions:
    """How one run is simulated (everything but the model, trajectory and controllers).

    Attributes:
        dt: Time step [s]; ``None``: the robot's (:func:`pinuam.sim.default_dt`: the
            paper's 2e-3 s except where a robot needs a shorter one).
        t_max: Simulated-time cap [s]; required for open-ended trajectories.
        stop: Early-stop thresholds.
        eq17: Variant of eq. 17 (the paper's ``"full"``, or a variant of the
            reproduction study: ``"no-rotation"``, ``"no-omega"``, ``"no-base"``).
        ee_gain: EE position feedback added to the desired velocity [1/s] (0 = the
            paper's pure feed-forward).
        trim: Start in a trimmed hover: the attitude loops hold the initial gravity
            moment (zero for the paper's arms, whose CoG starts under the UAV CoG);
            ``None``: trimmed, unless a ready-made UAV controller is given.
        planar: The planar problem (x, z task, CoG objective on x, and for a planar
            model the paper's z and pitch PID) or the 3D one; ``None``: the model's.
        task_axes: Axes of the EE position task, e.g. ``(0, 2)``; ``None``: ``(0, 2)``
            when planar, else the robot's (:func:`pinuam.posture.default_task_axes`).
        engine: What executes the loop (:class:`~pinuam.enums.Engine`): ``"auto"`` (the
            compiled loop of :mod:`pinuam.sim.fast` where it applies, else the Python
            loop), ``"python"`` (the reference implementation) or ``"compiled"`` (an
            error where the compiled loop does not apply). Both give the same run to
            1e-12; the result records which one ran (``meta.engine``).
    """

    dt: float | None = None
    t_max: float | None = None
    stop: StopCriteria = field(default_factory=StopCriteria)
    eq17: Eq17Variant = Eq17Variant.FULL
    ee_gain: float = 0.0
    trim: bool | None = None
    planar: bool | None = None
    task_axes: tuple[int, ...] | None = None
    engine: Engine = Engine.AUTO

    def __post_init__(self) -> None:
        """Validate and normalise every field (strings become enums)."""
        set_ = object.__setattr__
        if self.dt is not None:
            set_(self, "dt", require_positive("dt", self.dt, "s"))
        if self.t_max is not None:
            set_(self, "t_max", require_positive("t_max", self.t_max, "s"))
        if not isinstance(self.stop, StopCriteria):
            raise ParameterError(f"stop must be a StopCriteria, got {type(self.stop).__name__}")
        set_(self, "eq17", parse_enum(Eq17Variant, self.eq17, "eq17 variant"))
        set_(
            self,
            "ee_gain",
            check_magnitude("ee_gain", require_nonnegative("ee_gain", self.ee_gain)),
        )
        set_(self, "engine", parse_enum(Engine, self.engine, "engine"))
        for name in ("trim", "planar"):
            if getattr(self, name) is not None:
                set_(self, name, _flag(name, getattr(self, name)))
        if self.task_axes is not None:
            set_(self, "task_axes", _task_axes(self.task_axes))

    def with_(self, **changes: Any) -> SimOptions:
        """A copy with ``changes`` applied (validated again)."""
        return replace(self, **changes)

    @classmethod
    def field_names(cls) -> tuple[str, ...]:
        """The option names (the keyword arguments of :func:`pinuam.simulate` they mirror)."""
        return tuple(f.name for f in fields(cls))
