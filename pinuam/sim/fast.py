r"""The compiled loop: Section 3.2 with the paper's and the full plant, in C++.

The Python loop (:func:`pinuam.sim.loop._loop` with :class:`~pinuam.sim.plant.PaperPlant`
or :class:`~pinuam.sim.full_plant.FullPlant`) is the reference implementation. The
compiled loop (``csrc/``, one header per part) computes the same formulas with the same
Pinocchio algorithms (``computeJointJacobians``, ``getFrameJacobian``,
``jacobianSubtreeCenterOfMass``, ``crba``, ``rnea``, ``nonLinearEffects``, ``aba``,
``integrate``, compiled from the pip Pinocchio's headers), eq. 17
(:mod:`pinuam.sim.step`), eq. 9-11 and the CoG objective of eq. 13-15
(:mod:`pinuam.control.ik`, :class:`~pinuam.control.objectives.CogOffset`), the hover PID
of eq. 4-5 (:class:`~pinuam.control.uav.HoverController`), eq. 16/20 and semi-implicit
Euler, or the full plant's rotors (RotorS first-order lag), floating-base servos, joint
stops and friction (``csrc/joint_stops.hpp``), ABA and its integrators
(``csrc/integrators.hpp``), and the stop checks, with plain Eigen products where Python
has numpy's. The tests (``tests/test_fast.py``, ``tests/test_core_callbacks.py``) hold
the two within tolerances on the paper's runs (1e-10 relative on the full plant's) and
compare the compiled parts with their Python versions one call at a time; no test asks
for the same bits.

It applies to the paper's plant and the full plant (its wind, sensor noise and
saturated allocation call back into Python, the same functions) and an arm of 1-DoF
joints. The parts it compiles are the ``pseudoinverse``, ``nullspace`` and
``generalized-jacobian`` controllers without joint limits, the CoG objective (analytic or
eq. 15's finite differences), ``JointLimitDistance``, the analytic ``Manipulability`` and a
``WeightedSum`` of them (:func:`compiled_objective`), the hover PID and the SE(3) controller
(``csrc/uav.hpp``). Any other IK controller, objective or UAV controller, a user's own
included, is a Python object that the loop calls back once per step (:func:`_callbacks`),
holding the GIL only around the call. A plant of the user's own (:func:`unsupported`
says why) runs the Python loop; :class:`~pinuam.enums.Engine` chooses.

The extension is built by ``pip install`` (a C++17 compiler) or comes in a wheel; it is
required (``import pinuam`` refuses to run without it, :class:`~pinuam.errors.CoreNotBuilt`).
A core built with another Pinocchio's headers than the one that runs (:func:`available`)
is not used: runs take the Python loop and say so once, in one line on stderr.

A batch (:func:`run_batch`) advances many runs in lockstep on one model, :data:`BLOCK`
steps at a time (every run advances one block before any advances the next); a run
that stops drops out of the batch.
"""

from __future__ import annotations

import importlib
import logging
import weakref
from collections import OrderedDict
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin

from ..actuation.allocation import Allocator
from ..control.base import Objective
from ..control.generalized import GeneralizedJacobian
from ..control.ik import NullSpace, Pseudoinverse
from ..control.linalg import SINGULAR_TOL
from ..control.objectives import CogOffset, JointLimitDistance, Manipulability, WeightedSum
from ..control.se3 import GeometricController
from ..control.uav import HoverController
from ..enums import DriftModel, Engine, Eq17Variant, GradientMode, StopReason
from ..errors import CoreNotBuilt, ParameterError, StopSimulation
from ..kinematics import StepKinematics, rows_as_axes
from .full_plant import FullPlant
from .plant import PaperPlant

if TYPE_CHECKING:
    from ..control.base import IKController
    from ..control.uav import UAVController
    from ..model import UAM
    from .plant import Plant
    from .recorder import Recorder
    from .setup import RunPlan
    from .step import StopChecks


def _import_extension() -> Any:
    """The compiled core (``import pinuam`` has found it; it must load here too).

    Raises:
        CoreNotBuilt: the core exists but does not load (built for another Python, a
            library missing), in one line.
    """
    try:
        return importlib.import_module("pinuam._fastloop")
    except ImportError as exc:
        raise CoreNotBuilt(
            f"pinuam's compiled core does not load ({' '.join(str(exc).split())}): "
            "reinstall pinuam (pip install --force-reinstall, from a wheel or its source)"
        ) from None


# built by pip install (setup.py); required, as import pinuam checks
_fastloop = _import_extension()

__all__ = [
    "BLOCK",
    "REASONS",
    "FastRun",
    "ObjectiveTerm",
    "available",
    "build_info",
    "compiled_loop",
    "compiled_objective",
    "resolve_engine",
    "run_batch",
    "unavailable_reason",
    "unsupported",
]

_log = logging.getLogger(__name__)

#: Stop codes of the compiled loop (index) and the reasons they mean; 0 is the plan's
#: own end reason (completed or time cap).
REASONS: tuple[StopReason | None, ...] = (
    None,
    StopReason.JOINT_SPEED,
    StopReason.UAV_TRANSLATION,
    StopReason.EE_ERROR,
    StopReason.SINGULAR,
    StopReason.DIVERGED,
    StopReason.JOINT_LIMIT,
    StopReason.INTERRUPTED,
)

_EQ17 = {
    Eq17Variant.FULL: 0,
    Eq17Variant.NO_OMEGA: 1,
    Eq17Variant.NO_ROTATION: 2,
    Eq17Variant.NO_BASE: 3,
}

#: Steps a run of a batch advances before the next run takes its turn: lockstep by
#: blocks keeps one run's state in cache (measured: 256 runs step by step cost 27 %
#: more per step than one run alone; by blocks of 32, the same as one run).
BLOCK = 32

#: Pinocchio joint types the compiled model rebuilds.
_JOINTS = frozenset(
    {
        "JointModelFreeFlyer",
        "JointModelRX",
        "JointModelRY",
        "JointModelRZ",
        "JointModelRevoluteUnaligned",
        "JointModelPX",
        "JointModelPY",
        "JointModelPZ",
        "JointModelPrismaticUnaligned",
    }
)

#: Largest difference the construction-time self-check accepts between the compiled
#: model's kinematics and dynamics and Pinocchio's own (a mis-exported model fails it).
SELF_CHECK_TOL = 1e-10

_warned = False
_LOOPS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

#: Compiled loops and plant twins kept per model, least recently used dropped first: a
#: model edited again and again, or a model mismatch drawn anew at every run, would
#: otherwise grow the cache by a loop each time (about 0.25 MiB).
CACHE_PER_MODEL = 16


def _cached(uam: UAM, key: Any, make: Any) -> Any:
    """``make()``, cached under ``key`` for ``uam`` (weakly, at most :data:`CACHE_PER_MODEL`)."""
    per_uam: OrderedDict = _LOOPS.setdefault(uam, OrderedDict())
    if key in per_uam:
        per_uam.move_to_end(key)
        return per_uam[key]
    made = make()
    per_uam[key] = made
    while len(per_uam) > CACHE_PER_MODEL:
        per_uam.popitem(last=False)
    return made


def available() -> bool:
    """True when the compiled loop can run here: built against the Pinocchio that runs.

    The core is always built and loaded once ``pinuam`` imports; a core built with
    another Pinocchio's headers (an upgrade of ``pin`` since) fails this check, and runs
    take the Python loop until pinuam is reinstalled (:func:`unavailable_reason`).
    """
    return unavailable_reason() is None


def unavailable_reason() -> str | None:
    """Why the compiled loop cannot run here (in one line), or ``None`` when it can."""
    built = str(_fastloop.PINOCCHIO_VERSION)
    if built != pin.__version__:
        return (
            f"the compiled loop was built with Pinocchio {built}'s headers and Pinocchio "
            f"{pin.__version__} runs (reinstall pinuam to rebuild it)"
        )
    return None


def build_info() -> dict[str, Any]:
    """What the compiled loop was built with; ``available`` False (and why) if it cannot run."""
    why = unavailable_reason()
    return {
        "available": why is None,
        **({} if why is None else {"reason": why}),
        "pinocchio_headers": str(_fastloop.PINOCCHIO_VERSION),
        "eigen": str(_fastloop.EIGEN_VERSION),
        "module": str(getattr(_fastloop, "__file__", "")),
    }


def unsupported(
    uam: UAM, ctrl: IKController, uav: UAVController, plant: Plant, eq17: Eq17Variant
) -> str | None:
    """Why this run cannot take the compiled loop, or ``None`` when it can."""
    why = unavailable_reason()
    if why is not None:
        return why
    if type(plant) not in (PaperPlant, FullPlant):
        return f"the compiled loop has no plant {type(plant).__name__}"
    # any IK controller, objective or UAV controller runs: those the loop does not compile
    # (a user's own, the SE(3) controller, SNS limits, ...) are called back (_callbacks)
    if eq17 not in _EQ17:
        return f"the compiled loop has no eq. 17 variant {eq17}"
    model = uam.model
    kinds = {model.joints[j].shortname() for j in range(1, model.njoints)}
    if not kinds <= _JOINTS or model.nq != model.nv + 1:
        other = sorted(kinds - _JOINTS) or ["with more than one configuration entry"]
        return f"the compiled loop has no joint {', '.join(other)} (1-DoF revolute/prismatic)"
    return None


def resolve_engine(
    engine: Engine,
    uam: UAM,
    ctrl: IKController,
    uav: UAVController,
    plant: Plant,
    eq17: Eq17Variant,
) -> Engine:
    """The engine that runs: ``PYTHON`` or ``COMPILED`` (``AUTO`` resolved).

    Raises:
        ParameterError: ``COMPILED`` asked for where it does not apply.
    """
    if engine is Engine.PYTHON:
        return Engine.PYTHON
    why = unsupported(uam, ctrl, uav, plant, eq17)
    if why is None:
        return Engine.COMPILED
    if engine is Engine.COMPILED:
        raise ParameterError(f"engine='compiled' cannot run this: {why}; use engine='auto'")
    global _warned
    core = unavailable_reason()
    if core is not None and not _warned:
        _warned = True
        _log.warning("pinuam: %s; runs use the Python loop (same results, slower)", core)
    return Engine.PYTHON


def _export(uam: UAM, model: pin.Model | None = None) -> tuple[Any, ...]:
    """The joints, inertias, gravity and EE frame of ``uam``'s Pinocchio model (or ``model``)."""
    model = uam.model if model is None else model
    kinds, parents, placements, axes, masses, levers, inertias = [], [], [], [], [], [], []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kinds.append(joint.shortname())
        parents.append(int(model.parents[j]))
        placements.append(np.array(model.jointPlacements[j].homogeneous))
        axis = getattr(joint.extract(), "axis", None) if "Unaligned" in kinds[-1] else None
        axes.append(np.zeros(3) if axis is None else np.array(axis, dtype=float))
        inertia = model.inertias[j]
        masses.append(float(inertia.mass))
        levers.append(np.array(inertia.lever))
        inertias.append(np.array(inertia.inertia))
    frame = uam.model.frames[uam.ee_frame_id]
    return (
        kinds,
        parents,
        placements,
        axes,
        masses,
        levers,
        inertias,
        np.array(model.gravity.linear),
        int(frame.parentJoint),
        np.array(frame.placement.homogeneous),
        np.array(model.armature, dtype=float),
    )


def _fingerprint(exported: tuple[Any, ...], *more: Any) -> bytes:
    """A key that changes whenever any exported number of a model changes (about 30 us)."""
    kinds, parents, placements, axes, masses, levers, inertias, g, ee_parent, ee_M, arm = exported
    numbers = [np.ravel(x) for x in (*placements, *axes, masses, *levers, *inertias, g, ee_M, arm)]
    head = "|".join(kinds) + repr((parents, ee_parent, *(np.ravel(m).tolist() for m in more)))
    return head.encode() + np.concatenate(numbers).tobytes()


def _self_check(loop: Any, uam: UAM, q: np.ndarray) -> None:
    """Compare the compiled model's kinematics and dynamics with Pinocchio's at ``q``."""
    from ..kinematics import BodyKinematics

    rng = np.random.default_rng(0)
    v = rng.standard_normal(uam.model.nv)
    a = rng.standard_normal(uam.model.nv)
    p, J, pG, JG, M, tau = loop.evaluate(q, v, a)
    f = BodyKinematics(uam).frame(q[7:])
    data = uam.model.createData()
    M_ref = pin.crba(uam.model, data, q)
    M_ref = np.triu(M_ref) + np.triu(M_ref, 1).T
    tau_ref = pin.rnea(uam.model, data, q, v, a)
    pairs = ((p, f.B_r_EE), (J, f.B_J_full), (pG, f.B_p_G), (JG, f.B_J_G), (M, M_ref))
    err = max(float(np.max(np.abs(x - y))) for x, y in (*pairs, (tau, tau_ref)))
    if not err <= SELF_CHECK_TOL * max(1.0, float(np.max(np.abs(M_ref)))):
        raise ParameterError(
            f"the compiled model of {uam.name} differs from Pinocchio's by {err:.3g}"
        )


def compiled_loop(
    uam: UAM,
    task_axes: Sequence[int],
    ctrl: IKController,
    eq17: Eq17Variant,
    ee_gain: float,
    dt: float,
) -> Any:
    """The compiled loop of ``uam`` for one task and controller (built once, then cached).

    The cache key holds every number the loop copies from the model, so a model edited
    after a run gets a new loop.

    Raises:
        ParameterError: the loop cannot be built (see :func:`unsupported`) or its model
            fails the self-check against Pinocchio.
    """
    why = unavailable_reason()
    if why is not None:
        raise ParameterError(why)
    kind = _compiled_ik(ctrl)
    with_objective = _with_objective(ctrl, kind)
    obj = ctrl.objective if with_objective else None
    axes = tuple(int(a) for a in obj.axes) if isinstance(obj, CogOffset) else (0,)
    fd = isinstance(obj, CogOffset) and obj.mode is GradientMode.FINITE_DIFFERENCE
    eps = obj.epsilon if isinstance(obj, CogOffset) else 1e-6
    k0 = float(ctrl.k0) if with_objective else 0.0
    gj = None
    if isinstance(ctrl, GeneralizedJacobian) and kind == _GENERALIZED:
        gj = (_DRIFT[ctrl.drift], bool(ctrl.second_order), float(dt))
    kind = 1 if with_objective else 0  # a Python controller: the loop's own IK stays unused
    terms = None if type(obj) is CogOffset else compiled_objective(obj, uam.n_dof)
    exported = _export(uam)
    c_base = np.asarray(uam.B_p_CoGbase, dtype=float)
    rows = tuple(int(a) for a in task_axes)
    key = (
        (rows, kind, k0, axes, fd, eps, _EQ17[eq17], ee_gain, gj, terms),
        _fingerprint(exported, c_base, uam.arm_root_joint),  # a model edited since: new loop
    )

    def make() -> Any:
        loop = _fastloop.Loop(
            *exported,
            int(uam.arm_root_joint),
            c_base,
            list(rows),
            kind,
            k0,
            list(axes),
            fd,
            float(eps),
            _EQ17[eq17],
            float(ee_gain),
            float(SINGULAR_TOL),
        )
        if gj is not None:
            loop.set_generalized(*gj, with_objective)
        for code, weight, t_axes, t_fd, t_eps, c, q_mid in terms or ():
            loop.add_objective(
                code, weight, list(t_axes), t_fd, t_eps, np.array(c), np.array(q_mid)
            )
        _self_check(loop, uam, uam.configuration(np.full(uam.n_dof, 0.3)))
        loop.set_stop_class(StopSimulation)  # a callback's stop is a stop reason, as in Python
        return loop

    return _cached(uam, key, make)


#: Codes of the compiled IK controllers (:func:`_compiled_ik`); -1: called back in Python.
_PYTHON, _PSEUDOINVERSE, _NULLSPACE, _GENERALIZED = -1, 0, 1, 2
_IK_CODES = {
    Pseudoinverse: _PSEUDOINVERSE,
    NullSpace: _NULLSPACE,
    GeneralizedJacobian: _GENERALIZED,
}

#: The generalized Jacobian's drift models, as the compiled loop codes them. In the loop
#: the control wrench is always known, so ``auto`` is ``control``.
_DRIFT = {DriftModel.AUTO: 0, DriftModel.CONTROL: 0, DriftModel.PREVIOUS_STEP: 1,
          DriftModel.MOMENTUM: 2}  # fmt: skip


#: Codes of the compiled objectives (``ObjectiveSum`` in ``csrc/objectives.hpp``).
_COG, _JOINT_LIMITS, _MANIPULABILITY = 0, 1, 2

#: A term of a compiled objective: (code, weight, CoG axes, CoG finite differences, CoG
#: epsilon, joint-limit weights c, joint-limit midpoints): hashable, a cache key's part.
ObjectiveTerm = tuple[
    int, float, tuple[int, ...], bool, float, tuple[float, ...], tuple[float, ...]
]


def compiled_objective(
    obj: Objective | None, n: int, weight: float = 1.0
) -> tuple[ObjectiveTerm, ...] | None:
    """The terms of ``weight * obj`` the compiled loop computes, or None: called back.

    :class:`~pinuam.control.objectives.CogOffset`, :class:`JointLimitDistance` (``n``
    joints), the analytic :class:`Manipulability` and a :class:`WeightedSum` of them
    (nested sums flattened, their weights multiplied). Exact types only: a subclass may
    change the gradient, so it is called back.
    """
    t = type(obj)
    if t is CogOffset:
        assert isinstance(obj, CogOffset)
        fd = obj.mode is GradientMode.FINITE_DIFFERENCE
        return ((_COG, weight, tuple(obj.axes), fd, float(obj.epsilon), (), ()),)
    if t is JointLimitDistance:
        assert isinstance(obj, JointLimitDistance)
        if obj.q_mid.size != n:
            return None  # the Python objective reports the size error
        c, mid = tuple(obj.gradient_weights.tolist()), tuple(obj.q_mid.tolist())
        return ((_JOINT_LIMITS, weight, (), False, 0.0, c, mid),)
    if t is Manipulability:
        assert isinstance(obj, Manipulability)
        if obj.mode is not GradientMode.ANALYTIC:
            return None
        return ((_MANIPULABILITY, weight, (), False, 0.0, (), ()),)
    if t is WeightedSum:
        assert isinstance(obj, WeightedSum)
        out: list[ObjectiveTerm] = []
        for c_i, o in obj.terms:
            sub = compiled_objective(o, n, weight * c_i)
            if sub is None:
                return None
            out.extend(sub)
        return tuple(out)
    return None


def _compiled_ik(ctrl: IKController) -> int:
    """The compiled IK of ``ctrl`` (``_PSEUDOINVERSE``, ...), or ``_PYTHON`` (called back)."""
    if ctrl.limits is not None:
        return _PYTHON  # SNS limits: the whole controller runs in Python
    return _IK_CODES.get(type(ctrl), _PYTHON)


def _with_objective(ctrl: IKController, kind: int) -> bool:
    """The compiled IK adds a secondary objective's rate (eq. 11) to its solution."""
    return kind == _NULLSPACE or (kind == _GENERALIZED and ctrl.k0 > 0)


def _callbacks(loop: Any, r: Any, kin: StepKinematics, ctrl: IKController, uav: Any) -> None:
    """Bind the Python parts of a run to its compiled twin ``r`` (module docstring).

    Each callback takes the step ``k`` and reads the step's kinematics from ``kin``, a
    :class:`~pinuam.kinematics.StepKinematics` whose arrays are read-only views of the
    compiled loop's buffers (:meth:`Loop.views`): the loop fills them before each call,
    so a callback costs one Python call, not a copy of the state.
    """
    kind = _compiled_ik(ctrl)
    python_ik = kind == _PYTHON
    python_objective = (
        _with_objective(ctrl, kind) and compiled_objective(ctrl.objective, kin.uam.n_dof) is None
    )
    python_uav = type(uav) not in (HoverController, GeometricController)
    if not (python_ik or python_objective or python_uav):
        return  # every part compiled: nothing to call back, no views to make
    views = loop.views()
    rows = kin.task_rows
    n = kin.uam.n_dof
    live = StepKinematics(
        uam=kin.uam,
        dt=kin.dt,
        task_rows=rows,
        q=views["q"],
        v=views["v"],
        W_R_B=views["W_R_B"],
        B_J_full=views["B_J_full"],
        B_r_EE=views["B_r_EE"],
        B_p_G=views["B_p_G"],
        B_J_G=views["B_J_G"][:, 6:],
        B_f_ctrl=views["B_f_ctrl"],
    )
    B_v_e, J = views["B_v_e"], views["B_J_full"]
    sliced = isinstance(rows, slice)
    if sliced:  # views of views: they follow the buffers
        live.B_J_task = J[rows, 6:]
    index = np.ix_(rows_as_axes(rows), range(6, 6 + n))

    def at(k: int) -> StepKinematics:
        live.k = k
        if not sliced:
            live.B_J_task = J[index]
        return live

    if python_ik:
        task = B_v_e[rows] if sliced else None
        r.ik = lambda k: ctrl.joint_velocity(at(k), B_v_e[rows] if task is None else task)
    elif python_objective:
        objective, k0 = ctrl.objective, float(ctrl.k0)
        assert objective is not None
        r.objective = lambda k: objective.scaled_gradient(at(k), k0)
    if python_uav:
        q_view, v_view, R_view = views["q"], views["v"], views["W_R_B"]
        dt = float(kin.dt)
        r.uav = lambda k: uav.command(q_view, v_view.tolist(), R_view.tolist(), dt)


@dataclass
class FastRun:
    """One run handed to the compiled loop: its parts and its compiled twin.

    Build it with :meth:`make` after :func:`pinuam.sim.loop._assemble` (row 0 recorded);
    :func:`run_batch` runs it and :meth:`outcome` reads the stop reason and last row.
    """

    loop: Any
    native: Any
    uav: UAVController
    plan: RunPlan
    plant: Plant

    @classmethod
    def make(
        cls,
        loop: Any,
        plan: RunPlan,
        rec: Recorder,
        uav: UAVController,
        stops: StopChecks,
        W_v_des: np.ndarray,
        W_p_des: np.ndarray,
        plant: Plant,
        kin: StepKinematics,
        ctrl: IKController,
    ) -> FastRun:
        """Bind the recorder's rows, the desired EE path, the PID's state and gains, the plant.

        The parts the loop does not compile (``ctrl``, its objective, ``uav``) are bound as
        callbacks reading ``kin``'s model, step and task rows (:func:`_callbacks`).
        """
        for name in ("Q", "V", "B_a_B", "B_f_ctrl", "B_r_EE", "B_p_G"):
            _check_rows(name, getattr(rec, name))
        r = _fastloop.Run()
        if isinstance(plant, FullPlant):
            r.full = _full_plant(plant)
            r.observe = plant.observe if plant.adds_noise else None
        else:
            assert isinstance(plant, PaperPlant)
            r.joint_torque = plant.joint_torque
        r.Q, r.V, r.A, r.F = rec.Q, rec.V, rec.B_a_B, rec.B_f_ctrl
        r.EE, r.PG = rec.B_r_EE, rec.B_p_G
        r.W_v_des = np.ascontiguousarray(W_v_des, dtype=float)
        r.W_p_des = np.ascontiguousarray(W_p_des, dtype=float)
        r.n_steps, r.dt = int(plan.n_steps), float(plan.dt)
        if type(uav) is HoverController:
            r.planar_uav = bool(uav.planar)
            r.set_gains(*uav.pid_gains())
            r.set_hover(float(uav.hover_thrust), float(uav.z_ref), np.array(uav.tau_trim))
            r.set_integrators(uav.int_z, uav.int_roll, uav.int_pitch, uav.int_yaw)
        elif type(uav) is GeometricController:
            g = uav.gains
            r.set_geometric(
                *(np.array(x, dtype=float) for x in (g.k_x, g.k_v, g.k_R, g.k_Omega)),
                uav.mass,
                uav.g,
                uav.J,
                uav.W_p_ref,
                uav.b1d,
                np.array(uav.tau_trim, dtype=float),
            )
        _callbacks(loop, r, kin, ctrl, uav)
        r.cos_tilt = float(stops.cos_tilt)
        r.max_joint_speed = float(stops.max_joint_speed)
        r.max_ee_error = float(stops.max_ee_error)
        r.max_uav_translation = float(stops.max_uav_translation)
        return cls(loop, r, uav, plan, plant)

    def begin(self) -> None:
        """Start the run at its row 0 (then :meth:`advance` it)."""
        self.loop.begin([self.native])

    def advance(self, n: int) -> int:
        """Take up to ``n`` more steps (fewer at the run's end or stop); the last step taken."""
        self.loop.advance([self.native], int(n), BLOCK)
        return int(self.native.k)

    @property
    def running(self) -> bool:
        """The run has begun and has neither stopped nor reached its end."""
        return int(self.native.reason) < 0

    def outcome(self) -> tuple[StopReason, int]:
        """The stop reason and the last recorded row; the PID's integrators written back."""
        r, uav = self.native, self.uav
        if type(uav) is HoverController:
            uav.int_z, uav.int_roll, uav.int_pitch, uav.int_yaw = r.integrators()
        if r.reason < 0:
            raise RuntimeError("FastRun.outcome() of a run that has not run (run_batch first)")
        if isinstance(self.plant, FullPlant) and r.full.touched:
            _write_back(self.plant, r.full)
        reason = REASONS[r.reason] if r.reason > 0 else self.plan.end_reason
        assert reason is not None
        return reason, int(r.last)


def _dynamics(uam: UAM, model: pin.Model) -> Any:
    """The compiled twin of the plant's ``model`` (``uam.model`` or one with a mismatch).

    Cached per model and numbers (a mismatch's model is new at every reset, the same
    numbers give the same twin).
    """
    exported = _export(uam, model)

    def make() -> Any:
        dyn = _fastloop.Dynamics(*exported)
        rng = np.random.default_rng(1)
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        v, tau, f = (rng.standard_normal(n) for n in (model.nv, model.nv, 6))
        fext = pin.StdVec_Force()
        for j in range(model.njoints):
            fext.append(pin.Force(f) if j == 1 else pin.Force.Zero())
        ref = pin.aba(model, model.createData(), q, v, tau, fext)
        err = float(np.max(np.abs(dyn.aba(q, v, tau, f) - ref)))
        if not err <= SELF_CHECK_TOL * max(1.0, float(np.max(np.abs(ref)))):
            raise ParameterError(f"the compiled plant model differs from Pinocchio's by {err:.3g}")
        return dyn

    return _cached(uam, ("dynamics", _fingerprint(exported)), make)


def _full_plant(plant: FullPlant) -> Any:
    """The compiled twin of a reset :class:`FullPlant` (its arrays bound, not copied)."""
    uam, rows = plant.uam, plant.rows
    for name, a in vars(rows).items():
        _check_rows(name, a)
    P = _fastloop.FullPlant()
    P.dyn = _dynamics(uam, plant.model)
    P.n_sub, P.h = int(plant.n_sub), float(plant.h)
    r = len(plant.rotor_set)
    P.A, P.demand_map = plant.A, plant._demand
    P.lb = np.broadcast_to(plant._lb, (r,)).astype(float)
    P.ub = np.broadcast_to(plant._ub, (r,)).astype(float)
    P.alpha_up = np.broadcast_to(plant._alpha_up, (r,)).astype(float)
    P.alpha_down = np.broadcast_to(plant._alpha_down, (r,)).astype(float)
    P.vel_lim, P.eff_lim = plant.servos.velocity_limit, plant.servos.effort_limit
    P.v_min = float(plant._v_min)
    P.kp, P.kd = float(plant.servos.gains.kp), float(plant.servos.gains.kd)
    sv = plant.servos
    if sv.friction_compensation:  # the servos' friction feed-forward (JointServos)
        P.ff_damping, P.ff_friction, P.ff_v_s = sv.ff_damping, sv.ff_friction, float(sv.ff_v_s)
    P.c_base = np.asarray(uam.B_p_CoGbase, dtype=float)
    alloc = plant.alloc
    if type(alloc) is Allocator:  # attitude before altitude, compiled (csrc/allocation.hpp)
        lb, ub = (np.broadcast_to(b, (r,)).astype(float) for b in (alloc.lb, alloc.ub))
        P.set_allocator(alloc.A, np.diag(alloc.W), lb, ub)
    else:  # an allocator of the user's own: called back for a saturated demand
        P.allocate = lambda u: alloc.allocate(u).thrust
    P.wind = plant.wind_proc.step if plant.wind_proc.active else None
    P.rotor_thrust, P.rotor_thrust_cmd = rows.rotor_thrust, rows.rotor_thrust_cmd
    P.rotor_thrust_setpoint, P.joint_torque = rows.rotor_thrust_setpoint, rows.joint_torque
    P.joint_torque_cmd, P.joint_rate_cmd = rows.joint_torque_cmd, rows.joint_rate_cmd
    P.B_f_ext_rows, P.a_rows, P.quat_rows = rows.B_f_ext, rows.a, rows.quat
    P.nu_rows, P.B_f_applied_rows = rows.nu, rows.B_f_applied
    P.joint_servo_torque, P.joint_stop_torque = rows.joint_servo_torque, rows.joint_stop_torque
    P.joint_friction_torque = rows.joint_friction_torque
    pj = plant.passive
    P.set_joints(pj.lower, pj.upper, pj.k_stop, pj.d_stop, pj.damping, pj.friction, pj.v_s)
    P.rk4 = plant.integrator == "rk4"
    P.thrust, P.q_ref, P.qd_cmd_prev = plant.thrust, plant.q_ref, plant.qd_cmd_prev
    P.B_f_ext, P.B_f_applied = plant._B_f_ext, plant._B_f_applied
    return P


def _write_back(plant: FullPlant, P: Any) -> None:
    """The compiled plant's state after its last step, into the Python plant (its last row).

    As the Python plant leaves it: a step that began (``touched``) has set the command,
    the hold and the motors, one that ended (``steps``) the end state too.
    """
    plant.thrust, plant.q_ref, plant.qd_cmd_prev = P.thrust, P.q_ref, P.qd_cmd_prev
    plant._hold = (P.hold_f, P.hold_sp, P.hold_qd)
    if P.steps > 0:
        plant._q_end, plant._v_end = P.q_end, P.v_end
    plant._qd_raw, plant._tau, plant._tau_cmd = P.qd_raw, P.tau, P.tau_cmd
    plant._tau_servo, plant._tau_stop, plant._tau_fric = P.tau_servo, P.tau_stop, P.tau_fric
    plant._B_f_ext, plant._B_f_applied = P.B_f_ext, P.B_f_applied


def _check_rows(name: str, a: np.ndarray) -> None:
    """The loop writes into ``a`` in place: it must not be copied on the way in."""
    if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous
            and a.flags.writeable):  # fmt: skip
        raise ParameterError(f"{name} must be a writeable C-contiguous float64 array")


def run_batch(runs: Sequence[FastRun]) -> None:
    """Run ``runs`` in lockstep, grouped by compiled loop (one model and controller each)."""
    groups: dict[int, tuple[Any, list[Any]]] = {}
    for run in runs:
        groups.setdefault(id(run.loop), (run.loop, []))[1].append(run.native)
    for loop, natives in groups.values():
        loop.run_batch(natives, BLOCK)
