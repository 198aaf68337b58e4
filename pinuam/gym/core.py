r"""A UAM run that advances one control period at a time (no Gymnasium import).

The loop of :func:`pinuam.simulate` behind a ``step(qd_cmd)`` call, stepped through
:func:`pinuam.sim.loop.start_run` (the compiled loop where it is built): the paper plant
(:class:`~pinuam.sim.plant.PaperPlant`: prescribed joint rates, base by eq. 16), the
trimmed hover PID (eq. 4-5, Table 3) and the body-frame kinematics, at the run's ``dt``.
The IK controller is the agent: :class:`HeldRates` returns the joint rates of its last
action, held over ``frame_skip`` steps. No step of its own is kept here.
"""

from __future__ import annotations

import numpy as np

from ..control.base import IKController
from ..enums import StopReason
from ..kinematics import BodyKinematics, StepKinematics
from ..model import UAM
from ..posture import default_task_axes
from ..sim.loop import RunState, start_run
from ..sim.options import SimOptions
from ..sim.setup import initial_posture, plan_run
from ..trajectories import Trajectory, get_trajectory

__all__ = ["HeldRates", "SteppedRun"]


class HeldRates(IKController):
    """The agent's joint rates (n) [rad/s], held until the next action (the IK of the loop)."""

    name = "held-rates"

    def __init__(self, n_dof: int) -> None:
        self.qd = np.zeros(n_dof)

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """The held rates, whatever the task (the agent tracks it, not the loop)."""
        return self.qd.copy()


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
        self.options = SimOptions(dt=dt, t_max=t_max)
        self.plan = plan_run(uam, self.traj, self.options)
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

    @property
    def k(self) -> int:
        """Steps taken since the reset."""
        return self.state.k

    @property
    def q(self) -> np.ndarray:
        """Configuration now (``[W_p_B, quat xyzw, q_arm]``)."""
        return self.state.q

    @property
    def v(self) -> np.ndarray:
        """Velocity now (LOCAL base twist in B, joint rates)."""
        return self.state.v

    def reset(self, q_arm: np.ndarray | None = None) -> None:
        """Back to hover at ``q_arm`` (default the initial posture), step 0."""
        q_arm = self.q_arm0 if q_arm is None else np.asarray(q_arm, float)
        self.held = HeldRates(self.uam.n_dof)
        self.state: RunState = start_run(
            self.uam, self.traj, self.held, options=self.options, plant="paper", q0=q_arm
        )
        self.kin = StepKinematics(
            uam=self.uam, dt=self.dt, task_rows=self.body.rows, q=self.q, v=self.v
        )
        self.body.update(self.kin, self.q, 0)
        self.W_p_des = self.body.frame(q_arm).B_r_EE + self.W_dp_des  # base at the origin

    def advance(self, qd_cmd: np.ndarray, steps: int = 1) -> int:
        """Hold the joint-rate command ``qd_cmd`` (n) [rad/s] for up to ``steps`` steps.

        Returns:
            The steps taken (fewer at the end of the run, or when it stops: the state is
            not finite or the UAV tilted past the loop's limit).
        """
        self.held.qd = np.array(qd_cmd, dtype=float).reshape(self.uam.n_dof)
        taken = self.state.advance(steps)
        self.body.update(self.kin, self.q, self.k)
        self.kin.v = self.v
        return taken

    @property
    def failed(self) -> bool:
        """The loop stopped the run before its end (diverged, tilted past its limit, ...)."""
        reason = self.state.stop_reason
        return reason is not None and reason not in (StopReason.COMPLETED, StopReason.TIME_CAP)

    @property
    def W_p_EE(self) -> np.ndarray:
        """EE position in W (3) [m]."""
        return self.q[:3] + self.kin.W_R_B @ self.kin.B_r_EE

    @property
    def tilt(self) -> float:
        """Angle of the body z axis from the vertical [rad]."""
        return float(np.arccos(np.clip(self.kin.W_R_B[2, 2], -1.0, 1.0)))
