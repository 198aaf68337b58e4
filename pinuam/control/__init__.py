"""Controllers: the UAV's hover PID, the arm's IK, joint limits and objectives.

The hover PID (eq. 4-5), the arm's inverse kinematics (eq. 9-11), the base-aware
generalized Jacobian, joint limits and secondary objectives.

Write your own by subclassing :class:`IKController` or :class:`Objective`
(``docs/extending.md``).
"""

from .base import IKController, Objective, objective_rate
from .generalized import GeneralizedJacobian
from .ik import NullSpace, Pseudoinverse
from .limits import JointLimits, sns_solve
from .objectives import (
    CogOffset,
    JointLimitDistance,
    Manipulability,
    UserObjective,
    WeightedSum,
    finite_difference_gradient,
    make_objective,
    step_kinematics,
)
from .registry import CONTROLLERS, canonical_controller, make_controller
from .uav import HoverController, UAVController

__all__ = [
    "CONTROLLERS",
    "CogOffset",
    "GeneralizedJacobian",
    "HoverController",
    "IKController",
    "JointLimitDistance",
    "JointLimits",
    "Manipulability",
    "NullSpace",
    "Objective",
    "Pseudoinverse",
    "UAVController",
    "UserObjective",
    "WeightedSum",
    "canonical_controller",
    "finite_difference_gradient",
    "make_controller",
    "make_objective",
    "objective_rate",
    "sns_solve",
    "step_kinematics",
]
