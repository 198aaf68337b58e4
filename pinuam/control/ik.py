r"""Inverse kinematic controllers of the arm (eq. 9-11, 18).

All controllers solve for the joint rates ``qd`` (n) [rad/s] that give the task
velocity ``B_v`` (m) [m/s] of the end effector *relative to the base, in the body
frame B*, with the body-frame task Jacobian ``J = kin.B_J_task`` (m x n). The
minimum-norm pseudoinverse is computed as ``J^T (J J^T)^{-1}`` (never
``np.linalg.pinv``): the m x m Gram system is solved by LAPACK
(:mod:`pinuam.control.linalg`).

A singular ``J J^T`` (a kinematic singularity) raises
:class:`~pinuam.errors.SingularTask`; the loop then stops with reason ``"singular"``.

Joint limits: every controller takes an optional
:class:`~pinuam.control.limits.JointLimits`; then the solution is computed by
Saturation in the Null Space (:func:`~pinuam.control.limits.sns_solve`) and a task that
cannot be met within the limits raises :class:`~pinuam.errors.JointLimitReached`.
Without limits the code path (and every number) is the one of eq. 9-11.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..errors import JointLimitReached, SingularTask, require_nonnegative
from .base import IKController, Objective, check_limits, objective_rate
from .limits import JointLimits, sns_solve
from .linalg import min_norm_solution
from .objectives import CogOffset

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["NullSpace", "Pseudoinverse", "limited_solve", "solve_task"]


def limited_solve(
    limits: JointLimits,
    kin: StepKinematics,
    J: np.ndarray,
    v: np.ndarray,
    qd0: np.ndarray | None,
) -> np.ndarray:
    """``qd`` within the limits for the task ``J qd = v`` (SNS).

    Args:
        limits: The joint limits.
        kin: Step kinematics (``q_arm``, ``dt``, ``k`` are read).
        J: Task Jacobian (m x n), body frame.
        v: Task velocity (m), body frame [m/s].
        qd0: Preferred null-space joint velocity (n), or ``None``.

    Returns:
        The joint rates (n) [rad/s].

    Raises:
        SingularTask: ``J`` is singular.
        JointLimitReached: the task had to be scaled below ``limits.min_task_scale``.
    """
    lo, hi = limits.bounds(kin.q_arm, kin.dt)
    qd, s = sns_solve(J, v, qd0, lo, hi)
    if qd is None:
        raise SingularTask(f"step {kin.k}: the task Jacobian is singular")
    if s < limits.min_task_scale - 1e-9:
        at = np.flatnonzero((np.abs(qd - lo) < 1e-9) | (np.abs(qd - hi) < 1e-9))
        raise JointLimitReached(
            f"step {kin.k}: the task needs {1 / max(s, 1e-12):.3g}x the joint rates the limits "
            f"allow (task scaled to {s:.3f}); joints at a bound: {[int(i) + 1 for i in at]}"
        )
    return qd


def solve_task(
    limits: JointLimits | None,
    kin: StepKinematics,
    J: np.ndarray,
    v: np.ndarray,
    qd0: np.ndarray | None = None,
) -> np.ndarray:
    """Eq. 10 (eq. 9 when ``qd0`` is ``None``), or its SNS version under ``limits``.

    Raises:
        SingularTask: ``J J^T`` is singular.
        JointLimitReached: see :func:`limited_solve`.
    """
    if limits is not None:
        return limited_solve(limits, kin, J, v, qd0)
    qd = min_norm_solution(J, v, qd0)
    if qd is None:
        raise SingularTask(f"step {kin.k}: the task Jacobian is singular")
    return qd


class Pseudoinverse(IKController):
    """Minimum joint-velocity solution, eq. 9: ``qd = J^+ B_v``.

    Args:
        limits: Optional joint limits (SNS, see module docstring).
    """

    name = "pseudoinverse"

    def __init__(self, *, limits: JointLimits | None = None) -> None:
        """Create the controller."""
        self.limits = check_limits(limits)

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 9 (see :meth:`IKController.joint_velocity`)."""
        return solve_task(self.limits, kin, kin.B_J_task, B_v_task)


class NullSpace(IKController):
    r"""Gradient projection method, eq. 10-11 (eq. 18 in the loop).

    .. math::

        \dot q = J^+ v + (I - J^+ J)\,\dot q_0, \qquad
        \dot q_0 = k_0 \left(\frac{\partial w}{\partial q}\right)^T

    evaluated as ``qd0 + J^T (J J^T)^{-1} (v - J qd0)`` (the same vector, one m x m
    solve). With ``k0 = 0`` it is the pseudoinverse.

    Args:
        objective: Secondary objective (:class:`~pinuam.control.objectives.CogOffset`
            by default: eq. 13, on x only; give ``CogOffset(axes=(0, 1))`` in 3D).
        k0: Weight of eq. 11 (paper: 2e3) [rad/s per unit of dw/dq].
        limits: Optional joint limits (SNS: the null-space motion is given up first).
    """

    name = "nullspace"
    uses_objective = True
    objective: Objective

    def __init__(
        self,
        objective: Objective | None = None,
        k0: float = 2e3,
        *,
        limits: JointLimits | None = None,
    ) -> None:
        """Create the controller."""
        self.objective = objective if objective is not None else CogOffset()
        self.k0 = require_nonnegative("k0", k0)
        self.limits = check_limits(limits)

    def secondary(self, kin: StepKinematics) -> np.ndarray:
        """``qd0`` of eq. 11 at the current kinematics."""
        return objective_rate(self.objective, kin, self.k0)

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 10-11 (see :meth:`IKController.joint_velocity`)."""
        return solve_task(self.limits, kin, kin.B_J_task, B_v_task, self.secondary(kin))
