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
"""

from __future__ import annotations

import numpy as np

from ..errors import ControllerError, require_nonnegative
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


def pseudoinverse(J: np.ndarray) -> np.ndarray:
    """Moore-Penrose pseudoinverse of a full-row-rank wide matrix, eq. 9: ``J^T (J J^T)^-1``."""
    return J.T @ np.linalg.inv(J @ J.T)


class IKController:
    """Interface of an IK controller (see module docstring)."""

    name = "base"
    #: True when the controller uses a secondary objective (needs redundancy).
    uses_objective = False

    def joint_velocity(self, kin, B_v_task: np.ndarray):
        """Joint rates for the body-frame task velocity, or ``None`` at a singularity."""
        raise NotImplementedError

    def describe(self) -> dict:
        return {"controller": self.name}


class Pseudoinverse(IKController):
    """Minimum joint-velocity solution, eq. 9: ``qd = J^+ B_v``."""

    name = "pseudoinverse"

    def joint_velocity(self, kin, B_v_task):
        J = kin.B_J_task
        y = solve_gram(J, B_v_task)
        return None if y is None else J.T @ y


class NullSpace(Pseudoinverse):
    """Gradient projection method, eq. 10-11 (eq. 18 in the loop).

    .. math::

        \\dot q = J^+ v + (I - J^+ J)\\,\\dot q_0, \\qquad
        \\dot q_0 = k_0 \\left(\\frac{\\partial w}{\\partial q}\\right)^T

    evaluated as ``qd0 + J^T (J J^T)^{-1} (v - J qd0)`` (the same vector, one
    m x m solve). With ``k0 = 0`` it is the pseudoinverse.

    Args:
        objective: Secondary objective (:class:`~pinuam.control.objectives.CogOffset`
            by default: eq. 13).
        k0: Weight of eq. 11 (paper: 2e3) [rad/s per unit of dw/dq].
    """

    name = "nullspace"
    uses_objective = True

    def __init__(self, objective=None, k0: float = 2e3):
        self.objective = objective if objective is not None else CogOffset()
        self.k0 = require_nonnegative("k0", k0)

    def secondary(self, kin) -> np.ndarray:
        """``qd0`` of eq. 11 at the current kinematics."""
        return self.k0 * self.objective.gradient(kin)

    def joint_velocity(self, kin, B_v_task):
        J = kin.B_J_task
        qd0 = self.secondary(kin)
        y = solve_gram(J, B_v_task - J @ qd0)
        return None if y is None else qd0 + J.T @ y

    def describe(self) -> dict:
        return {"controller": self.name, "k0": self.k0, "objective": self.objective.name}


#: Controllers by name (issue 7 adds ``generalized-jacobian``).
CONTROLLERS: dict[str, type] = {"pseudoinverse": Pseudoinverse, "nullspace": NullSpace}


def make_controller(name, *, k0: float = 2e3, objective=None) -> IKController:
    """Build a controller by name, or return ``name`` if it already is one.

    Raises:
        ControllerError: unknown name.
    """
    if isinstance(name, IKController):
        return name
    key = str(name).strip().lower().replace("_", "-")
    aliases = {"pinv": "pseudoinverse", "null-space": "nullspace", "optimized": "nullspace",
               "non-optimized": "pseudoinverse"}
    key = aliases.get(key, key)
    if key not in CONTROLLERS:
        raise ControllerError(
            f"unknown controller {name!r}; choose one of: {', '.join(CONTROLLERS)}"
        )
    cls = CONTROLLERS[key]
    if cls is Pseudoinverse:
        require_nonnegative("k0", k0)
        return cls()
    return cls(objective=objective, k0=k0)
