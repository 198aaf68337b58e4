"""Everything a run needs before its first step, resolved and checked at the boundary.

Options that do not apply raise a :class:`~pinuam.errors.ControllerError` or
:class:`~pinuam.errors.ParameterError` naming the conflict instead of being ignored: a
``k0``, ``objective`` or ``gradient`` given beside a ready-made controller, ``gains``
or ``trim`` beside a ready-made UAV controller.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..control.base import IKController, Objective
from ..control.limits import JointLimits
from ..control.objectives import CogOffset
from ..control.registry import USES_OBJECTIVE, canonical_controller, make_controller
from ..control.uav import HoverController, UAVController
from ..enums import GradientMode, PlantKind, StopReason, parse_enum
from ..errors import ControllerError, ModelError, ParameterError
from ..kinematics import BodyKinematics
from ..model import UAM
from ..params import (
    PAPER_DT,
    PAPER_K0,
    HoverGains,
    check_dof,
    check_joint_angles,
    check_magnitude,
    check_run_memory,
    check_steps,
)
from ..posture import balanced_posture, default_task_axes, paper_posture
from ..robots import spec_of
from ..trajectories import Trajectory
from .options import SimOptions
from .plant import Plant

__all__ = [
    "RunPlan",
    "build_controller",
    "build_uav",
    "check_redundancy",
    "check_run_size",
    "check_task_rank",
    "check_uam",
    "default_dt",
    "initial_posture",
    "plan_run",
    "run_columns",
]


#: How to build the model :func:`check_uam` asks for.
_BUILD_HINT = "UAM.planar(n), UAM.from_example_robot_data(name) or UAM.from_urdf(path, ee_frame)"


def check_uam(uam: object) -> None:
    """Raise :class:`~pinuam.errors.ModelError` unless ``uam`` is a :class:`UAM`.

    A robot name is refused, not resolved: the caller keeps the model it ran (plots,
    replays and limit checks take it), and a name would build a new one every call.
    The message names the call that builds the model the name means.
    """
    if isinstance(uam, UAM):
        return
    if isinstance(uam, str):
        low = uam.strip().lower()
        digits = low[len("planar-") : -len("dof")]
        if low.startswith("planar-") and low.endswith("dof") and digits.isdigit():
            call = f"UAM.planar({int(digits)})"
        else:
            call = f"UAM.from_example_robot_data({uam!r})"
        raise ModelError(f"simulate needs a UAM, not the name {uam!r}: build it with {call}")
    raise ModelError(
        f"simulate needs a UAM, got {type(uam).__name__}; build one with {_BUILD_HINT}"
    )


def default_dt(uam: UAM) -> float:
    """The time step a UAM runs at by default [s].

    The paper's 2 ms, except for a robot whose :class:`~pinuam.robots.RobotSpec` asks
    for less (the hextilt: its small inertia puts the explicit attitude damping of
    Table 3 at its stability edge at 2 ms; see ``docs/controllers.md``).
    """
    spec = spec_of(uam)
    return float(spec.dt) if spec is not None else PAPER_DT


@dataclass(frozen=True)
class RunPlan:
    """The resolved timing and task of one run.

    Attributes:
        dt: Time step [s].
        n_steps: Number of loop steps N (rows 0..N).
        t: Sample times (N+1) [s].
        planar: Planar problem.
        task_axes: Axes of the EE position task.
        end_reason: The stop reason when the loop runs to its last step.
    """

    dt: float
    n_steps: int
    t: np.ndarray
    planar: bool
    task_axes: tuple[int, ...]
    end_reason: StopReason


def run_columns(uam: UAM, full_plant: bool = False) -> int:
    """Estimated float64 values one row of a run takes at its peak, for its memory bound.

    Measured with :mod:`tracemalloc` (the growth of the peak per row of a run): the
    paper plant ``6 n + 101`` (the recorder, the result's series and the limit checks'
    generalized forces), the full plant ``12 n + 171`` with 4 rotors and about 14 more
    per rotor (its own rows), and 20 more for the Python loop's eq. 17 series. The
    estimate keeps a margin (other library versions allocate otherwise) and allows up to
    8 rotors: ``8 n + 136`` and ``14 n + 256``.

    Args:
        uam: The model (``n`` arm joints).
        full_plant: The full plant runs (:class:`~pinuam.sim.full_plant.FullPlant`).
    """
    n = uam.n_dof
    return 14 * n + 256 if full_plant else 8 * n + 136


def check_run_size(uam: UAM, T: float, dt: float, plant: Plant | None = None) -> None:
    """Refuse a run over the bounds of :mod:`pinuam.params` before anything is allocated.

    Its joints (:data:`~pinuam.params.MAX_DOF`), its control and physics steps
    (:data:`~pinuam.params.MAX_STEPS`) and its arrays' memory (:func:`run_columns`).
    :func:`plan_run` calls it; a caller that plans runs of its own (a scan's time cap)
    can check them up front.

    Args:
        uam: The model.
        T: Simulated time [s].
        dt: Control step [s].
        plant: What runs it (its physics step and rows), default the paper plant.

    Raises:
        ParameterError: over a bound, naming it.
    """
    check_dof(uam.n_dof, f"{uam.name}: the number of arm joints", minimum=1)
    steps = T / dt
    check_steps(steps, f"{T:g} s / dt = {dt:g} s")
    physics_dt = getattr(plant, "physics_dt", None)
    if physics_dt is not None and physics_dt < dt:
        check_steps(T / physics_dt, f"{T:g} s / physics_dt = {physics_dt:g} s")
    full = plant is not None and plant.kind is PlantKind.FULL
    check_run_memory(int(math.floor(steps + 1e-9)) + 1, run_columns(uam, full))


def plan_run(
    uam: UAM,
    traj: Trajectory,
    options: SimOptions,
    plant_dt: float | None = None,
    plant: Plant | None = None,
) -> RunPlan:
    """Resolve the robot defaults of ``options`` for ``uam`` and ``traj``.

    The time step is ``options.dt``, else the plant's (``plant_dt``), else the robot's.
    ``plant`` is what runs it (its physics steps and rows are bounded too).

    Raises:
        ParameterError: open-ended trajectory without ``t_max``, ``dt`` longer than
            the time to simulate, or a run over the bounds of :mod:`pinuam.params`
            (joints, steps, memory).
    """
    dt = float(options.dt) if options.dt is not None else plant_dt or default_dt(uam)
    T = traj.duration if options.t_max is None else min(traj.duration, options.t_max)
    if not math.isfinite(T):
        raise ParameterError(f"trajectory {traj.name!r} is open-ended: give t_max")
    check_run_size(uam, T, dt, plant)
    # whole steps within T (never past a time cap; 1e-9: T a multiple of dt up to round-off)
    n_steps = int(math.floor(T / dt + 1e-9))
    if n_steps < 1:
        raise ParameterError(f"dt = {dt} s is longer than the {T} s to simulate")
    planar = uam.is_planar if options.planar is None else options.planar
    axes = options.task_axes
    if axes is None:
        axes = (0, 2) if planar else tuple(default_task_axes(uam))
    end = StopReason.COMPLETED if T == traj.duration else StopReason.TIME_CAP
    return RunPlan(dt, n_steps, np.arange(n_steps + 1) * dt, planar, tuple(axes), end)


def build_controller(
    uam: UAM,
    controller: str | IKController,
    *,
    planar: bool,
    k0: float | None = None,
    objective: Objective | None = None,
    gradient: str | GradientMode | None = None,
    limits: JointLimits | None = None,
) -> IKController:
    """The run's IK controller from a name or an instance, with its default objective.

    A name gets the paper's weight ``k0`` (2e3) and, when it takes one, the CoG
    objective of eq. 13 (x only when ``planar``, else x and y) with ``gradient``.

    Raises:
        ControllerError: ``k0``, ``objective``, ``gradient`` or ``limits`` beside a
            controller instance (configure the instance instead), ``gradient`` beside an
            objective, ``k0``/``objective``/``gradient`` for a controller without a
            null-space term, or an ``objective`` that is not an :class:`Objective`.
        ParameterError: ``k0`` beyond :data:`~pinuam.params.MAX_MAGNITUDE`.
    """
    if isinstance(controller, IKController):
        named = (("k0", k0), ("objective", objective), ("gradient", gradient), ("limits", limits))
        given = [n for n, v in named if v is not None]
        if given:
            raise ControllerError(
                f"{', '.join(given)} given beside the {controller.name} controller instance; "
                "set them on the instance (or pass the controller by name)"
            )
        return controller
    key = canonical_controller(controller)
    if k0 is not None:
        check_magnitude("k0", k0)
    if objective is not None and not isinstance(objective, Objective):
        raise ControllerError(
            f"objective must be an Objective (pinuam.control), got {type(objective).__name__}"
        )
    if objective is not None and gradient is not None:
        raise ControllerError("gradient given beside an objective; set it on the objective")
    extra = [
        n
        for n, v in (("k0", k0), ("objective", objective), ("gradient", gradient))
        if v is not None
    ]
    if key not in USES_OBJECTIVE and extra:
        raise ControllerError(
            f"the {key} controller has no null-space term, so {', '.join(extra)} would be "
            f"ignored; use one of: {', '.join(sorted(USES_OBJECTIVE))}"
        )
    if objective is None and key in USES_OBJECTIVE:
        mode = parse_enum(
            GradientMode, gradient or GradientMode.ANALYTIC, "gradient", ControllerError
        )
        objective = CogOffset(axes=(0,) if planar else (0, 1), gradient=mode, uam=uam)
    return make_controller(
        key, k0=PAPER_K0 if k0 is None else k0, objective=objective, limits=limits
    )


def check_redundancy(uam: UAM, ctrl: IKController, task_axes: tuple[int, ...]) -> None:
    """Raise :class:`ControllerError` when the arm cannot do what the controller asks.

    A controller with a secondary objective needs more joints than task axes; every
    controller needs at least as many.
    """
    m = len(task_axes)
    if ctrl.uses_objective and uam.n_dof <= m:
        axes = "".join("xyz"[a] for a in task_axes)
        raise ControllerError(
            f"{uam.name}: the {ctrl.name} controller needs a redundant arm, but its "
            f"{uam.n_dof} joints are not redundant for the {m}-D task ({axes}); use "
            "pseudoinverse or generalized-jacobian"
        )
    if uam.n_dof < m:
        raise ControllerError(f"{uam.name}: {uam.n_dof} joints cannot track a {m}-D position task")


def check_task_rank(uam: UAM, q_arm: np.ndarray, task_axes: tuple[int, ...]) -> None:
    """Raise :class:`ControllerError` when the arm cannot move its EE along the task axes.

    The task Jacobian at the start must have full row rank: a planar arm has no EE
    motion along y, so ``task_axes=(1,)`` would stop as ``"singular"`` at once.
    """
    J = BodyKinematics(uam).frame(q_arm).B_J_full[:3, 6:][list(task_axes)]
    rank = int(np.linalg.matrix_rank(J, tol=1e-9 * max(1.0, float(np.abs(J).max()))))
    if rank < len(task_axes):
        axes = "".join("xyz"[a] for a in task_axes)
        raise ControllerError(
            f"{uam.name}: the arm cannot move its EE along all of {axes} at the start (task "
            f"Jacobian rank {rank} < {len(task_axes)}); choose other task_axes"
        )


def initial_posture(
    uam: UAM, q0: ArrayLike | None, planar: bool, task_axes: tuple[int, ...]
) -> np.ndarray:
    """The initial joint angles [rad]: ``q0``, else the paper's or a balanced posture.

    Raises:
        ParameterError: ``q0`` has the wrong size, is not finite, or has an angle beyond
            :data:`~pinuam.params.MAX_JOINT_ANGLE` and the joint's position limits.
    """
    if q0 is None:
        if uam.params is not None:
            return paper_posture(uam)
        return balanced_posture(uam, task_axes=task_axes, cog_axes=(0,) if planar else None)
    return check_joint_angles(q0, uam.n_dof, limits=(uam.q_lower, uam.q_upper))


def build_uav(
    uam: UAM,
    q: np.ndarray,
    *,
    planar: bool,
    trim: bool | None,
    gains: HoverGains | None,
    uav: UAVController | None,
    own: UAVController | None = None,
) -> UAVController:
    """The hover PID of the run (eq. 4-5), trimmed for the initial posture.

    At rest the base rows need ``f_ctrl = g_b`` (generalized gravity, in B): with
    ``trim`` the attitude loops hold its torque. The planar (z, pitch) PID runs only
    for a model that cannot leave its xz plane; a 3D robot run with ``planar=True``
    keeps its roll and yaw loops (planar = task and objective only).

    Raises:
        ControllerError: ``uav`` is not a UAVController, or ``gains``/``trim`` are
            given beside it (a ready-made controller is used as given).
        ParameterError: ``gains`` is not a :class:`~pinuam.params.HoverGains`.

    ``own`` is the plant's controller (the SE(3) controller of the full plant for a 3D
    robot), used when neither ``uav`` nor ``gains`` (the PID's) is given.
    """
    if uav is not None:
        if not isinstance(uav, UAVController):
            raise ControllerError(f"uav must be a UAVController, got {type(uav).__name__}")
        given = [n for n, v in (("gains", gains), ("trim", trim)) if v is not None]
        if given:
            raise ControllerError(
                f"{', '.join(given)} given beside a UAV controller instance (uav=); set them "
                "on the instance"
            )
        return uav
    if gains is not None and not isinstance(gains, HoverGains):
        raise ParameterError(f"gains must be a HoverGains, got {type(gains).__name__}")
    if own is not None:
        return own
    g_b0 = pin.computeGeneralizedGravity(uam.model, uam.model.createData(), q)[:6]
    tau_trim = g_b0[3:6] if (trim is None or trim) else np.zeros(3)
    planar_uav = planar and uam.is_planar
    if planar_uav:
        tau_trim = np.array([0.0, tau_trim[1], 0.0])
    return HoverController(
        uam.m_total, uam.gravity, gains, planar=planar_uav, z_ref=q[2], B_tau_trim=tau_trim
    )
