r"""The redundancy plan: the best arm motion FDDP finds for a UAV that keeps its controller.

The UAV is flown by the paper's hover PID (eq. 4-5, Table 3) under the paper plant
(prescribed joints, base by eq. 16); only the arm's motion is decided. The optimal
control problem, solved by Crocoddyl's FDDP from the null-space run:

.. math::

    \min_{\ddot q_{0..K-1}} \sum_i \Delta t \Big(
        \tfrac{w_{ee}}{2} \|p_{EE}(y_i) - p_{des}(t_i)\|^2
        + \tfrac{w_x}{2} x_i^2 + \tfrac{w_z}{2} z_i^2 + \tfrac{w_\phi}{2} \phi_i^2
        + \tfrac{w_{\dot q}}{2} \|\dot q_i\|^2 + \tfrac{w_{\ddot q}}{2} \|\ddot q_i\|^2
    \Big) + \ell_K(y_K)

subject to ``y_{i+1} = f(y_i, qdd_i)``: :class:`~pinuam.ocp.planar.PlanarPaperStep`, the
paper plant with the PID integrators in the state, on knots of ``knot_dt`` (``substeps``
plant steps per knot). The dynamics derivatives are forward finite differences of that
map (no analytic derivatives of eq. 16 with the PID are coded); the cost derivatives are
analytic, with the Gauss-Newton Hessian of the EE and state residuals.

The plan is then flown by the true loop at the paper's 2 ms
(:class:`~pinuam.ocp.tracking.PlanTracking`: the task closed by eq. 17-18, the plan in
the null space), so the result is an ordinary :class:`~pinuam.result.Result`, and its
figures (the flown run's, not the knots') are the ones to quote.

**What it is, and is not.** FDDP is a local method on a non-convex problem: the result
is *the best plan FDDP found* from the null-space warm start, a local optimum when
:attr:`OCPRun.converged` (FDDP's stopping criterion met) and merely the last iterate when
not. It is not a bound on what any arm motion can reach: another start may find a
better one. Compare a controller to it as "achieves X % of the reduction of the best
plan found". The default iteration cap (:class:`SolverSettings`, 250) converges on the
6 trajectory/DOF pairs of the paper's 12 cases (at most 208 iterations, measured,
``docs/optimal.md``); a run that stops at the cap says "not converged".
"""

from __future__ import annotations

import time
import warnings
from dataclasses import asdict, dataclass, field
from typing import Any

import crocoddyl
import numpy as np

from ..control.uav import HoverController
from ..errors import ParameterError
from ..model import UAM
from ..result import Result
from ..sim import simulate
from ..sim.setup import build_uav
from ..trajectories import Trajectory, get_trajectory
from .planar import PlanarPaperStep, check_solver_settings, state_from_result
from .tracking import PlanTracking

__all__ = [
    "OCPRun",
    "RedundancyActionModel",
    "RedundancyWeights",
    "SolverSettings",
    "redundancy_bound",
    "redundancy_plan",
    "redundancy_problem",
]


@dataclass(frozen=True)
class RedundancyWeights:
    """Cost weights of the redundancy plan (module docstring), SI units squared.

    Attributes:
        ee: EE position error [1/(m² s)].
        x: Base horizontal translation [1/(m² s)].
        z: Base altitude change [1/(m² s)].
        phi: Base pitch [1/(rad² s)].
        qd: Joint rates (effort) [s/rad²].
        qdd: Joint accelerations (effort) [s³/rad²].
        terminal_v: Terminal base and joint velocities [s²/m²].
    """

    ee: float = 1e6
    x: float = 1e4
    z: float = 1e3
    phi: float = 1e3
    qd: float = 1e-2
    qdd: float = 1e-3
    terminal_v: float = 1e2


@dataclass(frozen=True)
class SolverSettings:
    """How the problems are discretised and solved.

    Attributes:
        knot_dt: Time between knots [s].
        substeps: Plant steps per knot (``knot_dt / substeps`` each).
        max_iter: FDDP iteration cap (250: enough for every paper case to converge).
        threshold: Stop when the expected improvement is below this (Crocoddyl's
            ``th_stop``).
        fd_eps: Relative step of the finite-difference derivatives.
        gain: Null-space feedback of the flown plan on the planned angles [1/s].
    """

    knot_dt: float = 0.02
    substeps: int = 1
    max_iter: int = 250
    threshold: float = 1e-7
    fd_eps: float = 1e-7
    gain: float = 5.0

    def __post_init__(self) -> None:
        """Validate: a positive knot step and at least one iteration."""
        check_solver_settings(self.knot_dt, self.max_iter)


@dataclass
class OCPRun:
    """One solved problem and its flown run: the best plan FDDP found (a local optimum).

    Attributes:
        result: The plan flown by the paper's loop (:class:`~pinuam.result.Result`):
            the figures to quote.
        warm: The run the solver started from (the null-space controller's).
        t: Knot times [s]; ``xs``, ``us``: the optimal states and controls.
        iterations: FDDP iterations; ``cost``: final cost; ``cost0``: the warm start's.
        converged: FDDP's own convergence flag (expected improvement below threshold):
            a local optimum; ``False``: stopped at the iteration cap, "not converged".
        solve_time_s: Wall-clock time of the solve [s].
        settings: The solver settings; ``weights``: the cost weights.
    """

    result: Result
    warm: Result
    t: np.ndarray
    xs: np.ndarray
    us: np.ndarray
    iterations: int
    cost: float
    cost0: float
    converged: bool
    solve_time_s: float
    settings: SolverSettings
    weights: Any
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def status(self) -> str:
        """``"converged"`` (a local optimum) or ``"not converged"`` (stopped at the cap)."""
        return "converged" if self.converged else "not converged"

    def reduction_share(self, other: Result, reference: Result) -> float:
        """The share of this plan's base-translation reduction that ``other`` achieves.

        ``(ref - other) / (ref - plan)`` of the max base translation (flown runs), with
        ``reference`` the run both reduce from (the pseudoinverse's): 1.0 = as good as the
        best plan found.
        """
        ref = reference.metrics().max_translation_m
        plan = self.result.metrics().max_translation_m
        return (ref - other.metrics().max_translation_m) / (ref - plan)

    def describe(self) -> dict[str, Any]:
        """A JSON-ready summary: metrics of both runs, the solve, settings and weights."""
        return {
            "what": "the best plan FDDP found (a local optimum when converged), flown",
            "status": self.status,
            "metrics": self.result.metrics().as_dict(),
            "warm_start_metrics": self.warm.metrics().as_dict(),
            "iterations": self.iterations,
            "cost": self.cost,
            "warm_start_cost": self.cost0,
            "converged": self.converged,
            "solve_time_s": self.solve_time_s,
            "knots": len(self.t) - 1,
            "settings": asdict(self.settings),
            "weights": asdict(self.weights),
            **self.info,
        }


class RedundancyActionModel(crocoddyl.ActionModelAbstract):
    """One knot of the redundancy plan: the paper plant under the PID, and its cost.

    Args:
        step: The plant map.
        p_des: Desired EE ``(x, z)`` in W at this knot (2) [m].
        weights: Cost weights.
        settings: Knot time, substeps and finite-difference step.
        terminal: The last knot (no control, no dynamics, terminal velocity cost).
    """

    def __init__(
        self,
        step: PlanarPaperStep,
        p_des: np.ndarray,
        weights: RedundancyWeights,
        settings: SolverSettings,
        terminal: bool = False,
    ) -> None:
        crocoddyl.ActionModelAbstract.__init__(self, crocoddyl.StateVector(step.nx), step.nu, 1)
        self.step, self.p_des, self.w, self.s = step, np.asarray(p_des, float), weights, settings
        self.terminal = terminal
        self.h = settings.knot_dt / settings.substeps
        n = step.n
        self._iqd = slice(6 + n, 6 + 2 * n)
        self._iv = slice(3 + n, 6 + 2 * n)
        self._scale = 1.0 if terminal else settings.knot_dt

    def _next(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        y = x
        for _ in range(self.s.substeps):
            y = self.step.step(y, u, self.h)
        return y

    def _cost(self, x: np.ndarray, u: np.ndarray | None) -> float:
        w, p = self.w, self.step.ee(x)[0]
        c = w.ee * np.sum((p - self.p_des) ** 2) + w.x * x[0] ** 2 + w.z * x[1] ** 2
        c += w.phi * x[2] ** 2 + w.qd * np.sum(x[self._iqd] ** 2)
        if u is not None:
            c += w.qdd * np.sum(u**2)
        if self.terminal:
            c += w.terminal_v * np.sum(x[self._iv] ** 2)
        return 0.5 * self._scale * float(c)

    def calc(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Next state and cost of the knot."""
        if u is None or self.terminal:
            data.xnext[:] = x
            data.cost = self._cost(x, None)
            return
        data.xnext[:] = self._next(x, u)
        data.cost = self._cost(x, u)

    def calcDiff(self, data: Any, x: np.ndarray, u: np.ndarray | None = None) -> None:
        """Finite-difference dynamics derivatives, analytic Gauss-Newton cost derivatives."""
        self._cost_diff(data, x, u)
        if u is None or self.terminal:
            return
        f0 = self._next(x, u)
        nx, eps = self.step.nx, self.s.fd_eps
        Fx = np.empty((nx, nx))
        for i in range(nx):
            e = eps * max(1.0, abs(x[i]))
            xp = x.copy()
            xp[i] += e
            Fx[:, i] = (self._next(xp, u) - f0) / e
        Fu = np.empty((nx, self.step.nu))
        for i in range(self.step.nu):
            e = eps * max(1.0, abs(u[i]))
            up = u.copy()
            up[i] += e
            Fu[:, i] = (self._next(x, up) - f0) / e
        data.Fx[:, :] = Fx
        data.Fu[:, :] = Fu

    def _cost_diff(self, data: Any, x: np.ndarray, u: np.ndarray | None) -> None:
        w, s, nx = self.w, self._scale, self.step.nx
        p, D = self.step.ee(x)
        r = p - self.p_des
        npos = D.shape[1]
        Lx = np.zeros(nx)
        Lxx = np.zeros((nx, nx))
        Lx[:npos] = w.ee * D.T @ r
        Lxx[:npos, :npos] = w.ee * D.T @ D
        for i, wi in ((0, w.x), (1, w.z), (2, w.phi)):
            Lx[i] += wi * x[i]
            Lxx[i, i] += wi
        diag = np.zeros(nx)
        diag[self._iqd] += w.qd
        if self.terminal:
            diag[self._iv] += w.terminal_v
        Lx += diag * x
        Lxx[np.diag_indices(nx)] += diag
        data.Lx[:] = s * Lx
        data.Lxx[:, :] = s * Lxx
        if u is not None and not self.terminal:
            data.Lu[:] = s * w.qdd * u
            data.Luu[:, :] = s * w.qdd * np.eye(self.step.nu)


def redundancy_problem(
    step: PlanarPaperStep,
    P_des: np.ndarray,
    x0: np.ndarray,
    weights: RedundancyWeights,
    settings: SolverSettings,
) -> crocoddyl.ShootingProblem:
    """The shooting problem over the knots of ``P_des`` (K+1, 2), from ``x0``."""
    running = [RedundancyActionModel(step, p, weights, settings) for p in P_des[:-1]]
    terminal = RedundancyActionModel(step, P_des[-1], weights, settings, terminal=True)
    return crocoddyl.ShootingProblem(np.asarray(x0, float), running, terminal)


def _warm_start(
    warm: Result, t: np.ndarray, z_ref: float, n: int
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """States at the knots and joint accelerations between them, from a paper-plant run."""
    X = state_from_result(warm, t, z_ref=z_ref)
    qd = X[:, 6 + n : 6 + 2 * n]
    U = np.diff(qd, axis=0) / np.diff(t)[:, None]
    return list(X), list(U)


def redundancy_plan(
    uam: UAM,
    trajectory: str | Trajectory = "horizontal-line",
    *,
    t_max: float | None = None,
    weights: RedundancyWeights | None = None,
    settings: SolverSettings | None = None,
    warm: Result | None = None,
) -> OCPRun:
    """The best redundancy plan FDDP finds for ``uam`` on ``trajectory``, flown (module docstring).

    A local optimum when ``converged`` (check it, or :attr:`OCPRun.status`), never a bound.

    Args:
        uam: A planar UAM (the paper's arms).
        trajectory: A trajectory name or :class:`~pinuam.trajectories.Trajectory`.
        t_max: Simulated-time cap [s] (default the trajectory's end).
        weights: Cost weights (default :class:`RedundancyWeights`).
        settings: Discretisation and solver settings (default :class:`SolverSettings`).
        warm: The warm start; default the null-space controller's run (k0 = 2e3).

    Raises:
        ParameterError: the warm start is not a completed paper-plant run.
    """
    weights = weights or RedundancyWeights()
    s = settings or SolverSettings()
    traj = get_trajectory(trajectory)
    if warm is None:
        warm = simulate(uam, traj, "nullspace", t_max=t_max)
    if str(warm.meta.plant) != "paper" or str(warm.stop_reason) not in ("completed", "time_cap"):
        raise ParameterError(
            "the warm start must be a run of the paper plant that completed or reached t_max"
        )
    q0 = uam.configuration(warm.q[0])
    uav = build_uav(uam, q0, planar=True, trim=None, gains=None, uav=None)
    assert isinstance(uav, HoverController)
    step = PlanarPaperStep(uam, uav)
    K = int(round(float(warm.t[-1]) / s.knot_dt))
    t = np.arange(K + 1) * s.knot_dt
    P_des = np.column_stack([np.interp(t, warm.t, warm.W_p_EE_des[:, i]) for i in (0, 2)])
    xs0, us0 = _warm_start(warm, t, uav.z_ref, uam.n_dof)
    problem = redundancy_problem(step, P_des, xs0[0], weights, s)
    solver = crocoddyl.SolverFDDP(problem)
    solver.th_stop = s.threshold
    cost0 = float(problem.calc(xs0, us0))
    wall = time.perf_counter()
    converged = bool(solver.solve(xs0, us0, s.max_iter, False))
    wall = time.perf_counter() - wall
    xs, us = np.array(solver.xs), np.array(solver.us)
    n = uam.n_dof
    plan = PlanTracking(
        t, xs[:, 3 : 3 + n], xs[:, 6 + n : 6 + 2 * n], gain=s.gain, name="redundancy-plan"
    )
    result = simulate(uam, traj, plan, q0=warm.q[0], t_max=float(warm.t[-1]))
    return OCPRun(
        result,
        warm,
        t,
        xs,
        us,
        int(solver.iter),
        float(solver.cost),
        cost0,
        converged,
        wall,
        s,
        weights,
    )


def redundancy_bound(*args: Any, **kwargs: Any) -> OCPRun:
    """Deprecated alias of :func:`redundancy_plan` (the result is no bound: issue 19).

    Emits :class:`DeprecationWarning`; the arguments and the result are
    :func:`redundancy_plan`'s.
    """
    warnings.warn(
        "redundancy_bound is deprecated: the result is the best plan FDDP found (a local "
        "optimum), not a bound; call pinuam.ocp.redundancy_plan",
        DeprecationWarning,
        stacklevel=2,
    )
    return redundancy_plan(*args, **kwargs)
