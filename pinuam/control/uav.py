"""Hover controller of the UAV (eq. 4-5, Table 3).

Sign convention (chosen once, used everywhere): the planar attitude ``phi``
is the rotation of the body about **+y**. With thrust along the body z axis
the inertial force is ``U1 (sin phi, 0, cos phi)``, so eq. 1 reads
``m x'' = +U1 sin(phi)`` in this convention, while eq. 19's ``U2`` and
``r x F`` are about +y as printed. (Eq. 1 as printed, ``-U1 sin(phi)``,
corresponds to phi about -y; mixing the two literally is unstable.) An arm CoG
displaced to +x gives a positive torque about +y, a positive ``phi``, a thrust
tilted toward +x, and a UAV that drifts to +x — the paper's "tilts to the
right and moves in that direction".
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..params import HoverGains

__all__ = ["HoverController", "UAVController"]


class UAVController(ABC):
    """The UAV's own controller: the control wrench on the base from the state ``k-1``.

    The loop calls :meth:`command` once per step, before the IK (step 4 of Section 3.2
    depends on the state ``k-1`` only).
    """

    #: Thrust that holds the UAM at rest [N] (row 0 of the result).
    hover_thrust: float = 0.0
    #: Constant body torque of the trimmed hover [N·m] (row 0 of the result).
    tau_trim: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @abstractmethod
    def command(
        self, q: np.ndarray, v_l: list[float], R_l: list[list[float]], dt: float
    ) -> tuple[float, float, float, float]:
        """Advance the controller by ``dt`` and return ``(U1, tau_x, tau_y, tau_z)``.

        Args:
            q: Pinocchio configuration ``k-1`` (base position in W first).
            v_l: Pinocchio velocity ``k-1`` as a list (LOCAL base twist in B first).
            R_l: Base orientation ``W_R_B`` as nested lists.
            dt: Control period [s].

        Returns:
            Thrust along +z_B [N] and body torque [N·m].
        """

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description recorded with the run (``meta.controller_spec["uav"]``)."""
        return {"uav": type(self).__name__}


class HoverController(UAVController):
    r"""PID on altitude and attitude about hover, with the hover thrust as feed-forward.

    .. math::

        U_1 = m_T g - k_{P_z} z - k_{D_z} \dot z - k_{I_z} \int_0^t z\,dt \qquad (4)

        U_2 = -k_{P_\phi} \phi - k_{D_\phi} \dot\phi
              - k_{I_\phi} \int_0^t \phi\,dt \qquad (5)

    ``z`` is the inertial altitude error from the reference (the start), ``phi``
    the pitch about body y (see module docstring). Eq. 4 alone gives zero thrust at
    hover; the feed-forward ``m_T g`` makes hover an equilibrium. In ``planar``
    mode only these two loops act; otherwise roll and yaw loops (same PID form on
    the ZYX Euler angles, body rates as derivatives) give the 3D attitude torque.

    The integrators are explicit state (:attr:`int_z`, :attr:`int_roll`,
    :attr:`int_pitch`, :attr:`int_yaw`, in m·s and rad·s) and are advanced by
    :meth:`update` with the rectangle rule (error at the sample times k-1).

    Args:
        m_total: Total UAM mass m_T [kg] (for the feed-forward).
        gravity: g [m/s²].
        gains: PID gains; defaults to Table 3 as published (the runs of
            :func:`pinuam.simulate` default to Table 3 re-derived for the robot's mass
            and inertia, :meth:`~pinuam.params.HoverGains.for_robot`).
        planar: Only the z and pitch loops (the paper's planar UAV).
        z_ref: Altitude reference [m] (inertial).
        feedforward: Add ``m_T g`` to U1 (default True).
        B_tau_trim: Constant body torque added to the attitude loops [N·m] (3): the
            torque that holds the initial hover when the UAM's CoG is not on the thrust
            axis (robots we did not design). Zero for the paper's arms, whose start
            has x_G,man = 0 (see :func:`pinuam.sim.simulate`).
        gains_from: Where the gains come from, recorded by :meth:`describe` (default
            ``"table 3"`` without ``gains``, else ``"given"``).
    """

    def __init__(
        self,
        m_total: float,
        gravity: float,
        gains: HoverGains | None = None,
        *,
        planar: bool = True,
        z_ref: float = 0.0,
        feedforward: bool = True,
        B_tau_trim: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
        gains_from: str | None = None,
    ) -> None:
        """Create the controller (see the class docstring for the arguments)."""
        if gains is not None and not isinstance(gains, HoverGains):
            raise ParameterError(f"gains must be a HoverGains, got {type(gains).__name__}")
        self.gains = gains or HoverGains()
        self.gains_from = gains_from or ("table 3" if gains is None else "given")
        g = self.gains
        # plain floats: this runs every step of the hot loop
        self._z = (g.z.kP, g.z.kD, g.z.kI)
        self._pitch = (g.phi.kP, g.phi.kD, g.phi.kI)
        self._roll = (g.roll.kP, g.roll.kD, g.roll.kI)
        self._yaw = (g.yaw.kP, g.yaw.kD, g.yaw.kI)
        self.planar = planar
        self.z_ref = float(z_ref)
        self.hover_thrust = m_total * gravity if feedforward else 0.0
        try:
            trim = tuple(float(x) for x in B_tau_trim)
        except (TypeError, ValueError):
            trim = ()
        if len(trim) != 3 or not all(math.isfinite(x) for x in trim):
            raise ParameterError(f"B_tau_trim must be 3 finite torques [N·m], got {B_tau_trim!r}")
        self.tau_trim = (trim[0], trim[1], trim[2])
        self.reset()

    def pid_gains(self) -> tuple[tuple[float, float, float], ...]:
        """``(kP, kD, kI)`` of the z, pitch, roll and yaw loops, as floats."""
        return self._z, self._pitch, self._roll, self._yaw

    def describe(self) -> dict[str, Any]:
        """The PID as run: its loops' gains, where they come from, planar or 3D."""
        loops = ("z", "phi") if self.planar else ("z", "phi", "roll", "yaw")
        gains = self.gains.to_dict()
        return {
            "uav": "hover-pid",
            "planar": self.planar,
            "gains_from": self.gains_from,
            "gains": {name: gains[name] for name in loops},
        }

    def reset(self, z_ref: float | None = None) -> None:
        """Zero the integrators (and optionally set a new altitude reference)."""
        if z_ref is not None:
            self.z_ref = float(z_ref)
        self.int_z = 0.0
        self.int_roll = 0.0
        self.int_pitch = 0.0
        self.int_yaw = 0.0

    def command(
        self, q: np.ndarray, v_l: list[float], R_l: list[list[float]], dt: float
    ) -> tuple[float, float, float, float]:
        """Eq. 4-5 from the full state (see :meth:`UAVController.command`)."""
        # vertical speed in W: the third row of R times the LOCAL linear velocity
        W_zdot = R_l[2][0] * v_l[0] + R_l[2][1] * v_l[1] + R_l[2][2] * v_l[2]
        return self.update(q[2], W_zdot, R_l, v_l[3:6], dt)

    def update(
        self,
        W_z: float,
        W_zdot: float,
        W_R_B: list[list[float]] | np.ndarray,
        B_omega: list[float] | np.ndarray,
        dt: float,
    ) -> tuple[float, float, float, float]:
        """Advance the integrators by ``dt`` and return the control of this sample.

        Args:
            W_z: Base altitude in W [m].
            W_zdot: Base vertical speed in W [m/s].
            W_R_B: Base orientation (3x3, indexable as ``R[i][j]``).
            B_omega: Base angular velocity in B [rad/s] (indexable, 3).
            dt: Time step [s].

        Returns:
            ``(U1, tau_x, tau_y, tau_z)``: thrust along +z_B [N] and body torque [N·m].
        """
        kP, kD, kI = self._z
        ez = W_z - self.z_ref
        self.int_z += ez * dt
        U1 = self.hover_thrust - kP * ez - kD * W_zdot - kI * self.int_z
        kP, kD, kI = self._pitch
        if self.planar:
            # planar pitch about +y: R = Ry(phi) -> phi = atan2(R02, R22)
            pitch = math.atan2(W_R_B[0][2], W_R_B[2][2])
            self.int_pitch += pitch * dt
            tau_y = self.tau_trim[1] - kP * pitch - kD * B_omega[1] - kI * self.int_pitch
            return U1, 0.0, tau_y, 0.0
        # ZYX Euler angles; for a pure rotation about y, pitch equals the planar phi
        pitch = math.asin(max(-1.0, min(1.0, -W_R_B[2][0])))
        roll = math.atan2(W_R_B[2][1], W_R_B[2][2])
        yaw = math.atan2(W_R_B[1][0], W_R_B[0][0])
        self.int_roll += roll * dt
        self.int_pitch += pitch * dt
        self.int_yaw += yaw * dt
        tx0, ty0, tz0 = self.tau_trim
        tau_y = ty0 - kP * pitch - kD * B_omega[1] - kI * self.int_pitch
        kP, kD, kI = self._roll
        tau_x = tx0 - kP * roll - kD * B_omega[0] - kI * self.int_roll
        kP, kD, kI = self._yaw
        tau_z = tz0 - kP * yaw - kD * B_omega[2] - kI * self.int_yaw
        return U1, tau_x, tau_y, tau_z
