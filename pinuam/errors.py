"""Typed exceptions raised at the API boundary.

Every error raised for bad input subclasses :class:`ValueError` (or
:class:`FileNotFoundError` for a missing file) and carries a one-line message
that names the offending value and, where it helps, the allowed values.
"""

from __future__ import annotations

__all__ = [
    "ControllerError",
    "CoreNotBuilt",
    "JointLimitReached",
    "ModelError",
    "ParameterError",
    "PinuamError",
    "ResultFileError",
    "RunInterrupted",
    "SingularTask",
    "StopSimulation",
    "TrajectoryError",
    "require_nonnegative",
    "require_positive",
]


class PinuamError(ValueError):
    """Base class of the input errors raised by pinuam."""


class ParameterError(PinuamError):
    """A physical or numerical parameter is out of its valid range."""


class ModelError(PinuamError):
    """A robot model (URDF, frame, arm chain) cannot be used as an aerial manipulator."""


class TrajectoryError(PinuamError):
    """A trajectory name or definition is invalid."""


class ControllerError(PinuamError):
    """An IK controller, objective or UAV controller is unknown or misconfigured."""


class ResultFileError(PinuamError):
    """A result file (``.npz``) is damaged, not a pinuam result, or of an unknown schema."""


class CoreNotBuilt(ImportError):
    """pinuam's compiled core, ``pinuam._fastloop``, is missing or does not load here.

    Raised by ``import pinuam`` (or by the first use of the simulation loop, for a core
    that exists but does not load) with one line that says how to get the core: build it
    (``pip install .`` needs a C++17 compiler) or install a prebuilt wheel.
    """


def require_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``value`` as float, or raise :class:`ParameterError` if it is not > 0 and finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not (v > 0.0) or v == float("inf"):
        suffix = f" {unit}" if unit else ""
        raise ParameterError(f"{name} must be positive and finite, got {value!r}{suffix}")
    return v


def require_nonnegative(name: str, value: float) -> float:
    """Return ``value`` as float, or raise :class:`ParameterError` if it is < 0 or not finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not (v >= 0.0) or v == float("inf"):
        raise ParameterError(f"{name} must be non-negative and finite, got {value!r}")
    return v


class StopSimulation(Exception):
    """Raised inside the loop (by a controller, objective or plant) to end the run.

    Not an input error: the loop catches it, keeps every row computed so far and
    records :attr:`reason` as ``Result.stop_reason``.

    Attributes:
        reason: The stop reason, a value of :class:`pinuam.enums.StopReason`.
    """

    #: Stop reason recorded when this exception ends a run.
    default_reason: str = "diverged"

    def __init__(self, message: str = "", reason: str | None = None) -> None:
        """Create the stop with a human-readable ``message`` and an optional reason."""
        self.reason = reason if reason is not None else self.default_reason
        super().__init__(message or self.reason)


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C (SIGINT) stopped a run: the rows computed so far, as results.

    A :class:`KeyboardInterrupt`, so code that does not catch it stops as before; the
    command line catches it to write what was computed. Each result's ``stop_reason`` is
    ``interrupted`` (a run of the batch that had ended before keeps its own).

    Attributes:
        results: One :class:`~pinuam.result.Result` per run of the call.
    """

    def __init__(self, results: list) -> None:
        self.results = list(results)
        super().__init__(f"interrupted: {len(self.results)} run(s) kept up to their last row")

    @property
    def result(self):  # noqa: ANN201 (a Result; no import here)
        """The first (for :func:`pinuam.simulate`, the only) run's result."""
        return self.results[0]


class SingularTask(StopSimulation):
    """``J J^T`` of the task is singular: the arm is at a kinematic singularity."""

    default_reason = "singular"


class JointLimitReached(StopSimulation):
    """The task cannot be met within the joint position or speed limits."""

    default_reason = "joint_limit"
