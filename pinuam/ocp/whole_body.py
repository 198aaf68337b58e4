r"""The whole-body optimum: rotor thrusts and joint torques decided within their limits.

Unlike the redundancy bound (:mod:`pinuam.ocp.redundancy`), no controller of the paper is
kept: the solver decides every input of the full plant's actuators, so its base motion is
a lower estimate of what *any* controller of this hardware can reach.

* **State** (:class:`WholeBodyPlant`): the planar UAM state
  ``y = [x, z, phi, q (n), B_vx, B_vz, B_wy, qd (n)]`` (the layout of
  :class:`~pinuam.ocp.planar.PlanarPaperStep` without the PID integrals; the base twist
  LOCAL, as Pinocchio's free flyer).
* **Control**: ``u = [T_g (g), tau_arm (n)]``: the thrusts of the rotor groups of
  :func:`rotor_pairs` (for the paper's quad X, the front pair and the back pair: rotors
  of a group share a thrust, the only thrusts that keep the side force, roll and yaw
  torques zero, i.e. the UAM in its plane; each rotor's thrust is ``P u``), and the joint
  torques.
* **Dynamics**: Pinocchio's ABA on ``uam.model`` with the rotor wrench
  ``A P T_g`` (:meth:`~pinuam.actuation.rotors.RotorSet.allocation_matrix`, at the base
  origin in B) as the free flyer's generalized force and ``tau_arm`` on the joints,
  semi-implicit Euler (``v += a h``, ``q = q (+) v h``) on knots of ``knot_dt``; the
  dynamics derivatives are forward finite differences (relative step 1e-7).
* **Cost** per knot (times ``knot_dt``): ``w_ee ||p_EE - p_des(t)||^2`` (heavy), the
  base translation ``w_p (dx^2 + dz^2)`` and rotation ``w_R phi^2`` from the start (the
  quantity to minimise), ``w_u ||u - u_hover||^2`` and a state regularisation
  ``w_q ||q - q_0||^2 + w_v ||v||^2``; the terminal knot: the same state terms, unscaled,
  with the velocities weighted ``terminal_v``. Analytic Gauss-Newton cost derivatives.
* **Bounds**: ``thrust_min <= T <= thrust_max`` per rotor (the tightest of a group),
  ``|tau_arm| <= uam.model.effortLimit`` (the URDF's); solved by
  ``crocoddyl.SolverBoxFDDP`` (box-constrained controls in every knot).
* **Warm start**: the hover rollout (group thrusts at the hover allocation, ``tau_arm``
  the gravity compensation), or the null-space run's states at the knots with the hover
  controls (infeasible start, gaps closed by Box-FDDP).

Why not (yet) Crocoddyl's multibody models (``StateMultibody``,
``ActuationModelFloatingBaseThrusters``, ``DifferentialActionModelFreeFwdDynamics``):
they were written when pinuam ran on Pinocchio 4.1, which the ``libcrocoddyl`` 3.2.1
wheel was not built for (its ABA 14.7 off, ``ResidualModelFrameTranslation`` zeros, even
on ``pin.buildSampleModelManipulator()``). pinuam now pins Pinocchio 4.0.x, with which
they agree (:func:`pinuam.extras.crocoddyl_status`, ``docs/optimal.md``); until this
problem moves onto them (issue 21), the dynamics and kinematics are evaluated by this
package's Pinocchio and only the solver is Crocoddyl's.

The result is an ordinary :class:`~pinuam.result.Result` **recorded at the knot rate**
(``meta.dt = knot_dt``; row ``k`` = knot ``k`` and the inputs applied from it, the last
row holding the last control), with the applied wrench as ``U``, the arm's wrench on the
UAV by :func:`~pinuam.dynamics.arm_wrench_series` and ``extras`` ``rotor_thrust``,
``rotor_thrust_cmd`` (the same: the optimum's thrusts are the commands) and
``joint_torque`` like the full plant. The solution is not re-flown through a loop.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any

import crocoddyl
import numpy as np
import pinocchio as pin

from .. import __version__
from ..actuation.rotors import RotorSet, default_rotors
from ..control.uav import HoverController
from ..dynamics import arm_wrench_series
from ..enums import StopReason
from ..errors import ModelError, ParameterError
from ..kinematics import BodyKinematics
from ..model import UAM
from ..result import Result, RunMeta, quat_to_matrix
from ..sim import simulate
from ..sim.setup import build_uav, initial_posture
from ..trajectories import Trajectory, get_trajectory
from ..violations import check_run
from .planar import PlanarPaperStep, check_solver_settings, planar_state, state_from_result

__all__ = [
    "WholeBodyRun",
    "WholeBodySettings",
    "WholeBodyWeights",
    "WholeBodyActionModel",
    "WholeBodyPlant",
    "rotor_pairs",
    "whole_body_optimum",
    "whole_body_problem",
]


@dataclass(frozen=True)
class WholeBodyWeights:
    """Cost weights of the whole-body optimum (module docstring), SI units squared per s.

    Attributes:
        ee: EE position error [1/(m² s)].
        base_translation: Base translation from the start [1/(m² s)].
        base_rotation: Base rotation from the start (``log3``) [1/(rad² s)].
        control: Thrusts and joint torques about the hover [1/(N² s)].
        q_arm: Joint angles about the start [1/(rad² s)].
        v: Every velocity (base twist, joint rates) [s/m²].
        terminal_v: Terminal velocities [s²/m²].
    """

    ee: float = 1e5
    base_translation: float = 1e3
    base_rotation: float = 1e2
    control: float = 1e-3
    q_arm: float = 1e-3
    v: float = 1e-1
    terminal_v: float = 1e2


@dataclass(frozen=True)
class WholeBodySettings:
    """Discretisation and solver settings of the whole-body optimum.

    Attributes:
        knot_dt: Time between knots [s] (10-20 ms).
        max_iter: Box-FDDP iteration cap.
        threshold: Crocoddyl's ``th_stop``: converged when the stopping criterion (the
            squared norm of the control gradient ``Qu`` summed over the knots) is below it.
        warm: ``"hover"`` (a hover rollout) or ``"nullspace"`` (the null-space run's
            states at the knots, hover controls).
    """

    knot_dt: float = 0.02
    max_iter: int = 100
    threshold: float = 1e-6
    warm: str = "hover"

    def __post_init__(self) -> None:
        """Validate: a positive knot step and at least one iteration."""
        check_solver_settings(self.knot_dt, self.max_iter)


@dataclass
class WholeBodyRun:
    """One solved whole-body problem.

    Attributes:
        result: The optimum as a :class:`~pinuam.result.Result` at the knot rate.
        t: Knot times [s]; ``xs``, ``us``: the solver's states and controls.
        iterations, cost, cost0: Box-FDDP iterations, final and warm-start cost.
        converged: Box-FDDP's own flag (stopping criterion below ``threshold``).
        solve_time_s: Wall-clock time of the solve [s].
        rotors: The rotor set; ``settings`` and ``weights`` as given.
    """

    result: Result
    t: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    iterations: int
    cost: float
    cost0: float
    converged: bool
    solve_time_s: float
    rotors: RotorSet
    settings: WholeBodySettings
    weights: WholeBodyWeights
    info: dict[str, Any] = field(default_factory=dict)

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary: metrics, input extremes, the solve, settings and weights."""
        ex = self.result.extras
        return {
            "metrics": self.result.metrics().as_dict(),
            "iterations": self.iterations,
            "cost": self.cost,
            "warm_start_cost": self.cost0,
            "converged": self.converged,
            "solve_time_s": self.solve_time_s,
            "knots": len(self.t) - 1,
            "rotor_thrust_range_N": [
                float(ex["rotor_thrust"].min()),
                float(ex["rotor_thrust"].max()),
            ],
            "max_abs_joint_torque_Nm": float(np.abs(ex["joint_torque"]).max()),
            "settings": asdict(self.settings),
            "weights": asdict(self.weights),
            **self.info,
        }


def rotor_pairs(rotors: RotorSet) -> np.ndarray:
    """The (r, g) map from the planar thrust groups to the rotors' thrusts.

    Rotors with the same vertical force and pitch torque columns share one thrust: the
    only thrusts of a symmetric layout (quad X) that keep the side force, the roll and the
    yaw torques zero, i.e. keep the UAM in its plane.

    Raises:
        ModelError: the grouped rotors do not cancel the out-of-plane wrench.
    """
    A = rotors.allocation_matrix()
    keys = [(round(float(A[2, i]), 9), round(float(A[4, i]), 9)) for i in range(len(rotors))]
    groups = sorted(set(keys))
    P = np.zeros((len(rotors), len(groups)))
    for i, key in enumerate(keys):
        P[i, groups.index(key)] = 1.0
    if not np.allclose((A @ P)[[0, 1, 3, 5]], 0.0, atol=1e-9):
        raise ModelError("the rotor layout cannot keep a planar UAM in its plane")
    return P


class WholeBodyActionModel(crocoddyl.ActionModelAbstract):
    """One knot of the whole-body optimum: ABA under thrusts and torques, and its cost.

    Args:
        plant: The planar maps (:class:`WholeBodyPlant`).
        p_des: Desired EE ``(x, z)`` in W at this knot [m].
        y_ref: The start state (the base and arm references).
        weights: Cost weights; ``knot_dt``: the knot time [s] (0 for the terminal knot).
    """

    def __init__(
        self,
        plant: WholeBodyPlant,
        p_des: np.ndarray,
        y_ref: np.ndarray,
        weights: WholeBodyWeights,
        knot_dt: float,
        fd_eps: float = 1e-7,
    ) -> None:
        crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(plant.nx), plant.nu, 1)
        self.plant, self.p_des, self.y_ref, self.w = plant, np.asarray(p_des, float), y_ref, weights
        self.h, self.eps = float(knot_dt), fd_eps
        self.terminal = knot_dt == 0.0
        self._scale = 1.0 if self.terminal else self.h
        n = plant.n
        self._diag = np.zeros(plant.nx)
        self._diag[0] = self._diag[1] = weights.base_translation
        self._diag[2] = weights.base_rotation
        self._diag[3 : 3 + n] = weights.q_arm
        self._diag[3 + n :] = weights.terminal_v if self.terminal else weights.v
        self.u_lb, self.u_ub = plant.u_lb, plant.u_ub

    def _cost(self, x: np.ndarray, u: np.ndarray | None) -> float:
        p = self.plant.paper.ee(x)[0]
        dx = x - self.y_ref
        c = self.w.ee * np.sum((p - self.p_des) ** 2) + float(self._diag @ (dx * dx))
        if u is not None:
            c += self.w.control * np.sum((u - self.plant.u_hover) ** 2)
        return 0.5 * self._scale * float(c)

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Next state and cost of the knot."""
        if u is None or self.terminal:
            data.xnext[:] = x
            data.cost = self._cost(x, None)
            return
        data.xnext[:] = self.plant.step(x, u, self.h)
        data.cost = self._cost(x, u)

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Finite-difference dynamics derivatives, analytic Gauss-Newton cost derivatives."""
        p, D = self.plant.paper.ee(x)
        npos, s, nx = D.shape[1], self._scale, self.plant.nx
        Lx = self._diag * (x - self.y_ref)
        Lxx = np.diag(self._diag)
        Lx[:npos] += self.w.ee * D.T @ (p - self.p_des)
        Lxx[:npos, :npos] += self.w.ee * D.T @ D
        data.Lx[:] = s * Lx
        data.Lxx[:, :] = s * Lxx
        if u is None or self.terminal:
            return
        data.Lu[:] = s * self.w.control * (u - self.plant.u_hover)
        data.Luu[:, :] = s * self.w.control * np.eye(self.plant.nu)
        f0, step, h = self.plant.step(x, u, self.h), self.plant.step, self.h
        for i in range(nx):
            e = self.eps * max(1.0, abs(x[i]))
            xp = x.copy()
            xp[i] += e
            data.Fx[:, i] = (step(xp, u, h) - f0) / e
        for i in range(self.plant.nu):
            e = self.eps * max(1.0, abs(u[i]))
            up = u.copy()
            up[i] += e
            data.Fu[:, i] = (step(x, up, h) - f0) / e


class WholeBodyPlant:
    """The planar whole-body dynamics: ABA with the rotor wrench, semi-implicit Euler.

    State ``y = [x, z, phi, q (n), B_vx, B_vz, B_wy, qd (n)]`` (the layout of
    :class:`~pinuam.ocp.planar.PlanarPaperStep` without the PID integrals); control
    ``u = [T_g (g), tau_arm (n)]``, the group thrusts of :func:`rotor_pairs`.

    Args:
        uam: A generated planar UAM.
        rotors: Its rotor set.
    """

    def __init__(self, uam: UAM, rotors: RotorSet) -> None:
        if not uam.is_planar:
            raise ModelError(f"{uam.name}: the whole-body optimum needs a planar UAM")
        q0 = uam.configuration(np.zeros(uam.n_dof))
        uav = build_uav(uam, q0, planar=True, trim=None, gains=None, uav=None)
        assert isinstance(uav, HoverController)
        self.paper = PlanarPaperStep(uam, uav)  # its state maps and EE kinematics
        self.uam, self.model, self.data = uam, uam.model, uam.model.createData()
        self.n = n = uam.n_dof
        self.P = rotor_pairs(rotors)
        self.A = rotors.allocation_matrix()
        self.AP = self.A @ self.P
        g = self.P.shape[1]
        self.nx, self.nu = 2 * (3 + n), g + n
        lim = np.asarray(uam.model.effortLimit)[6:]
        grp = self.P.T.astype(bool)
        tmin = np.array([rotors.thrust_min[m].max() for m in grp])
        tmax = np.array([rotors.thrust_max[m].min() for m in grp])
        self.u_lb, self.u_ub = np.concatenate([tmin, -lim]), np.concatenate([tmax, lim])
        self._tau = np.zeros(uam.model.nv)
        self.u_hover = np.zeros(self.nu)

    def hover(self, y: np.ndarray) -> np.ndarray:
        """The control that holds ``y`` at rest (least-squares group thrusts, gravity torques)."""
        q, _ = self.paper.full_state(y)
        gg = pin.computeGeneralizedGravity(self.model, self.data, q)
        T = np.linalg.lstsq(self.AP, gg[:6], rcond=None)[0]
        return np.concatenate([T, gg[6:]])

    def full_input(self, u: np.ndarray) -> np.ndarray:
        """The generalized force ``[A T (6), tau_arm]`` of ``u``."""
        g = self.P.shape[1]
        self._tau[:6] = self.AP @ u[:g]
        self._tau[6:] = u[g:]
        return self._tau

    def step(self, y: np.ndarray, u: np.ndarray, h: float) -> np.ndarray:
        """The state after ``h`` [s]: ``v += ABA(q, v, tau) h``, ``q = q (+) v h``."""
        n = self.n
        q, v = self.paper.full_state(y)
        a = pin.aba(self.model, self.data, q, v, self.full_input(u))
        v = v + a * h
        q = pin.integrate(self.model, q, v * h)
        out = np.empty(self.nx)
        out[:2] = q[0], q[2]
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        d_phi = math.atan2(R[0, 2], R[2, 2]) - y[2]
        out[2] = y[2] + (d_phi + math.pi) % (2 * math.pi) - math.pi
        out[3 : 3 + n] = q[7:]
        out[3 + n : 6 + n] = v[0], v[2], v[4]
        out[6 + n :] = v[6:]
        return out


def whole_body_problem(
    plant: WholeBodyPlant,
    P_des: np.ndarray,
    y0: np.ndarray,
    weights: WholeBodyWeights,
    knot_dt: float,
) -> crocoddyl.ShootingProblem:
    """The bounded shooting problem over the knots of ``P_des`` (K+1, 2) from ``y0``."""
    plant.u_hover = plant.hover(y0)
    running = [WholeBodyActionModel(plant, p, y0, weights, knot_dt) for p in P_des[:-1]]
    terminal = WholeBodyActionModel(plant, P_des[-1], y0, weights, 0.0)
    return crocoddyl.ShootingProblem(np.asarray(y0, float), running, terminal)


def _warm(
    plant: WholeBodyPlant, traj: Trajectory, q_arm0: np.ndarray, t: np.ndarray, how: str
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The warm start at the knots ``t`` (module docstring)."""
    K = len(t) - 1
    y0 = planar_state(plant.uam.configuration(q_arm0), np.zeros(plant.model.nv))[:-2]
    us = [plant.u_hover.copy() for _ in range(K)]
    if how == "hover":
        xs = [y0]
        for u in us:  # the hover rollout (an equilibrium up to round-off)
            xs.append(plant.step(xs[-1], u, float(t[1] - t[0])))
        return xs, us
    ns = simulate(plant.uam, traj, "nullspace", q0=q_arm0, t_max=float(t[-1]))
    X = state_from_result(ns, t)[:, :-2]
    return list(X), us


def whole_body_optimum(
    uam: UAM,
    trajectory: str | Trajectory = "horizontal-line",
    *,
    t_max: float | None = None,
    rotors: RotorSet | None = None,
    q0: np.ndarray | None = None,
    weights: WholeBodyWeights | None = None,
    settings: WholeBodySettings | None = None,
) -> WholeBodyRun:
    """Solve the whole-body optimum of ``uam`` on ``trajectory`` (module docstring).

    Args:
        uam: A generated planar UAM (it flies :func:`~pinuam.actuation.rotors.paper_default`).
        trajectory: A trajectory name or :class:`~pinuam.trajectories.Trajectory`.
        t_max: Time cap [s] (default the trajectory's end).
        rotors: The rotor set; default the model's (:func:`default_rotors`).
        q0: Initial joint angles [rad]; default the loop's initial posture.
        weights: Cost weights (default :class:`WholeBodyWeights`).
        settings: Discretisation and solver settings (default :class:`WholeBodySettings`).

    Raises:
        ParameterError: no rotor set is known, a bad warm start or knot time.
        ModelError: not a planar UAM, or rotors that cannot keep it in its plane.
    """
    w, s = weights or WholeBodyWeights(), settings or WholeBodySettings()
    if s.warm not in ("hover", "nullspace"):
        raise ParameterError(f"warm must be 'hover' or 'nullspace', got {s.warm!r}")
    if not s.knot_dt > 0:
        raise ParameterError(f"knot_dt must be > 0 s, got {s.knot_dt}")
    rs = rotors or default_rotors(uam)
    if rs is None:
        raise ParameterError(f"{uam.name}: no rotor layout is known; give rotors=")
    traj = get_trajectory(trajectory)
    T = float(traj.duration if t_max is None else min(t_max, traj.duration))
    K = max(1, int(round(T / s.knot_dt)))
    t = np.arange(K + 1) * s.knot_dt
    q_arm0 = initial_posture(uam, q0, True, (0, 2))
    plant = WholeBodyPlant(uam, rs)
    y0 = planar_state(uam.configuration(q_arm0), np.zeros(uam.model.nv))[:-2]
    p0 = plant.paper.ee(y0)[0]
    P_des = p0 + traj.sample(t)[0][:, [0, 2]]
    problem = whole_body_problem(plant, P_des, y0, w, s.knot_dt)
    xs0, us0 = _warm(plant, traj, q_arm0, t, s.warm)
    solver = crocoddyl.SolverBoxFDDP(problem)
    solver.th_stop = s.threshold
    cost0 = float(problem.calc(xs0, us0))
    wall = time.perf_counter()
    converged = bool(solver.solve(xs0, us0, s.max_iter, s.warm == "hover"))
    wall = time.perf_counter() - wall
    xs, us = np.array(solver.xs), np.array(solver.us)
    result = _result(plant, traj, rs, t, xs, us, P_des, s, wall)
    return WholeBodyRun(
        result, t, xs, us, int(solver.iter), float(solver.cost), cost0, converged, wall, rs, s, w
    )


def _result(
    plant: WholeBodyPlant,
    traj: Trajectory,
    rs: RotorSet,
    t: np.ndarray,
    xs: np.ndarray,
    us: np.ndarray,
    P_des: np.ndarray,
    s: WholeBodySettings,
    wall: float,
) -> Result:
    """The solution as a :class:`Result` at the knot rate (module docstring)."""
    uam, model, data = plant.uam, plant.model, plant.data
    N, g = len(t), plant.P.shape[1]
    U_all = np.vstack([us, us[-1:]])  # the last row holds the last control
    thrust = U_all[:, :g] @ plant.P.T
    F = thrust @ plant.A.T  # the applied wrench at the base origin, in B
    Q = np.empty((N, model.nq))
    V = np.empty((N, model.nv))
    acc = np.empty((N, model.nv))
    ee = np.zeros((N, 3))
    body = BodyKinematics(uam, (0, 2))
    p_G = np.empty((N, 3))
    for k in range(N):
        Q[k], V[k] = plant.paper.full_state(xs[k])
        acc[k] = pin.aba(model, data, Q[k], V[k], plant.full_input(U_all[k]))
        ee[k, [0, 2]] = plant.paper.ee(xs[k])[0]
        p_G[k] = body.frame(Q[k, 7:]).B_p_G
    ee[:, 1] = Q[:, 1] + (ee[0, 1] - Q[0, 1])  # planar: the EE keeps its y offset
    W_p_des = np.column_stack([P_des[:, 0], ee[:, 1], P_des[:, 1]])
    R = quat_to_matrix(Q[:, 3:7])
    meta = RunMeta(
        model=uam.spec(),
        controller="whole-body-optimum",
        controller_spec={"controller": "whole-body-optimum", "settings": asdict(s)},
        trajectory=traj.name,
        trajectory_spec=traj.describe(),
        stages=tuple((a, min(b, float(t[-1]))) for a, b in traj.stages() if a < t[-1]),
        plant="whole-body-ocp",
        plant_spec={"rotors": rs.to_dict(), "knot_dt_s": s.knot_dt, "integrator": "Euler"},
        dt=s.knot_dt,
        q0=tuple(float(x) for x in Q[0, 7:]),
        pinuam_version=__version__,
    )
    done = float(t[-1]) >= traj.duration - 1e-9
    arm = U_all[:, g:]
    res = Result(
        t=t.copy(),
        W_p_B=Q[:, :3].copy(),
        W_quat_B=Q[:, 3:7].copy(),
        B_nu_B=V[:, :6].copy(),
        B_a_B=acc[:, :6].copy(),
        q=Q[:, 7:].copy(),
        qd=V[:, 6:].copy(),
        W_p_EE=ee,
        W_p_EE_des=W_p_des,
        U=F[:, 2:].copy(),
        B_w_arm=arm_wrench_series(uam, R, V[:, :6], acc[:, :6], F),
        B_p_G=p_G,
        stop_reason=StopReason.COMPLETED if done else StopReason.TIME_CAP,
        meta=meta,
        wall_time_s=wall,
        extras={
            "rotor_thrust": thrust,
            "rotor_thrust_cmd": thrust.copy(),
            "joint_torque": arm.copy(),
            "a": acc,
        },
    )
    res.violations = check_run(res, uam, rotors=rs)
    return res
