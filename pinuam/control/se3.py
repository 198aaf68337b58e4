r"""Geometric SE(3) hover and position controller of a multirotor (Lee, Leok, McClamroch 2010).

T. Lee, M. Leok and N. H. McClamroch, "Geometric tracking control of a quadrotor UAV on
SE(3)", IEEE CDC 2010. With z up (gravity ``-g e_3``), position errors in the inertial
frame W and the attitude error on SO(3):

.. math::

    e_x = x - x_d, \quad e_v = \dot x - \dot x_d, \qquad
    F = -k_x e_x - k_v e_v + m g\, e_3 + m \ddot x_d, \qquad f = F \cdot R e_3

    b_{3d} = F / \|F\|, \quad b_{2d} = \frac{b_{3d} \times b_{1d}}{\|b_{3d} \times b_{1d}\|},
    \quad R_d = [\,b_{2d} \times b_{3d},\ b_{2d},\ b_{3d}\,]

    e_R = \tfrac12 (R_d^T R - R^T R_d)^\vee, \quad e_\Omega = \Omega - R^T R_d \Omega_d,
    \qquad M = -k_R e_R - k_\Omega e_\Omega + \Omega \times J \Omega + M_{trim}

Here ``x`` is the base origin (Pinocchio's free-flyer position), ``Omega`` the body
angular velocity (the LOCAL twist's angular part), ``m`` the mass of the whole UAM and
``J`` its rotational inertia about the base origin in B (the CRBA's base block at the
start); ``M_trim`` holds the gravity moment of the initial posture (the arm's CoG off the
thrust axis), as the paper PID's trim does. The references are the hover at the start:
``x_d = x(0)``, ``b_1d`` the initial heading, ``Omega_d = 0``.

Gains from the robot's own mass and inertia (:meth:`SE3Gains.from_bandwidth`): each loop
is a critically damped second-order system, ``k_x = m w_x^2``, ``k_v = 2 m w_x`` and
``k_R = J_ii w_R^2``, ``k_Omega = 2 J_ii w_R`` per body axis. The defaults, ``w_x = 3``
rad/s and ``w_R = 20`` rad/s, keep the attitude loop four times slower than the
fastest rotor response of RotorS (``1/tau_up = 80`` 1/s) and the position loop well
below the attitude loop (time-scale separation).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError, require_positive
from .uav import UAVController

__all__ = ["GeometricController", "SE3Gains"]

_GAIN_FIELDS = ("k_x", "k_v", "k_R", "k_Omega")


@dataclass(frozen=True)
class SE3Gains:
    """Gains of the geometric controller, per axis where they are vectors.

    Attributes:
        k_x: Position gains (3) [N/m].
        k_v: Velocity gains (3) [N·s/m].
        k_R: Attitude gains (3) [N·m/rad].
        k_Omega: Angular-rate gains (3) [N·m·s/rad].
    """

    k_x: tuple[float, float, float]
    k_v: tuple[float, float, float]
    k_R: tuple[float, float, float]
    k_Omega: tuple[float, float, float]

    def __post_init__(self) -> None:
        """Validate: three non-negative finite gains per field."""
        for name in _GAIN_FIELDS:
            v = tuple(float(x) for x in getattr(self, name))
            if len(v) != 3 or not all(math.isfinite(x) and x >= 0 for x in v):
                raise ParameterError(f"{name} must be 3 non-negative finite gains, got {v}")
            object.__setattr__(self, name, v)

    @classmethod
    def from_bandwidth(
        cls,
        mass_kg: float,
        B_J_diag: np.ndarray | tuple[float, float, float],
        omega_x: float = 3.0,
        omega_R: float = 20.0,
        zeta: float = 1.0,
    ) -> SE3Gains:
        """Critically damped (``zeta = 1``) loops of natural frequencies ``omega_x``, ``omega_R``.

        Args:
            mass_kg: Mass of the whole UAM [kg].
            B_J_diag: Principal rotational inertias about the base origin, in B [kg·m²].
            omega_x: Position-loop natural frequency [rad/s].
            omega_R: Attitude-loop natural frequency [rad/s].
            zeta: Damping ratio of both loops.
        """
        m = require_positive("mass", mass_kg, "kg")
        wx, wR = require_positive("omega_x", omega_x), require_positive("omega_R", omega_R)
        z = require_positive("zeta", zeta)
        J = [require_positive("inertia", j, "kg·m²") for j in B_J_diag]
        return cls(
            k_x=(m * wx * wx,) * 3,
            k_v=(2 * z * m * wx,) * 3,
            k_R=(J[0] * wR * wR, J[1] * wR * wR, J[2] * wR * wR),
            k_Omega=(2 * z * J[0] * wR, 2 * z * J[1] * wR, 2 * z * J[2] * wR),
        )


class GeometricController(UAVController):
    """Lee et al.'s SE(3) controller holding the start pose (module docstring).

    Args:
        mass_kg: Mass of the whole UAM [kg].
        gravity: g [m/s²].
        B_J: Rotational inertia about the base origin, in B (3x3) [kg·m²].
        W_p_ref: Position to hold, in W [m].
        yaw_ref: Heading to hold [rad] (defines ``b_1d``).
        gains: Gains; default :meth:`SE3Gains.from_bandwidth` of the mass and inertia.
        B_tau_trim: Constant body torque of the trimmed start [N·m].
    """

    def __init__(
        self,
        mass_kg: float,
        gravity: float,
        B_J: np.ndarray,
        W_p_ref: np.ndarray,
        yaw_ref: float = 0.0,
        gains: SE3Gains | None = None,
        B_tau_trim: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
    ) -> None:
        J = np.asarray(B_J, dtype=float)
        if J.shape != (3, 3) or not np.all(np.isfinite(J)):
            raise ParameterError(f"B_J must be a finite 3x3 inertia, got shape {J.shape}")
        self.mass = require_positive("mass", mass_kg, "kg")
        self.g = require_positive("gravity", gravity, "m/s²")
        self.gains = gains or SE3Gains.from_bandwidth(self.mass, np.diag(J))
        self.J = J
        self.W_p_ref = np.asarray(W_p_ref, dtype=float).reshape(3).copy()
        self.b1d = np.array([math.cos(yaw_ref), math.sin(yaw_ref), 0.0])
        self.hover_thrust = self.mass * self.g
        t = tuple(float(x) for x in B_tau_trim)
        if len(t) != 3 or not all(math.isfinite(x) for x in t):
            raise ParameterError(f"B_tau_trim must be 3 finite torques [N·m], got {B_tau_trim}")
        self.tau_trim = (t[0], t[1], t[2])
        self._kx, self._kv = np.array(self.gains.k_x), np.array(self.gains.k_v)
        self._kR, self._kW = np.array(self.gains.k_R), np.array(self.gains.k_Omega)

    def describe(self) -> dict[str, Any]:
        """The controller as run: ``"se3"`` and its gains per axis."""
        g = self.gains
        return {"uav": "se3", "gains": {k: list(getattr(g, k)) for k in _GAIN_FIELDS}}

    def command(
        self, q: np.ndarray, v_l: list[float], R_l: list[list[float]], dt: float
    ) -> tuple[float, float, float, float]:
        """Thrust along z_B and body torque from the state (see :class:`UAVController`)."""
        R = np.array(R_l)
        W_v = R @ np.array(v_l[:3])  # LOCAL linear velocity -> W
        B_Omega = np.array(v_l[3:6])
        F = -self._kx * (q[:3] - self.W_p_ref) - self._kv * W_v
        F[2] += self.mass * self.g
        f = float(F @ R[:, 2])
        b3d = F / np.linalg.norm(F)
        b2d = np.cross(b3d, self.b1d)
        b2d /= np.linalg.norm(b2d)
        Rd = np.column_stack([np.cross(b2d, b3d), b2d, b3d])
        E = Rd.T @ R - R.T @ Rd
        e_R = 0.5 * np.array([E[2, 1], E[0, 2], E[1, 0]])  # vee map
        M = -self._kR * e_R - self._kW * B_Omega + np.cross(B_Omega, self.J @ B_Omega)
        tx, ty, tz = self.tau_trim
        return f, float(M[0]) + tx, float(M[1]) + ty, float(M[2]) + tz
