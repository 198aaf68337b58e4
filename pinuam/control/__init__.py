"""Controllers: the UAV hover PID (eq. 4-5), the arm's inverse kinematics (eq. 9-11),
the base-aware generalized Jacobian, joint limits and secondary objectives."""

from .generalized import GeneralizedJacobian
from .ik import CONTROLLERS, IKController, NullSpace, Pseudoinverse, make_controller
from .limits import JointLimits, sns_solve
from .objectives import (
    CogOffset,
    JointLimitDistance,
    Manipulability,
    Objective,
    UserObjective,
    WeightedSum,
    finite_difference_gradient,
    make_objective,
    step_kinematics,
)
from .uav import HoverController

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
    "UserObjective",
    "WeightedSum",
    "finite_difference_gradient",
    "make_controller",
    "make_objective",
    "sns_solve",
    "step_kinematics",
]
