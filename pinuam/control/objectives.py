"""Secondary objectives w(q) for the null-space term (eq. 11, 13-15).

An objective maps the per-step kinematics (:class:`pinuam.sim.StepKinematics`)
to the gradient ``dw/dq`` (n) that eq. 11 scales by ``k0``; ``value`` gives ``w``.
Objectives are *maximised* (the paper's convention).
"""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..errors import ControllerError


class Objective(Protocol):
    """What the null-space controller needs from a secondary objective."""

    name: str

    def value(self, kin) -> float:
        """w(q) at the current kinematics."""

    def gradient(self, kin) -> np.ndarray:
        """dw/dq (n,) at the current kinematics [1/rad for w in m² → m²/rad]."""


class CogOffset:
    """Eq. 13: ``w = -(x_G,man)^2`` (planar) or ``-(x_G^2 + y_G^2)`` (3D).

    ``x_G,man`` is the arm-only CoG relative to the UAV CoG in the UAV body
    frame (eq. 14) — not the whole-robot CoM — so that ``k0 = 2e3`` keeps the
    paper's meaning. The analytic gradient uses Pinocchio's subtree CoM
    Jacobian (``kin.B_J_G``):

    .. math::  \\frac{\\partial w}{\\partial q} = -2 \\sum_a p_{G,a}\\, \\frac{\\partial p_{G,a}}{\\partial q}

    Args:
        axes: Body axes whose CoG offset is penalised: ``(0,)`` planar, ``(0, 1)`` 3D.
        gradient: ``"analytic"`` (default) or ``"finite-difference"``, the paper's
            forward difference of eq. 15 with step ``epsilon``.
        uam: Needed for the finite-difference gradient (it re-evaluates the CoG).
        epsilon: Perturbation of eq. 15 [rad].
    """

    name = "cog"

    def __init__(self, axes=(0,), gradient: str = "analytic", uam=None, epsilon: float = 1e-6):
        self.axes = tuple(int(a) for a in axes)
        if not self.axes or any(a not in (0, 1, 2) for a in self.axes):
            raise ControllerError(f"CoG objective axes must be a subset of (0, 1, 2), got {axes}")
        if gradient not in ("analytic", "finite-difference"):
            raise ControllerError(
                f"unknown gradient {gradient!r}; use 'analytic' or 'finite-difference'"
            )
        if gradient == "finite-difference":
            if uam is None:
                raise ControllerError("the finite-difference CoG gradient needs the uam")
            if not epsilon > 0:
                raise ControllerError(f"epsilon must be positive, got {epsilon}")
            self._fd = _CogEvaluator(uam)
        self.mode = gradient
        self.epsilon = float(epsilon)
        self._single = self.axes[0] if len(self.axes) == 1 else None

    def value(self, kin) -> float:
        p = kin.B_p_G
        return -float(sum(p[a] * p[a] for a in self.axes))

    def gradient(self, kin) -> np.ndarray:
        if self.mode == "finite-difference":
            return self._fd_gradient(kin.q_arm)
        a = self._single
        if a is not None:  # planar fast path of the same formula
            return (-2.0 * kin.B_p_G[a]) * kin.B_J_G[a]
        return -2.0 * (kin.B_p_G[list(self.axes)] @ kin.B_J_G[list(self.axes)])

    def _w(self, q_arm) -> float:
        p = self._fd.cog(q_arm)
        return -float(sum(p[a] * p[a] for a in self.axes))

    def _fd_gradient(self, q_arm) -> np.ndarray:
        # eq. 15: forward difference, one coordinate at a time
        w0 = self._w(q_arm)
        g = np.empty(q_arm.size)
        for i in range(q_arm.size):
            qp = q_arm.copy()
            qp[i] += self.epsilon
            g[i] = (self._w(qp) - w0) / self.epsilon
        return g


class _CogEvaluator:
    """Arm CoG in the body frame for given joint angles (base pose irrelevant)."""

    def __init__(self, uam):
        import pinocchio as pin

        self._pin = pin
        self.uam = uam
        self.data = uam.model.createData()
        self.q = pin.neutral(uam.model)

    def cog(self, q_arm) -> np.ndarray:
        pin = self._pin
        self.q[7:] = q_arm
        pin.jacobianSubtreeCenterOfMass(self.uam.model, self.data, self.q, self.uam.arm_root_joint)
        # base at identity: world = body coordinates; data.com[j] is in WORLD here
        return self.data.com[self.uam.arm_root_joint] - self.uam.B_p_CoGbase


OBJECTIVES = {"cog": CogOffset}
