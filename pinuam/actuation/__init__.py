"""Actuation of an aerial manipulator: rotors, control allocation and joint servos.

* :mod:`.rotors` — rotor geometry and limits, the allocation matrix, layouts
  (:func:`quad_x`, :func:`hexa`, ..., :func:`for_robot`, :func:`paper_default`) and the
  RotorS first-order motor response (:func:`motor_step`).
* :mod:`.allocation` — :class:`Allocator`: wrench to thrusts within limits, attitude
  over altitude.
* :mod:`.servos` — :class:`JointServos`: computed-torque arm servos with effort limits.
"""

from __future__ import annotations

from .allocation import Allocation, Allocator, bounded_least_squares
from .rotors import (
    ROBOT_ROTORS,
    ROTORS_K_TORQUE,
    ROTORS_TAU_DOWN,
    ROTORS_TAU_UP,
    MotorState,
    Rotor,
    RotorSet,
    for_robot,
    hexa,
    motor_step,
    octo,
    paper_default,
    quad_plus,
    quad_x,
)
from .servos import DEFAULT_BANDWIDTH_HZ, JointServos, RateClip, ServoGains, ServoTorque

__all__ = [
    "DEFAULT_BANDWIDTH_HZ",
    "ROBOT_ROTORS",
    "ROTORS_K_TORQUE",
    "ROTORS_TAU_DOWN",
    "ROTORS_TAU_UP",
    "Allocation",
    "Allocator",
    "JointServos",
    "MotorState",
    "RateClip",
    "Rotor",
    "RotorSet",
    "ServoGains",
    "ServoTorque",
    "bounded_least_squares",
    "for_robot",
    "hexa",
    "motor_step",
    "octo",
    "paper_default",
    "quad_plus",
    "quad_x",
]
