r"""The whole-body optimum: rotor thrusts and joint torques decided within their limits.

Unlike the redundancy plan (:mod:`pinuam.ocp.redundancy`), no controller of the paper is
kept: the solver decides every input of the full plant's actuators. The problem runs on
Crocoddyl's own multibody models, every derivative analytic (Crocoddyl's, from
Pinocchio's ABA and kinematics derivatives), for every UAM with rotors (the generated
planar UAMs, ``hextilt_flying_arm_5``, ``borinot_flying_arm_2``, composed robots):

* **State**: ``crocoddyl.StateMultibody`` of ``uam.model``, ``x = [q (nq), v (nv)]``
  (Pinocchio's free flyer: the base pose in W, the LOCAL base twist in B, then the arm).
* **Control**: ``u = [T (r), tau_arm (n)]``, one thrust per rotor and the joint torques.
* **Actuation** (:func:`thrusters`): ``crocoddyl.ActuationModelFloatingBaseThrusters``,
  one ``crocoddyl.Thruster`` per rotor at ``SE3(R_i, p_i)`` with ``R_i e_z = a_i``, the
  torque coefficient ``k_i`` and the type ``CW`` for spin ``+1`` (Crocoddyl's ``CW`` adds
  ``+ctorque a_i``, checked by ``tests/test_ocp.py``), so the base wrench is
  :meth:`~pinuam.actuation.rotors.RotorSet.allocation_matrix` ``A T``; the model passes
  the remaining controls through as the joint torques (``tau = [A T, tau_arm]``).
* **Dynamics**: ``crocoddyl.DifferentialActionModelFreeFwdDynamics`` (ABA, gravity
  inside), integrated by ``crocoddyl.IntegratedActionModelEuler`` (semi-implicit:
  ``v' = v + a h``, ``q' = q (+) v' h``; Crocoddyl docs, ``IntegratedActionModelEuler``)
  or ``IntegratedActionModelRK`` (RK4) on knots of ``knot_dt``.
* **Cost** per knot (Crocoddyl integrates it: times ``knot_dt``; each term is
  ``w/2 ||r||^2``, Crocoddyl's quadratic activation):

  - ``ee``: ``ResidualModelFrameTranslation``, ``W_p_EE - W_p_des(t)``;
  - ``ee_rotation`` (when its weight is > 0): ``ResidualModelFrameRotation``,
    ``log3(W_R_des(t)^T W_R_EE)`` (in the EE frame) through an
    ``ActivationModelWeightedQuad`` with ``ee_rotation_axes``: all three axes, or a
    subset (``(0, 0, 1)``: the EE's own z axis only);
  - ``base_translation``, ``base_rotation``: ``ResidualModelFrameTranslation`` and
    ``ResidualModelFrameRotation`` of the root joint from the start pose (the base motion
    to minimise);
  - ``state``: ``ResidualModelState`` (Pinocchio's ``difference``), weights 0 on the
    base pose, ``q_arm`` on the joints from the start, ``v`` on every velocity;
  - ``control``: ``ResidualModelControl`` about the hover control, ``control`` on the
    thrusts, ``torque`` on the joint torques;
  - ``side_force`` (when its weight is > 0 and the rotors are tilted):
    :class:`SideForceResidual`, the rotors' force across ``z_B``, ``S A T`` (linear in
    ``u``; the one residual coded here, in Python).

  The terminal knot: the same state terms, unscaled, with the velocities weighted
  ``terminal_v``.
* **Bounds**: ``thrust_min <= T_i <= thrust_max`` per rotor, ``|tau_arm| <=
  uam.model.effortLimit`` (the URDF's); ``crocoddyl.SolverBoxFDDP`` keeps every knot's
  control in the box (Marti-Saumell et al. 2020, "Squash-Box Feasibility Driven
  Differential Dynamic Programming", IROS).
* **Warm start**: the hover rollout (thrusts ``A^+ g_b``, joint torques the gravity
  compensation: an equilibrium, so a feasible start) or the null-space run's states at
  the knots with the hover controls (infeasible start, gaps closed by Box-FDDP).

The result is an ordinary :class:`~pinuam.result.Result` **recorded at the knot rate**
(``meta.dt = knot_dt``; row ``k`` = knot ``k`` and the inputs applied from it, the last
row holding the last control), with the applied wrench as ``U``, the arm's wrench on the
UAV by :func:`~pinuam.dynamics.arm_wrench_series` and ``extras`` ``rotor_thrust``,
``rotor_thrust_cmd`` (the same: the optimum's thrusts are the commands) and
``joint_torque`` like the full plant. The solution is not re-flown through a loop
(:class:`~pinuam.ocp.whole_body_mpc.WholeBodyMPC` flies it, re-solved, on the full plant).

Before issue 21 this problem ran on a custom ``ActionModelAbstract`` with finite-difference
dynamics (Crocoddyl's wheel computed with another Pinocchio); that model is kept as the
test oracle (``tests/wb_oracle.py``), and the planar optima of both agree.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import crocoddyl
import numpy as np
import pinocchio as pin

from .. import __version__
from ..actuation.rotors import RotorSet, default_rotors
from ..dynamics import arm_wrench_series
from ..enums import StopReason
from ..errors import ModelError, ParameterError
from ..kinematics import BodyKinematics
from ..model import UAM
from ..result import Result, RunMeta, quat_to_matrix
from ..robots import spec_of
from ..sim import simulate
from ..sim.setup import initial_posture
from ..trajectories import Trajectory, get_trajectory
from ..violations import check_run
from .planar import check_solver_settings

__all__ = [
    "INTEGRATORS",
    "SideForceResidual",
    "WholeBodyOCP",
    "WholeBodyRun",
    "WholeBodySettings",
    "WholeBodyWeights",
    "hover_control",
    "task_axes_of",
    "thrusters",
    "whole_body_optimum",
    "whole_body_problem",
]

#: The integrators of the knots: Crocoddyl's semi-implicit Euler, or RK4.
INTEGRATORS = ("euler", "rk4")

#: A joint torque limit above this [N·m] is taken as "no limit" (URDFs without efforts).
_NO_LIMIT = 1e6


@dataclass(frozen=True)
class WholeBodyWeights:
    """Cost weights of the whole-body optimum (module docstring), SI units squared per s.

    Attributes:
        ee: EE position error [1/(m² s)].
        base_translation: Base translation from the start [1/(m² s)].
        base_rotation: Base rotation from the start (``log3``) [1/(rad² s)].
        control: Rotor thrusts about the hover [1/(N² s)].
        q_arm: Joint angles about the start [1/(rad² s)].
        v: Every velocity (base twist, joint rates) [s/m²].
        terminal_v: Terminal velocities [s²/m²].
        torque: Joint torques about the gravity compensation [1/(N² m² s)].
        ee_rotation: EE orientation error (``log3`` in the EE frame) [1/(rad² s)]; 0 (the
            default) leaves the orientation free.
        ee_rotation_axes: Relative weight of each EE axis of the orientation error (3):
            ``(1, 1, 1)`` the full orientation, ``(0, 0, 1)`` the rotation about the
            EE's z axis only, ``(1, 1, 0)`` its z axis's direction only.

    Raises:
        ParameterError: a negative or non-finite weight, or ``ee_rotation_axes`` not 3.
    """

    ee: float = 1e5
    base_translation: float = 1e3
    base_rotation: float = 1e2
    control: float = 1e-3
    q_arm: float = 1e-3
    v: float = 1e-1
    terminal_v: float = 1e2
    torque: float = 1e-3
    ee_rotation: float = 0.0
    ee_rotation_axes: tuple[float, float, float] = (1.0, 1.0, 1.0)
    side_force: float = 0.0

    def __post_init__(self) -> None:
        """Validate: finite non-negative weights, three axis weights."""
        for name, value in asdict(self).items():
            values = value if name == "ee_rotation_axes" else [value]
            for v in values:
                if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                    raise ParameterError(f"weight {name} must be finite and >= 0, got {value!r}")
        if len(self.ee_rotation_axes) != 3:
            raise ParameterError(
                f"ee_rotation_axes must have 3 weights (x, y, z of the EE frame), "
                f"got {self.ee_rotation_axes!r}"
            )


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
        integrator: ``"euler"`` (Crocoddyl's semi-implicit Euler) or ``"rk4"``.
    """

    knot_dt: float = 0.02
    max_iter: int = 100
    threshold: float = 1e-6
    warm: str = "hover"
    integrator: str = "euler"

    def __post_init__(self) -> None:
        """Validate: a positive knot step, at least one iteration, known names."""
        check_solver_settings(self.knot_dt, self.max_iter)
        if self.warm not in ("hover", "nullspace"):
            raise ParameterError(f"warm must be 'hover' or 'nullspace', got {self.warm!r}")
        if self.integrator not in INTEGRATORS:
            raise ParameterError(
                f"integrator must be one of {', '.join(INTEGRATORS)}, got {self.integrator!r}"
            )


@dataclass
class WholeBodyRun:
    """One solved whole-body problem.

    Attributes:
        result: The optimum as a :class:`~pinuam.result.Result` at the knot rate.
        t: Knot times [s]; ``xs``, ``us``: the solver's states ``[q, v]`` and controls
            ``[T, tau_arm]``.
        iterations, cost, cost0: Box-FDDP iterations, final and warm-start cost.
        converged: Box-FDDP's own flag (stopping criterion below ``threshold``).
        solve_time_s: Wall-clock time of the solve [s].
        rotors: The rotor set; ``settings`` and ``weights`` as given.
        ocp: The problem (:class:`WholeBodyOCP`).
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
    ocp: WholeBodyOCP | None = None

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
            "max_ee_rotation_error_rad": float(np.max(self.info.get("ee_rotation_error_rad", 0))),
            "settings": asdict(self.settings),
            "weights": asdict(self.weights),
            **{k: v for k, v in self.info.items() if k != "ee_rotation_error_rad"},
        }


def thrusters(rotors: RotorSet) -> list[crocoddyl.Thruster]:
    r"""Crocoddyl's thrusters of ``rotors`` (module docstring), in the rotors' order.

    Thruster ``i`` sits at ``SE3(R_i, p_i)`` in the root joint's frame (B), ``R_i`` the
    shortest rotation taking ``e_z`` to the axis ``a_i``; ``ctorque = k_i`` with the type
    ``CW`` for ``spin = +1`` and ``CCW`` for ``-1`` (Crocoddyl's ``CW`` adds ``+ctorque
    a_i`` to the torque, its ``CCW`` ``-ctorque a_i``: our :math:`s_i k_i a_i`);
    ``min_thrust``, ``max_thrust`` the rotor's limits [N].
    """
    out = []
    ez = np.array([0.0, 0.0, 1.0])
    for r in rotors.rotors:
        R = pin.Quaternion.FromTwoVectors(ez, np.asarray(r.axis_B)).toRotationMatrix()
        kind = crocoddyl.ThrusterType.CW if r.spin > 0 else crocoddyl.ThrusterType.CCW
        M = pin.SE3(R, np.array(r.position_B, dtype=float))
        out.append(crocoddyl.Thruster(M, float(r.k_torque), kind, r.thrust_min, r.thrust_max))
    return out


def task_axes_of(uam: UAM) -> tuple[int, ...]:
    """The EE task axes of ``uam``: its robot spec's, ``(0, 2)`` if planar, else all three."""
    spec = spec_of(uam)
    if spec is not None:
        return spec.task_axes
    return (0, 2) if uam.is_planar else (0, 1, 2)


def hover_control(uam: UAM, rotors: RotorSet, q: np.ndarray) -> np.ndarray:
    """The control ``[T, tau_arm]`` that holds ``q`` at rest: ``A^+ g_b`` and ``g_arm``.

    ``g = computeGeneralizedGravity(q)`` (Pinocchio); the thrusts are the minimum-norm
    solution of ``A T = g_b`` (exact for every layout here: the gravity wrench of a level
    base is a vertical force and a torque, which any of them can make).

    Raises:
        ModelError: the rotors cannot make the gravity wrench, or the hover thrusts lie
            outside their limits.
    """
    data = uam.model.createData()
    g = pin.computeGeneralizedGravity(uam.model, data, np.asarray(q, dtype=float))
    A = rotors.allocation_matrix()
    T = np.linalg.lstsq(A, g[:6], rcond=None)[0]
    if not np.allclose(A @ T, g[:6], atol=1e-8 * max(1.0, float(np.abs(g[:6]).max()))):
        raise ModelError(f"{uam.name}: the rotors cannot make the hover wrench at this posture")
    if np.any(T < rotors.thrust_min - 1e-9) or np.any(T > rotors.thrust_max + 1e-9):
        raise ModelError(
            f"{uam.name}: the hover thrusts {np.round(T, 3).tolist()} N lie outside the "
            f"rotor limits"
        )
    return np.concatenate([T, g[6:]])


class SideForceResidual(crocoddyl.ResidualModelAbstract):
    """``r = [f_x, f_y]`` of the rotor wrench ``A T`` in B [N]: linear in ``u``, ``R_u = S A``.

    Args:
        state: The multibody state; ``A``: the (6, r) allocation matrix; ``nu``: controls.
    """

    def __init__(self, state: Any, A: np.ndarray, nu: int) -> None:
        crocoddyl.ResidualModelAbstract.__init__(self, state, 2, nu, False, False, True)
        self.Ru = np.zeros((2, nu))
        self.Ru[:, : A.shape[1]] = A[:2]

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """``r = S A T``."""
        if u is not None:
            data.r[:] = self.Ru @ u

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """``R_u = S A`` (constant), ``R_x = 0``."""
        data.Ru[:, :] = self.Ru


class WholeBodyOCP:
    """The whole-body shooting problem on Crocoddyl's models (module docstring).

    Built once for ``n_knots`` knots; :meth:`set_targets` moves the EE references (the
    MPC re-uses one problem, re-targeted at every solve).

    Args:
        uam: A UAM with a free-flyer base.
        rotors: Its rotor set.
        x0: The start state ``[q, v]`` (the base and arm references, the hover control).
        weights: Cost weights.
        knot_dt: Time between knots [s], or one duration per running knot (a grid
            that coarsens along the horizon, as the MPC's).
        n_knots: Number of running knots ``K`` (with a single ``knot_dt``).
        integrator: ``"euler"`` or ``"rk4"``.
        constraints: Also state the control bounds as Crocoddyl constraints
            (``ConstraintModelResidual`` of ``ResidualModelControl`` in each running knot's
            ``ConstraintModelManager``), for a constrained solver such as mim-solvers'
            ``SolverCSQP``; Box-FDDP reads the box ``u_lb``, ``u_ub`` either way.
    """

    def __init__(
        self,
        uam: UAM,
        rotors: RotorSet,
        x0: np.ndarray,
        weights: WholeBodyWeights,
        knot_dt: float | Sequence[float] | np.ndarray,
        n_knots: int | None = None,
        integrator: str = "euler",
        constraints: bool = False,
    ) -> None:
        model = uam.model
        self.constraints = bool(constraints)
        if model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ModelError(f"{uam.name}: the whole-body problem needs a free-flyer base")
        if integrator not in INTEGRATORS:
            raise ParameterError(f"integrator must be one of {', '.join(INTEGRATORS)}")
        self.uam, self.rotors, self.weights = uam, rotors, weights
        if isinstance(knot_dt, (int, float)):
            if n_knots is None:
                raise ParameterError("n_knots is needed with a single knot_dt")
            dts = np.full(int(n_knots), float(knot_dt))
        else:
            dts = np.asarray(knot_dt, dtype=float)
        if dts.ndim != 1 or dts.size < 1 or not np.all(np.isfinite(dts) & (dts > 0)):
            raise ParameterError(f"knot durations must be > 0 s, got {knot_dt!r}")
        self.dts = dts
        self.t_knots = np.concatenate([[0.0], np.cumsum(dts)])
        self.knot_dt, self.n_knots, self.integrator = float(dts[0]), len(dts), integrator
        # a private copy: the MPC moves its gravity (set_disturbance), never uam.model's
        self.model = pin.Model(model)
        self._g0 = np.array(model.gravity.linear, dtype=float)
        self.state = crocoddyl.StateMultibody(self.model)
        self.actuation = crocoddyl.ActuationModelFloatingBaseThrusters(
            self.state, thrusters(rotors)
        )
        self.nq, self.nv, self.r, self.n = model.nq, model.nv, len(rotors), uam.n_dof
        self.nu = self.actuation.nu
        if self.nu != self.r + self.n:
            raise ModelError(f"{uam.name}: actuation has {self.nu} controls, not r + n")
        lim = np.minimum(np.asarray(model.effortLimit, dtype=float)[6:], _NO_LIMIT)
        self.u_lb = np.concatenate([rotors.thrust_min, -lim])
        self.u_ub = np.concatenate([rotors.thrust_max, lim])
        self.x0 = np.asarray(x0, dtype=float).copy()
        q0 = self.x0[: self.nq]
        self.u_hover = hover_control(uam, rotors, q0)
        data = model.createData()
        pin.framesForwardKinematics(model, data, q0)
        self.ee_id = uam.ee_frame_id
        self.base_id = model.getFrameId("root_joint")
        self.W_M_B0 = data.oMf[self.base_id].copy()
        self.W_M_EE0 = data.oMf[self.ee_id].copy()
        self._ee: list[Any] = []
        self._rot: list[Any] = []
        self._py: list[Any] = []
        self.boxes: list[Any] = []  # the constraints (constraints=True), one per running knot
        running = [self._knot(False, float(h)) for h in self.dts]
        terminal = self._knot(True, 0.0)
        self.problem = crocoddyl.ShootingProblem(self.x0.copy(), running, terminal)

    def _knot(self, terminal: bool, h: float) -> Any:
        """One knot's integrated action model (the terminal one without control cost)."""
        st, nu, w = self.state, self.nu, self.weights
        costs = crocoddyl.CostModelSum(st, nu)
        ee = crocoddyl.ResidualModelFrameTranslation(
            st, self.ee_id, self.W_M_EE0.translation.copy(), nu
        )
        costs.addCost("ee", crocoddyl.CostModelResidual(st, ee), w.ee)
        self._ee.append(ee)
        if w.ee_rotation > 0:
            rot = crocoddyl.ResidualModelFrameRotation(
                st, self.ee_id, self.W_M_EE0.rotation.copy(), nu
            )
            act = crocoddyl.ActivationModelWeightedQuad(np.asarray(w.ee_rotation_axes, float))
            costs.addCost("ee_rotation", crocoddyl.CostModelResidual(st, act, rot), w.ee_rotation)
            self._rot.append(rot)
        B0 = self.W_M_B0
        bt = crocoddyl.ResidualModelFrameTranslation(st, self.base_id, B0.translation.copy(), nu)
        costs.addCost("base_translation", crocoddyl.CostModelResidual(st, bt), w.base_translation)
        br = crocoddyl.ResidualModelFrameRotation(st, self.base_id, B0.rotation.copy(), nu)
        costs.addCost("base_rotation", crocoddyl.CostModelResidual(st, br), w.base_rotation)
        wx = np.zeros(2 * self.nv)
        wx[6 : self.nv] = w.q_arm
        wx[self.nv :] = w.terminal_v if terminal else w.v
        x_ref = self.x0.copy()
        x_ref[self.nq :] = 0.0
        xr = crocoddyl.ResidualModelState(st, x_ref, nu)
        act_x = crocoddyl.ActivationModelWeightedQuad(wx)
        costs.addCost("state", crocoddyl.CostModelResidual(st, act_x, xr), 1.0)
        if not terminal:
            wu = np.concatenate([np.full(self.r, w.control), np.full(self.n, w.torque)])
            ur = crocoddyl.ResidualModelControl(st, self.u_hover.copy())
            act_u = crocoddyl.ActivationModelWeightedQuad(wu)
            costs.addCost("control", crocoddyl.CostModelResidual(st, act_u, ur), 1.0)
            A = self.rotors.allocation_matrix()
            if w.side_force > 0 and np.abs(A[:2]).max() > 1e-12:
                sf = SideForceResidual(st, A, nu)
                self._py.append(sf)  # Crocoddyl holds it; keep the Python object alive
                costs.addCost("side_force", crocoddyl.CostModelResidual(st, sf), w.side_force)
        if self.constraints and not terminal:
            cons = crocoddyl.ConstraintModelManager(st, nu)
            ub = crocoddyl.ResidualModelControl(st, nu)
            box = crocoddyl.ConstraintModelResidual(st, ub, self.u_lb.copy(), self.u_ub.copy())
            cons.addConstraint("control_box", box)
            self.boxes.append(box)
            dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(st, self.actuation, costs, cons)
        else:
            dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(st, self.actuation, costs)
        dam.u_lb, dam.u_ub = self.u_lb.copy(), self.u_ub.copy()
        if self.integrator == "rk4":
            iam = crocoddyl.IntegratedActionModelRK(dam, crocoddyl.RKType.four, h)
        else:
            iam = crocoddyl.IntegratedActionModelEuler(dam, h)
        iam.u_lb, iam.u_ub = self.u_lb.copy(), self.u_ub.copy()
        return iam

    def set_targets(self, W_p_des: np.ndarray, W_R_des: np.ndarray | None = None) -> None:
        """The EE position (K+1, 3) [m] and, when weighted, orientation (K+1, 3, 3) targets."""
        W_p_des = np.asarray(W_p_des, dtype=float)
        if W_p_des.shape != (self.n_knots + 1, 3):
            raise ParameterError(
                f"W_p_des must be ({self.n_knots + 1}, 3), one row per knot; got {W_p_des.shape}"
            )
        for res, p in zip(self._ee, W_p_des, strict=True):
            res.reference = p
        if W_R_des is not None and self._rot:
            for res, R in zip(self._rot, np.asarray(W_R_des, dtype=float), strict=True):
                res.reference = R

    def set_disturbance(self, W_f: np.ndarray) -> None:
        """A constant external force on the UAM [N] (W), as a uniform field ``W_f / m_T``.

        Crocoddyl's free forward dynamics take no external wrench; the force is added to
        gravity (the problem's private model), which is exact for the total force and the
        CoM motion and leaves out its torque about the CoM (a wind on the UAV body, whose
        centre is near the CoM).
        """
        self.model.gravity.linear = self._g0 + np.asarray(W_f, dtype=float) / self.uam.m_total

    def set_x0(self, x0: np.ndarray) -> None:
        """The initial state of the problem (the MPC's measurement)."""
        self.problem.x0 = np.asarray(x0, dtype=float)

    def rollout(self, us: list[np.ndarray]) -> list[np.ndarray]:
        """The states of ``us`` from the problem's ``x0`` (Crocoddyl's rollout)."""
        return list(self.problem.rollout(us))

    def acceleration(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """``ABA(q, v, [A T, tau_arm])`` [Pinocchio LOCAL] of a state and control."""
        model = self.uam.model
        data = model.createData()
        tau = np.concatenate([self.rotors.allocation_matrix() @ u[: self.r], u[self.r :]])
        return np.array(pin.aba(model, data, x[: self.nq], x[self.nq :], tau))


def whole_body_problem(
    uam: UAM,
    rotors: RotorSet,
    W_p_des: np.ndarray,
    x0: np.ndarray,
    weights: WholeBodyWeights,
    knot_dt: float,
    *,
    W_R_des: np.ndarray | None = None,
    integrator: str = "euler",
) -> crocoddyl.ShootingProblem:
    """The bounded shooting problem over the knots of ``W_p_des`` (K+1, 3) from ``x0``.

    Args:
        uam: A UAM with a free-flyer base.
        rotors: Its rotor set.
        W_p_des: EE position targets at the knots [m].
        x0: Start state ``[q, v]``.
        weights: Cost weights.
        knot_dt: Time between knots [s].
        W_R_des: EE orientation targets (K+1, 3, 3) (used when ``weights.ee_rotation > 0``;
            default the start orientation).
        integrator: ``"euler"`` or ``"rk4"``.
    """
    ocp = WholeBodyOCP(uam, rotors, x0, weights, knot_dt, len(W_p_des) - 1, integrator)
    ocp.set_targets(W_p_des, W_R_des)
    return ocp.problem


def _rotation_targets(
    orientation: Callable[[float], np.ndarray] | np.ndarray | None, t: np.ndarray, R0: np.ndarray
) -> np.ndarray:
    """``W_R_EE_des`` at the knots: a function of time, an array, or the start orientation."""
    if orientation is None:
        return np.repeat(R0[None], len(t), axis=0)
    if callable(orientation):
        return np.array([np.asarray(orientation(float(tk)), dtype=float) for tk in t])
    R = np.asarray(orientation, dtype=float)
    if R.shape != (len(t), 3, 3):
        raise ParameterError(
            f"orientation must be (knots = {len(t)}, 3, 3) or a function of t, got {R.shape}"
        )
    return R


def whole_body_optimum(
    uam: UAM,
    trajectory: str | Trajectory = "horizontal-line",
    *,
    t_max: float | None = None,
    rotors: RotorSet | None = None,
    q0: np.ndarray | None = None,
    weights: WholeBodyWeights | None = None,
    settings: WholeBodySettings | None = None,
    orientation: Callable[[float], np.ndarray] | np.ndarray | None = None,
) -> WholeBodyRun:
    """Solve the whole-body optimum of ``uam`` on ``trajectory`` (module docstring).

    Args:
        uam: A UAM with rotors (generated planar UAMs fly
            :func:`~pinuam.actuation.rotors.paper_default`; the example-robot-data robots
            their own layouts).
        trajectory: A trajectory name or :class:`~pinuam.trajectories.Trajectory`, placed
            at the start EE (as :func:`pinuam.simulate` does).
        t_max: Time cap [s] (default the trajectory's end).
        rotors: The rotor set; default the model's (:func:`default_rotors`).
        q0: Initial joint angles [rad]; default the loop's initial posture.
        weights: Cost weights (default :class:`WholeBodyWeights`).
        settings: Discretisation and solver settings (default :class:`WholeBodySettings`).
        orientation: EE orientation target ``W_R_EE_des``: a function of time [s] giving a
            rotation matrix, or one per knot (K+1, 3, 3); default the start orientation.
            Weighted by ``weights.ee_rotation`` (0: free).

    Raises:
        ParameterError: no rotor set is known, a bad time cap or orientation target.
        ModelError: the hover is out of the rotors' reach.
    """
    w, s = weights or WholeBodyWeights(), settings or WholeBodySettings()
    if not isinstance(w, WholeBodyWeights) or not isinstance(s, WholeBodySettings):
        raise ParameterError("weights and settings must be WholeBodyWeights, WholeBodySettings")
    rs = rotors or default_rotors(uam)
    if rs is None:
        raise ParameterError(f"{uam.name}: no rotor layout is known; give rotors=")
    if t_max is not None and not (math.isfinite(t_max) and t_max > 0):
        raise ParameterError(f"t_max must be > 0 s, got {t_max}")
    traj = get_trajectory(trajectory)
    T = float(traj.duration if t_max is None else min(t_max, traj.duration))
    K = max(1, int(round(T / s.knot_dt)))
    t = np.arange(K + 1) * s.knot_dt
    if orientation is not None and not callable(orientation):
        if np.shape(orientation) != (K + 1, 3, 3):
            raise ParameterError(
                f"orientation must be (knots = {K + 1}, 3, 3) or a function of t, "
                f"got {np.shape(orientation)}"
            )
    axes = task_axes_of(uam)
    q_arm0 = initial_posture(uam, q0, uam.is_planar, axes)
    x0 = np.concatenate([uam.configuration(q_arm0), np.zeros(uam.model.nv)])
    ocp = WholeBodyOCP(uam, rs, x0, w, s.knot_dt, K, s.integrator)
    W_p_des = ocp.W_M_EE0.translation + traj.sample(t)[0]
    W_R_des = _rotation_targets(orientation, t, ocp.W_M_EE0.rotation)
    ocp.set_targets(W_p_des, W_R_des)
    us0 = [ocp.u_hover.copy() for _ in range(K)]
    if s.warm == "hover":
        xs0 = ocp.rollout(us0)
    else:
        ns = simulate(uam, traj, "nullspace", q0=q_arm0, t_max=float(t[-1]))
        xs0 = list(_states_of(ns, t))
        xs0[0] = x0
    solver = crocoddyl.SolverBoxFDDP(ocp.problem)
    solver.th_stop = s.threshold
    cost0 = float(ocp.problem.calc(xs0, us0))
    wall = time.perf_counter()
    converged = bool(solver.solve(xs0, us0, s.max_iter, s.warm == "hover"))
    wall = time.perf_counter() - wall
    xs, us = np.array(solver.xs), np.array(solver.us)
    result, rot_err = _result(ocp, traj, t, xs, us, W_p_des, W_R_des, s, wall, axes)
    return WholeBodyRun(
        result, t, xs, us, int(solver.iter), float(solver.cost), cost0, converged, wall, rs,
        s, w, {"ee_rotation_error_rad": rot_err}, ocp,
    )  # fmt: skip


def _states_of(res: Result, t: np.ndarray) -> np.ndarray:
    """States ``[q, v]`` of a run at the times ``t`` (the nearest rows)."""
    rows = np.clip(np.rint(t / res.dt).astype(int), 0, len(res.t) - 1)
    return np.column_stack(
        [res.W_p_B[rows], res.W_quat_B[rows], res.q[rows], res.B_nu_B[rows], res.qd[rows]]
    )


def ee_rotation_error(uam: UAM, Q: np.ndarray, W_R_des: np.ndarray) -> np.ndarray:
    """``||log3(W_R_des^T W_R_EE(q))||`` [rad] of each configuration row of ``Q``."""
    model, data = uam.model, uam.model.createData()
    out = np.empty(len(Q))
    for k, q in enumerate(Q):
        pin.framesForwardKinematics(model, data, q)
        out[k] = np.linalg.norm(pin.log3(W_R_des[k].T @ data.oMf[uam.ee_frame_id].rotation))
    return out


def _result(
    ocp: WholeBodyOCP,
    traj: Trajectory,
    t: np.ndarray,
    xs: np.ndarray,
    us: np.ndarray,
    W_p_des: np.ndarray,
    W_R_des: np.ndarray,
    s: WholeBodySettings,
    wall: float,
    axes: tuple[int, ...],
) -> tuple[Result, np.ndarray]:
    """The solution as a :class:`Result` at the knot rate (module docstring)."""
    uam, rs = ocp.uam, ocp.rotors
    model, data = uam.model, uam.model.createData()
    N, r, nq = len(t), ocp.r, ocp.nq
    U_all = np.vstack([us, us[-1:]])  # the last row holds the last control
    thrust = U_all[:, :r]
    F = thrust @ rs.allocation_matrix().T  # the applied wrench at the base origin, in B
    Q, V = xs[:, :nq].copy(), xs[:, nq:].copy()
    acc = np.array([ocp.acceleration(xs[k], U_all[k]) for k in range(N)])
    ee = np.empty((N, 3))
    body = BodyKinematics(uam, axes)
    p_G = np.empty((N, 3))
    for k in range(N):
        pin.framesForwardKinematics(model, data, Q[k])
        ee[k] = data.oMf[ocp.ee_id].translation
        p_G[k] = body.frame(Q[k, 7:]).B_p_G
    R = quat_to_matrix(Q[:, 3:7])
    meta = RunMeta(
        model=uam.spec(),
        controller="whole-body-optimum",
        controller_spec={"controller": "whole-body-optimum", "settings": asdict(s)},
        trajectory=traj.name,
        trajectory_spec=traj.describe(),
        stages=tuple((a, min(b, float(t[-1]))) for a, b in traj.stages() if a < t[-1]),
        plant="whole-body-ocp",
        plant_spec={
            "rotors": rs.to_dict(),
            "knot_dt_s": s.knot_dt,
            "integrator": s.integrator,
            "models": "crocoddyl DifferentialActionModelFreeFwdDynamics + "
            "ActuationModelFloatingBaseThrusters",
        },
        dt=s.knot_dt,
        q0=tuple(float(x) for x in Q[0, 7:]),
        pinuam_version=__version__,
    )
    done = float(t[-1]) >= traj.duration - 1e-9
    res = Result(
        t=t.copy(),
        W_p_B=Q[:, :3].copy(),
        W_quat_B=Q[:, 3:7].copy(),
        B_nu_B=V[:, :6].copy(),
        B_a_B=acc[:, :6].copy(),
        q=Q[:, 7:].copy(),
        qd=V[:, 6:].copy(),
        W_p_EE=ee,
        W_p_EE_des=np.asarray(W_p_des, dtype=float).copy(),
        U=F[:, 2:].copy(),
        B_w_arm=arm_wrench_series(uam, R, V[:, :6], acc[:, :6], F),
        B_p_G=p_G,
        stop_reason=StopReason.COMPLETED if done else StopReason.TIME_CAP,
        meta=meta,
        wall_time_s=wall,
        extras={
            "rotor_thrust": thrust.copy(),
            "rotor_thrust_cmd": thrust.copy(),
            "joint_torque": U_all[:, r:].copy(),
            "a": acc,
        },
    )
    res.violations = check_run(res, uam, rotors=rs)
    return res, ee_rotation_error(uam, Q, W_R_des)
