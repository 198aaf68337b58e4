"""pinuam: simulation and control of redundant aerial manipulators on Pinocchio.

Reproduces and extends "Null-Space Minimization of Center of Gravity
Displacement of a Redundant Aerial Manipulator" (eq. numbers in docstrings).

The names below are imported on first use (PEP 562): ``import pinuam`` and
``pinuam --version`` load neither Pinocchio nor NumPy; ``pinuam.UAM`` (or
``from pinuam import UAM``) imports :mod:`pinuam.model` then.

The compiled core (``pinuam._fastloop``, built by ``pip install``) is required: without
it ``import pinuam`` raises :class:`~pinuam.errors.CoreNotBuilt`, one line that says how
to build or install it.
"""

from __future__ import annotations

import importlib
import importlib.machinery
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

#: Where each public name lives (imported by :func:`__getattr__` on first access).
_EXPORTS: dict[str, str] = {
    "Eq17Variant": "enums",
    "GradientMode": "enums",
    "StopReason": "enums",
    "ControllerError": "errors",
    "CoreNotBuilt": "errors",
    "JointLimitReached": "errors",
    "ModelError": "errors",
    "ParameterError": "errors",
    "PinuamError": "errors",
    "ResultFileError": "errors",
    "SingularTask": "errors",
    "StopSimulation": "errors",
    "TrajectoryError": "errors",
    "UAM": "model",
    "ModelSpec": "model",
    "HoverGains": "params",
    "PaperParams": "params",
    "PIDGains": "params",
    "Metrics": "result",
    "Result": "result",
    "RunMeta": "result",
    "Engine": "sim",
    "PaperPlant": "sim",
    "Plant": "sim",
    "RunSpec": "sim",
    "SimOptions": "sim",
    "StopCriteria": "sim",
    "simulate": "sim",
    "simulate_batch": "sim",
    "simulate_runs": "sim",
}

if TYPE_CHECKING:  # the same names, for type checkers and the API docs
    from .enums import Eq17Variant, GradientMode, StopReason
    from .errors import (
        ControllerError,
        CoreNotBuilt,
        JointLimitReached,
        ModelError,
        ParameterError,
        PinuamError,
        ResultFileError,
        SingularTask,
        StopSimulation,
        TrajectoryError,
    )
    from .model import UAM, ModelSpec
    from .params import HoverGains, PaperParams, PIDGains
    from .result import Metrics, Result, RunMeta
    from .sim import (
        Engine,
        PaperPlant,
        Plant,
        RunSpec,
        SimOptions,
        StopCriteria,
        simulate,
        simulate_batch,
        simulate_runs,
    )

__all__ = [
    "ControllerError",
    "CoreNotBuilt",
    "Engine",
    "Eq17Variant",
    "GradientMode",
    "HoverGains",
    "JointLimitReached",
    "Metrics",
    "ModelError",
    "ModelSpec",
    "PIDGains",
    "PaperParams",
    "PaperPlant",
    "ParameterError",
    "PinuamError",
    "Plant",
    "Result",
    "ResultFileError",
    "RunSpec",
    "RunMeta",
    "SimOptions",
    "SingularTask",
    "StopCriteria",
    "StopReason",
    "StopSimulation",
    "TrajectoryError",
    "UAM",
    "__version__",
    "simulate",
    "simulate_batch",
    "simulate_runs",
]


# The compiled core is required: found here (not loaded: that stays lazy), in this
# package's own folder only, where the simulation loop's import looks first (not through
# another finder, such as an editable install's). At module level: the traceback of
# ``import pinuam`` is then two frames deep above the one-line message.
if importlib.machinery.PathFinder.find_spec(f"{__name__}._fastloop", __path__) is None:
    from .errors import CoreNotBuilt

    raise CoreNotBuilt(
        "pinuam's compiled core (pinuam._fastloop) is not installed: reinstall pinuam "
        "from a wheel (pip install pinuam-*.whl, no compiler needed) or from its source "
        "with a C++17 compiler (pip install .; README.md, Install)"
    )


def __getattr__(name: str) -> Any:
    """A public name of :data:`_EXPORTS`, or a subpackage/module (``pinuam.sim``), on first use.

    Raises:
        AttributeError: ``name`` is neither (as for any module).
    """
    if name.startswith("__"):  # __wrapped__, __path__ probes: never a submodule
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    module = _EXPORTS.get(name)
    if module is not None:
        value = getattr(importlib.import_module(f".{module}", __name__), name)
        globals()[name] = value  # next time a plain module attribute
        return value
    try:
        return importlib.import_module(f".{name}", __name__)
    except ModuleNotFoundError as exc:
        if exc.name != f"{__name__}.{name}":
            raise  # the module exists but one of its imports is missing
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    """The module's names, the lazily imported ones included."""
    return sorted(set(globals()) | set(__all__))
