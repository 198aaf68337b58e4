"""Controllers: the UAV hover PID (eq. 4-5) and the arm's inverse kinematics (eq. 9-11)."""

from .ik import CONTROLLERS, IKController, NullSpace, Pseudoinverse, make_controller
from .objectives import CogOffset, Objective
from .uav import HoverController

__all__ = [
    "CONTROLLERS",
    "CogOffset",
    "HoverController",
    "IKController",
    "NullSpace",
    "Objective",
    "Pseudoinverse",
    "make_controller",
]
