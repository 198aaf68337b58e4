"""pinuam: simulation and control of redundant aerial manipulators on Pinocchio.

Reproduces and extends "Null-Space Minimization of Center of Gravity
Displacement of a Redundant Aerial Manipulator" (eq. numbers in docstrings).
"""

__version__ = "0.1.0"

from .enums import Eq17Variant, GradientMode, StopReason  # noqa: E402
from .errors import (  # noqa: E402
    ControllerError,
    JointLimitReached,
    ModelError,
    ParameterError,
    PinuamError,
    ResultFileError,
    SingularTask,
    StopSimulation,
    TrajectoryError,
)
from .model import UAM, ModelSpec  # noqa: E402
from .params import HoverGains, PaperParams, PIDGains  # noqa: E402
from .result import Metrics, Result, RunMeta  # noqa: E402
from .sim import (  # noqa: E402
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
