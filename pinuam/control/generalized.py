r"""Base-aware inverse kinematics: the generalized Jacobian of a thrust-controlled base.

Umetani & Yoshida's generalized Jacobian (1989) inverts the kinematics of a
free-floating manipulator whose momentum is conserved: the base moves in
reaction to the arm, ``H_b nu_b + H_bm qd = 0``, so the EE velocity is
``J* qd`` with ``J* = J_m - J_b H_b^{-1} H_bm``. A UAM is not free floating:
thrust, the hover PID and gravity act on the base. Over one step of the loop
(:mod:`pinuam.sim`, eq. 16) the base twist changes by

.. math::

    \nu_k = \nu_{k-1} + dt\, d_k - H_b^{-1} H_{bm}\,(\dot q_k - \dot q_{k-1}),
    \qquad d_k = H_b^{-1} (F_{ctrl} - c_b - g_b)

(the momentum exchanged with the arm, plus the drift ``d_k`` of the base under
control, gravity and velocity terms), and the EE velocity of step ``k`` is
``J_b nu_k + J_m qd_k``. Requiring it to equal the desired one gives the task

.. math::

    \underbrace{(J_m - J_b H_b^{-1} H_{bm})}_{J^*}\, \dot q_k =
    {}^B v_e - J_b \left(dt\, d_k + H_b^{-1} H_{bm}\, \dot q_{k-1}\right)

(``B_v_e`` the loop's eq. 17 velocity, which already removes ``J_b nu_{k-1}``),
solved with the minimum norm or with the null-space term of eq. 10-11 on top.
The drift comes from this step's control wrench, which ``pinuam.simulate`` hands
over as ``kin.B_f_ctrl`` (``drift="auto"`` / ``"control"``); without it, it is
estimated from the previous step, where it is known exactly:
``d_{k-1} = (nu_{k-1} - nu_{k-2}) / dt + H_b^{-1} H_bm (qd_{k-1} - qd_{k-2}) / dt``.

Second order (default on): the loop integrates the joint angles linearly, so the
EE moves by ``p(q + qd dt) - p(q) = J_m(q + qd dt / 2) qd dt + O(dt^3)``; the
Jacobian at the midpoint of the step, predicted with ``qd_{k-1}``,

.. math:: J_m \leftarrow J_m\left(q_{k-1} + \tfrac{dt}{2}\,\dot q_{k-1}\right)

(one more Pinocchio Jacobian, likewise for ``J_b``) removes the chord error that
accumulates when the joints move fast (the null-space motion).
The derivation, the frames and the orders of the errors are in
``docs/generalized_jacobian.md``.

Frames: everything is in the body frame B. ``J_b = kin.B_J_full[:3, :6]`` maps
the LOCAL base twist (Pinocchio's free-flyer velocity) to the EE velocity in B;
``J_m = kin.B_J_full[:3, 6:]``; ``H_b``, ``H_bm`` are the base rows of the CRBA
in the same LOCAL coordinates (functions of the joint angles only).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..enums import DriftModel, parse_enum
from ..errors import ControllerError, require_nonnegative
from ..kinematics import BodyKinematics
from .base import IKController, Objective, check_limits, objective_rate
from .ik import solve_task
from .limits import JointLimits
from .objectives import CogOffset

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["DRIFT_MODELS", "GeneralizedJacobian"]

#: Ways to predict the base drift ``d_k`` over the step (:class:`~pinuam.enums.DriftModel`).
DRIFT_MODELS = DriftModel.values()


class GeneralizedJacobian(IKController):
    r"""Generalized-Jacobian IK for a base under thrust and PID control (module docstring).

    .. math::

        \dot q = \dot q_0 + J^{*T} (J^* J^{*T})^{-1} (v^* - J^* \dot q_0), \qquad
        \dot q_0 = k_0 \left(\frac{\partial w}{\partial q}\right)^T

    With ``k0 = 0`` (default) it is the minimum-norm solution of the base-aware task;
    with ``k0 > 0`` the secondary objective moves the arm in the null space of
    ``J*``: motions that, base reaction included, leave the EE still.

    Per step: one CRBA and one frame Jacobian on a private Pinocchio data
    (:class:`~pinuam.kinematics.BodyKinematics`), the analytic inverse of the composite
    spatial inertia ``H_b`` and one m x m solve.

    Args:
        objective: Secondary objective when ``k0 > 0`` (default
            :class:`~pinuam.control.objectives.CogOffset` on x; use
            ``CogOffset(axes=(0, 1))`` in 3D).
        k0: Null-space weight of eq. 11 (0 = no null-space term).
        limits: Optional joint limits (SNS, see :mod:`pinuam.control.limits`).
        drift: How ``d_k`` is predicted (:class:`~pinuam.enums.DriftModel`):
            ``"control"``: from the control wrench of this step, ``kin.B_f_ctrl``
            (the PID output depends on the state ``k-1`` only), exact up to the
            velocity terms; ``"previous-step"``: the previous step's drift, exact for
            that step; ``"momentum"``: ``d_k = 0``, only the momentum exchanged with the
            arm (the step-wise form of Umetani & Yoshida's momentum conservation);
            ``"auto"`` (default): ``"control"`` when ``kin.B_f_ctrl`` is set (always in
            :func:`pinuam.simulate`), else ``"previous-step"``.
        second_order: Use the midpoint arm Jacobian of the step (module docstring).

    Raises:
        ParameterError: negative ``k0``.
        ControllerError: unknown ``drift`` or bad ``limits``.
    """

    def __init__(
        self,
        objective: Objective | None = None,
        k0: float = 0.0,
        *,
        limits: JointLimits | None = None,
        drift: str | DriftModel = DriftModel.AUTO,
        second_order: bool = True,
    ) -> None:
        """Create the controller."""
        self.k0 = require_nonnegative("k0", k0)
        self.drift = parse_enum(DriftModel, drift, "drift model", ControllerError)
        self.second_order = bool(second_order)
        if self.k0 > 0 and objective is None:
            objective = CogOffset()
        self.objective = objective
        self.limits = check_limits(limits)
        self.name = "generalized-jacobian-nullspace" if self.k0 > 0 else "generalized-jacobian"
        #: The null-space term is on (``k0 > 0``): the arm must be redundant.
        self.uses_objective = self.k0 > 0
        self._body: BodyKinematics | None = None
        self._nu_prev: np.ndarray | None = None
        self._qd_prev: np.ndarray | None = None

    def reset(self, kin: StepKinematics) -> None:
        """Start a run: bind a private evaluator to the model, forget the previous step."""
        super().reset(kin)
        if self._body is None or self._body.uam is not kin.uam:
            self._body = BodyKinematics(kin.uam)  # never the loop's evaluator
            self._zero_a = np.zeros(kin.uam.model.nv)
        self._nu_prev = None
        self._qd_prev = None

    def coupling(self, kin: StepKinematics) -> np.ndarray:
        """``H_b^{-1} H_bm`` (6 x n) at ``kin.q_arm`` (LOCAL base coordinates) [m/rad, 1]."""
        if self._body is None or self._body.uam is not kin.uam:
            self.reset(kin)
        assert self._body is not None
        return self._body.coupling(kin.q[7:])

    def _drift(self, kin: StepKinematics, G: np.ndarray) -> np.ndarray | None:
        """``d_k`` of the module docstring (LOCAL base coordinates), or ``None``."""
        nu, qd_prev = kin.v[:6], kin.v[6:]
        f_ctrl = kin.B_f_ctrl if self.drift in (DriftModel.AUTO, DriftModel.CONTROL) else None
        if f_ctrl is not None:
            # this step's control wrench is known: d_k = H_b^-1 (F_ctrl - c_b - g_b) at the
            # state k-1 (c_b with qd_{k-1} for qd_k), in LOCAL base coordinates
            assert self._body is not None
            model, data = kin.uam.model, self._body.data
            rhs = np.asarray(f_ctrl) - pin.rnea(model, data, kin.q, kin.v, self._zero_a)[:6]
            return data.Ycrb[1].inverse() @ rhs  # Ycrb[1] still H_b(q_arm) (coupling above)
        if self.drift is DriftModel.CONTROL:
            raise ControllerError(
                "drift='control' needs the loop to provide the control wrench kin.B_f_ctrl"
            )
        if self.drift is not DriftModel.MOMENTUM and self._nu_prev is not None:
            assert self._qd_prev is not None
            # the previous step's base drift, exact: eq. 16 solved for H_b^-1 (F - c - g)
            return (nu - self._nu_prev + G @ (qd_prev - self._qd_prev)) / kin.dt
        return None

    def task(self, kin: StepKinematics, B_v_task: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The base-aware task ``(J*, v*)`` of the module docstring (task rows only).

        Args:
            kin: Step kinematics of the state ``k-1``.
            B_v_task: The loop's eq. 17 task velocity (EE relative to the base, in B) [m/s].

        Returns:
            ``J*`` (m x n) [m/rad] and ``v*`` (m) [m/s], body frame B.
        """
        dt = kin.dt
        G = self.coupling(kin)
        nu = np.array(kin.v[:6])
        qd_prev = np.array(kin.v[6:])
        d = self._drift(kin, G)
        self._nu_prev = nu
        self._qd_prev = qd_prev
        Jb0 = kin.B_J_full[:3, :6]
        if self.second_order:  # Jacobians at the midpoint of the step, q + qd_{k-1} dt / 2
            assert self._body is not None
            Jmid = self._body.ee_jacobian(kin.q[7:] + (0.5 * dt) * qd_prev)
            Jb, Jm = Jmid[:3, :6], Jmid[:3, 6:]
        else:
            Jb, Jm = Jb0, kin.B_J_full[:3, 6:]
        rows = kin.task_rows
        J_star = (Jm - Jb @ G)[rows]
        dnu = G @ qd_prev if d is None else G @ qd_prev + dt * d
        corr = Jb @ dnu
        if self.second_order:
            corr = corr + (Jb - Jb0) @ nu  # the loop removed Jb0 nu_{k-1}; the step sees Jb
        return J_star, B_v_task - corr[rows]

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 9/10 on the base-aware task (see :meth:`IKController.joint_velocity`)."""
        J, v = self.task(kin, B_v_task)
        qd0 = None
        if self.k0 > 0 and self.objective is not None:
            qd0 = objective_rate(self.objective, kin, self.k0)
        return solve_task(self.limits, kin, J, v, qd0)

    def describe(self) -> dict[str, Any]:
        """Name, drift model, order, limits and (with ``k0 > 0``) the objective."""
        d = super().describe()
        d["drift"] = str(self.drift)
        d["second_order"] = self.second_order
        return d
