"""Everything a run needs before its first step, resolved and checked at the boundary.

Options that do not apply raise a :class:`~pinuam.errors.ControllerError` or
:class:`~pinuam.errors.ParameterError` naming the conflict instead of being ignored: a
``k0``, ``objective`` or ``gradient`` given beside a ready-made controller, ``gains``
or ``trim`` beside a ready-made UAV controller, the PID's ``gains`` on a run that flies
the SE(3) controller (ask for the PID with ``uav="hover-pid"``).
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
    PAPER_GAINS_MASS,
    PAPER_K0,
    HoverGains,
    check_dof,
    check_joint_angles,
    check_magnitude,
    check_run_memory,
    check_steps,
    has_paper_airframe,
)
from ..posture import balanced_posture, default_task_axes, paper_posture
from ..robots import spec_of
from ..trajectories import Trajectory
from .options import SimOptions
from .plant import Plant

__all__ = [
    "ROTOR_SEPARATION",
    "UAV_CHOICES",
    "RunPlan",
    "build_controller",
    "build_uav",
    "check_redundancy",
    "check_run_size",
    "check_task_rank",
    "check_uam",
    "default_dt",
    "default_gains",
    "gains_fault",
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


#: The UAV controllers ``uav=`` names: the hover PID of eq. 4-5, the plant's SE(3).
UAV_CHOICES = ("hover-pid", "se3")

#: How much slower than the rotors a PID loop must be: ``omega_n <= 1 / (4 tau_up)``
#: on a plant with rotor lag (the separation of the SE(3) controller's defaults).
ROTOR_SEPARATION = 4.0


def gains_fault(
    gains: HoverGains,
    mass_kg: float,
    B_J_diag: np.ndarray,
    dt: float,
    rotor_tau: float | None = None,
    planar: bool = False,
) -> str | None:
    r"""Why ``gains`` cannot hold a robot of this mass and inertia, or ``None``.

    Each loop ``I e'' = -kP e - kD e' - kI \int e`` (eq. H1 of
    :meth:`~pinuam.params.HoverGains.for_robot`) moves the inertia ``I`` (``m`` for z,
    ``J_yy`` pitch, ``J_xx`` roll, ``J_zz`` yaw) and must be

    * stable with its explicit damping at the step ``dt``: ``kD dt < 2 I`` (H3);
    * where the rotors lag (``rotor_tau``, their slowest rise time constant), slower
      than them: ``omega_n = sqrt(kP / I) <= 1 / (4 tau_up)`` (H4).

    Measured on a 43 g copy of the paper's 3-DOF UAM on the full plant: Table 3's
    absolute gains (pitch ``omega_n`` = 89 rad/s against the rotors' 20) saturate the
    rotors and spin a joint at 7e4 rad/s; the same robot's ideal paper plant holds them.

    Args:
        gains: The PID gains.
        mass_kg: Mass of the whole UAM [kg].
        B_J_diag: Principal inertias about the base origin in B [kg·m²].
        dt: Control step [s].
        rotor_tau: The rotors' rise time constant [s]; ``None``: no rotor lag.
        planar: Only the z and pitch loops run.
    """
    loops = [("z", gains.z, mass_kg, "kg"), ("pitch", gains.phi, B_J_diag[1], "kg·m²")]
    if not planar:
        loops += [
            ("roll", gains.roll, B_J_diag[0], "kg·m²"),
            ("yaw", gains.yaw, B_J_diag[2], "kg·m²"),
        ]
    for name, g, inertia, unit in loops:
        if g.kD * dt >= 2.0 * inertia:
            return (
                f"the {name} loop's kD dt = {g.kD * dt:.3g} is not below 2 I = "
                f"{2.0 * inertia:.3g} {unit} (its explicit damping is unstable at dt = {dt:g} s)"
            )
        w_max = math.inf if rotor_tau is None else 1.0 / (ROTOR_SEPARATION * rotor_tau)
        w = math.sqrt(g.kP / inertia)
        if w > w_max:
            return (
                f"the {name} loop's natural frequency {w:.3g} rad/s exceeds the rotors' "
                f"1 / (4 tau_up) = {w_max:.3g} rad/s"
            )
    return None


def default_gains(
    uam: UAM,
    q: np.ndarray,
    dt: float = PAPER_DT,
    rotor_tau: float | None = None,
    planar: bool = False,
) -> tuple[HoverGains, str]:
    """The hover PID's gains for ``uam`` at the configuration ``q``, and where they come from.

    The paper's airframe and links (:func:`~pinuam.params.has_paper_airframe`: the 12
    cases of the paper) fly Table 3 as published. Another robot flies Table 3 too while
    it can hold the robot (:func:`gains_fault`); where it cannot, Table 3 re-derived
    for the robot's mass and rotational inertia about the base origin at the start (the
    CRBA's base block), which keeps each loop's natural frequency and damping of the
    paper's 6.7 kg UAM (:meth:`~pinuam.params.HoverGains.for_robot`, eq. H1-H2).

    Bandwidth scaling is not the default for every robot: a real arm's torque does not
    shrink with its airframe, and on the hextilt (1.7 kg, J_yy = 0.019 kg·m², an arm
    like the paper's) the re-derived gains, 46 times softer in pitch, let the
    pseudoinverse and generalized-Jacobian runs tilt past 1 rad and diverge, where
    Table 3 holds them to 2-3 mrad.

    Args:
        uam: The model.
        q: Its start configuration.
        dt: Control step [s].
        rotor_tau: The rotors' rise time constant where the plant models their lag [s].
        planar: Only the z and pitch loops run.
    """
    table3 = HoverGains()
    if has_paper_airframe(uam.params):
        return table3, "table 3"
    J = np.diag(pin.crba(uam.model, uam.model.createData(), q)[3:6, 3:6]).copy()
    m = float(uam.m_total)
    fault = gains_fault(table3, m, J, dt, rotor_tau, planar)
    if fault is None:
        return table3, "table 3"
    note = (
        f"table 3 re-derived for m = {m:.4g} kg, J = ({J[0]:.4g}, {J[1]:.4g}, {J[2]:.4g}) "
        f"kg·m² from {PAPER_GAINS_MASS:g} kg (as published, {fault})"
    )
    return HoverGains.for_robot(m, J), note


def _uav_choice(uav: object) -> str | None:
    """The name ``uav=`` asks for (``None``: the plant's default), or a ControllerError."""
    if uav is None:
        return None
    if isinstance(uav, str) and uav.strip().lower() in UAV_CHOICES:
        return uav.strip().lower()
    what = repr(uav) if isinstance(uav, str) else f"a {type(uav).__name__}"
    raise ControllerError(
        f"uav must be a UAVController or one of: {', '.join(UAV_CHOICES)}; got {what}"
    )


def _uav_instance(uav: UAVController, gains: object, trim: bool | None) -> UAVController:
    """A ready-made UAV controller, used as given (``gains``/``trim`` beside it refused)."""
    given = [n for n, v in (("gains", gains), ("trim", trim)) if v is not None]
    if given:
        raise ControllerError(
            f"{', '.join(given)} given beside a UAV controller instance (uav=); set them "
            "on the instance"
        )
    return uav


def build_uav(
    uam: UAM,
    q: np.ndarray,
    *,
    planar: bool,
    trim: bool | None,
    gains: HoverGains | None,
    uav: UAVController | str | None,
    own: UAVController | None = None,
    dt: float = PAPER_DT,
    rotor_tau: float | None = None,
) -> UAVController:
    """The run's UAV controller: the plant's own, or the hover PID (eq. 4-5), trimmed.

    ``own`` is the plant's controller (the SE(3) controller of the full plant for a 3D
    robot), flown unless ``uav="hover-pid"`` asks for the PID; without ``own`` the PID
    flies (``dt``, ``rotor_tau``: the run's step and rotor lag, for
    :func:`default_gains`).
    ``gains`` are the PID's, so they are refused where the SE(3) controller flies: an
    option never swaps the controller by itself. The PID's default gains are
    :func:`default_gains`. At rest the base rows need ``f_ctrl = g_b`` (generalized
    gravity, in B): with ``trim`` the attitude loops hold its torque. The planar (z,
    pitch) PID runs only for a model that cannot leave its xz plane; a 3D robot run
    with ``planar=True`` keeps its roll and yaw loops (planar = task and objective
    only).

    Raises:
        ControllerError: ``uav`` is neither a UAVController nor ``"hover-pid"``/``"se3"``,
            ``gains``/``trim`` beside an instance, or ``"se3"`` where the plant has no
            SE(3) controller.
        ParameterError: ``gains`` is not a :class:`~pinuam.params.HoverGains`, or
            ``gains`` where the SE(3) controller flies.
    """
    if isinstance(uav, UAVController):
        return _uav_instance(uav, gains, trim)
    choice = _uav_choice(uav)
    if gains is not None and not isinstance(gains, HoverGains):
        raise ParameterError(f"gains must be a HoverGains, got {type(gains).__name__}")
    if choice == "se3" and own is None:
        raise ControllerError(
            f"uav='se3': only the full plant flies a 3D robot with the SE(3) controller, "
            f"and {uam.name} on this plant flies the hover PID; leave uav out"
        )
    if own is not None and choice != "hover-pid":
        if gains is not None:
            raise ParameterError(
                f"gains= sets the hover PID, but this run of {uam.name} flies the SE(3) "
                "controller; pass uav='hover-pid' to fly the PID with them, or leave gains out"
            )
        return own
    planar_uav = planar and uam.is_planar
    if gains is None:
        gains, origin = default_gains(uam, q, dt, rotor_tau, planar_uav)
    else:
        origin = "given"
    if choice is not None and own is not None:
        origin += "; uav='hover-pid' replaces the plant's SE(3) controller"
    return _hover_pid(uam, q, planar_uav, trim, gains, origin)


def _hover_pid(
    uam: UAM,
    q: np.ndarray,
    planar_uav: bool,
    trim: bool | None,
    gains: HoverGains,
    origin: str,
) -> HoverController:
    """The hover PID trimmed for ``q`` (see :func:`build_uav`)."""
    g_b0 = pin.computeGeneralizedGravity(uam.model, uam.model.createData(), q)[:6]
    tau_trim = g_b0[3:6] if (trim is None or trim) else np.zeros(3)
    if planar_uav:
        tau_trim = np.array([0.0, tau_trim[1], 0.0])
    return HoverController(
        uam.m_total, uam.gravity, gains, planar=planar_uav, z_ref=q[2], B_tau_trim=tau_trim,
        gains_from=origin,
    )  # fmt: skip
