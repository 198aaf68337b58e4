r"""A UAM run that advances one control period at a time (no Gymnasium import).

The parts of :func:`pinuam.simulate` behind a ``step(qd_cmd)`` call: the paper plant
(:class:`~pinuam.sim.plant.PaperPlant`: prescribed joint rates, base by eq. 16), the
trimmed hover PID (eq. 4-5, Table 3) and the body-frame kinematics, at the run's ``dt``
with the command held over ``frame_skip`` steps.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from ..control.uav import UAVController
from ..kinematics import BodyKinematics, StepKinematics
from ..model import UAM
from ..posture import default_task_axes
from ..sim.options import SimOptions
from ..sim.plant import PaperPlant
from ..sim.setup import build_uav, initial_posture, plan_run
from ..trajectories import Trajectory, get_trajectory

__all__ = ["SteppedRun"]


class SteppedRun:
    """One run of a UAM on a trajectory, stepped from outside.

    Args:
        uam: The aerial manipulator.
        trajectory: A name or :class:`~pinuam.trajectories.Trajectory` (placed at the EE).
        dt: Plant step [s] (default the robot's, 2 ms for the paper's arms).
        t_max: Simulated-time cap [s].
        q0: Initial joint angles [rad] (default the paper's / a balanced posture).
    """

    def __init__(
        self,
        uam: UAM,
        trajectory: str | Trajectory,
        *,
        dt: float | None = None,
        t_max: float | None = None,
        q0: np.ndarray | None = None,
    ) -> None:
        self.uam = uam
        self.traj = get_trajectory(trajectory)
        self.plan = plan_run(uam, self.traj, SimOptions(dt=dt, t_max=t_max))
        self.planar = self.plan.planar
        self.task_axes = self.plan.task_axes if uam.is_planar else tuple(default_task_axes(uam))
        self.q_arm0 = initial_posture(uam, q0, self.planar, self.task_axes)
        self.body = BodyKinematics(uam, self.task_axes)
        self.W_dp_des, self.W_v_des = self.traj.sample(self.plan.t)
        self.reset()

    @property
    def dt(self) -> float:
        """Plant step [s]."""
        return self.plan.dt

    @property
    def n_steps(self) -> int:
        """Steps of the whole run."""
        return self.plan.n_steps

    def reset(self, q_arm: np.ndarray | None = None) -> None:
        """Back to hover at ``q_arm`` (default the initial posture), step 0."""
        q_arm = self.q_arm0 if q_arm is None else np.asarray(q_arm, float)
        self.q = self.uam.configuration(q_arm)
        self.v = np.zeros(self.uam.model.nv)
        self.k = 0
        self.uav: UAVController = build_uav(
            self.uam, self.q, planar=self.planar, trim=None, gains=None, uav=None
        )
        self.plant = PaperPlant()
        self.plant.reset(self.uam, self.q, self.dt, self.n_steps)
        self._step = self.plant.stepper()
        self._f = np.zeros(6)
        self.kin = StepKinematics(
            uam=self.uam, dt=self.dt, task_rows=self.body.rows, q=self.q, v=self.v,
            B_f_ctrl=self._f,
        )  # fmt: skip
        self.body.update(self.kin, self.q, 0)
        self.W_p_des = self.body.frame(q_arm).B_r_EE + self.W_dp_des  # base at the origin

    def advance(self, qd_cmd: np.ndarray, steps: int = 1) -> int:
        """Hold the joint-rate command ``qd_cmd`` (n) [rad/s] for up to ``steps`` steps.

        Returns:
            The steps taken (fewer at the end of the run or when the state is not finite).
        """
        qd = np.asarray(qd_cmd, dtype=float)
        taken = 0
        for _ in range(steps):
            if self.k >= self.n_steps or not np.all(np.isfinite(self.q)):
                break
            k = self.k + 1
            R_l = pin.XYZQUATToSE3(self.q[:7]).rotation.tolist()
            self._f[2:] = self.uav.command(self.q, self.v.tolist(), R_l, self.dt)
            self.q, _ = self._step(k, self.q, self.v, qd.copy(), self._f)
            self.k = k
            taken += 1
        self.body.update(self.kin, self.q, self.k)
        self.kin.v = self.v
        return taken

    @property
    def W_p_EE(self) -> np.ndarray:
        """EE position in W (3) [m]."""
        return self.q[:3] + self.kin.W_R_B @ self.kin.B_r_EE

    @property
    def tilt(self) -> float:
        """Angle of the body z axis from the vertical [rad]."""
        return float(np.arccos(np.clip(self.kin.W_R_B[2, 2], -1.0, 1.0)))
