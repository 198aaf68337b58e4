"""Closed sets of options as str-valued enums, and the one name-normalising helper.

Every option that takes one of a fixed set of values is an :class:`enum.Enum` whose
members are also ``str``: the CLI strings map straight onto them
(``Eq17Variant("no-omega")``), they compare equal to their strings
(``StopReason.COMPLETED == "completed"``) and they serialise to JSON as those strings.

:func:`normalize_name` is the single place where user spellings (``"Null_Space"``,
``"horizontal line"``) become registry keys, for controllers, trajectories and
objectives alike; :func:`parse_enum` turns a string into a member or raises the typed,
one-line error of the option.
"""

from __future__ import annotations

from enum import Enum
from typing import TypeVar

from .errors import ParameterError, PinuamError

__all__ = [
    "DriftModel",
    "Engine",
    "Eq17Variant",
    "ExecutorKind",
    "GradientMode",
    "PlantKind",
    "StopReason",
    "StrEnum",
    "normalize_name",
    "parse_enum",
]


class StrEnum(str, Enum):
    """A str-valued enum whose ``str()`` and ``format()`` are its value on every Python."""

    def __str__(self) -> str:
        """The member's value, e.g. ``"completed"``."""
        return str(self.value)

    @classmethod
    def values(cls) -> tuple[str, ...]:
        """The allowed strings, in declaration order."""
        return tuple(str(m.value) for m in cls)


E = TypeVar("E", bound=StrEnum)


def normalize_name(name: object) -> str:
    """A user spelling as a registry key: lower case, ``_`` and spaces as ``-``.

    Examples: ``"Null_Space"`` → ``"null-space"``, ``" Horizontal line "`` →
    ``"horizontal-line"``.
    """
    return str(name).strip().lower().replace("_", "-").replace(" ", "-")


def parse_enum(
    cls: type[E],
    value: object,
    what: str,
    error: type[PinuamError] = ParameterError,
    aliases: dict[str, str] | None = None,
) -> E:
    """``value`` as a member of ``cls``, or a one-line ``error`` naming the allowed values.

    Args:
        cls: The enum.
        value: A member, or a string in any spelling :func:`normalize_name` accepts.
        what: The option's name for the message, e.g. ``"eq17 variant"``.
        error: The exception class raised for an unknown value.
        aliases: Other spellings, normalised key → canonical value.

    Raises:
        PinuamError: ``error`` when ``value`` is not one of the members.
    """
    if isinstance(value, cls):
        return value
    if str(value) in cls.values():
        return cls(str(value))
    key = normalize_name(value)
    if aliases:
        key = aliases.get(key, key)
    try:
        return cls(key)
    except ValueError:
        raise error(f"unknown {what} {value!r}; choose one of: {', '.join(cls.values())}") from None


class StopReason(StrEnum):
    """Why a run ended (``Result.stop_reason``)."""

    COMPLETED = "completed"  #: the trajectory ran to its end
    TIME_CAP = "time_cap"  #: the simulated time reached ``t_max`` first
    JOINT_SPEED = "joint_speed"  #: a joint rate exceeded its threshold
    UAV_TRANSLATION = "uav_translation"  #: the UAV moved horizontally past its threshold
    EE_ERROR = "ee_error"  #: the EE position error exceeded its threshold
    SINGULAR = "singular"  #: ``J J^T`` became singular
    JOINT_LIMIT = "joint_limit"  #: a joint limit could not be respected
    DIVERGED = "diverged"  #: non-finite state, or the UAV tilted past its limit
    INTERRUPTED = (
        "interrupted"  #: Ctrl-C (SIGINT) stopped it (:class:`~pinuam.errors.RunInterrupted`)
    )


class Eq17Variant(StrEnum):
    """Variants of eq. 17 (the relative EE velocity) for the reproduction study."""

    FULL = "full"  #: the paper's eq. 17
    NO_ROTATION = "no-rotation"  #: the inertial vector used as a body vector
    NO_OMEGA = "no-omega"  #: drops ``omega x r``
    NO_BASE = "no-base"  #: ignores the base motion


class GradientMode(StrEnum):
    """How an objective's gradient is computed."""

    ANALYTIC = "analytic"  #: closed form (Pinocchio Jacobians)
    FINITE_DIFFERENCE = "finite-difference"  #: eq. 15's forward difference


class DriftModel(StrEnum):
    """How the generalized-Jacobian controller predicts the base drift over a step."""

    AUTO = "auto"
    CONTROL = "control"
    PREVIOUS_STEP = "previous-step"
    MOMENTUM = "momentum"


class PlantKind(StrEnum):
    """Which plant advances the state."""

    PAPER = "paper"  #: Section 3.2: prescribed joint rates, eq. 16 base, semi-implicit Euler
    FULL = "full"  #: rotors, joint servos and Pinocchio's ABA (:mod:`pinuam.sim.full_plant`)


class Engine(StrEnum):
    """What executes the loop of a run (:mod:`pinuam.sim.fast`)."""

    AUTO = "auto"  #: the compiled loop where it applies, else the Python loop
    PYTHON = "python"  #: the Python loop, the reference implementation
    COMPILED = "compiled"  #: the compiled loop; an error where it does not apply


class ExecutorKind(StrEnum):
    """Where many runs execute."""

    AUTO = "auto"
    SERIAL = "serial"
    PROCESS = "process"
    DASK = "dask"
