"""Base-aware inverse kinematics: the generalized Jacobian of a thrust-controlled base.

Umetani & Yoshida's generalized Jacobian (1989) inverts the kinematics of a
free-floating manipulator whose momentum is conserved: the base moves in
reaction to the arm, ``H_b nu_b + H_bm qd = 0``, so the EE velocity is
``J* qd`` with ``J* = J_m - J_b H_b^{-1} H_bm``. A UAM is not free floating:
thrust, the hover PID and gravity act on the base. Over one step of the loop
(:mod:`pinuam.sim`, eq. 16) the base twist changes by

.. math::

    \\nu_k = \\nu_{k-1} + dt\\, d_k - H_b^{-1} H_{bm}\\,(\\dot q_k - \\dot q_{k-1}),
    \\qquad d_k = H_b^{-1} (F_{ctrl} - c_b - g_b)

(the momentum exchanged with the arm, plus the drift ``d_k`` of the base under
control, gravity and velocity terms), and the EE velocity of step ``k`` is
``J_b nu_k + J_m qd_k``. Requiring it to equal the desired one gives the task

.. math::

    \\underbrace{(J_m - J_b H_b^{-1} H_{bm})}_{J^*}\\, \\dot q_k =
    {}^B v_e - J_b \\left(dt\\, d_k + H_b^{-1} H_{bm}\\, \\dot q_{k-1}\\right)

(``B_v_e`` the loop's eq. 17 velocity, which already removes ``J_b nu_{k-1}``),
solved with the minimum norm or with the null-space term of eq. 10-11 on top.
The drift comes from this step's control wrench, which ``pinuam.simulate`` hands
over as ``kin.B_f_ctrl`` (``drift="auto"`` / ``"control"``); without it, it is
estimated from the previous step, where it is known exactly:
``d_{k-1} = (nu_{k-1} - nu_{k-2}) / dt + H_b^{-1} H_bm (qd_{k-1} - qd_{k-2}) / dt``.

Second order (default on): the loop integrates the joint angles linearly, so the
EE moves by ``p(q + qd dt) - p(q) = J_m(q + qd dt / 2) qd dt + O(dt^3)``; the
Jacobian at the midpoint of the step, predicted with ``qd_{k-1}``,

.. math:: J_m \\leftarrow J_m\\left(q_{k-1} + \\tfrac{dt}{2}\\,\\dot q_{k-1}\\right)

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

import numpy as np
import pinocchio as pin

from ..errors import ControllerError, require_nonnegative
from .ik import (
    CONTROLLERS,
    IKController,
    check_limits,
    limited_solve,
    min_norm_solution,
    objective_rate,
)
from .limits import JointLimits
from .objectives import CogOffset

#: Ways to predict the base drift ``d_k`` over the step.
DRIFT_MODELS = ("auto", "control", "previous-step", "momentum")


class GeneralizedJacobian(IKController):
    """Generalized-Jacobian IK for a base under thrust and PID control (module docstring).

    .. math::

        \\dot q = \\dot q_0 + J^{*T} (J^* J^{*T})^{-1} (v^* - J^* \\dot q_0), \\qquad
        \\dot q_0 = k_0 \\left(\\frac{\\partial w}{\\partial q}\\right)^T

    With ``k0 = 0`` (default) it is the minimum-norm solution of the base-aware task;
    with ``k0 > 0`` the secondary objective moves the arm in the null space of
    ``J*`` — motions that, base reaction included, leave the EE still.

    Per step: one CRBA and one frame Jacobian on a private Pinocchio data, the
    analytic inverse of the composite spatial inertia ``H_b`` and one m x m solve.

    Args:
        objective: Secondary objective when ``k0 > 0`` (default
            :class:`~pinuam.control.objectives.CogOffset` on x; use
            ``CogOffset(axes=(0, 1))`` in 3D).
        k0: Null-space weight of eq. 11 (0 = no null-space term).
        limits: Optional joint limits (SNS, see :mod:`pinuam.control.limits`).
        drift: How ``d_k`` is predicted: ``"control"`` — from the control wrench of
            this step, ``kin.B_f_ctrl`` (when the loop provides it; the PID output
            depends on the state ``k-1`` only), exactly up to the velocity terms;
            ``"previous-step"`` — the previous step's drift, exact for that step;
            ``"momentum"`` — ``d_k = 0``, only the momentum exchanged with the arm
            (the step-wise form of Umetani & Yoshida's momentum conservation);
            ``"auto"`` (default) — ``"control"`` when ``kin`` carries ``B_f_ctrl``,
            else ``"previous-step"``.
        second_order: Use the midpoint arm Jacobian of the step (module docstring).

    Raises:
        ParameterError: negative ``k0``.
        ControllerError: unknown ``drift`` or bad ``limits``.
    """

    def __init__(self, objective=None, k0: float = 0.0, *, limits: JointLimits | None = None,
                 drift: str = "auto", second_order: bool = True) -> None:
        self.k0 = require_nonnegative("k0", k0)
        if drift not in DRIFT_MODELS:
            raise ControllerError(f"unknown drift model {drift!r}; choose one of {DRIFT_MODELS}")
        self.drift = drift
        self.second_order = bool(second_order)
        self.objective = (objective if objective is not None else CogOffset()) if k0 > 0 else (
            objective
        )
        self.limits = check_limits(limits)
        self.name = "generalized-jacobian-nullspace" if self.k0 > 0 else "generalized-jacobian"
        self._model = None
        self._data = None
        self._reset()

    @property
    def uses_objective(self) -> bool:  # type: ignore[override]
        """True when the null-space term is on (``k0 > 0``): needs a redundant arm."""
        return self.k0 > 0

    def _reset(self) -> None:
        self._k_last = None
        self._nu_prev = None
        self._qd_prev = None

    def _data_for(self, model):
        if self._model is not model:
            self._model = model
            self._data = model.createData()  # never the loop's uam.data
            self._q_body = pin.neutral(model)  # base at the identity: Pinocchio's world = B
            self._zero_a = np.zeros(model.nv)
            self._reset()
        return self._data

    def coupling(self, kin) -> np.ndarray:
        """``H_b^{-1} H_bm`` (6 x n) at ``kin.q_arm`` (LOCAL base coordinates) [m/rad, 1].

        ``H_b`` and ``H_bm`` in LOCAL coordinates depend on the joint angles only; the
        CRBA runs with the base at the identity on the controller's own data.
        """
        model = kin.uam.model
        data = self._data_for(model)
        qb = self._q_body
        qb[7:] = kin.q[7:]
        M = pin.crba(model, data, qb)  # data.Ycrb[1] is H_b, the composite inertia
        return data.Ycrb[1].inverse() @ M[:6, 6:]

    def task(self, kin, B_v_task: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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
        if kin.k == 1 or self._k_last != kin.k - 1:
            self._reset()  # a new run (the start is a hover at rest)
        f_ctrl = getattr(kin, "B_f_ctrl", None) if self.drift in ("auto", "control") else None
        if f_ctrl is not None:
            # this step's control wrench is known: d_k = H_b^-1 (F_ctrl - c_b - g_b) at the
            # state k-1 (c_b with qd_{k-1} for qd_k), in LOCAL base coordinates
            model = kin.uam.model
            rhs = np.asarray(f_ctrl) - pin.rnea(model, self._data, kin.q, kin.v,
                                                self._zero_a)[:6]
            d = self._data.Ycrb[1].inverse() @ rhs  # Ycrb[1] still H_b(q_arm) (crba above)
        elif self.drift == "control":
            raise ControllerError(
                "drift='control' needs the loop to provide the control wrench kin.B_f_ctrl"
            )
        elif self.drift != "momentum" and self._nu_prev is not None:
            # the previous step's base drift, exact: eq. 16 solved for H_b^-1 (F - c - g)
            d = (nu - self._nu_prev + G @ (qd_prev - self._qd_prev)) / dt
        else:
            d = None
        self._nu_prev = nu
        self._qd_prev = qd_prev
        self._k_last = kin.k
        Jb0 = kin.B_J_full[:3, :6]
        if self.second_order:  # Jacobians at the midpoint of the step, q + qd_{k-1} dt / 2
            qb = self._q_body
            qb[7:] = kin.q[7:] + (0.5 * dt) * qd_prev
            Jmid = pin.computeFrameJacobian(kin.uam.model, self._data, qb, kin.uam.ee_frame_id,
                                            pin.LOCAL_WORLD_ALIGNED)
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

    def joint_velocity(self, kin, B_v_task):
        J, v = self.task(kin, B_v_task)
        qd0 = objective_rate(self.objective, kin, self.k0) if self.k0 > 0 else None
        if self.limits is not None:
            return limited_solve(self.limits, kin, J, v, qd0)
        return min_norm_solution(J, v, qd0)

    def describe(self) -> dict:
        d = super().describe()
        d["drift"] = self.drift
        d["second_order"] = self.second_order
        if self.k0 > 0:
            d.update(k0=self.k0, objective=getattr(self.objective, "name", "w"))
        return d


CONTROLLERS["generalized-jacobian"] = GeneralizedJacobian
CONTROLLERS["generalized-jacobian-nullspace"] = GeneralizedJacobian
