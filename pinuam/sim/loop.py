r"""The simulation loop of Section 3.2 (steps 1-5), as a short orchestrator.

At every step ``k`` (``t_k = k dt``), from the state ``k-1``:

1. the secondary objective's gradient at ``q_{k-1}`` gives ``qd0`` (eq. 11);
2. the desired inertial EE velocity becomes the velocity relative to the base, in body
   axes (eq. 17, :mod:`pinuam.sim.step`);
3. the IK (eq. 18) with the body-frame Jacobian ``J_{k-1}`` gives ``qd_k``;
4. the hover PID gives ``U1, U2`` from the state ``k-1`` (eq. 4-5), the control part of
   ``F_b`` (eq. 19). Step 4 depends on the state ``k-1`` only, so the loop runs it
   before the IK and hands its wrench to controllers that predict the base
   (``kin.B_f_ctrl``);
5. the plant advances the state (:class:`~pinuam.sim.plant.PaperPlant`: eq. 16/20 and
   semi-implicit Euler, with the joints integrated from ``qd_k``).

The base twist is kept in the LOCAL frame (Pinocchio's free flyer); the inertial
quantities of the paper are recovered in :class:`~pinuam.result.Result`. Body-frame
kinematics come from :class:`~pinuam.kinematics.BodyKinematics`; the base pose enters
through its rotation ``R`` alone. The start is a trimmed hover.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import __version__
from ..control.base import IKController, Objective
from ..control.uav import UAVController
from ..enums import Engine, GradientMode, PlantKind, StopReason
from ..errors import ParameterError, RunInterrupted, StopSimulation
from ..kinematics import BodyKinematics, StepKinematics
from ..model import UAM
from ..params import HoverGains, check_joint_angles, check_run_memory
from ..result import Result, RunMeta
from ..trajectories import Trajectory, get_trajectory
from ..violations import check_run
from . import fast
from .options import SimOptions, StopCriteria
from .plant import Plant
from .plants import make_plant
from .recorder import Recorder
from .setup import (
    RunPlan,
    build_controller,
    build_uav,
    check_redundancy,
    check_task_rank,
    check_uam,
    initial_posture,
    plan_run,
    run_columns,
)
from .step import Eq17Fn, StopChecks, make_eq17

__all__ = ["RunSpec", "RunState", "simulate", "simulate_batch", "simulate_runs", "start_run"]


@dataclass
class _Run:
    """The parts of one run that the loop drives (built by :func:`simulate`)."""

    plan: RunPlan
    body: BodyKinematics
    kin: StepKinematics
    ctrl: IKController
    uav: UAVController
    plant: Plant
    rec: Recorder
    eq17: Eq17Fn | None  # None for a run the compiled loop takes
    stops: StopChecks
    W_p_des: np.ndarray
    W_v_des: np.ndarray


def _loop(run: _Run, q: np.ndarray) -> tuple[StopReason, int]:
    """Steps 1..N of Section 3.2 from ``q`` at rest; returns the stop reason and the last row."""
    reason, last = _steps(run, q, run.kin.v, 1, run.plan.n_steps)
    assert reason is not None
    return reason, last


def _steps(
    run: _Run, q: np.ndarray, v: np.ndarray, first: int, until: int
) -> tuple[StopReason | None, int]:
    """Steps ``first..until`` of Section 3.2 from the state ``(q, v)`` of row ``first - 1``.

    ``v`` is the true velocity, advanced in place by the plant. Returns the stop reason
    and the last row, or ``(None, until)`` when the run goes on past ``until``.
    """
    observe = run.plant.observe if run.plant.adds_noise else None
    update, plant_step = run.body.updater(), run.plant.stepper()
    kin, ctrl, uav, rec = run.kin, run.ctrl, run.uav, run.rec
    eq17, stops, dt, rows = run.eq17, run.stops, run.plan.dt, run.body.rows
    assert eq17 is not None
    Q, V, A, F, EE, PG = rec.Q, rec.V, rec.B_a_B, rec.B_f_ctrl, rec.B_r_EE, rec.B_p_G
    f_ctrl = kin.B_f_ctrl
    assert f_ctrl is not None
    check_speed, thresholds, cos_tilt = stops.check_speed, stops.thresholds, stops.cos_tilt
    k = first - 1
    try:
        for k in range(first, min(until, run.plan.n_steps) + 1):
            # what the controllers see: the state, or with the plant's sensor noise
            q_obs, v_obs = (q, v) if observe is None else observe(q, v)
            update(kin, q_obs, k)  # kinematics of the state k-1, in B
            kin.v = v_obs
            EE[k - 1] = kin.B_r_EE
            PG[k - 1] = kin.B_p_G
            R_l = kin.W_R_B.tolist()
            if not R_l[2][2] > cos_tilt:  # tilted past the limit, or a non-finite state
                return StopReason.DIVERGED, k - 1
            if thresholds and (reason := stops.before_step(kin, R_l, k - 1)) is not None:
                return reason, k - 1
            v_l = v_obs.tolist()
            B_v_e = eq17(k, kin, R_l, v_l)  # step 2: eq. 17
            # step 4 (state k-1 only, so it may come first): hover PID, eq. 4-5 -> eq. 19
            f_ctrl[2:] = uav.command(q_obs, v_l, R_l, dt)
            try:  # steps 1 and 3: IK (eq. 18) with J_{k-1} and qd0 at q_{k-1}
                qd = ctrl.joint_velocity(kin, B_v_e[rows])
                q, a_b = plant_step(k, q, v, qd, f_ctrl)  # step 5
            except StopSimulation as stop:
                return StopReason(stop.reason), k - 1
            Q[k] = q
            V[k] = v
            A[k] = a_b
            F[k] = f_ctrl
            if check_speed and stops.joint_speed_exceeded(qd):
                return StopReason.JOINT_SPEED, k
    except KeyboardInterrupt:  # Ctrl-C: rows before k are whole
        return StopReason.INTERRUPTED, max(first - 1, k - 1)
    if until < run.plan.n_steps:
        return None, until
    last = run.plan.n_steps
    x, y = Q[last, 3], Q[last, 4]  # the final state passes the same tilt check (R_22)
    ok = np.all(np.isfinite(Q[last])) and 1.0 - 2.0 * (x * x + y * y) > cos_tilt
    return (run.plan.end_reason if ok else StopReason.DIVERGED), last


def _options(options: SimOptions | None, given: dict[str, Any]) -> SimOptions:
    """``options``, or the options made from the keyword arguments (not both)."""
    given = {k: v for k, v in given.items() if v is not None}
    if options is None:
        return SimOptions(**given)
    if not isinstance(options, SimOptions):
        raise ParameterError(f"options must be a SimOptions, got {type(options).__name__}")
    if given:
        raise ParameterError(
            f"{', '.join(sorted(given))} given beside options=; put them in the SimOptions"
        )
    return options


def simulate(
    uam: UAM,
    trajectory: str | Trajectory = "horizontal-line",
    controller: str | IKController = "nullspace",
    *,
    options: SimOptions | None = None,
    plant: Plant | str | None = None,
    q0: ArrayLike | None = None,
    k0: float | None = None,
    objective: Objective | None = None,
    gradient: str | GradientMode | None = None,
    gains: HoverGains | None = None,
    uav: UAVController | str | None = None,
    dt: float | None = None,
    t_max: float | None = None,
    stop: StopCriteria | None = None,
    eq17: str | None = None,
    ee_gain: float | None = None,
    planar: bool | None = None,
    task_axes: tuple[int, ...] | None = None,
    trim: bool | None = None,
    engine: str | Engine | None = None,
    joint_friction: bool | None = None,
    integrator: str | None = None,
    joint_stops: bool | None = None,
    servo_friction_ff: bool | None = None,
) -> Result:
    """Run the Section 3.2 loop for one trajectory and return the :class:`Result`.

    Args:
        uam: The aerial manipulator.
        trajectory: A name (``horizontal-line``, ``tilted-line``, ``circle``) or a
            :class:`~pinuam.trajectories.Trajectory`; it is placed at the initial EE.
        controller: A name (``pseudoinverse``, eq. 9; ``nullspace``, eq. 10-11;
            ``generalized-jacobian[-nullspace]``) or an :class:`IKController`.
        options: The run's :class:`SimOptions`; or give its fields (``dt``, ``t_max``,
            ``stop``, ``eq17``, ``ee_gain``, ``planar``, ``task_axes``, ``trim``) as
            keywords, documented there.
        plant: What advances the state: ``"paper"`` (default, :class:`PaperPlant`),
            ``"full"`` (:class:`~pinuam.sim.full_plant.FullPlant`) or a :class:`Plant`.
        q0: Initial joint angles [rad]; default the paper's posture or a balanced one.
        k0: Null-space weight of eq. 11 for a controller given by name (paper: 2e3).
        objective: Secondary objective for a named controller (default eq. 13's CoG).
        gradient: ``"analytic"`` or ``"finite-difference"`` (eq. 15), default objective.
        gains: Hover PID gains; default :func:`~pinuam.sim.setup.default_gains` (Table 3,
            re-derived for a robot it cannot hold). Refused where the SE(3)
            controller flies (a 3D robot on the full plant) unless ``uav="hover-pid"``.
        uav: ``"hover-pid"`` (the hover PID, also on the full plant), ``"se3"`` (the full
            plant's SE(3) controller, 3D robots) or a UAV controller of your own, used
            as given (not reset); default the plant's. Recorded in
            ``meta.controller_spec["uav"]`` with its gains.
        dt: See :class:`SimOptions` (as are the next seven).
        t_max: Simulated-time cap [s].
        stop: Early-stop thresholds.
        eq17: Variant of eq. 17.
        ee_gain: EE position feedback [1/s].
        planar: The planar problem.
        task_axes: Axes of the EE task.
        trim: Trimmed hover start.
        engine: ``"auto"``, ``"python"`` or ``"compiled"`` (:class:`SimOptions`).
        joint_friction: Full plant: the URDF damping and friction (default on).
        integrator: Full plant: ``"euler"`` (default) or ``"rk4"``.
        joint_stops: Full plant: the URDF limits as stops (default on).
        servo_friction_ff: Full plant: the servos' friction feed-forward (default on).

    Raises:
        ParameterError, ControllerError, TrajectoryError: a bad or unknown option, an
            option given twice or one that does not apply.
    """
    full: dict[str, Any] = {"joint_friction": joint_friction, "joint_stops": joint_stops}
    full.update(servo_friction_ff=servo_friction_ff, integrator=integrator)
    plant = _full_plant_keywords(plant, **full)
    given: dict[str, Any] = {"dt": dt, "t_max": t_max, "stop": stop, "eq17": eq17}
    given.update(ee_gain=ee_gain, planar=planar, task_axes=task_axes, trim=trim, engine=engine)
    opts = _options(options, given)
    p = _prepare(uam, trajectory, controller, opts, plant, q0, k0, objective, gradient, gains, uav)
    return _execute([p])[0]


def _full_plant_keywords(plant: Plant | str | None, **given: Any) -> Plant | str | None:
    """``plant="full"`` with :func:`simulate`'s full-plant keywords, which apply to it only.

    Raises:
        ParameterError: a keyword with another plant (give a configured ``FullPlant``).
    """
    kw: dict[str, Any] = {k: v for k, v in given.items() if v is not None}
    if not kw:
        return plant
    if not (isinstance(plant, str) and plant.strip().lower() == PlantKind.FULL.value):
        raise ParameterError(
            f"{', '.join(kw)} only apply to plant='full' (or give FullPlant({', '.join(kw)}=...))"
        )
    from .full_plant import FullPlant

    return FullPlant(**kw)


def _execute(prepared: list[_Prepared]) -> list[Result]:
    """Run prepared runs (the compiled ones in one lockstep batch) and make their Results.

    Each result's ``wall_time_s`` is its share of the wall time, by steps run.
    """
    wall0 = time.perf_counter()
    fast.run_batch([p.compiled for p in prepared if p.compiled is not None])
    stop = StopReason.INTERRUPTED
    outcomes = [p.compiled.outcome() for p in prepared if p.compiled is not None]
    interrupted = any(reason is stop for reason, _ in outcomes)
    compiled = iter(outcomes)
    outcomes = []
    for p in prepared:  # after a Ctrl-C, the Python runs not yet begun stay at row 0
        if p.compiled is not None:
            outcomes.append(next(compiled))
        else:
            outcomes.append((stop, 0) if interrupted else _loop(p.run, p.run.kin.q))
            interrupted = interrupted or outcomes[-1][0] is stop
    wall = time.perf_counter() - wall0
    steps = max(1, sum(last for _, last in outcomes))
    share = [wall] if len(prepared) == 1 else [wall * last / steps for _, last in outcomes]
    results = [
        _finish(p, reason, last, w)
        for p, (reason, last), w in zip(prepared, outcomes, share, strict=True)
    ]
    if interrupted:
        raise RunInterrupted(results)
    return results


@dataclass
class _Prepared:
    """A run set up and checked, ready for either loop (:func:`_prepare`)."""

    uam: UAM
    traj: Trajectory
    opts: SimOptions
    q_arm0: np.ndarray
    engine: Engine
    run: _Run
    compiled: fast.FastRun | None


def _prepare(
    uam: UAM,
    trajectory: str | Trajectory,
    controller: str | IKController,
    opts: SimOptions,
    plant: Plant | str | None,
    q0: ArrayLike | None,
    k0: float | None,
    objective: Objective | None,
    gradient: str | GradientMode | None,
    gains: HoverGains | None,
    uav: UAVController | str | None,
) -> _Prepared:
    """Resolve, check and reset every part of a run (all errors raised here, before work)."""
    check_uam(uam)
    the_plant = make_plant(plant)
    traj = get_trajectory(trajectory)
    plan = plan_run(uam, traj, opts, the_plant.default_dt(uam), the_plant)
    ctrl = build_controller(
        uam, controller, planar=plan.planar, k0=k0, objective=objective, gradient=gradient
    )
    check_redundancy(uam, ctrl, plan.task_axes)
    q_arm0 = initial_posture(uam, q0, plan.planar, plan.task_axes)
    check_task_rank(uam, q_arm0, plan.task_axes)
    q = uam.configuration(q_arm0)
    own = the_plant.uav_controller(uam, q, planar=plan.planar, trim=opts.trim is not False)
    rotors = the_plant.rotor_model(uam) if the_plant.kind is PlantKind.FULL else None
    lag = max(r.tau_up for r in rotors.rotors) if rotors is not None else None
    hover = build_uav(uam, q, planar=plan.planar, trim=opts.trim, gains=gains, uav=uav, own=own,
                      dt=plan.dt, rotor_tau=lag)  # fmt: skip
    engine = fast.resolve_engine(opts.engine, uam, ctrl, hover, the_plant, opts.eq17)
    python = engine is Engine.PYTHON
    run = _assemble(uam, traj, plan, opts, ctrl, hover, the_plant, q, python)
    compiled = None if python else _compiled(run, opts)
    return _Prepared(uam, traj, opts, q_arm0, engine, run, compiled)


class RunState:
    """A run advanced from outside, a few steps at a time (:func:`start_run`).

    The same loop as :func:`simulate` (the compiled one where :func:`simulate` would take
    it), resumed where the previous :meth:`advance` left it: advancing by ``n`` then by
    ``m`` steps gives the run that advancing by ``n + m`` gives. The Gymnasium
    environment steps through it.

    Attributes:
        k: The last step taken (0 at the start); row ``k`` holds the current state.
        stop_reason: Why the run ended, or ``None`` while it goes on.
    """

    def __init__(self, prepared: _Prepared) -> None:
        self._p = prepared
        self._v = prepared.run.kin.v  # the true velocity, which the plant advances
        self.k = 0
        self.stop_reason: StopReason | None = None
        if prepared.compiled is not None:
            prepared.compiled.begin()

    @property
    def plan(self) -> RunPlan:
        """The run's time grid and task."""
        return self._p.run.plan

    @property
    def q(self) -> np.ndarray:
        """Configuration of row :attr:`k` (``[W_p_B, quat xyzw, q_arm]``), read-only view."""
        return _readonly(self._p.run.rec.Q[self.k])

    @property
    def v(self) -> np.ndarray:
        """Velocity of row :attr:`k` (LOCAL base twist in B, joint rates), read-only view."""
        return _readonly(self._p.run.rec.V[self.k])

    def advance(self, n: int = 1) -> int:
        """Take up to ``n`` steps (fewer when the run stops or ends); the steps taken."""
        if self.stop_reason is not None or n <= 0:
            return 0
        p, k0 = self._p, self.k
        if p.compiled is not None:
            self.k = p.compiled.advance(n)
            if not p.compiled.running:
                self.stop_reason, self.k = p.compiled.outcome()
        else:
            q = p.run.rec.Q[k0].copy()
            self.stop_reason, self.k = _steps(p.run, q, self._v, k0 + 1, k0 + int(n))
        if self.stop_reason is StopReason.INTERRUPTED:
            raise RunInterrupted([self.result()])
        return self.k - k0

    def result(self) -> Result:
        """The :class:`Result` of the rows so far (stop reason ``time_cap`` if still going)."""
        reason = StopReason.TIME_CAP if self.stop_reason is None else self.stop_reason
        return _finish(self._p, reason, self.k, 0.0)


def _readonly(a: np.ndarray) -> np.ndarray:
    view = a.view()
    view.flags.writeable = False
    return view


def start_run(
    uam: UAM,
    trajectory: str | Trajectory,
    controller: str | IKController,
    *,
    options: SimOptions | None = None,
    plant: Plant | str | None = None,
    q0: ArrayLike | None = None,
) -> RunState:
    """Set up a run as :func:`simulate` does and return it at step 0, to :meth:`~RunState.advance`.

    Raises:
        ParameterError, ControllerError, TrajectoryError: as :func:`simulate`.
    """
    opts = _options(options, {})
    return RunState(
        _prepare(uam, trajectory, controller, opts, plant, q0, None, None, None, None, None)
    )


def _finish(p: _Prepared, reason: StopReason, last: int, wall: float) -> Result:
    """The :class:`Result` of a run that stopped at row ``last``, checked against limits."""
    run, uam = p.run, p.uam
    meta = _meta(uam, p.traj, run.ctrl, run.plant, p.opts, run.plan, p.q_arm0, p.engine, run.uav)
    res = run.rec.result(last, run.body, run.plan, run.W_p_des, reason, meta, wall, run.plant)
    res.violations = check_run(res, uam, run.plant.limit_set(uam), run.plant.rotor_model(uam))
    return res


def simulate_batch(
    uam: UAM,
    trajectories: Sequence[str | Trajectory],
    controller: str | IKController = "nullspace",
    *,
    options: SimOptions | None = None,
    plant: str | Callable[[], Plant] | None = None,
    q0: ArrayLike | None = None,
    k0: float | None = None,
    gradient: str | GradientMode | None = None,
    gains: HoverGains | None = None,
) -> list[Result]:
    """Run one controller along many trajectories, in lockstep, and return every Result.

    Every run is set up and checked first (any error is raised before work), then the
    runs the compiled loop takes advance together, step by step, in one call
    (:func:`pinuam.sim.fast.run_batch`); a run that stops early drops out of the batch.
    Runs the compiled loop does not take run one after the other in Python. Each
    result equals :func:`simulate` of its trajectory to 1e-12 (the tests hold it); its
    ``wall_time_s`` is its share of the batch's wall time, by steps run.

    Args:
        uam: The aerial manipulator.
        trajectories: Names or :class:`~pinuam.trajectories.Trajectory` objects.
        controller: A controller name, or an :class:`IKController` shared by the runs
            (the built-in ones are stateless).
        options: The runs' :class:`SimOptions` (default ``SimOptions()``).
        plant: ``"paper"`` (default), ``"full"``, or a function of no argument that
            makes a new plant (``FullPlant``, ``lambda: FullPlant(wind=...)``): each run
            needs a plant of its own, so a plant instance is refused.
        q0: Initial joint angles [rad], as for :func:`simulate`.
        k0: Null-space weight of eq. 11, as for :func:`simulate`.
        gradient: Gradient mode of the CoG objective, as for :func:`simulate`.
        gains: Hover PID gains, as for :func:`simulate`.

    Raises:
        ParameterError, ControllerError, TrajectoryError: as :func:`simulate`.
    """
    opts = _options(options, {})
    check_uam(uam)
    limits = (uam.q_lower, uam.q_upper)
    q0_t = None if q0 is None else tuple(check_joint_angles(q0, uam.n_dof, limits=limits).tolist())
    specs = [
        RunSpec(
            trajectory=t,
            controller=controller,
            options=opts,
            plant=plant,
            q0=q0_t,
            k0=k0,
            gradient=gradient,
            gains=gains,
        )  # fmt: skip
        for t in trajectories
    ]
    return simulate_runs(uam, specs)


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """One run of :func:`simulate_runs`: the arguments of :func:`simulate` but the model.

    Attributes:
        trajectory: A name or a :class:`~pinuam.trajectories.Trajectory`.
        controller: A name or an :class:`IKController` (shared runs: the built-in ones
            are stateless).
        options: The run's :class:`SimOptions`.
        plant: ``"paper"`` (default), ``"full"``, or a function of no argument that makes
            a new plant (each run needs its own; a plant instance is refused).
        q0: Initial joint angles [rad]; ``None``: as :func:`simulate`.
        k0: Null-space weight of eq. 11 for a controller given by name.
        gradient: Gradient mode of the default CoG objective.
        gains: Hover PID gains (default as :func:`simulate`).
        uav: ``"hover-pid"`` or ``"se3"``, as :func:`simulate` (a controller instance
            is refused: the runs of a batch would share its state).
    """

    trajectory: str | Trajectory = "horizontal-line"
    controller: str | IKController = "nullspace"
    options: SimOptions = field(default_factory=SimOptions)
    plant: str | Callable[[], Plant] | None = None
    q0: tuple[float, ...] | None = None
    k0: float | None = None
    gradient: str | GradientMode | None = None
    gains: HoverGains | None = None
    uav: str | None = None

    def __post_init__(self) -> None:
        """Refuse a plant or UAV controller instance (runs would share its state)."""
        if self.uav is not None and not isinstance(self.uav, str):
            raise ParameterError(
                f"RunSpec.uav must be 'hover-pid' or 'se3' (each run of a batch builds its "
                f"own), got a {type(self.uav).__name__}"
            )
        p = self.plant
        if isinstance(p, Plant) or not (p is None or isinstance(p, str) or callable(p)):
            raise ParameterError(
                f"RunSpec.plant must be 'paper', 'full' or a function that makes a new plant "
                f"(each run of a batch needs its own), got a {type(p).__name__}"
            )
        if not isinstance(self.options, SimOptions):
            raise ParameterError(
                f"RunSpec.options must be a SimOptions, got {type(self.options).__name__}"
            )

    def make_plant(self) -> Plant | str | None:
        """A new plant for one run: the name, or what the function makes."""
        p = self.plant
        if p is None or isinstance(p, str):
            return p
        made = p()
        if not isinstance(made, Plant):
            raise ParameterError(
                f"RunSpec.plant made a {type(made).__name__}, not a Plant (pinuam.sim.Plant)"
            )
        return made


def simulate_runs(uam: UAM, specs: Sequence[RunSpec]) -> list[Result]:
    """Run ``specs`` on ``uam`` as one batch, in lockstep; a :class:`Result` per spec.

    Every run is set up and checked first (any error is raised before work). The runs
    the compiled loop takes advance together, step by step, one call per controller
    configuration (:func:`pinuam.sim.fast.run_batch`); a run that stops early drops out
    of the batch. The others run one after the other in Python. Each result equals
    :func:`simulate` of its spec to 1e-12 (the tests hold it); its ``wall_time_s`` is
    its share of the batch's wall time, by steps run.

    Raises:
        ParameterError, ControllerError, TrajectoryError: as :func:`simulate`.
    """
    prepared: list[_Prepared] = []
    rows, columns = 0, 0  # the batch's, bounded as one run's (pinuam.params.MAX_RUN_BYTES)
    for sp in specs:  # RunSpec validated its options and plant when it was made
        if not isinstance(sp, RunSpec):
            raise ParameterError(f"simulate_runs takes RunSpec records, got {type(sp).__name__}")
        p = _prepare(uam, sp.trajectory, sp.controller, sp.options, sp.make_plant(), sp.q0,
                     sp.k0, None, sp.gradient, sp.gains, sp.uav)  # fmt: skip
        prepared.append(p)
        rows += p.run.plan.n_steps + 1
        columns = max(columns, run_columns(uam, p.run.plant.kind is PlantKind.FULL))
        check_run_memory(rows, columns, len(prepared))
    return _execute(prepared)


def _assemble(
    uam: UAM,
    traj: Trajectory,
    plan: RunPlan,
    opts: SimOptions,
    ctrl: IKController,
    uav: UAVController,
    plant: Plant,
    q: np.ndarray,
    python: bool = True,
) -> _Run:
    """Reset every part at the initial state ``q`` (at rest) and record row 0.

    ``python``: the Python loop runs it (it then needs the eq. 17 function).
    """
    body = BodyKinematics(uam, plan.task_axes)
    W_dp_des, W_v_des = traj.sample(plan.t)
    W_p_des = body.frame(q[7:]).B_r_EE + W_dp_des  # base at the origin: B_r_EE = W_p_EE
    v = np.zeros(uam.model.nv)
    kin = StepKinematics(uam=uam, dt=plan.dt, task_rows=body.rows, q=q, v=v, B_f_ctrl=np.zeros(6))
    body.update(kin, q, 0)
    ctrl.reset(kin)
    plant.reset(uam, q, plan.dt, plan.n_steps)
    rec = Recorder(uam, plan.n_steps)
    f0 = np.array([0.0, 0.0, uav.hover_thrust, *uav.tau_trim])
    rec.first_row(q, v, plant.initial_acceleration(q, v, f0), f0)
    eq17 = make_eq17(opts.eq17, opts.ee_gain, W_v_des, W_p_des) if python else None
    stops = StopChecks(opts.stop, W_p_des, q[:3])
    return _Run(plan, body, kin, ctrl, uav, plant, rec, eq17, stops, W_p_des, W_v_des)


def _compiled(run: _Run, opts: SimOptions) -> fast.FastRun:
    """The run's twin for the compiled loop (:mod:`pinuam.sim.fast`), row 0 recorded."""
    loop = fast.compiled_loop(
        run.body.uam, run.plan.task_axes, run.ctrl, opts.eq17, opts.ee_gain, run.plan.dt
    )
    return fast.FastRun.make(
        loop,
        run.plan,
        run.rec,
        run.uav,
        run.stops,
        run.W_v_des,
        run.W_p_des,
        run.plant,
        run.kin,
        run.ctrl,
    )


def _meta(
    uam: UAM,
    traj: Trajectory,
    ctrl: IKController,
    plant: Plant,
    opts: SimOptions,
    plan: RunPlan,
    q_arm0: np.ndarray,
    engine: Engine = Engine.PYTHON,
    uav: UAVController | None = None,
) -> RunMeta:
    """The :class:`RunMeta` of a run (stages clipped to the simulated time).

    ``controller_spec`` holds the IK controller's description and, under ``"uav"``,
    the UAV controller's (which one flew, its gains).
    """
    T = float(plan.t[-1])
    obj = ctrl.objective if ctrl.uses_objective else None
    return RunMeta(
        model=uam.spec(),
        controller=ctrl.name,
        controller_spec={**ctrl.describe(), **({"uav": uav.describe()} if uav else {})},
        trajectory=traj.name,
        trajectory_spec=traj.describe(),
        stages=tuple((a, min(b, T)) for a, b in traj.stages() if a < T),
        plant=str(plant.kind),
        plant_spec=plant.describe(),
        dt=plan.dt,
        k0=float(ctrl.k0) if ctrl.uses_objective else 0.0,
        gradient=str(getattr(obj, "mode", GradientMode.ANALYTIC)),
        eq17=str(opts.eq17),
        ee_gain=opts.ee_gain,
        planar=plan.planar,
        task_axes=plan.task_axes,
        q0=tuple(float(x) for x in q_arm0),
        pinuam_version=__version__,
        engine=str(engine),
    )
