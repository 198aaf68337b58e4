r"""Whole-body MPC at control rate on the full plant: :class:`WholeBodyMPC`.

Every ``1 / rate`` seconds (100 Hz by default) the controller solves the whole-body
problem of :mod:`pinuam.ocp.whole_body` (Crocoddyl's multibody models, analytic
derivatives, Box-FDDP within the rotor and torque limits) over a short horizon from the
measured state, and flies its first knot until the next solve:

* **Horizon and knots** (defaults): 0.5 s in 20 knots, the first ``fine = 0.1`` s in
  knots of ``knot_dt = 10 ms`` (``= 1 / rate``), the rest in knots of ``coarse_dt =
  40 ms``; semi-implicit Euler; at most ``max_iter = 3`` Box-FDDP iterations per solve
  (``th_stop = 1e-12``: the cap decides). A horizon as short as 0.15 s (15 knots of
  10 ms) solved faster but left the slow translation modes to the terminal cost, which
  does not hold them: the planar UAM drifted out of its plane and diverged after 9.9 s
  (``docs/optimal.md``). One problem is built at :meth:`reset` and re-targeted at every
  solve (the EE path over the horizon, the measured start).
* **Warm start**: the previous solution read at the new knot times (its states
  interpolated on the tangent space, its controls those of the knot holding each time),
  its first state replaced by the measurement (Box-FDDP closes the gap); the first solve
  starts from the hover rollout.
* **Between solves** (the loop's rate, the hextilt's 2 kHz): the thrusts of the plan's
  current knot with Box-FDDP's feedback gains on the state error (Crocoddyl's
  ``u = u_k - K_k (x (-) x_plan(t))``, ``x_plan`` interpolated on the tangent space
  between knots), clipped to the limits.
* **To the plant**: the full plant takes the UAV controller's ``[U1, tau]`` (thrust along
  ``z_B`` and body torque) and allocates it to the rotors itself
  (:class:`~pinuam.actuation.Allocator`), so the controller sends the plan's wrench
  ``A T`` without its side force (``f_x, f_y`` in B, which only tilted rotors make; the
  largest dropped is recorded, :meth:`timing`). The arm: the full plant's servos follow
  joint rates, so the IK side (:meth:`joint_velocity`) sends eq. 10 with the plan as the
  null-space motion, ``qd0 = qd_plan(t + dt) + k_q (q_plan(t) - q)`` (the EE task still
  closed by eq. 17-18, as :class:`~pinuam.ocp.mpc.MPCController`); the planned joint
  torques are not sent.
* **Disturbance estimate** (``disturbance_tau = 0.3`` s; ``None`` turns it off): at every
  loop step the base rows of Pinocchio's RNEA at the measured acceleration ``(v - v') / dt``
  minus the rotor wrench of the modelled motor response (the commands through the RotorS
  lag) is the wrench the model does not explain; its force, in W and low-pass filtered, is
  given to the problem at every solve as a uniform field (:meth:`WholeBodyOCP.set_disturbance`).
  Without it the model knows no wind, and the hextilt in a 1 N breeze diverged after 11 s.

Use: ``mpc = WholeBodyMPC(traj)``, then ``pinuam.simulate(uam, traj, mpc, plant="full",
uav=mpc.uav)``. The rotors' first-order lag (RotorS, 1/80 s up, 1/40 s down) is not in
the model: the re-solves absorb it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import crocoddyl
import numpy as np
import pinocchio as pin

from ..actuation.rotors import RotorSet, default_rotors
from ..control.base import IKController
from ..control.ik import solve_task
from ..control.uav import UAVController
from ..errors import ControllerError
from ..trajectories import Trajectory, get_trajectory
from .whole_body import INTEGRATORS, WholeBodyOCP, WholeBodyWeights

if TYPE_CHECKING:
    from ..kinematics import StepKinematics

__all__ = ["MPC_WEIGHTS", "WholeBodyMPC", "WholeBodyMPCUAV"]

#: The MPC's default weights: :class:`WholeBodyWeights` with a lighter terminal velocity
#: (the horizon ends in motion) and the side force the full plant cannot take weighted.
MPC_WEIGHTS = WholeBodyWeights(terminal_v=1.0, side_force=1e4)


class WholeBodyMPCUAV(UAVController):
    """The UAV side of :class:`WholeBodyMPC`: the plan's wrench to the full plant.

    The loop calls :meth:`command` before the IK in every step: the solve happens here
    (when due), :meth:`WholeBodyMPC.joint_velocity` reads the same plan.
    """

    def __init__(self, mpc: WholeBodyMPC) -> None:
        self.mpc = mpc

    def command(
        self, q: np.ndarray, v_l: list[float], R_l: list[list[float]], dt: float
    ) -> tuple[float, float, float, float]:
        """``(U1, tau_x, tau_y, tau_z)`` of the plan at the state ``k-1`` (module docstring)."""
        w = self.mpc.wrench(np.asarray(q), np.asarray(v_l))
        return float(w[2]), float(w[3]), float(w[4]), float(w[5])

    def describe(self) -> dict[str, Any]:
        """The MPC's settings (recorded as ``meta.controller_spec["uav"]``)."""
        return {"uav": "WholeBodyMPCUAV", **self.mpc.describe()}


class WholeBodyMPC(IKController):
    """Receding-horizon whole-body control (module docstring).

    Args:
        trajectory: The run's trajectory (the EE path over each horizon, placed at the
            start EE as :func:`pinuam.simulate` places it).
        rotors: The rotor set of the model; default the robot's (:func:`default_rotors`).
        horizon: Horizon length [s].
        knot_dt: Time between the knots of the first ``fine`` seconds [s].
        fine: The part of the horizon in knots of ``knot_dt`` [s].
        coarse_dt: Time between the later knots [s].
        rate: Solves per second [Hz]; a whole number of loop steps apart.
        max_iter: Box-FDDP iterations per solve (the cap of the real-time budget).
        weights: Cost weights (default :data:`MPC_WEIGHTS`).
        integrator: ``"euler"`` or ``"rk4"``.
        gain: Feedback ``k_q`` of the arm on the planned angles [1/s].
        feedback: Fly Box-FDDP's feedback gains between solves (else the plan's thrusts).
        orientation: EE orientation target (a function of time [s] to a rotation
            matrix), weighted by ``weights.ee_rotation``; default the start orientation.
        disturbance_tau: Time constant [s] of the external-force estimate (module
            docstring); ``None``: no estimate, the model knows no disturbance.

    Raises:
        ControllerError: a non-positive horizon, knot time, rate or iteration cap, or an
            unknown integrator.
    """

    name = "whole-body-mpc"

    def __init__(
        self,
        trajectory: str | Trajectory,
        *,
        rotors: RotorSet | None = None,
        horizon: float = 0.5,
        knot_dt: float = 0.01,
        fine: float = 0.1,
        coarse_dt: float = 0.04,
        rate: float = 100.0,
        max_iter: int = 3,
        weights: WholeBodyWeights | None = None,
        integrator: str = "euler",
        gain: float = 5.0,
        feedback: bool = True,
        orientation: Callable[[float], np.ndarray] | None = None,
        disturbance_tau: float | None = 0.3,
    ) -> None:
        if not (horizon > 0 and knot_dt > 0 and coarse_dt > 0 and rate > 0 and max_iter >= 1):
            raise ControllerError(
                "whole-body MPC: horizon, knot_dt, coarse_dt, rate, max_iter must be > 0"
            )
        if horizon < knot_dt or fine < 0:
            raise ControllerError(
                f"whole-body MPC: horizon {horizon} s < knot_dt {knot_dt} s, or fine < 0"
            )
        if integrator not in INTEGRATORS:
            raise ControllerError(f"whole-body MPC: integrator must be one of {INTEGRATORS}")
        self.traj = get_trajectory(trajectory)
        self.rotors = rotors
        self.horizon, self.knot_dt, self.rate = float(horizon), float(knot_dt), float(rate)
        n_fine = max(1, int(round(min(fine, horizon) / knot_dt)))
        n_coarse = max(0, int(round((horizon - n_fine * knot_dt) / coarse_dt)))
        self.dts = np.array([knot_dt] * n_fine + [coarse_dt] * n_coarse, dtype=float)
        self.fine, self.coarse_dt = n_fine * float(knot_dt), float(coarse_dt)
        self.n_knots = len(self.dts)
        self.max_iter, self.gain, self.feedback = int(max_iter), float(gain), bool(feedback)
        self.weights = weights or MPC_WEIGHTS
        self.integrator = integrator
        self.orientation = orientation
        if disturbance_tau is not None and not disturbance_tau > 0:
            raise ControllerError(f"disturbance_tau must be > 0 s or None, got {disturbance_tau}")
        self.disturbance_tau = disturbance_tau
        self.uav = WholeBodyMPCUAV(self)
        self.solve_times: list[float] = []
        self.cpu_times: list[float] = []
        self.iterations: list[int] = []
        self.saturated: list[bool] = []
        self.side_force: list[float] = []
        self.ocp: WholeBodyOCP | None = None

    # ------------------------------------------------------------------ set-up
    def reset(self, kin: StepKinematics) -> None:
        """Build the problem at the start state, hover the UAV side; clear the warm start.

        Raises:
            ControllerError: no rotor set is known, or a rate that is not a whole number
                of loop steps.
        """
        super().reset(kin)
        uam = kin.uam
        rs = self.rotors or default_rotors(uam)
        if rs is None:
            raise ControllerError(f"whole-body MPC: no rotor layout is known for {uam.name}")
        every = 1.0 / (self.rate * kin.dt)
        if abs(every - round(every)) > 1e-6 or round(every) < 1:
            raise ControllerError(f"MPC: 1/rate = {1 / self.rate} s is not a multiple of dt")
        self._every, self._dt = int(round(every)), float(kin.dt)
        self._step = 0
        self._kin_uam = uam
        x0 = np.concatenate([kin.q, np.zeros(uam.model.nv)])
        ocp = WholeBodyOCP(uam, rs, x0, self.weights, self.dts, None, self.integrator)
        self.ocp, self.rs = ocp, rs
        self.A = rs.allocation_matrix()
        self.solver = crocoddyl.SolverBoxFDDP(ocp.problem)
        self.solver.th_stop = 1e-12
        self._p0, self._R0 = ocp.W_M_EE0.translation.copy(), ocp.W_M_EE0.rotation.copy()
        hover = self.A @ ocp.u_hover[: ocp.r]
        self.uav.hover_thrust = float(hover[2])
        self.uav.tau_trim = (float(hover[3]), float(hover[4]), float(hover[5]))
        self._us = np.repeat(ocp.u_hover[None], self.n_knots, axis=0)
        self._xs = np.array(ocp.rollout(list(self._us)))
        self._K = np.zeros((self.n_knots, ocp.nu, ocp.state.ndx))
        self._have_plan = False
        self._t_solve = 0.0
        self._tol = 1e-6 * np.maximum(1.0, np.abs(ocp.u_ub - ocp.u_lb))
        # the external-force estimate: the base rows of RNEA at the measured acceleration
        # against the rotor wrench of the motors' modelled response (RotorS lag)
        self._data = uam.model.createData()
        self._prev: tuple[np.ndarray, np.ndarray] | None = None
        self._thrust = ocp.u_hover[: ocp.r].copy()
        self._a_up = 1.0 - np.exp(-kin.dt / rs.tau_up)
        self._a_down = 1.0 - np.exp(-kin.dt / rs.tau_down)
        self.W_f_est = np.zeros(3)
        self.W_f_log: list[np.ndarray] = []
        self.solve_times, self.cpu_times, self.iterations = [], [], []
        self.saturated, self.side_force = [], []

    # ------------------------------------------------------------------ the solve
    def _targets(self, t0: float) -> tuple[np.ndarray, np.ndarray | None]:
        """EE position and orientation targets at the knots from ``t0`` [s]."""
        assert self.ocp is not None
        t = t0 + self.ocp.t_knots
        dp, _ = self.traj.sample(np.minimum(t, self.traj.duration))
        R = None
        if self.orientation is not None:
            R = np.array([np.asarray(self.orientation(float(tk)), dtype=float) for tk in t])
        return self._p0 + dp, R

    def solve(self, x: np.ndarray, t0: float) -> None:
        """Solve the horizon from the measured state ``x`` at ``t0`` [s], warm-started."""
        ocp = self.ocp
        assert ocp is not None
        P, R = self._targets(t0)
        dt = t0 - self._t_solve if self._have_plan else 0.0
        X = [x] + [self._plan_at(dt + tk)[1] for tk in ocp.t_knots[1:]]
        U = [self._us[self._plan_at(dt + tk)[0]] for tk in ocp.t_knots[:-1]]
        wall, cpu = time.perf_counter(), time.thread_time()
        ocp.set_targets(P, R)
        ocp.set_x0(x)
        self.solver.solve(X, U, self.max_iter, False)
        self._xs, self._us = np.array(self.solver.xs), np.array(self.solver.us)
        if self.feedback:
            self._K = np.array(self.solver.K)
        self.solve_times.append(time.perf_counter() - wall)
        self.cpu_times.append(time.thread_time() - cpu)
        self.iterations.append(int(self.solver.iter))
        u0 = self._us[0]
        self.saturated.append(
            bool(np.any(u0 <= ocp.u_lb + self._tol) or np.any(u0 >= ocp.u_ub - self._tol))
        )
        self._t_solve, self._have_plan = t0, True

    def _plan_at(self, tau: float) -> tuple[int, np.ndarray]:
        """The knot ``j`` holding ``tau`` [s] after the solve, and the plan's state there."""
        assert self.ocp is not None
        tk = self.ocp.t_knots
        if tau >= tk[-1]:
            return self.n_knots - 1, self._xs[-1]
        j = min(int(np.searchsorted(tk, tau + 1e-12, side="right")) - 1, self.n_knots - 1)
        j = max(j, 0)
        a = min(max((tau - tk[j]) / (tk[j + 1] - tk[j]), 0.0), 1.0)
        st = self.ocp.state
        if a < 1e-12:
            return j, self._xs[j]
        return j, st.integrate(self._xs[j], a * st.diff(self._xs[j], self._xs[j + 1]))

    def _estimate(self, q: np.ndarray, v: np.ndarray) -> None:
        """Update the external-force estimate from the step that reached ``(q, v)``.

        ``f = RNEA(q', v', (v - v') / dt)[:6] - A T`` (the base rows: the wrench on the base
        that the model's inputs do not explain, in B; ``T`` the motors' modelled thrusts),
        rotated to W and low-pass filtered with ``disturbance_tau``.
        """
        if self._prev is not None and self.disturbance_tau is not None:
            q0, v0 = self._prev
            uam = self._kin_uam
            a = (v - v0) / self._dt
            f = pin.rnea(uam.model, self._data, q0, v0, a)[:6] - self.A @ self._thrust
            R = pin.Quaternion(q0[3:7]).toRotationMatrix()
            alpha = min(1.0, self._dt / self.disturbance_tau)
            self.W_f_est += alpha * (R @ f[:3] - self.W_f_est)
        self._prev = (q.copy(), v.copy())

    def wrench(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The base wrench ``A T`` [N, N·m] (B) to fly at the state ``k-1``; solves when due."""
        ocp = self.ocp
        assert ocp is not None, "reset() first: simulate calls it"
        self._step += 1  # the loop calls the UAV side once per step, first: k
        k = self._step
        t = (k - 1) * self._dt
        x = np.concatenate([q, v])
        self._estimate(q, v)
        if not self._have_plan or (k - 1) % self._every == 0:
            if self.disturbance_tau is not None:
                ocp.set_disturbance(self.W_f_est)
                self.W_f_log.append(self.W_f_est.copy())
            self.solve(x, t)
        j, x_plan = self._plan_at(t - self._t_solve)
        u = self._us[j]
        if self.feedback:
            u = np.clip(u - self._K[j] @ ocp.state.diff(x_plan, x), ocp.u_lb, ocp.u_ub)
        T_cmd = u[: ocp.r]
        self._thrust = self._thrust + np.where(T_cmd > self._thrust, self._a_up, self._a_down) * (
            T_cmd - self._thrust
        )
        w = self.A @ T_cmd
        if (k - 1) % self._every == 0:
            self.side_force.append(float(np.hypot(w[0], w[1])))
        return w

    # ------------------------------------------------------------------ the arm
    def joint_velocity(self, kin: StepKinematics, B_v_task: np.ndarray) -> np.ndarray:
        """Eq. 10 with ``qd0`` from the current plan (module docstring)."""
        ocp = self.ocp
        assert ocp is not None
        if not self._have_plan:
            raise ControllerError(
                "WholeBodyMPC flies with its UAV side: simulate(..., uav=mpc.uav)"
            )
        tau = (self._step - 1) * self._dt - self._t_solve
        _, x_now = self._plan_at(tau)
        _, x_next = self._plan_at(tau + kin.dt)
        nq = ocp.nq
        qd0 = x_next[nq + 6 :] + self.gain * (x_now[7:nq] - kin.q[7:])
        return solve_task(self.limits, kin, kin.B_J_task, B_v_task, qd0)

    # ------------------------------------------------------------------ reports
    def timing(self) -> dict[str, Any]:
        """Solves, wall-time percentiles [s], the budget, iterations and saturation.

        ``cpu_*``: the same percentiles of the solving thread's CPU time
        (``time.thread_time``), which a loaded machine does not inflate as it does the
        wall clock (a solve waiting for a core): the estimate of a quiet machine's.
        """
        st, ct = np.asarray(self.solve_times), np.asarray(self.cpu_times)
        if st.size == 0:
            return {"solves": 0}
        budget = 1.0 / self.rate
        return {
            "solves": int(st.size),
            "solve_time_median_s": float(np.median(st)),
            "solve_time_p90_s": float(np.percentile(st, 90)),
            "solve_time_p99_s": float(np.percentile(st, 99)),
            "solve_time_max_s": float(st.max()),
            "cpu_time_median_s": float(np.median(ct)),
            "cpu_time_p99_s": float(np.percentile(ct, 99)),
            "cpu_time_max_s": float(ct.max()),
            "budget_s": budget,
            "over_budget": int(np.sum(st > budget)),
            "iterations_mean": float(np.mean(self.iterations)),
            "iterations_max": int(np.max(self.iterations)),
            "saturated_solves": int(np.sum(self.saturated)),
            "max_dropped_side_force_N": float(max(self.side_force, default=0.0)),
            "final_external_force_estimate_N": self.W_f_est.tolist(),
        }

    def describe(self) -> dict[str, Any]:
        """The horizon, knots, rate, iteration cap, integrator and gain."""
        return {
            "controller": self.name,
            "horizon_s": float(self.dts.sum()),
            "knots": self.n_knots,
            "knot_dt_s": self.knot_dt,
            "fine_s": self.fine,
            "coarse_dt_s": self.coarse_dt,
            "rate_hz": self.rate,
            "max_iter": self.max_iter,
            "integrator": self.integrator,
            "feedback": self.feedback,
            "disturbance_tau_s": self.disturbance_tau,
            "gain": self.gain,
        }
