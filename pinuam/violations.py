r"""Physical-limit checks of a run: which joint and rotor limits it crossed, when and how far.

A run can follow its trajectory and still be unphysical: a joint past its URDF range, a
joint rate or torque the servos cannot make, a rotor asked for more thrust than it has.
:func:`check_run` lists every such limit once, as a :class:`Violation` with the time of
its first crossing and the worst value seen; :func:`summary_lines` turns the list into
one warning line per kind (the CLI prints them on stderr).

What happened, and what was asked. The checks judge what the run did: the recorded
``q`` and ``qd``, the joint torques and the rotor thrusts the actuators gave. A plant
with actuators also records their commands (``joint_rate_cmd``, ``joint_torque_cmd``,
``rotor_thrust_cmd``); a command past its limit was clipped, and is reported as a
saturation (``servo 1 saturated: asked 3.16e3 N·m, gave 1.00 N·m ... for 2.30 s``), a
kind of its own, never as a value the joint or rotor reached. Every number a violation
quotes is an entry of the array it names (:attr:`Violation.source`).

Joint torques. A plant with servos records them (``extras["joint_torque"]``). The paper
plant prescribes the joint motion instead, so :func:`joint_torques` reconstructs the
torque the joints must have produced by inverse dynamics at the state eq. 16 was
evaluated at (:func:`step_generalized_forces`):

.. math::

    \tau_k = \mathrm{RNEA}(q_k^\star, v_k^\star, [{}^B a_{B,k};\ \ddot q_k])_{6:}, \quad
    q_k^\star = (x_{b,k-1}, q_k),\ v_k^\star = (\nu_{b,k-1}, \dot q_k),\
    \ddot q_k = (\dot q_k - \dot q_{k-1}) / \Delta t,

whose base rows are then the control wrench :math:`[0, 0, U_1, \tau_B]` exactly (eq. 16
solved for :math:`{}^B a_B`), an independent consistency check.

Rotor thrusts. A plant with rotors records the thrusts they gave
(``extras["rotor_thrust"]``) and the unsaturated demand (``rotor_thrust_cmd``); for
the paper plant :func:`rotor_thrusts_for` gives
the thrusts a rotor set would need for each row's control wrench, from the allocator's
*unsaturated* (weighted pseudoinverse) solution, so that out-of-range thrusts show up
(reported as what a rotor *would need*).

A value exactly at a limit is not a violation (relative tolerance :data:`REL_TOL`).
"""

from __future__ import annotations

import dataclasses
import math
import weakref
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

from .enums import StopReason, StrEnum
from .errors import ParameterError

if TYPE_CHECKING:
    from .actuation.rotors import RotorSet
    from .model import UAM
    from .result import Result
    from .trajectories import Trajectory

__all__ = [
    "REL_TOL",
    "SATURATION_KINDS",
    "LimitSet",
    "Violation",
    "ViolationKind",
    "check_run",
    "control_wrenches",
    "joint_torques",
    "rotor_thrusts_for",
    "step_generalized_forces",
    "summary_lines",
    "trajectory_start_warning",
]

Array = NDArray[np.float64]

#: Relative tolerance of every limit check: ``x`` violates ``x <= b`` when
#: ``x > b + REL_TOL * max(1, |b|)``.
REL_TOL = 1e-9
#: URDF effort limits above this [N·m] mean "no limit" (as do 0 and non-finite values).
EFFORT_NO_LIMIT = 1e10


class ViolationKind(StrEnum):
    """Which kind of limit a :class:`Violation` is about.

    The first four judge what happened (the recorded state and actuator outputs); the
    three ``*_saturation`` kinds say that a command went past a limit and was clipped.
    """

    JOINT_POSITION = "joint_position"  #: an achieved joint angle outside its URDF range [rad]
    JOINT_SPEED = "joint_speed"  #: an achieved joint rate above its velocity limit [rad/s]
    JOINT_TORQUE = "joint_torque"  #: an achieved joint torque above its effort limit [N·m]
    ROTOR_THRUST = "rotor_thrust"  #: an achieved (or needed) rotor thrust outside its range [N]
    RATE_SATURATION = "rate_saturation"  #: a joint rate command clipped to its limit [rad/s]
    SERVO_SATURATION = "servo_saturation"  #: a servo torque command clipped to its limit [N·m]
    ROTOR_SATURATION = "rotor_saturation"  #: a rotor thrust command clipped to its range [N]
    DIVERGED = "diverged"  #: non-finite state, or the run stopped as diverged


#: The saturation kinds: a command (``worst_value``, from array ``source``) clipped.
SATURATION_KINDS = frozenset(
    {ViolationKind.RATE_SATURATION, ViolationKind.SERVO_SATURATION, ViolationKind.ROTOR_SATURATION}
)


#: Per kind: what is measured (for messages), its unit, and the noun of its index.
_KIND_TEXT: dict[ViolationKind, tuple[str, str, str]] = {
    ViolationKind.JOINT_POSITION: ("position", "rad", "joint"),
    ViolationKind.JOINT_SPEED: ("speed", "rad/s", "joint"),
    ViolationKind.JOINT_TORQUE: ("torque", "N·m", "joint"),
    ViolationKind.ROTOR_THRUST: ("thrust", "N", "rotor"),
    ViolationKind.RATE_SATURATION: ("rate", "rad/s", "joint"),
    ViolationKind.SERVO_SATURATION: ("torque", "N·m", "servo"),
    ViolationKind.ROTOR_SATURATION: ("thrust", "N", "rotor"),
    ViolationKind.DIVERGED: ("tilt", "rad", ""),
}

#: Per kind: the head of its :func:`summary_lines` line.
_SUMMARY_HEAD: dict[ViolationKind, str] = {
    ViolationKind.JOINT_POSITION: "joint position limits crossed",
    ViolationKind.JOINT_SPEED: "joint speed limits crossed",
    ViolationKind.JOINT_TORQUE: "joint torque limits crossed",
    ViolationKind.ROTOR_THRUST: "rotor thrust limits crossed",
    ViolationKind.RATE_SATURATION: "joint rate commands saturated",
    ViolationKind.SERVO_SATURATION: "servo torques saturated",
    ViolationKind.ROTOR_SATURATION: "rotor thrusts saturated",
    ViolationKind.DIVERGED: "the run diverged",
}


def _sig3(x: float) -> str:
    """``x`` to 3 significant figures, trailing zeros kept (``2.90``, ``159``, ``0.0300``)."""
    if not math.isfinite(x) or x == 0:
        return f"{x:g}"
    s = f"{x:#.3g}"
    if "e" in s:
        mantissa, exp = s.split("e")
        return f"{mantissa.rstrip('.')}e{int(exp)}"
    return s.rstrip(".")


def _float_to_json(x: float) -> float | str:
    """A float for strict JSON: non-finite values as ``"inf"``, ``"-inf"``, ``"nan"``."""
    return float(x) if math.isfinite(x) else str(float(x))


@dataclass(frozen=True)
class Violation:
    """One violated limit of a run.

    Every number a violation quotes comes from a recorded array of the run (or, for a
    run without such a record, from a named reconstruction), named by ``source`` and
    ``achieved_source``; limits come from the :class:`LimitSet`, times from ``t``.

    Attributes:
        kind: Which limit (:class:`ViolationKind`).
        index: Joint, servo or rotor number 1..n; ``None`` for whole-run kinds
            (``diverged``).
        first_time_s: Time of the first violation [s].
        worst_value: The value farthest past the limit, signed as observed (SI: rad,
            rad/s, N·m, N; for ``diverged`` the largest finite base tilt [rad]); for a
            saturation kind, the peak of the command (what was asked).
        limit: The bound it crossed (SI, signed: ``-10`` for a joint rate of ``-159``
            rad/s; ``nan`` for ``diverged``).
        unit: The unit of ``worst_value`` and ``limit``.
        other_limit: The opposite bound of the allowed range when it has one (for the
            message: ``±1.67 rad`` for a symmetric range, ``[0, 32.9] N`` otherwise).
        source: The array ``worst_value`` is an entry of: a result field (``q``,
            ``qd``, ``tilt``), an ``extras`` key (``joint_torque``, ``rotor_thrust``,
            ``joint_torque_cmd``, ...), or a reconstruction (``inverse_dynamics``:
            :func:`joint_torques`; ``rotor_thrust_needed``: :func:`rotor_thrusts_for`).
        achieved: For a saturation kind, what the actuator gave at the row of the
            command's peak (an entry of ``achieved_source``); else ``None``.
        achieved_source: The array ``achieved`` is an entry of (``qd``,
            ``joint_torque``, ``rotor_thrust``), or ``None``.
        duration_s: For a saturation kind, the total time the command was past the
            limit (rows times the step) [s]; else ``None``.
    """

    kind: ViolationKind
    index: int | None
    first_time_s: float
    worst_value: float
    limit: float
    unit: str
    other_limit: float | None = None
    source: str | None = None
    achieved: float | None = None
    achieved_source: str | None = None
    duration_s: float | None = None

    def _range_text(self) -> str:
        """The allowed range: ``±1.67 rad``, ``[0, 32.9] N`` or ``1.67 rad``."""
        lim, other, u = self.limit, self.other_limit, self.unit
        if other is None or not math.isfinite(other):
            return f"{_sig3(lim)} {u}"
        if math.isclose(other, -lim, rel_tol=1e-9, abs_tol=1e-300):
            return f"±{_sig3(abs(lim))} {u}"
        lo, hi = sorted((lim, other))
        return f"[{_sig3(lo)}, {_sig3(hi)}] {u}"

    def _saturation_text(self) -> str:
        """``asked 3.16e3 N·m, gave 1.00 N·m (limit ±1.00 N·m) for 2.30 s from t = 0.5 s``."""
        u = self.unit
        gave = "" if self.achieved is None else f", gave {_sig3(self.achieved)} {u}"
        during = "" if self.duration_s is None else f" for {_sig3(self.duration_s)} s"
        return (
            f"asked {_sig3(self.worst_value)} {u}{gave} (limit {self._range_text()})"
            f"{during} from t = {_sig3(self.first_time_s)} s"
        )

    def describe(self) -> str:
        """One human line.

        Examples: ``joint 3 position reached 2.90 rad at t = 4.12 s (limit ±1.67 rad)``;
        ``servo 1 saturated: asked 3.16e3 N·m, gave 1.00 N·m (limit ±1.00 N·m) for
        2.30 s from t = 0.512 s``.
        """
        t = _sig3(self.first_time_s)
        if self.kind is ViolationKind.DIVERGED:
            tilt = f"largest tilt {_sig3(self.worst_value)} {self.unit}"
            return f"the run diverged at t = {t} s ({tilt})"
        what, _, noun = _KIND_TEXT[self.kind]
        if self.kind in SATURATION_KINDS:
            return f"{noun} {self.index} {what} saturated: {self._saturation_text()}"
        verb = "would need" if self.source == "rotor_thrust_needed" else "reached"
        return (
            f"{noun} {self.index} {what} {verb} {_sig3(self.worst_value)} {self.unit} "
            f"at t = {t} s (limit {self._range_text()})"
        )

    def to_dict(self) -> dict[str, Any]:
        """A strict-JSON dict (non-finite floats as strings), read back by :meth:`from_dict`."""

        def opt(x: float | None) -> float | str | None:
            return None if x is None else _float_to_json(x)

        return {
            "kind": str(self.kind),
            "index": self.index,
            "first_time_s": _float_to_json(self.first_time_s),
            "worst_value": _float_to_json(self.worst_value),
            "limit": _float_to_json(self.limit),
            "unit": self.unit,
            "other_limit": opt(self.other_limit),
            "source": self.source,
            "achieved": opt(self.achieved),
            "achieved_source": self.achieved_source,
            "duration_s": opt(self.duration_s),
        }

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Violation:
        """The violation of :meth:`to_dict` (files without the newer keys read as ``None``).

        Raises:
            ParameterError: an unknown kind or a missing key.
        """

        def opt(key: str, cast: Any = float) -> Any:
            x = d.get(key)
            return None if x is None else cast(x)

        try:
            return cls(
                kind=ViolationKind(str(d["kind"])),
                index=opt("index", int),
                first_time_s=float(d["first_time_s"]),
                worst_value=float(d["worst_value"]),
                limit=float(d["limit"]),
                unit=str(d["unit"]),
                other_limit=opt("other_limit"),
                source=opt("source", str),
                achieved=opt("achieved"),
                achieved_source=opt("achieved_source", str),
                duration_s=opt("duration_s"),
            )
        except (KeyError, ValueError, TypeError) as exc:
            raise ParameterError(f"not a violation dict ({exc}): {d!r}") from None


def _readonly(x: Any, size: int | None, name: str) -> Array:
    """``x`` as a read-only float vector of ``size`` entries, else :class:`ParameterError`."""
    a = np.array(x, dtype=float).reshape(-1)
    if size is not None and a.shape != (size,):
        raise ParameterError(f"{name} needs {size} values, got {a.shape[0]}")
    if np.any(np.isnan(a)):
        raise ParameterError(f"{name} has NaN entries: {a.tolist()}")
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class LimitSet:
    """The limits :func:`check_run` checks (SI; ``inf`` entries mean no limit).

    Attributes:
        q_lower: Joint position lower limits (n) [rad].
        q_upper: Joint position upper limits (n) [rad].
        qd_max: Joint speed limits (n) [rad/s], on ``|qd|``.
        tau_max: Joint torque (effort) limits (n) [N·m], on ``|tau|``.
        rotor_thrust_min: Rotor thrust lower limits (r) [N], or ``None`` (no rotor model).
        rotor_thrust_max: Rotor thrust upper limits (r) [N], or ``None``.

    Raises:
        ParameterError: arrays of different lengths, NaN entries, or only one of the
            rotor limits given.
    """

    q_lower: Array
    q_upper: Array
    qd_max: Array
    tau_max: Array
    rotor_thrust_min: Array | None = None
    rotor_thrust_max: Array | None = None

    def __post_init__(self) -> None:
        """Normalise to read-only float arrays and check the lengths."""
        s = object.__setattr__
        n = np.size(self.q_lower)
        for name in ("q_lower", "q_upper", "qd_max", "tau_max"):
            s(self, name, _readonly(getattr(self, name), n, name))
        lo, hi = self.rotor_thrust_min, self.rotor_thrust_max
        if (lo is None) != (hi is None):
            raise ParameterError("give both rotor_thrust_min and rotor_thrust_max, or neither")
        if lo is not None:
            s(self, "rotor_thrust_min", _readonly(lo, None, "rotor_thrust_min"))
            s(self, "rotor_thrust_max", _readonly(hi, np.size(lo), "rotor_thrust_max"))

    @property
    def n_joints(self) -> int:
        """Number of arm joints."""
        return int(self.q_lower.size)

    @classmethod
    def from_uam(cls, uam: UAM, rotors: RotorSet | None = None) -> LimitSet:
        """The URDF limits of ``uam`` and, when given, the thrust limits of ``rotors``.

        Effort limits of 0, non-finite or above :data:`EFFORT_NO_LIMIT` mean no limit.

        Args:
            uam: The aerial manipulator (its ``q_lower``, ``q_upper``, ``qd_limit`` and
                the model's ``effortLimit`` of the arm joints).
            rotors: The rotor set, or ``None`` for a run without a rotor model.
        """
        effort = np.asarray(uam.model.effortLimit, dtype=float)[uam.arm_v_index]
        tau = np.where(
            np.isfinite(effort) & (effort > 0) & (effort <= EFFORT_NO_LIMIT), effort, np.inf
        )
        return cls(
            q_lower=uam.q_lower,
            q_upper=uam.q_upper,
            qd_max=uam.qd_limit,
            tau_max=tau,
            rotor_thrust_min=None if rotors is None else rotors.thrust_min,
            rotor_thrust_max=None if rotors is None else rotors.thrust_max,
        )


# ---------------------------------------------------------------------------- reconstructions
def step_generalized_forces(uam: UAM, result: Result) -> Array:
    r"""Inverse dynamics of every row at the state eq. 16 was evaluated at, (N, nv).

    Row ``k >= 1`` is ``pin.rnea(q*, v*, a)`` at the configuration (base pose of row
    ``k-1``, joint angles of row ``k``), the velocity (base twist of row ``k-1``, joint
    rates of row ``k``) and ``a = [B_a_B[k], (qd_k - qd_{k-1}) / dt]``; row 0 uses the
    row-0 state and no joint acceleration. For a paper-plant run the base rows equal
    the control wrench ``[0, 0, U1, tau]`` (eq. 16) and the arm rows are the joint
    torques :func:`joint_torques` returns.

    Args:
        uam: The model the run used.
        result: The run.

    Returns:
        Generalized forces (N, nv): base wrench in B [N, N·m], then joint torques [N·m].

    Raises:
        ParameterError: the result's joint count is not the model's.
    """
    model = uam.model
    n, N = uam.n_dof, len(result.t)
    if result.q.shape != (N, n) or model.nq != 7 + n:
        raise ParameterError(
            f"{uam.name}: the result has {result.q.shape[1]} joint angles per row, "
            f"the model {n} (nq = {model.nq})"
        )
    prev = np.concatenate([[0], np.arange(N - 1)])  # row k's base state is row k-1's
    Q = np.column_stack([result.W_p_B[prev], result.W_quat_B[prev], result.q])
    V = np.column_stack([result.B_nu_B[prev], result.qd])
    qdd = np.zeros((N, n))
    if N > 1:
        qdd[1:] = np.diff(result.qd, axis=0) / result.dt
    A = np.column_stack([result.B_a_B, qdd])
    # every row at once: Pinocchio's rneaInParallel over a ModelPool (the same RNEA,
    # bit for bit, at half the cost of a Python loop of pin.rnea)
    tau = pin.rneaInParallel(1, _model_pool(model), Q.T, V.T, A.T)
    return np.ascontiguousarray(tau.T)


_POOLS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _model_pool(model: pin.Model) -> pin.ModelPool:
    """A one-thread :class:`pinocchio.ModelPool` of ``model``, kept while it lives."""
    pool = _POOLS.get(model)
    if pool is None:
        pool = _POOLS[model] = pin.ModelPool(model, 1)
    return pool


def joint_torques(uam: UAM, result: Result) -> Array:
    """The torque each arm joint must have produced at each row (N, n) [N·m].

    For a run without recorded joint torques (the paper plant prescribes the joint
    motion): the arm rows of :func:`step_generalized_forces`.
    """
    return step_generalized_forces(uam, result)[:, 6:]


def control_wrenches(result: Result) -> Array:
    """The control wrench ``[0, 0, U1, tau]`` of every row (N, 6), at the base origin in B."""
    U = np.asarray(result.U, dtype=float)
    return np.column_stack([np.zeros((len(U), 2)), U])


def rotor_thrusts_for(result: Result, rotors: RotorSet) -> Array:
    """The thrusts ``rotors`` would need for each row's control wrench (N, r) [N].

    The allocator's unsaturated solution: the weighted pseudoinverse
    ``pinv(W A) W w`` of :class:`~pinuam.actuation.Allocator` (what ``allocate``
    returns whenever it is within the limits), so thrusts outside the limits stay
    visible instead of being clipped.
    """
    M = _demand_matrix(rotors)  # (r, 6)
    return np.asarray(control_wrenches(result) @ M.T, dtype=float)


_DEMAND: dict[int, tuple[weakref.ref, Array]] = {}


def _demand_matrix(rotors: RotorSet) -> Array:
    """``pinv(W A) W`` of the allocator of ``rotors``, kept while that (frozen) set lives."""
    from .actuation.allocation import Allocator

    hit = _DEMAND.get(id(rotors))
    if hit is not None and hit[0]() is rotors:
        return hit[1]
    alloc = Allocator(rotors)
    M: Array = np.asarray(np.linalg.pinv(alloc.W @ alloc.A) @ alloc.W, dtype=np.float64)
    M.setflags(write=False)
    key = id(rotors)

    def forget(_: weakref.ref, key: int = key) -> None:
        _DEMAND.pop(key, None)

    _DEMAND[key] = (weakref.ref(rotors, forget), M)
    return M


# ---------------------------------------------------------------------------- checks
def _exceed(x: Array, lo: Array, hi: Array) -> tuple[Array, Array]:
    """Amounts (N, m) by which ``x`` is below ``lo`` and above ``hi`` (0 within tolerance)."""
    with np.errstate(invalid="ignore"):
        tol_lo = REL_TOL * np.maximum(1.0, np.where(np.isfinite(lo), np.abs(lo), 1.0))
        tol_hi = REL_TOL * np.maximum(1.0, np.where(np.isfinite(hi), np.abs(hi), 1.0))
        below = np.where(x < lo - tol_lo, lo - x, 0.0)
        above = np.where(x > hi + tol_hi, x - hi, 0.0)
    return np.nan_to_num(below), np.nan_to_num(above)


_BLOCK = 64  # rows reduced together by _column_extrema


def _column_extrema(x: Array) -> tuple[Array, Array]:
    """Each column's min and max of ``x`` (N, m), NaN if it holds one (``x.min(axis=0)``).

    numpy reduces a C-ordered (N, m) array along its rows m entries at a time; viewed as
    (N / B, B m) the reduction runs along rows of B m entries, then over the B blocks.
    Exact (a min is a min), some 50 times faster for N = 30000, m = 5.
    """
    N, m = x.shape
    nf = N - N % _BLOCK
    if nf == 0:
        return x.min(axis=0), x.max(axis=0)
    blocks = x[:nf].reshape(-1, _BLOCK * m)
    lo = blocks.min(axis=0).reshape(_BLOCK, m).min(axis=0)
    hi = blocks.max(axis=0).reshape(_BLOCK, m).max(axis=0)
    if nf < N:
        lo = np.minimum(lo, x[nf:].min(axis=0))
        hi = np.maximum(hi, x[nf:].max(axis=0))
    return lo, hi


def _within(x: Array, lo: Array, hi: Array) -> bool:
    """Every entry of ``x`` (N, m) is inside ``[lo, hi]`` within tolerance (two reductions)."""
    if not x.size:
        return True
    with np.errstate(invalid="ignore"):
        tol_lo = REL_TOL * np.maximum(1.0, np.where(np.isfinite(lo), np.abs(lo), 1.0))
        tol_hi = REL_TOL * np.maximum(1.0, np.where(np.isfinite(hi), np.abs(hi), 1.0))
        x_min, x_max = _column_extrema(x)
        # a NaN fails both comparisons and goes to the full check
        return bool(np.all(x_min >= lo - tol_lo) and np.all(x_max <= hi + tol_hi))


def _range_violations(
    kind: ViolationKind, t: Array, x: Array, lo: Array, hi: Array, source: str
) -> list[Violation]:
    """One violation per column of ``x`` (N, m, the array named ``source``) leaving ``[lo, hi]``."""
    if _within(x, lo, hi):  # the common case, without the per-row arrays
        return []
    below, above = _exceed(x, lo, hi)
    out = []
    unit = _KIND_TEXT[kind][1]
    for j in np.flatnonzero((below > 0).any(axis=0) | (above > 0).any(axis=0)):
        first = int(np.argmax((below[:, j] > 0) | (above[:, j] > 0)))
        kb, ka = int(np.argmax(below[:, j])), int(np.argmax(above[:, j]))
        low_side = below[kb, j] > above[ka, j]
        k = kb if low_side else ka
        limit, other = (lo[j], hi[j]) if low_side else (hi[j], lo[j])
        out.append(
            Violation(
                kind=kind,
                index=int(j) + 1,
                first_time_s=float(t[first]),
                worst_value=float(x[k, j]),
                limit=float(limit),
                unit=unit,
                other_limit=float(other) if math.isfinite(other) else None,
                source=source,
            )
        )
    return out


@dataclass(frozen=True)
class _Command:
    """A command array and what the actuator gave (same shape), by their array names."""

    kind: ViolationKind
    cmd: Array
    cmd_name: str
    achieved: Array | None
    achieved_name: str | None


def _saturations(c: _Command, t: Array, dt: float, lo: Array, hi: Array) -> list[Violation]:
    """One saturation per column of ``c.cmd`` leaving ``[lo, hi]``: peak, limit, duration.

    The peak is the command farthest past its limit; ``achieved`` is what the actuator
    gave at that row; the duration counts the rows past the limit, ``dt`` each.
    """
    found = _range_violations(c.kind, t, c.cmd, lo, hi, c.cmd_name)
    if not found:
        return found
    below, above = _exceed(c.cmd, lo, hi)
    out = []
    for v in found:
        j = int(v.index or 1) - 1
        past = (below[:, j] > 0) | (above[:, j] > 0)
        k = int(np.argmax(c.cmd[:, j] == v.worst_value))  # the peak's row
        gave = None if c.achieved is None else float(c.achieved[k, j])
        out.append(
            dataclasses.replace(
                v,
                achieved=gave,
                achieved_source=None if c.achieved is None else c.achieved_name,
                duration_s=float(np.count_nonzero(past)) * dt,
            )
        )
    return out


def _bad_rows(*arrays: Array) -> NDArray[np.bool_]:
    """Rows (N,) where any of ``arrays`` (N, m_i) is not finite (no stacking: one test each)."""
    bad = np.zeros(len(arrays[0]), dtype=bool)
    for x in arrays:
        fin = np.isfinite(x)
        if not fin.all():
            bad |= ~fin.all(axis=1)
    return bad


def _divergence(result: Result) -> list[Violation]:
    """A ``diverged`` violation when the run stopped as diverged or has a non-finite state."""
    bad = _bad_rows(result.W_p_B, result.W_quat_B, result.B_nu_B, result.q, result.qd, result.B_a_B)
    if not (bad.any() or str(result.stop_reason) == StopReason.DIVERGED):
        return []
    first = int(np.argmax(bad)) if bad.any() else len(result.t) - 1
    tilt = result.tilt[~bad]
    worst = float(np.max(tilt)) if tilt.size else math.nan
    return [
        Violation(
            ViolationKind.DIVERGED, None, float(result.t[first]), worst, math.nan, "rad",
            source="tilt",
        )
    ]  # fmt: skip


def _extra(result: Result, key: str, shape: tuple[int, int]) -> Array | None:
    """``result.extras[key]`` as a float array of ``shape``, ``None`` when not recorded.

    Raises:
        ParameterError: recorded with another shape.
    """
    if key not in result.extras:
        return None
    x = np.asarray(result.extras[key], dtype=float)
    if x.shape != shape:
        raise ParameterError(f"extras[{key!r}] has shape {x.shape}, the limits need {shape}")
    return x


def _rotor_thrusts(
    result: Result, limits: LimitSet, rotors: RotorSet | None
) -> tuple[Array, str] | None:
    """The thrusts to judge and their array's name: recorded, else reconstructed, else ``None``.

    A run with rotors records what they gave (``rotor_thrust``); for one without (the
    paper plant) :func:`rotor_thrusts_for` gives what they would have needed.
    """
    if limits.rotor_thrust_min is None:
        return None
    shape = (len(result.t), limits.rotor_thrust_min.size)
    T = _extra(result, "rotor_thrust", shape)
    if T is not None:
        return T, "rotor_thrust"
    if rotors is None:
        if "rotor_thrust_cmd" in result.extras:
            return None  # only the commands: judged as saturation
        raise ParameterError(
            "the limits have rotor thrust limits but the run recorded no rotor thrusts: "
            "give rotors= to reconstruct them"
        )
    T = rotor_thrusts_for(result, rotors)
    if T.shape != shape:
        raise ParameterError(
            f"rotor thrusts of shape {T.shape} do not match {shape[1]} rotor limits over "
            f"{shape[0]} rows"
        )
    return T, "rotor_thrust_needed"


def _commands(result: Result, limits: LimitSet) -> list[tuple[_Command, Array, Array]]:
    """The recorded commands of a plant with actuators, each with its limits ``(lo, hi)``."""
    N, n = len(result.t), limits.n_joints
    out = []
    rate = _extra(result, "joint_rate_cmd", (N, n))
    if rate is not None:
        c = _Command(ViolationKind.RATE_SATURATION, rate, "joint_rate_cmd", result.qd, "qd")
        out.append((c, -limits.qd_max, limits.qd_max))
    tau = _extra(result, "joint_torque_cmd", (N, n))
    if tau is not None and np.any(np.isfinite(limits.tau_max)):
        name = "joint_servo_torque" if "joint_servo_torque" in result.extras else "joint_torque"
        gave = _extra(result, name, (N, n))
        c = _Command(ViolationKind.SERVO_SATURATION, tau, "joint_torque_cmd", gave, name)
        out.append((c, -limits.tau_max, limits.tau_max))
    lo, hi = limits.rotor_thrust_min, limits.rotor_thrust_max
    if lo is not None and hi is not None:
        T = _extra(result, "rotor_thrust_cmd", (N, lo.size))
        if T is not None:
            gave = _extra(result, "rotor_thrust", (N, lo.size))
            c = _Command(ViolationKind.ROTOR_SATURATION, T, "rotor_thrust_cmd", gave,
                         "rotor_thrust")  # fmt: skip
            out.append((c, lo, hi))
    return out


def check_run(
    result: Result, uam: UAM, limits: LimitSet | None = None, rotors: RotorSet | None = None
) -> tuple[Violation, ...]:
    """Every physical limit ``result`` violated, one :class:`Violation` per joint or rotor.

    Judges what happened: the recorded joint positions ``q`` and speeds ``qd``, the
    joint torques (``extras["joint_torque"]`` when recorded, else :func:`joint_torques`)
    and the rotor thrusts (``extras["rotor_thrust"]`` when recorded, else what
    :func:`rotor_thrusts_for` says ``rotors`` would need). A recorded command past its
    limit (``joint_rate_cmd``, ``joint_torque_cmd``, ``rotor_thrust_cmd``: clipped by
    the plant) is a saturation, with the asked peak, what was given and for how long.
    Then divergence. Rows with a non-finite state are only reported as ``diverged``.

    Args:
        result: The run.
        uam: The model it ran.
        limits: The limits; default :meth:`LimitSet.from_uam` of ``uam`` and ``rotors``.
        rotors: The rotor set, to reconstruct the thrusts of a run without a rotor model.

    Returns:
        The violations, by kind (declaration order of :class:`ViolationKind`), then index.

    Raises:
        ParameterError: limits of another joint count, rotor limits without recorded or
            reconstructible thrusts, or mismatched shapes.
    """
    if limits is None:
        limits = LimitSet.from_uam(uam, rotors)
    n = uam.n_dof
    if limits.n_joints != n:
        raise ParameterError(f"the limits are for {limits.n_joints} joints, {uam.name} has {n}")
    t = np.asarray(result.t, dtype=float)
    out = _divergence(result)
    bad = _bad_rows(result.q, result.qd, result.B_a_B, result.W_p_B, result.B_nu_B)
    every = not bad.any()  # the common case: no row to drop, no copies
    t_ok = t if every else t[~bad]

    def rows(x: Array | None) -> Any:
        return x if (every or x is None) else x[~bad]

    def check(kind: ViolationKind, x: Any, lo: Array, hi: Array, source: str) -> None:
        out.extend(_range_violations(kind, t_ok, rows(np.asarray(x, float)), lo, hi, source))

    check(ViolationKind.JOINT_POSITION, result.q, limits.q_lower, limits.q_upper, "q")
    check(ViolationKind.JOINT_SPEED, result.qd, -limits.qd_max, limits.qd_max, "qd")
    if np.any(np.isfinite(limits.tau_max)):
        # the actuators' torque against their effort limit: a full plant's servo torque
        # (its joint_torque adds the stops and friction, which are not the servos')
        name = "joint_servo_torque" if "joint_servo_torque" in result.extras else "joint_torque"
        tau = _extra(result, name, result.q.shape)
        name = "inverse_dynamics" if tau is None else name
        tau = joint_torques(uam, result) if tau is None else tau
        check(ViolationKind.JOINT_TORQUE, tau, -limits.tau_max, limits.tau_max, name)
    thrusts = _rotor_thrusts(result, limits, rotors)
    if thrusts is not None:
        assert limits.rotor_thrust_min is not None and limits.rotor_thrust_max is not None
        T, name = thrusts
        check(ViolationKind.ROTOR_THRUST, T, limits.rotor_thrust_min, limits.rotor_thrust_max, name)
    dt = result.dt
    for c, lo, hi in _commands(result, limits):
        c = dataclasses.replace(c, cmd=rows(c.cmd), achieved=rows(c.achieved))
        out.extend(_saturations(c, t_ok, dt, lo, hi))
    order = list(ViolationKind)
    return tuple(sorted(out, key=lambda v: (order.index(v.kind), v.index or 0)))


# ---------------------------------------------------------------------------- reporting
def _severity(v: Violation) -> float:
    """How far past its limit a violation went, relative to the size of the range."""
    if v.kind is ViolationKind.DIVERGED:
        return math.inf
    scale = max(abs(v.limit), abs(v.other_limit or 0.0), 1e-12)
    return abs(v.worst_value - v.limit) / scale


def summary_lines(violations: Sequence[Violation]) -> list[str]:
    """One warning line per kind of violation, naming the worst joint or rotor of the kind.

    Examples: ``warning: joint position limits crossed: joint 3 reached 2.90 rad at
    t = 4.12 s (limit ±1.67 rad); 2 joints in all``; ``warning: servo torques
    saturated: servo 1 asked 3.16e3 N·m, gave 1.00 N·m (limit ±1.00 N·m) for 2.30 s
    from t = 0.512 s``. The worst is the one farthest past its limit relative to its
    range; values have 3 significant figures, each an entry of the array the
    violation names (:attr:`Violation.source`, :attr:`Violation.achieved_source`).
    """
    lines = []
    for kind in ViolationKind:
        group = [v for v in violations if v.kind is kind]
        if not group:
            continue
        head = _SUMMARY_HEAD[kind]
        worst = max(group, key=_severity)
        if kind is ViolationKind.DIVERGED:
            lines.append(f"warning: {worst.describe()}")
            continue
        noun = _KIND_TEXT[kind][2]
        if kind in SATURATION_KINDS:
            text = f"{noun} {worst.index} {worst._saturation_text()}"
        else:
            verb = "would need" if worst.source == "rotor_thrust_needed" else "reached"
            text = (
                f"{noun} {worst.index} {verb} {_sig3(worst.worst_value)} {worst.unit} at "
                f"t = {_sig3(worst.first_time_s)} s (limit {worst._range_text()})"
            )
        if len(group) > 1:
            text += f"; {len(group)} {noun}s in all"
        lines.append(f"warning: {head}: {text}")
    return lines


def trajectory_start_warning(
    trajectory: str | Trajectory, dt: float, tol_mps: float = 1e-6
) -> str | None:
    """A one-line warning when ``trajectory`` does not start at rest, else ``None``.

    A trajectory whose EE velocity at t = 0 is not ~0 asks the arm to reach that speed
    in the first step of ``dt``: an acceleration of ``|v(0)| / dt`` and a torque spike
    (a figure-eight that starts moving gave 4.7 N·m).

    Args:
        trajectory: A trajectory or its name (:func:`~pinuam.trajectories.get_trajectory`).
        dt: Time step of the run [s].
        tol_mps: EE speeds at t = 0 up to this count as at rest [m/s].

    Raises:
        ParameterError: ``dt`` is not a positive number.
    """
    from .trajectories import get_trajectory

    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt must be a positive number of seconds, got {dt!r}")
    traj = get_trajectory(trajectory)
    _, v = traj.sample(np.array([0.0]))
    speed = float(np.linalg.norm(v[0]))
    if not speed > tol_mps:
        return None
    return (
        f"warning: trajectory {traj.name!r} does not start at rest: the EE speed at t = 0 is "
        f"{_sig3(speed)} m/s, reached in the first {_sig3(dt)} s step "
        f"({_sig3(speed / dt)} m/s² of EE acceleration): expect a joint torque spike"
    )
