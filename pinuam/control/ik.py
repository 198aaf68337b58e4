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

import operator

import numpy as np

from ..errors import ControllerError, require_nonnegative
from .limits import JointLimits, sns_solve
from .objectives import CogOffset

#: Relative singularity threshold on ``det(J J^T) / (tr(J J^T)/m)^m``.
SINGULAR_TOL = 1e-10


def solve_gram(J: np.ndarray, b: np.ndarray):
    """``y = (J J^T)^{-1} b`` for a wide Jacobian, or ``None`` when ``J J^T`` is singular."""
    A = J @ J.T
    if A.shape[0] == 2:  # closed form in Python floats: ~1 us instead of ~4 us for LAPACK
        (a00, a01), (_, a11) = A.tolist()
        det = a00 * a11 - a01 * a01
        tr = 0.5 * (a00 + a11)
        if not det > SINGULAR_TOL * tr * tr:
            return None
        b0, b1 = b.tolist()
        inv = 1.0 / det
        return np.array(((a11 * b0 - a01 * b1) * inv, (a00 * b1 - a01 * b0) * inv))
    m = A.shape[0]
    tr = np.trace(A) / m
    if not np.linalg.det(A) > SINGULAR_TOL * tr**m:
        return None
    return np.linalg.solve(A, b)


def min_norm_solution(J: np.ndarray, b: np.ndarray, qd0: np.ndarray | None = None):
    """``qd0 + J^T (J J^T)^{-1} (b - J qd0)`` — eq. 10 (eq. 9 when ``qd0`` is None).

    The joint rates closest to ``qd0`` that give ``J qd = b``; ``None`` when ``J J^T``
    is singular. For a 2-row task (the planar arm) the whole expression is evaluated
    in Python floats: about 1 us against 4 us for the same numpy operations, in the
    hot loop. Other task sizes go through :func:`solve_gram`.
    """
    if J.shape[0] != 2:
        if qd0 is None:
            y = solve_gram(J, b)
            return None if y is None else J.T @ y
        y = solve_gram(J, b - J @ qd0)
        return None if y is None else qd0 + J.T @ y
    r0, r1 = J.tolist()
    b0, b1 = b.tolist()
    mul = operator.mul
    a00 = sum(map(mul, r0, r0))
    a11 = sum(map(mul, r1, r1))
    a01 = sum(map(mul, r0, r1))
    det = a00 * a11 - a01 * a01
    tr = 0.5 * (a00 + a11)
    if not det > SINGULAR_TOL * tr * tr:
        return None
    if qd0 is not None:
        q0 = qd0.tolist()
        b0 -= sum(map(mul, r0, q0))
        b1 -= sum(map(mul, r1, q0))
    inv = 1.0 / det
    y0 = (a11 * b0 - a01 * b1) * inv
    y1 = (a00 * b1 - a01 * b0) * inv
    if qd0 is None:
        return np.array([y0 * x + y1 * z for x, z in zip(r0, r1)])  # noqa: B905 (same length)
    return np.array([q + y0 * x + y1 * z for q, x, z in zip(q0, r0, r1)])  # noqa: B905


def pseudoinverse(J: np.ndarray) -> np.ndarray:
    """Moore-Penrose pseudoinverse of a full-row-rank wide matrix, eq. 9: ``J^T (J J^T)^-1``."""
    return J.T @ np.linalg.inv(J @ J.T)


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
        scaled = getattr(self.objective, "scaled_gradient", None)
        if scaled is not None:
            return scaled(kin, self.k0)
        return self.k0 * self.objective.gradient(kin)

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
