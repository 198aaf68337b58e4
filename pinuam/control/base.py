r"""The contracts of the arm's controllers and of their secondary objectives.

An :class:`IKController` maps the body-frame task velocity of the EE relative to the
base, ``B_v_task`` (m) [m/s], to the joint rates ``qd`` (n) [rad/s] of the next step
(eq. 9-11, 18), reading the kinematics of the state ``k-1``
(:class:`~pinuam.kinematics.StepKinematics`). An :class:`Objective` gives the secondary
objective ``w(q)`` and its gradient ``dw/dq`` that eq. 11 scales by ``k0``; objectives are
*maximised* (the paper's convention).

Both have a :meth:`reset` that the loop calls once at the start of every run with the
initial kinematics (``k = 0``): that is where per-run state is cleared and where the
model is at hand. A controller ends a run by raising a
:class:`~pinuam.errors.StopSimulation` subclass (:class:`~pinuam.errors.SingularTask`,
:class:`~pinuam.errors.JointLimitReached`); it never returns ``None``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, Any

import numpy as np

from ..errors import ControllerError
from .limits import JointLimits

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["IKController", "Objective", "check_limits", "objective_rate"]


class Objective(ABC):
    """A secondary objective ``w(q)`` to maximise in the null space (eq. 11, 13).

    Subclasses set :attr:`name` and implement :meth:`value` and :meth:`gradient`; they
    may override :meth:`reset` (per-run state) and :meth:`scaled_gradient` (a fused
    ``k0 dw/dq`` for the hot loop).
    """

    #: Display name, recorded in the result's metadata.
    name: str = "w"

    def reset(self, kin: StepKinematics) -> None:  # noqa: B027 (optional hook)
        """Start a run at the initial kinematics ``kin`` (``kin.k == 0``); default: nothing."""

    @abstractmethod
    def value(self, kin: StepKinematics) -> float:
        """``w(q)`` at the current kinematics."""

    @abstractmethod
    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``dw/dq`` (n) at the current kinematics [unit of w per rad]."""

    def scaled_gradient(self, kin: StepKinematics, scale: float) -> np.ndarray:
        """``scale * dw/dq`` (n); override to fold the scale into a scalar."""
        return scale * self.gradient(kin)

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description recorded with the run."""
        return {"objective": self.name}


def objective_rate(objective: Objective, kin: StepKinematics, k0: float) -> np.ndarray:
    r"""``qd0 = k0 (dw/dq)^T`` of eq. 11."""
    return objective.scaled_gradient(kin, k0)


class IKController(ABC):
    """An inverse-kinematics controller of the arm (module docstring).

    Attributes:
        name: Registry name, recorded in the result.
        uses_objective: True when the controller uses a secondary objective (it then
            needs a redundant arm).
        limits: Joint limits respected by the solution (``None``: unconstrained).
        objective: The secondary objective, or ``None``.
        k0: Weight of eq. 11 (0 when unused).
    """

    name: str = "ik"
    uses_objective: bool = False
    limits: JointLimits | None = None
    objective: Objective | None = None
    k0: float = 0.0

    def reset(self, kin: StepKinematics) -> None:
        """Start a run at the initial kinematics ``kin`` (called once by the loop).

        The default resets the objective and checks that the start is inside the
        position limits.

        Raises:
            ParameterError: the run starts outside the joint position limits.
        """
        if self.objective is not None:
            self.objective.reset(kin)
        if self.limits is not None:
            self.limits.check(kin.q_arm)

    @abstractmethod
    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Joint rates (n) [rad/s] for the body-frame task velocity ``B_v_task`` (m).

        Raises:
            SingularTask: ``J J^T`` is singular.
            JointLimitReached: the task cannot be met within the limits.
        """

    def describe(self) -> dict[str, Any]:
        """A JSON-ready description recorded with the run."""
        d: dict[str, Any] = {"controller": self.name}
        if self.limits is not None:
            d["limits"] = self.limits.describe()
        if self.uses_objective and self.objective is not None:
            d.update(k0=self.k0, objective=self.objective.name)
        return d


def check_limits(limits: object) -> JointLimits | None:
    """``limits`` if it is a :class:`JointLimits` or ``None``; else :class:`ControllerError`."""
    if limits is not None and not isinstance(limits, JointLimits):
        raise ControllerError(f"limits must be a JointLimits, got {type(limits).__name__}")
    return limits
