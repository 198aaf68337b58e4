"""Inverse kinematic controllers of the arm (eq. 9-11, 18).

All controllers solve for the joint rates ``qd`` (n) [rad/s] that give the
task velocity ``B_v`` (m) [m/s] of the end effector *relative to the base, in
the body frame B*, with the body-frame task Jacobian ``J = kin.B_J_task``
(m x n). The minimum-norm pseudoinverse is computed as
``J^T (J J^T)^{-1}`` (never ``np.linalg.pinv``): the m x m system is solved in
closed form for m = 2 and by LAPACK otherwise.

A controller returns ``None`` when ``J J^T`` is singular (the arm is at a
kinematic singularity); the simulation loop then stops with reason
``"singular"``.

Joint limits: every controller takes an optional
:class:`~pinuam.control.limits.JointLimits`; then the solution is computed by
Saturation in the Null Space (:func:`~pinuam.control.limits.sns_solve`) and a
task that cannot be met within the limits stops the run with reason
``"joint_limit"`` (:class:`pinuam.sim.StopSimulation`). Without limits the
code path (and every number) is the one of eq. 9-11.

Controllers by name (:data:`CONTROLLERS`): ``pseudoinverse`` (eq. 9),
``nullspace`` (eq. 10-11), ``generalized-jacobian`` (the base-aware inversion of
:mod:`pinuam.control.generalized`) and ``generalized-jacobian-nullspace`` (the
same with the null-space term of eq. 10-11 on top).
"""

from __future__ import annotations

import numpy as np

from ..errors import ControllerError, require_nonnegative
from .limits import JointLimits, sns_solve
from .linalg import SINGULAR_TOL, min_norm_solution, pseudoinverse, solve_gram  # noqa: F401
from .objectives import CogOffset


def objective_rate(objective, kin, k0: float) -> np.ndarray:
    """``qd0 = k0 (dw/dq)^T`` of eq. 11 (with the objective's fused scaled gradient if any)."""
    scaled = getattr(objective, "scaled_gradient", None)
    if scaled is not None:
        return scaled(kin, k0)
    return k0 * objective.gradient(kin)


class IKController:
    """Interface of an IK controller (see module docstring)."""

    name = "base"
    #: True when the controller uses a secondary objective (needs redundancy).
    uses_objective = False
    #: Joint limits respected by the solution (``None``: unconstrained).
    limits: JointLimits | None = None

    def joint_velocity(self, kin, B_v_task: np.ndarray):
        """Joint rates for the body-frame task velocity, or ``None`` at a singularity.

        May raise :class:`pinuam.sim.StopSimulation` (e.g. ``"joint_limit"``).
        """
        raise NotImplementedError

    def describe(self) -> dict:
        d = {"controller": self.name}
        if self.limits is not None:
            d["limits"] = self.limits.describe()
        return d


def check_limits(limits) -> JointLimits | None:
    """``limits`` if it is a :class:`JointLimits` or ``None``; else :class:`ControllerError`."""
    if limits is not None and not isinstance(limits, JointLimits):
        raise ControllerError(f"limits must be a JointLimits, got {type(limits).__name__}")
    return limits


def limited_solve(limits: JointLimits, kin, J: np.ndarray, v: np.ndarray, qd0):
    """``qd`` within the limits for the task ``J qd = v`` (SNS), stopping the run if impossible.

    Args:
        limits: The joint limits.
        kin: Step kinematics (``q_arm``, ``dt``, ``k`` are read).
        J, v: Task Jacobian (m x n) and velocity (m), body frame.
        qd0: Preferred null-space joint velocity (n), or ``None``.

    Returns:
        The joint rates (n) [rad/s], or ``None`` when ``J`` is singular.

    Raises:
        pinuam.sim.StopSimulation: ``"joint_limit"`` when the task had to be scaled
            below ``limits.min_task_scale``.
        ParameterError: the run starts outside the position limits (step 1).
    """
    q = kin.q_arm
    if kin.k == 1:
        limits.check(q)
    lo, hi = limits.bounds(q, kin.dt)
    qd, s = sns_solve(J, v, qd0, lo, hi)
    if qd is None:
        return None
    if s < limits.min_task_scale - 1e-9:
        from ..sim import StopSimulation  # late import: the loop imports this module

        at = np.flatnonzero((np.abs(qd - lo) < 1e-9) | (np.abs(qd - hi) < 1e-9))
        raise StopSimulation(
            "joint_limit",
            f"step {kin.k}: the task needs {1 / max(s, 1e-12):.3g}x the joint rates the limits "
            f"allow (task scaled to {s:.3f}); joints at a bound: {[int(i) + 1 for i in at]}",
        )
    return qd


class Pseudoinverse(IKController):
    """Minimum joint-velocity solution, eq. 9: ``qd = J^+ B_v``.

    Args:
        limits: Optional joint limits (SNS, see module docstring).
    """

    name = "pseudoinverse"

    def __init__(self, *, limits: JointLimits | None = None) -> None:
        self.limits = check_limits(limits)

    def joint_velocity(self, kin, B_v_task):
        J = kin.B_J_task
        if self.limits is not None:
            return limited_solve(self.limits, kin, J, B_v_task, None)
        return min_norm_solution(J, B_v_task)


class NullSpace(Pseudoinverse):
    """Gradient projection method, eq. 10-11 (eq. 18 in the loop).

    .. math::

        \\dot q = J^+ v + (I - J^+ J)\\,\\dot q_0, \\qquad
        \\dot q_0 = k_0 \\left(\\frac{\\partial w}{\\partial q}\\right)^T

    evaluated as ``qd0 + J^T (J J^T)^{-1} (v - J qd0)`` (the same vector, one
    m x m solve). With ``k0 = 0`` it is the pseudoinverse.

    Args:
        objective: Secondary objective (:class:`~pinuam.control.objectives.CogOffset`
            by default: eq. 13, on x only — give ``CogOffset(axes=(0, 1))`` in 3D).
        k0: Weight of eq. 11 (paper: 2e3) [rad/s per unit of dw/dq].
        limits: Optional joint limits (SNS: the null-space motion is given up first).
    """

    name = "nullspace"
    uses_objective = True

    def __init__(self, objective=None, k0: float = 2e3, *, limits: JointLimits | None = None):
        self.objective = objective if objective is not None else CogOffset()
        self.k0 = require_nonnegative("k0", k0)
        self.limits = check_limits(limits)

    def secondary(self, kin) -> np.ndarray:
        """``qd0`` of eq. 11 at the current kinematics."""
        return objective_rate(self.objective, kin, self.k0)

    def joint_velocity(self, kin, B_v_task):
        J = kin.B_J_task
        qd0 = self.secondary(kin)
        if self.limits is not None:
            return limited_solve(self.limits, kin, J, B_v_task, qd0)
        return min_norm_solution(J, B_v_task, qd0)

    def describe(self) -> dict:
        d = super().describe()
        d.update(k0=self.k0, objective=getattr(self.objective, "name", "w"))
        return d


#: Controllers by name (``generalized-jacobian`` and ``generalized-jacobian-nullspace``
#: are registered by :mod:`pinuam.control.generalized`, imported below).
CONTROLLERS: dict[str, type] = {
    "pseudoinverse": Pseudoinverse,
    "nullspace": NullSpace,
}

# after CONTROLLERS exists: generalized.py subclasses IKController and registers itself
from . import generalized as _generalized  # noqa: E402, F401

#: Other spellings accepted by :func:`make_controller`.
ALIASES = {
    "pinv": "pseudoinverse",
    "null-space": "nullspace",
    "optimized": "nullspace",
    "non-optimized": "pseudoinverse",
    "gj": "generalized-jacobian",
    "generalized": "generalized-jacobian",
    "gj-nullspace": "generalized-jacobian-nullspace",
    "generalized-nullspace": "generalized-jacobian-nullspace",
}


def make_controller(name, *, k0: float = 2e3, objective=None,
                    limits: JointLimits | None = None) -> IKController:
    """Build a controller by name, or return ``name`` if it already is one.

    ``pseudoinverse`` and ``generalized-jacobian`` take no objective (``k0`` is
    only validated); ``nullspace`` and ``generalized-jacobian-nullspace`` use
    ``objective`` (default :class:`~pinuam.control.objectives.CogOffset`) with
    weight ``k0``.

    Raises:
        ControllerError: unknown name, or ``limits`` not a JointLimits.
        ParameterError: negative ``k0``.
    """
    if isinstance(name, IKController):
        return name
    key = str(name).strip().lower().replace("_", "-").replace(" ", "-")
    key = ALIASES.get(key, key)
    if key not in CONTROLLERS:
        raise ControllerError(
            f"unknown controller {name!r}; choose one of: {', '.join(CONTROLLERS)}"
        )
    require_nonnegative("k0", k0)
    cls = CONTROLLERS[key]
    if key in ("pseudoinverse", "generalized-jacobian"):
        return cls(limits=limits)
    return cls(objective=objective, k0=k0, limits=limits)
