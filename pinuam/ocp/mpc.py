r"""A receding-horizon controller of the arm: :class:`MPCController`.

Every ``1 / rate`` seconds the controller solves a short-horizon redundancy problem
(:mod:`pinuam.ocp.redundancy`: the paper plant under the hover PID, the joint
accelerations decided, Crocoddyl's FDDP with few iterations) from the measured state,
and between solves it flies the plan as :class:`~pinuam.ocp.tracking.PlanTracking` does:
the EE task closed by eq. 17-18, the plan in the null space,

.. math::

    \dot q_0 = \dot q_{plan}(\tau) + k_q\,(q_{plan}(\tau) - q)

The measured state is ``kin.q``, ``kin.v`` (the state ``k-1``) and the PID integrators.
The controller does not hold the loop's :class:`~pinuam.control.uav.HoverController`;
it recovers its integrators exactly from this step's control wrench ``kin.B_f_ctrl``
(eq. 4-5 solved for the integral, the PID's gains and trim being the run's defaults,
built as :func:`pinuam.simulate` builds them). A run with other PID gains (``gains=``,
``uav=``) must pass the same controller as ``uav=`` here.

Each solve is warm-started from the previous solution shifted by the knots elapsed since
(one knot when ``rate = 1 / knot_dt``), its first state replaced by the measurement
(FDDP closes the gap). Planar paper UAMs only (``UAM.planar``).
"""

from __future__ import annotations

import math
import time
from typing import TYPE_CHECKING, Any

import crocoddyl
import numpy as np

from ..control.base import IKController
from ..control.ik import solve_task
from ..control.uav import HoverController
from ..errors import ControllerError
from ..sim.setup import build_uav
from ..trajectories import Trajectory, get_trajectory
from .planar import PlanarPaperStep, planar_state
from .redundancy import RedundancyWeights, SolverSettings, redundancy_problem

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["MPCController"]


class MPCController(IKController):
    """Receding-horizon redundancy control (module docstring).

    Args:
        trajectory: The run's trajectory (the desired EE path over each horizon).
        horizon: Horizon length [s].
        knot_dt: Time between knots [s] (one plant step per knot).
        rate: Solves per second [Hz]; a whole number of loop steps apart.
        max_iter: FDDP iterations per solve.
        weights: Cost weights (default :class:`~pinuam.ocp.redundancy.RedundancyWeights`
            without the terminal velocity term).
        gain: Feedback ``k_q`` on the planned angles [1/s].
        uav: The run's hover PID when it is not the default (module docstring).
    """

    name = "mpc"

    def __init__(
        self,
        trajectory: str | Trajectory,
        *,
        horizon: float = 0.5,
        knot_dt: float = 0.05,
        rate: float = 20.0,
        max_iter: int = 2,
        weights: RedundancyWeights | None = None,
        gain: float = 5.0,
        uav: HoverController | None = None,
    ) -> None:
        if not (horizon > 0 and knot_dt > 0 and rate > 0 and max_iter >= 1):
            raise ControllerError("MPC: horizon, knot_dt, rate and max_iter must be > 0")
        self.traj = get_trajectory(trajectory)
        self.horizon, self.knot_dt, self.rate = float(horizon), float(knot_dt), float(rate)
        self.n_knots = max(1, int(round(horizon / knot_dt)))
        self.max_iter, self.gain = int(max_iter), float(gain)
        self.weights = weights or RedundancyWeights(terminal_v=0.0)
        self.settings = SolverSettings(knot_dt=self.knot_dt, substeps=1, max_iter=self.max_iter)
        self._uav = uav
        self.solve_times: list[float] = []
        self.iterations: list[int] = []
        self._xs: np.ndarray | None = None
        self._us: np.ndarray | None = None

    def reset(self, kin: StepKinematics) -> None:
        """Build the plant map and the path at the start state; clear the warm start.

        Raises:
            ControllerError: not a planar paper UAM, or a rate that is not a whole number
                of loop steps.
        """
        super().reset(kin)
        uam = kin.uam
        if uam.params is None or not uam.is_planar:
            raise ControllerError(f"MPCController needs a planar paper UAM, not {uam.name}")
        every = 1.0 / (self.rate * kin.dt)
        if abs(every - round(every)) > 1e-6 or round(every) < 1:
            raise ControllerError(f"MPC: 1/rate = {1 / self.rate} s is not a multiple of dt")
        self._every = int(round(every))
        uav = self._uav or build_uav(uam, kin.q, planar=True, trim=None, gains=None, uav=None)
        assert isinstance(uav, HoverController)
        self.step = PlanarPaperStep(uam, uav)
        self._p0 = (kin.q[:3] + kin.W_R_B @ kin.B_r_EE)[[0, 2]]
        self._xs = self._us = None
        self.solve_times, self.iterations = [], []
        self._k_solve = 1

    def measured_state(self, kin: StepKinematics) -> np.ndarray:
        """The planar state ``k-1`` with the PID integrals before this step's advance."""
        st, f = self.step, kin.B_f_ctrl
        y = planar_state(kin.q, kin.v)
        if f is None or kin.k < 1:
            return y
        n, dt = st.n, kin.dt
        phi, vx, vz, wy = y[2], y[3 + n], y[4 + n], y[5 + n]
        ez = y[1] - st.z_ref
        W_zdot = -math.sin(phi) * vx + math.cos(phi) * vz
        kP, kD, kI = st.gz
        int_z = (st.hover - kP * ez - kD * W_zdot - f[2]) / kI if kI else 0.0
        kP, kD, kI = st.gphi
        int_phi = (st.trim - kP * phi - kD * wy - f[4]) / kI if kI else 0.0
        y[-2:] = int_z - ez * dt, int_phi - phi * dt
        return y

    def _warm(self, y0: np.ndarray, shift: int) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """The previous solution shifted by ``shift`` knots, or a zero-acceleration rollout."""
        K, nu = self.n_knots, self.step.nu
        if self._xs is None or self._us is None:
            us = [np.zeros(nu) for _ in range(K)]
            xs = [y0]
            for u in us:
                xs.append(self.step.step(xs[-1], u, self.knot_dt))
            return xs, us
        s = min(shift, K)
        X = np.vstack([self._xs[s:], np.repeat(self._xs[-1:], s, axis=0)])
        U = np.vstack([self._us[s:], np.repeat(self._us[-1:], s, axis=0)])
        X[0] = y0
        return list(X), list(U)

    def solve(self, kin: StepKinematics) -> None:
        """Solve the horizon from the measured state of ``kin`` (the state ``k-1``)."""
        y0 = self.measured_state(kin)
        t0 = (kin.k - 1) * kin.dt
        t = t0 + np.arange(self.n_knots + 1) * self.knot_dt
        dp, _ = self.traj.sample(np.minimum(t, self.traj.duration))
        P_des = self._p0 + dp[:, [0, 2]]
        shift = int(round((kin.k - self._k_solve) * kin.dt / self.knot_dt))
        xs0, us0 = self._warm(y0, shift)
        problem = redundancy_problem(self.step, P_des, y0, self.weights, self.settings)
        solver = crocoddyl.SolverFDDP(problem)
        solver.th_stop = self.settings.threshold
        wall = time.perf_counter()
        solver.solve(xs0, us0, self.max_iter, False)
        self.solve_times.append(time.perf_counter() - wall)
        self.iterations.append(int(solver.iter))
        self._xs, self._us = np.array(solver.xs), np.array(solver.us)
        self._k_solve = kin.k

    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 10 with ``qd0`` from the current plan, re-solved every ``1/rate`` s."""
        if self._xs is None or (kin.k - 1) % self._every == 0:
            self.solve(kin)
        assert self._xs is not None
        n = self.step.n
        tk = np.arange(self.n_knots + 1) * self.knot_dt
        tau = (kin.k - self._k_solve) * kin.dt
        q_plan = [np.interp(tau, tk, c) for c in self._xs[:, 3 : 3 + n].T]
        qd_plan = [np.interp(tau + kin.dt, tk, c) for c in self._xs[:, 6 + n : 6 + 2 * n].T]
        qd0 = np.asarray(qd_plan) + self.gain * (np.asarray(q_plan) - kin.q[7:])
        return solve_task(self.limits, kin, kin.B_J_task, B_v_task, qd0)

    def timing(self) -> dict[str, Any]:
        """Solves, their median and max wall time [s], and whether they fit ``1/rate``."""
        st = np.asarray(self.solve_times)
        if st.size == 0:
            return {"solves": 0}
        return {
            "solves": int(st.size),
            "solve_time_median_s": float(np.median(st)),
            "solve_time_max_s": float(st.max()),
            "budget_s": 1.0 / self.rate,
            "real_time_median": bool(np.median(st) < 1.0 / self.rate),
            "real_time_max": bool(st.max() < 1.0 / self.rate),
            "iterations_mean": float(np.mean(self.iterations)),
        }

    def describe(self) -> dict[str, Any]:
        """The horizon, knots, rate, iterations and gain."""
        return {
            "controller": self.name,
            "horizon_s": self.horizon,
            "knot_dt_s": self.knot_dt,
            "rate_hz": self.rate,
            "max_iter": self.max_iter,
            "gain": self.gain,
        }
