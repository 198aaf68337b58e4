r"""Joint servos of the arm: computed-torque tracking of the IK's command.

The arm rows of the floating-base dynamics
:math:`M(q)\dot v + h(q, v) = [f_B;\ \tau]` read

.. math:: M_{mb}\, a_B + M_{mm}\, \ddot q_m + h_m = \tau ,

so the computed-torque law (Siciliano et al., "Robotics: Modelling, Planning and
Control", 2009, sec. 8.5.2, here on the arm block of the floating-base model)

.. math::

    \tau = M_{mm}(q)\,\big(\ddot q_{ref} + k_p (q_{ref} - q) + k_d (\dot q_{ref} - \dot q)\big)
           + M_{mb}(q)\, a_B + h_m(q, v)

gives :math:`\ddot q_m = \ddot q_{ref} + k_p e + k_d \dot e` exactly, where :math:`a_B`
is the base acceleration (Pinocchio's LOCAL spatial acceleration of the free-flyer,
the first six entries of :math:`\dot v`; a plant passes its latest estimate, or zero).
:math:`M` is Pinocchio's CRBA and :math:`h` its ``nonLinearEffects`` (Coriolis,
centrifugal *and* gravity, so gravity is counted once), both at the FULL state
:math:`(q, v)` with the base twist in the LOCAL frame.

**Friction feed-forward** (``friction_compensation=True``). The computed torque above is
model-based but its gains scale with the joint inertias (``kp M_eff`` is 0.04-5 N·m/rad
on the hextilt), far softer than the URDF friction it would otherwise fight as a
tracking error. The servo adds the friction its model knows (the controllers' URDF
``<dynamics damping friction>``, Pinocchio's ``model.damping`` and ``model.friction``),
evaluated at the *reference* rate, with the plant's friction law
(:mod:`pinuam.actuation.joint_stops`: Andersson et al. 2007, eq. 4, the same ``v_s``):

.. math:: \tau_{ff} = d\, \dot q_{ref} + f \tanh(\dot q_{ref} / v_s),

the model-based friction compensation reviewed by Olsson et al., "Friction models and
friction compensation", European Journal of Control 4, 1998 (feed-forward from the
desired velocity, which the measured velocity's noise does not enter). It is part of the
servo torque and saturated with it. While the joint tracks (``qd = qd_ref``) it cancels
the plant's friction exactly when the model is exact, so the steady error of a constant
rate, ``(d qd_ref + f tanh(qd_ref / v_s)) / (kp M_eff)`` without it, vanishes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from pinuam.errors import ParameterError

from ..model import UAM
from .joint_stops import COULOMB_SMOOTHING_SPEED

__all__ = [
    "FloatingBaseModel",
    "DEFAULT_BANDWIDTH_HZ",
    "JointServos",
    "RateClip",
    "ServoGains",
    "ServoTorque",
]

Array = NDArray[np.float64]

#: Default servo bandwidth [Hz]: 10 Hz, see :meth:`ServoGains.default`.
DEFAULT_BANDWIDTH_HZ = 10.0


@dataclass(frozen=True)
class ServoGains:
    r"""Gains of the error dynamics :math:`\ddot e + k_d \dot e + k_p e = 0`.

    Attributes:
        kp: Position gain [1/s²] (> 0).
        kd: Velocity gain [1/s] (>= 0).
    """

    kp: float
    kd: float

    def __post_init__(self) -> None:
        """Validate the gains."""
        if not (math.isfinite(self.kp) and self.kp > 0):
            raise ParameterError(f"kp must be positive and finite [1/s^2], got {self.kp}")
        if not (math.isfinite(self.kd) and self.kd >= 0):
            raise ParameterError(f"kd must be non-negative and finite [1/s], got {self.kd}")

    @classmethod
    def from_bandwidth(cls, omega_n: float, zeta: float = 1.0) -> ServoGains:
        r"""Gains of a second-order error with natural frequency and damping.

        :math:`k_p = \omega_n^2`, :math:`k_d = 2 \zeta \omega_n`.

        Args:
            omega_n: Natural frequency [rad/s] (> 0).
            zeta: Damping ratio (>= 0; 1 = critically damped).
        """
        if not (math.isfinite(omega_n) and omega_n > 0):
            raise ParameterError(f"omega_n must be positive and finite [rad/s], got {omega_n}")
        if not (math.isfinite(zeta) and zeta >= 0):
            raise ParameterError(f"zeta must be non-negative and finite, got {zeta}")
        return cls(omega_n**2, 2.0 * zeta * omega_n)

    @classmethod
    def default(cls) -> ServoGains:
        r"""The default: :math:`\omega_n = 2\pi \cdot 10` Hz, critically damped.

        kp = 3947.8 1/s², kd = 125.66 1/s. Why: 10 Hz is well above the IK task's
        bandwidth (its reference is smooth on the scale of tenths of a second), so the
        arm follows the IK command closely; at the paper's 500 Hz loop (2 ms) it is 1/50
        of the rate (:math:`\omega_n \Delta t` = 0.13 rad), far inside the stability
        limit of the discretised loop; critical damping gives no overshoot.
        """
        return cls.from_bandwidth(2.0 * math.pi * DEFAULT_BANDWIDTH_HZ, 1.0)


class ServoTorque(NamedTuple):
    """The output of :meth:`JointServos.torque`.

    Attributes:
        tau: Joint torques after saturation [N·m], shape (n,).
        saturated: Mask of the joints whose torque was clipped, shape (n,).
        tau_unsaturated: The computed torque before saturation [N·m], shape (n,).
    """

    tau: Array
    saturated: NDArray[np.bool_]
    tau_unsaturated: Array


class FloatingBaseModel(NamedTuple):
    """The arm's dynamics as seen with a free base, at one state (in LOCAL coordinates).

    Attributes:
        M_eff: ``H_m - H_bm^T H_b^-1 H_bm`` (n x n) [kg·m², ...].
        G_T: ``(H_b^-1 H_bm)^T`` (n x 6).
        h_m: Arm rows of ``nonLinearEffects`` (n) [N·m].
        h_b: Base rows of ``nonLinearEffects`` (6) [N, N·m], in B.
    """

    M_eff: NDArray[np.float64]
    G_T: NDArray[np.float64]
    h_m: NDArray[np.float64]
    h_b: NDArray[np.float64]


class RateClip(NamedTuple):
    """The output of :meth:`JointServos.clip_rate`.

    Attributes:
        qd: Joint rates within the velocity limits [rad/s], shape (n,).
        clipped: Mask of the clipped joints, shape (n,).
    """

    qd: Array
    clipped: NDArray[np.bool_]


def _limit(name: str, given: ArrayLike | None, urdf: Array, n: int) -> Array:
    """A per-joint limit: ``given`` (scalar or (n,)) or the URDF's (0 or > 1e10: none)."""
    if given is None:
        lim = np.asarray(urdf, dtype=float)
        return np.where(np.isfinite(lim) & (lim > 0) & (lim <= 1e10), lim, np.inf)
    lim = np.broadcast_to(np.asarray(given, dtype=float), (n,)).copy()
    if np.any(~(lim > 0)):
        raise ParameterError(f"{name} must be > 0 per joint (inf: none), got {lim.tolist()}")
    return lim


class JointServos:
    """Computed-torque servos of the arm joints (module docstring).

    Args:
        uam: The aerial manipulator.
        gains: Servo gains (default :meth:`ServoGains.default`).
        effort_limit: Torque limits [N·m] (scalar or per joint); default the URDF's
            ``effortLimit`` (0 or > 1e10 is read as no limit).
        velocity_limit: Rate limits [rad/s]; default the URDF's ``velocityLimit``
            (likewise).
        friction_compensation: Add the friction feed-forward of the module docstring
            from the URDF damping and friction of ``uam`` (default off).

    Attributes:
        effort_limit: Per-joint torque limit [N·m] (inf: none).
        velocity_limit: Per-joint rate limit [rad/s] (inf: none).
        ff_damping: The feed-forward's viscous coefficients ``d`` [N·m·s/rad] (0: off).
        ff_friction: The feed-forward's Coulomb torques ``f`` [N·m] (0: off).
        ff_v_s: Its smoothing speed ``v_s`` [rad/s] (the plant's).
    """

    def __init__(
        self,
        uam: UAM,
        gains: ServoGains | None = None,
        effort_limit: ArrayLike | None = None,
        velocity_limit: ArrayLike | None = None,
        friction_compensation: bool = False,
    ) -> None:
        if not isinstance(friction_compensation, (bool, np.bool_)):
            raise ParameterError(
                f"friction_compensation must be True or False, got {friction_compensation!r}"
            )
        self.uam = uam
        self.gains = gains if gains is not None else ServoGains.default()
        self.data = uam.model.createData()
        n = uam.n_dof
        self.effort_limit = _limit(
            "effort_limit", effort_limit, uam.model.effortLimit[uam.arm_v_index], n
        )
        self.velocity_limit = _limit(
            "velocity_limit", velocity_limit, uam.model.velocityLimit[uam.arm_v_index], n
        )
        self.friction_compensation = bool(friction_compensation)
        iv = uam.arm_v_index
        on = self.friction_compensation
        self.ff_damping = np.array(uam.model.damping[iv], dtype=float) if on else np.zeros(n)
        self.ff_friction = np.array(uam.model.friction[iv], dtype=float) if on else np.zeros(n)
        self.ff_v_s = COULOMB_SMOOTHING_SPEED

    def friction_feedforward(self, qd_ref: np.ndarray) -> np.ndarray:
        r"""``d qd_ref + f tanh(qd_ref / v_s)`` [N·m] (module docstring; 0 when off)."""
        return self.ff_damping * qd_ref + self.ff_friction * np.tanh(qd_ref / self.ff_v_s)

    def to_dict(self) -> dict[str, object]:
        """The friction feed-forward for ``plant_spec``."""
        return {
            "enabled": self.friction_compensation,
            "model": "tau_ff = d qd_ref + f tanh(qd_ref / v_s), the controllers' URDF d, f",
            "damping_Nms_per_rad": [float(x) for x in self.ff_damping],
            "friction_Nm": [float(x) for x in self.ff_friction],
            "v_s": float(self.ff_v_s),
        }

    def torque(
        self,
        q: ArrayLike,
        v: ArrayLike,
        q_ref: ArrayLike,
        qd_ref: ArrayLike,
        qdd_ref: ArrayLike,
        B_a_base: ArrayLike | None = None,
    ) -> ServoTorque:
        r"""Computed torque for the IK command, saturated at the effort limits.

        Args:
            q: Full configuration (nq,) (base pose then arm angles).
            v: Full velocity (nv,), base twist in Pinocchio's LOCAL frame.
            q_ref: Arm joint reference [rad], shape (n,).
            qd_ref: Arm rate reference [rad/s], shape (n,).
            qdd_ref: Arm acceleration reference [rad/s²], shape (n,).
            B_a_base: Base acceleration feed-forward :math:`a_B` (6, LOCAL, the first six
                entries of Pinocchio's :math:`\dot v`); ``None``: zero.

        Returns:
            A :class:`ServoTorque` (saturated torque, saturation mask, raw torque).
        """
        uam, d = self.uam, self.data
        q = np.asarray(q, dtype=float)
        v = np.asarray(v, dtype=float)
        iq, iv = uam.arm_q_index, uam.arm_v_index
        e = np.asarray(q_ref, dtype=float) - q[iq]
        ed = np.asarray(qd_ref, dtype=float) - v[iv]
        a_cmd = np.asarray(qdd_ref, dtype=float) + self.gains.kp * e + self.gains.kd * ed
        M = pin.crba(uam.model, d, q)
        h = pin.nonLinearEffects(uam.model, d, q, v)
        tau = M[np.ix_(iv, iv)] @ a_cmd + h[iv]
        if self.friction_compensation:
            tau = tau + self.friction_feedforward(np.asarray(qd_ref, dtype=float))
        if B_a_base is not None:
            tau = tau + M[iv, :6] @ np.asarray(B_a_base, dtype=float)
        lim = self.effort_limit
        tau_sat = np.clip(tau, -lim, lim)
        return ServoTorque(tau_sat, np.abs(tau) > lim, tau)

    def floating_base_model(self, q: np.ndarray, v: np.ndarray) -> FloatingBaseModel:
        """The model terms of :meth:`floating_base_torque` at the state ``(q, v)``.

        One CRBA and one ``nonLinearEffects``; a servo that runs its model at a slower
        rate than its PD reuses them (:class:`~pinuam.sim.full_plant.FullPlant` does, at
        the control rate).
        """
        uam, d = self.uam, self.data
        M = pin.crba(uam.model, d, q)
        h = pin.nonLinearEffects(uam.model, d, q, v)
        H_bm = M[:6, 6:]
        G = d.Ycrb[1].inverse() @ H_bm  # H_b^-1 H_bm: Ycrb[1] is H_b after the CRBA
        M_eff = M[6:, 6:] - H_bm.T @ G
        return FloatingBaseModel(M_eff, G.T.copy(), h[6:].copy(), h[:6].copy())

    def floating_base_torque(
        self,
        q: np.ndarray,
        v: np.ndarray,
        q_ref: np.ndarray,
        qd_ref: np.ndarray,
        qdd_ref: np.ndarray,
        B_f_base: np.ndarray,
        model: FloatingBaseModel | None = None,
    ) -> ServoTorque:
        r"""Computed torque on the floating-base model, saturated at the effort limits.

        With a free base the arm does not see ``M_mm``: the base rows of the dynamics,
        :math:`H_b a_b + H_{bm}\ddot q + h_b = F`, give the base acceleration, and the arm
        rows become

        .. math::

            \tau = (H_m - H_{bm}^T H_b^{-1} H_{bm})\,a_{cmd} + h_m
                   - H_{bm}^T H_b^{-1} (h_b - F), \qquad
            a_{cmd} = \ddot q_{ref} + k_p (q_{ref} - q) + k_d (\dot q_{ref} - \dot q)

        (``h`` = ``nonLinearEffects``, gravity included once), plus the friction
        feed-forward :math:`\tau_{ff}(\dot q_{ref})` when it is on. ``F`` is the wrench on the
        base the servos assume (the rotors'): with the actual wrench and the exact model
        this makes :math:`\ddot q = a_{cmd}` exactly. Plain computed torque with ``M_mm``
        (method :meth:`torque`) overestimates the arm's inertia on a light base.

        Args:
            q: Full configuration (nq,).
            v: Full velocity (nv,), base twist LOCAL.
            q_ref: Arm joint reference [rad] (n,).
            qd_ref: Arm rate reference [rad/s] (n,).
            qdd_ref: Arm acceleration reference [rad/s²] (n,).
            B_f_base: Wrench on the base at its origin, in B (6) [N, N·m].
            model: The model terms (:meth:`floating_base_model`); default at ``(q, v)``.
        """
        m = model if model is not None else self.floating_base_model(q, v)
        g = self.gains
        a_cmd = qdd_ref + g.kp * (q_ref - q[7:]) + g.kd * (qd_ref - v[6:])
        tau = m.M_eff @ a_cmd + m.h_m - m.G_T @ (m.h_b - B_f_base)
        if self.friction_compensation:
            tau = tau + self.friction_feedforward(qd_ref)
        lim = self.effort_limit
        sat = np.minimum(np.maximum(tau, -lim), lim)
        return ServoTorque(sat, np.abs(tau) > lim, tau)

    def clip_rate(self, qd_cmd: ArrayLike) -> RateClip:
        """Clip a joint-rate command [rad/s] to the velocity limits and report which clipped."""
        qd = np.asarray(qd_cmd, dtype=float)
        lim = self.velocity_limit
        return RateClip(np.clip(qd, -lim, lim), np.abs(qd) > lim)
