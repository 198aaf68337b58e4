"""pinuam: simulation and control of redundant aerial manipulators on Pinocchio.

Reproduces and extends "Null-Space Minimization of Center of Gravity
Displacement of a Redundant Aerial Manipulator" (eq. numbers in docstrings).
"""

__version__ = "0.1.0"

from .errors import (  # noqa: E402
    ControllerError,
    ModelError,
    ParameterError,
    PinuamError,
    TrajectoryError,
)
from .model import UAM  # noqa: E402
from .params import HoverGains, PaperParams, PIDGains  # noqa: E402
from .result import Result  # noqa: E402
from .sim import StopCriteria, simulate  # noqa: E402

__all__ = [
    "ControllerError",
    "HoverGains",
    "ModelError",
    "PIDGains",
    "PaperParams",
    "ParameterError",
    "PinuamError",
    "Result",
    "StopCriteria",
    "TrajectoryError",
    "UAM",
    "__version__",
    "simulate",
]
