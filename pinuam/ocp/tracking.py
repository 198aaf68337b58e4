r"""Playing an optimised joint plan through the paper's loop: :class:`PlanTracking`.

An optimal-control plan is computed on a coarser grid than the loop's 2 ms; it is flown
by :func:`pinuam.simulate` with the EE task still closed by eq. 17-18 and the plan in the
null space (eq. 10 with the plan as ``qd0``):

.. math::

    \dot q_0 = \dot q_{plan}(t) + k_q\,(q_{plan}(t) - q), \qquad
    \dot q = \dot q_0 + J^+ ({}^B v_e - J \dot q_0)

so the EE error is the loop's (as for every controller of the paper), the redundancy is
the plan's, and the run is an ordinary :class:`~pinuam.result.Result` of the true plant.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from ..control.base import IKController
from ..control.ik import solve_task
from ..errors import ControllerError

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["PlanTracking"]


class PlanTracking(IKController):
    """Eq. 10 with a joint plan as the null-space motion (module docstring).

    Args:
        t: Knot times of the plan (K+1) [s], increasing from 0.
        q: Planned joint angles at the knots (K+1, n) [rad].
        qd: Planned joint rates at the knots (K+1, n) [rad/s].
        gain: Feedback ``k_q`` on the planned angles [1/s].
        name: Recorded as the result's controller name.
    """

    name = "plan-tracking"

    def __init__(
        self,
        t: np.ndarray,
        q: np.ndarray,
        qd: np.ndarray,
        *,
        gain: float = 5.0,
        name: str = "plan-tracking",
    ) -> None:
        self.t = np.asarray(t, dtype=float)
        self.q_plan = np.asarray(q, dtype=float)
        self.qd_plan = np.asarray(qd, dtype=float)
        if self.q_plan.shape != self.qd_plan.shape or len(self.t) != len(self.q_plan):
            raise ControllerError("plan: t, q and qd must have matching lengths")
        self.gain = float(gain)
        self.name = name
        self._q_ref: np.ndarray = self.q_plan
        self._qd_ref: np.ndarray = self.qd_plan

    def reset(self, kin: StepKinematics) -> None:
        """Sample the plan on the run's grid (the loop's ``dt``)."""
        super().reset(kin)
        n_rows = int(np.floor(self.t[-1] / kin.dt + 1e-9)) + 1
        tk = np.arange(n_rows + 1) * kin.dt
        self._q_ref = np.column_stack([np.interp(tk, self.t, c) for c in self.q_plan.T])
        self._qd_ref = np.column_stack([np.interp(tk, self.t, c) for c in self.qd_plan.T])

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 10 with ``qd0`` from the plan (see :meth:`IKController.joint_velocity`)."""
        k = min(kin.k, len(self._qd_ref) - 1)
        qd0 = self._qd_ref[k] + self.gain * (self._q_ref[k - 1] - kin.q[7:])
        return solve_task(self.limits, kin, kin.B_J_task, B_v_task, qd0)

    def describe(self) -> dict[str, Any]:
        """The plan's size and the feedback gain."""
        return {"controller": self.name, "knots": len(self.t), "gain": self.gain}
