r"""The step functions of the loop: eq. 17 and the stop checks.

Eq. 17 is the EE velocity relative to the base, in the body frame.

Eq. 17 turns the desired inertial EE velocity into the velocity relative to the base,
in body axes:

.. math::

    {}^B v_e = R^T \left({}^W v_{e,k} - {}^W v_b - {}^W\omega_b \times {}^W r_{b,EE}\right)
             = R^T\,{}^W v_{e,k} - \left({}^B v_b + {}^B\omega_b \times {}^B r_{b,EE}\right)

The second term is also what the base columns of the body-frame EE Jacobian give from
the LOCAL base twist. :func:`eq17_plain` evaluates every variant with numpy.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from ..enums import Eq17Variant, StopReason
from ..kinematics import StepKinematics
from .options import StopCriteria

__all__ = ["Eq17Fn", "StopChecks", "eq17_plain", "make_eq17"]

#: ``eq17(k, kin, R_l, v_l) -> B_v_e`` (3) [m/s], in B.
Eq17Fn = Callable[[int, StepKinematics, list, list], np.ndarray]


def eq17_plain(
    variant: Eq17Variant,
    W_R_B: np.ndarray,
    B_J_full: np.ndarray,
    v: np.ndarray,
    W_v_des: np.ndarray,
) -> np.ndarray:
    """Eq. 17 or one of its variants, in numpy.

    Args:
        variant: Which form (:class:`~pinuam.enums.Eq17Variant`).
        W_R_B: Base orientation (3x3).
        B_J_full: Body-frame EE Jacobian (6 x nv); its base columns give
            ``B_v_b + B_omega_b x B_r_EE`` from the LOCAL twist.
        v: Pinocchio velocity (its first 6 entries: the LOCAL base twist in B).
        W_v_des: Desired EE velocity in W (3) [m/s] (feedback already added).

    Returns:
        ``B_v_e`` (3) [m/s]: the EE velocity relative to the base, in B.
    """
    if variant is Eq17Variant.FULL:
        return W_R_B.T @ W_v_des - B_J_full[:3, :6] @ v[:6]
    if variant is Eq17Variant.NO_OMEGA:
        return W_R_B.T @ W_v_des - v[:3]
    if variant is Eq17Variant.NO_ROTATION:
        return W_v_des - W_R_B @ (B_J_full[:3, :6] @ v[:6])
    return W_R_B.T @ W_v_des  # NO_BASE


def make_eq17(
    variant: Eq17Variant, ee_gain: float, W_v_des: np.ndarray, W_p_des: np.ndarray
) -> Eq17Fn:
    """The eq. 17 function of a run (:func:`eq17_plain`, with the EE position feedback).

    Args:
        variant: Which form of eq. 17.
        ee_gain: EE position feedback [1/s] (0 = pure feed-forward).
        W_v_des: Desired EE velocities per row (N+1, 3) [m/s], in W.
        W_p_des: Desired EE positions per row (N+1, 3) [m], in W.
    """

    def plain(k: int, kin: StepKinematics, R_l: list, v_l: list) -> np.ndarray:
        W_v = W_v_des[k]
        if ee_gain:
            W_v = W_v + ee_gain * (W_p_des[k - 1] - kin.q[:3] - kin.W_R_B @ kin.B_r_EE)
        return eq17_plain(variant, kin.W_R_B, kin.B_J_full, kin.v, W_v)

    return plain


class StopChecks:
    """The early-stop checks of a run (Section 5 thresholds and divergence).

    Args:
        stop: The thresholds.
        W_p_des: Desired EE positions per row (N+1, 3) [m], in W.
        W_p_B0: Initial base position in W (3) [m].
    """

    def __init__(self, stop: StopCriteria, W_p_des: np.ndarray, W_p_B0: np.ndarray) -> None:
        """Prepare the checks (disabled thresholds cost nothing per step)."""
        self.cos_tilt = -1.0 if stop.max_tilt >= math.pi else math.cos(stop.max_tilt)
        self.max_joint_speed = stop.max_joint_speed
        self.check_speed = math.isfinite(stop.max_joint_speed)
        self._emax = stop.max_ee_error
        self._tmax = stop.max_uav_translation
        self._check_err = math.isfinite(self._emax)
        self._check_trans = math.isfinite(self._tmax)
        #: An EE-error or translation threshold is set (the tilt is checked regardless).
        self.thresholds = self._check_err or self._check_trans
        self._P_des = W_p_des
        self._x0, self._y0 = float(W_p_B0[0]), float(W_p_B0[1])

    @property
    def max_ee_error(self) -> float:
        """The EE-error threshold [m] (``inf``: disabled)."""
        return self._emax

    @property
    def max_uav_translation(self) -> float:
        """The horizontal UAV translation threshold [m] (``inf``: disabled)."""
        return self._tmax

    def before_step(self, kin: StepKinematics, R_l: list, row: int) -> StopReason | None:
        """The reason to stop at the state of ``row`` (tilt, EE error, translation), or None.

        A non-finite state fails the tilt comparison and reads as diverged.
        """
        if not R_l[2][2] > self.cos_tilt:
            return StopReason.DIVERGED
        q = kin.q
        if self._check_err:  # |W_p_EE - W_p_des|, W_p_EE = p + W_R_B B_r_EE
            d = q[:3] + kin.W_R_B @ kin.B_r_EE - self._P_des[row]
            if math.sqrt(float(d @ d)) > self._emax:
                return StopReason.EE_ERROR
        if self._check_trans:
            dx, dy = float(q[0]) - self._x0, float(q[1]) - self._y0
            if math.sqrt(dx * dx + dy * dy) > self._tmax:
                return StopReason.UAV_TRANSLATION
        return None

    def joint_speed_exceeded(self, qd: np.ndarray) -> bool:
        """True when a joint rate exceeds the threshold (only called when it is finite)."""
        return max(abs(qd.max()), abs(qd.min())) > self.max_joint_speed
