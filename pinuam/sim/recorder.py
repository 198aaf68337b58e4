"""The recorder: preallocated rows filled by the loop, turned into a :class:`Result`.

Row ``k`` holds the state at the end of step ``k`` and what was computed during that
step (joint rates, base acceleration, control wrench); the kinematic rows (EE position,
arm CoG) are those of the state itself.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..dynamics import arm_wrench_series
from ..kinematics import BodyKinematics
from ..result import Result, RunMeta, quat_to_matrix

if TYPE_CHECKING:
    from ..model import UAM
    from .plant import Plant
    from .setup import RunPlan

__all__ = ["Recorder"]


class Recorder:
    """Per-row arrays of one run, allocated once (rows ``0..n_steps``).

    Attributes:
        Q: Configurations (N+1, nq).
        V: Velocities (N+1, nv).
        B_a_B: Base accelerations of each step (N+1, 6), LOCAL in B.
        B_f_ctrl: Control wrenches of each step (N+1, 6), in B.
        B_r_EE: EE positions relative to the base, in B (N+1, 3).
        B_p_G: Arm CoG relative to the UAV CoG, in B (N+1, 3).
    """

    def __init__(self, uam: UAM, n_steps: int) -> None:
        """Allocate the rows."""
        model = uam.model
        rows = n_steps + 1
        self.uam = uam
        self.Q = np.empty((rows, model.nq))
        self.V = np.empty((rows, model.nv))
        self.B_a_B = np.zeros((rows, 6))
        self.B_f_ctrl = np.zeros((rows, 6))
        self.B_r_EE = np.empty((rows, 3))
        self.B_p_G = np.empty((rows, 3))

    def first_row(
        self, q: np.ndarray, v: np.ndarray, B_a_B: np.ndarray, B_f_ctrl: np.ndarray
    ) -> None:
        """Row 0: the initial state, its base acceleration and the hover wrench."""
        self.Q[0] = q
        self.V[0] = v
        self.B_a_B[0] = B_a_B
        self.B_f_ctrl[0] = B_f_ctrl

    def result(
        self,
        last: int,
        body: BodyKinematics,
        plan: RunPlan,
        W_p_EE_des: np.ndarray,
        stop_reason: str,
        meta: RunMeta,
        wall_time_s: float,
        plant: Plant,
    ) -> Result:
        """The :class:`Result` of rows ``0..last``, with the plant's extra arrays.

        The arm wrench of row ``k`` is evaluated with the state and applied wrench at
        which the plant computed that row's base acceleration
        (:func:`~pinuam.dynamics.arm_wrench_series`): for the paper's plant the state
        ``k-1`` with the control wrench of step ``k`` (eq. 16), for others what
        :meth:`Plant.wrench_state` reports. A plant that adds sensor noise gets its EE
        and arm-CoG rows re-evaluated at the true states.
        """
        t = plan.t
        extras = plant.records(last)
        if plant.adds_noise:  # the loop's kinematic rows were the noisy ones: the truth
            for k in range(last):
                f = body.frame(self.Q[k, 7:])
                self.B_r_EE[k], self.B_p_G[k] = f.B_r_EE, f.B_p_G
        frame = body.frame(self.Q[last, 7:])  # kinematics of the last recorded state
        self.B_r_EE[last] = frame.B_r_EE
        self.B_p_G[last] = frame.B_p_G
        sl = slice(0, last + 1)
        Q = self.Q[sl]
        R_all = quat_to_matrix(Q[:, 3:7])
        W_p_EE = Q[:, :3] + np.einsum("nij,nj->ni", R_all, self.B_r_EE[sl])  # B_r_EE -> W
        nu = self.V[sl, :6]
        ws = plant.wrench_state(last)
        if ws is None:  # row k's step ran eq. 16 at the state k-1: shift by one row
            R_step = np.concatenate([R_all[:1], R_all[:-1]])
            nu_step = np.concatenate([nu[:1], nu[:-1]])
            B_f = self.B_f_ctrl[sl]
        else:
            R_step, nu_step, B_f = ws
        w_arm = arm_wrench_series(self.uam, R_step, nu_step, self.B_a_B[sl], B_f)
        return Result(
            t=t[sl].copy(),
            W_p_B=Q[:, :3].copy(),
            W_quat_B=Q[:, 3:7].copy(),
            B_nu_B=nu.copy(),
            B_a_B=self.B_a_B[sl].copy(),
            q=Q[:, 7:].copy(),
            qd=self.V[sl, 6:].copy(),
            W_p_EE=W_p_EE,
            W_p_EE_des=W_p_EE_des[sl].copy(),
            U=self.B_f_ctrl[sl, 2:].copy(),
            B_w_arm=w_arm,
            B_p_G=self.B_p_G[sl].copy(),
            stop_reason=stop_reason,
            meta=meta,
            wall_time_s=wall_time_s,
            extras=extras,
        )
