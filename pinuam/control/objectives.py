"""Secondary objectives w(q) for the null-space term (eq. 11, 13-15).

An objective (:class:`~pinuam.control.base.Objective`) maps the per-step kinematics
(:class:`pinuam.kinematics.StepKinematics`)
to the gradient ``dw/dq`` (n) that eq. 11 scales by ``k0``; ``value`` gives ``w``.
Objectives are *maximised* (the paper's convention).

Available objectives (all pluggable in :class:`~pinuam.control.ik.NullSpace` and
:class:`~pinuam.control.generalized.GeneralizedJacobian`):

* :class:`CogOffset` — eq. 13, the paper's arm-CoG offset from the UAV CoG;
* :class:`JointLimitDistance` — distance from the middle of the joint ranges;
* :class:`Manipulability` — Yoshikawa's ``sqrt(det(J J^T))`` of the task Jacobian;
* :class:`UserObjective` — any ``w(q)`` with its gradient (central finite
  differences when none is given);
* :class:`WeightedSum` — ``sum_i c_i w_i(q)`` of any of them.

:func:`step_kinematics` builds the per-step kinematics at any joint angles (for
finite-difference gradients and tests) and :func:`finite_difference_gradient`
differentiates any objective numerically.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from ..enums import GradientMode, normalize_name, parse_enum
from ..errors import ControllerError
from ..kinematics import BodyKinematics, StepKinematics, rows_as_axes
from ..params import check_magnitude
from .base import Objective

if TYPE_CHECKING:
    from ..model import UAM

__all__ = [
    "OBJECTIVES",
    "CogOffset",
    "JointLimitDistance",
    "Manipulability",
    "Objective",
    "UserObjective",
    "WeightedSum",
    "body_kinematics",
    "finite_difference_gradient",
    "make_objective",
    "position_jacobian_derivatives",
    "step_kinematics",
]

#: Attribute of a :class:`~pinuam.model.UAM` that holds its :func:`body_kinematics`.
_BODY_ATTR = "_pinuam_body_kinematics"


def body_kinematics(uam: UAM, task_axes: tuple[int, ...] = (0, 1, 2)) -> BodyKinematics:
    """A :class:`~pinuam.kinematics.BodyKinematics` of ``uam`` kept for objectives and tests.

    One per model and task (never the loop's own): objectives that re-evaluate the
    kinematics at perturbed angles (finite differences) share it. The evaluators live
    on the model itself, so they go with it: a module-level table keyed by the model
    would keep every model alive, since each evaluator holds its model (a weak key
    whose value refers to it is never dropped).
    """
    per_uam: dict[tuple[int, ...], BodyKinematics] | None = vars(uam).get(_BODY_ATTR)
    key = tuple(int(a) for a in task_axes)
    body = per_uam.get(key) if per_uam is not None else None
    if body is not None and body.uam is uam:
        return body
    if per_uam is None or any(b.uam is not uam for b in per_uam.values()):
        per_uam = {}  # none yet, or a shallow copy's: this model's own
        setattr(uam, _BODY_ATTR, per_uam)
    body = per_uam[key] = BodyKinematics(uam, key)
    return body


def _gradient_mode(gradient: str | GradientMode) -> GradientMode:
    return parse_enum(GradientMode, gradient, "gradient", ControllerError)


class CogOffset(Objective):
    r"""Eq. 13: ``w = -(x_G,man)^2`` (planar) or ``-(x_G^2 + y_G^2)`` (3D).

    ``x_G,man`` is the arm-only CoG relative to the UAV CoG in the UAV body
    frame (eq. 14) — not the whole-robot CoM — so that ``k0 = 2e3`` keeps the
    paper's meaning. The analytic gradient uses Pinocchio's subtree CoM
    Jacobian (``kin.B_J_G``):

    .. math::

        \frac{\partial w}{\partial q} =
        -2 \sum_a p_{G,a}\, \frac{\partial p_{G,a}}{\partial q}

    Args:
        axes: Body axes whose CoG offset is penalised: ``(0,)`` planar, ``(0, 1)`` 3D.
        gradient: ``"analytic"`` (default) or ``"finite-difference"``, the paper's
            forward difference of eq. 15 with step ``epsilon``.
        uam: Needed for the finite-difference gradient (it re-evaluates the CoG).
        epsilon: Perturbation of eq. 15 [rad].
    """

    name = "cog"

    def __init__(
        self,
        axes: tuple[int, ...] = (0,),
        gradient: str | GradientMode = GradientMode.ANALYTIC,
        uam: UAM | None = None,
        epsilon: float = 1e-6,
    ) -> None:
        """Create the objective (the finite-difference model comes from ``uam`` or reset)."""
        self.axes = tuple(int(a) for a in axes)
        if not self.axes or any(a not in (0, 1, 2) for a in self.axes):
            raise ControllerError(f"CoG objective axes must be a subset of (0, 1, 2), got {axes}")
        self.mode = _gradient_mode(gradient)
        self.epsilon = _check_epsilon(epsilon)
        self._body = body_kinematics(uam) if uam is not None else None
        self._single = self.axes[0] if len(self.axes) == 1 else None
        self._fd = self.mode is GradientMode.FINITE_DIFFERENCE

    def reset(self, kin: StepKinematics) -> None:
        """Bind the finite-difference evaluator to the run's model."""
        if self._fd and (self._body is None or self._body.uam is not kin.uam):
            self._body = body_kinematics(kin.uam)

    def value(self, kin: StepKinematics) -> float:
        """``w = -sum_a B_p_G[a]^2`` (eq. 13) [m²]."""
        p = kin.B_p_G
        return -float(sum(p[a] * p[a] for a in self.axes))

    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``dw/dq`` (n) [m²/rad]: analytic, or eq. 15's forward difference."""
        if self._fd:
            return self._fd_gradient(np.array(kin.q_arm), kin)
        a = self._single
        if a is not None:  # planar fast path of the same formula
            return (-2.0 * kin.B_p_G[a]) * kin.B_J_G[a]
        axes = list(self.axes)
        return -2.0 * (kin.B_p_G[axes] @ kin.B_J_G[axes])

    def scaled_gradient(self, kin: StepKinematics, scale: float) -> np.ndarray:
        """``scale * dw/dq`` with the scale folded into the scalar (one array op, hot loop)."""
        a = self._single
        if a is not None and not self._fd:
            return (-2.0 * scale * kin.B_p_G[a]) * kin.B_J_G[a]
        return scale * self.gradient(kin)

    def _w(self, body: BodyKinematics, q_arm: np.ndarray) -> float:
        p = body.cog(q_arm)
        return -float(sum(p[a] * p[a] for a in self.axes))

    def _fd_gradient(self, q_arm: np.ndarray, kin: StepKinematics) -> np.ndarray:
        # eq. 15: forward difference, one coordinate at a time
        body = self._body if self._body is not None else body_kinematics(kin.uam)
        w0 = self._w(body, q_arm)
        g = np.empty(q_arm.size)
        for i in range(q_arm.size):
            qp = q_arm.copy()
            qp[i] += self.epsilon
            g[i] = (self._w(body, qp) - w0) / self.epsilon
        return g

    def describe(self) -> dict[str, Any]:
        """Name, axes and gradient mode."""
        return {"objective": self.name, "axes": list(self.axes), "gradient": str(self.mode)}


def step_kinematics(
    uam: UAM,
    q_arm: np.ndarray,
    *,
    task_axes: tuple[int, ...] = (0, 1, 2),
    W_R_B: np.ndarray | None = None,
    W_p_B: tuple[float, float, float] | np.ndarray = (0.0, 0.0, 0.0),
    B_nu_B: np.ndarray | None = None,
    qd: np.ndarray | None = None,
    dt: float = 2e-3,
    k: int = 1,
) -> StepKinematics:
    """The :class:`~pinuam.kinematics.StepKinematics` the loop would hand over at ``q_arm``.

    A shortcut for ``BodyKinematics(uam, task_axes).at(q_arm, ...)`` (see
    :meth:`pinuam.kinematics.BodyKinematics.at` for the arguments).
    """
    return body_kinematics(uam, task_axes).at(
        q_arm, W_R_B=W_R_B, W_p_B=W_p_B, B_nu_B=B_nu_B, qd=qd, dt=dt, k=k
    )


def finite_difference_gradient(
    fun: Callable[[np.ndarray], float], q_arm: np.ndarray, epsilon: float = 1e-6
) -> np.ndarray:
    r"""Central finite-difference gradient of ``fun(q)`` at ``q_arm`` (n).

    .. math:: \frac{\partial w}{\partial q_i} \approx
              \frac{w(q + \epsilon e_i) - w(q - \epsilon e_i)}{2\epsilon}

    (truncation error ``O(epsilon^2)``; eq. 15 is the forward-difference version).
    """
    q = np.array(q_arm, dtype=float).reshape(-1)
    g = np.empty(q.size)
    for i in range(q.size):
        qp = q.copy()
        qm = q.copy()
        qp[i] += epsilon
        qm[i] -= epsilon
        g[i] = (float(fun(qp)) - float(fun(qm))) / (2.0 * epsilon)
    return g


def _check_epsilon(epsilon: float) -> float:
    if not (epsilon > 0 and math.isfinite(epsilon)):
        raise ControllerError(f"epsilon must be positive and finite, got {epsilon}")
    return float(epsilon)


class JointLimitDistance(Objective):
    r"""Distance from the middle of the joint ranges (Liégeois 1977), to be maximised.

    .. math::

        w(q) = -\frac{1}{2n} \sum_i \left(\frac{q_i - \bar q_i}{q_{M,i} - q_{m,i}}\right)^2,
        \qquad
        \frac{\partial w}{\partial q_i} = -\frac{1}{n}\,
        \frac{q_i - \bar q_i}{(q_{M,i} - q_{m,i})^2}

    with ``q_bar`` the middle of ``[q_m, q_M]``. Joints without finite limits do
    not contribute. ``w`` is dimensionless; its gradient is in 1/rad (scale it
    with ``k0`` or a :class:`WeightedSum` weight).

    Args:
        q_lower, q_upper: Position limits (n) [rad]; default the URDF limits of ``uam``.
        uam: Source of the default limits.

    Raises:
        ControllerError: no limits given, sizes differ or ``q_lower >= q_upper``.
    """

    name = "joint-limits"

    def __init__(
        self,
        q_lower: np.ndarray | None = None,
        q_upper: np.ndarray | None = None,
        *,
        uam: UAM | None = None,
    ) -> None:
        """Create the objective from explicit limits or the URDF limits of ``uam``."""
        if q_lower is None or q_upper is None:
            if uam is None:
                raise ControllerError("JointLimitDistance needs q_lower and q_upper, or a uam")
            q_lower = uam.q_lower if q_lower is None else q_lower
            q_upper = uam.q_upper if q_upper is None else q_upper
        lo = np.array(q_lower, dtype=float).reshape(-1)
        hi = np.array(q_upper, dtype=float).reshape(-1)
        if lo.shape != hi.shape or not np.all(lo < hi):
            raise ControllerError(
                f"JointLimitDistance needs q_lower < q_upper of one size, got {lo} and {hi}"
            )
        finite = np.isfinite(lo) & np.isfinite(hi)
        self.q_lower, self.q_upper = lo, hi
        lo_f, hi_f = np.where(finite, lo, 0.0), np.where(finite, hi, 1.0)
        self.q_mid = np.where(finite, 0.5 * (lo_f + hi_f), 0.0)
        span = hi_f - lo_f
        # d w / d q_i = -c_i (q_i - q_mid_i), zero for unlimited joints
        self._c = np.where(finite, 1.0 / (lo.size * span * span), 0.0)

    @property
    def gradient_weights(self) -> np.ndarray:
        """``c_i = 1 / (n (q_M,i - q_m,i)^2)`` (n) [1/rad²], 0 for an unlimited joint."""
        return self._c

    def value(self, kin: StepKinematics) -> float:
        """``w(q)`` (dimensionless)."""
        d = kin.q_arm - self.q_mid
        return -0.5 * float(np.sum(self._c * d * d))

    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``dw/dq`` (n) [1/rad]."""
        return -self._c * (kin.q_arm - self.q_mid)


class Manipulability(Objective):
    r"""Yoshikawa's manipulability of the EE position task, maximised to avoid singularities.

    .. math::

        w(q) = \sqrt{\det(J J^T)}, \qquad
        \frac{\partial w}{\partial q_i} = w\,
        \operatorname{tr}\left((J J^T)^{-1} J\,
        \left(\frac{\partial J}{\partial q_i}\right)^T\right)

    with ``J = kin.B_J_task`` (m x n, body frame, [m/rad]); ``w`` is in m^m. The
    analytic derivative of a Jacobian column of a serial chain (1-DoF joints,
    ``omega_j`` and ``v_j`` the angular and EE-point linear parts of column j) is

    .. math::

        \frac{\partial v_j}{\partial q_i} =
        \begin{cases} \omega_i \times v_j & i \le j \\
                        \omega_j \times v_i & i > j \end{cases}

    (the first: joint i rotates the distal part carrying column j; the second:
    joint i only moves the EE point along ``v_i``).

    Args:
        gradient: ``"analytic"`` (default) or ``"finite-difference"`` (central
            differences, needs ``uam``).
        uam: The model (finite-difference mode).
        epsilon: Finite-difference step [rad].
    """

    name = "manipulability"

    def __init__(
        self,
        gradient: str | GradientMode = GradientMode.ANALYTIC,
        *,
        uam: UAM | None = None,
        epsilon: float = 1e-6,
    ) -> None:
        """Create the objective (the finite-difference model comes from ``uam`` or reset)."""
        self.mode = _gradient_mode(gradient)
        self.uam = uam
        self.epsilon = _check_epsilon(epsilon)

    def reset(self, kin: StepKinematics) -> None:
        """Bind the finite-difference evaluator to the run's model."""
        self.uam = kin.uam

    @staticmethod
    def _w(J: np.ndarray) -> float:
        d = float(np.linalg.det(J @ J.T))
        return math.sqrt(d) if d > 0 else 0.0

    def value(self, kin: StepKinematics) -> float:
        """``w = sqrt(det(J J^T))`` [m^m]."""
        return self._w(kin.B_J_task)

    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``dw/dq`` (n): analytic (class docstring) or central differences."""
        if self.mode is GradientMode.FINITE_DIFFERENCE:
            body = body_kinematics(self.uam or kin.uam, tuple(rows_as_axes(kin.task_rows)))

            def w_of(q: np.ndarray) -> float:
                return self._w(body.frame(q).B_J_full[:3, 6:][body.rows])

            return finite_difference_gradient(w_of, kin.q_arm, self.epsilon)
        J = kin.B_J_task
        A = J @ J.T
        w = math.sqrt(max(float(np.linalg.det(A)), 0.0))
        if w == 0.0:
            return np.zeros(J.shape[1])
        K = np.linalg.solve(A, J)  # (J J^T)^-1 J, m x n
        D = position_jacobian_derivatives(kin.B_J_full[:, 6:])[:, rows_as_axes(kin.task_rows)]
        return w * np.einsum("aj,iaj->i", K, D)


def position_jacobian_derivatives(J6: np.ndarray) -> np.ndarray:
    r"""``dJ_v / dq_i`` (n, 3, n) of a serial chain of 1-DoF joints, from its 6 x n Jacobian.

    ``J6`` holds, per joint column j, the EE point's linear velocity ``v_j``
    (rows 0-2) and the angular velocity ``omega_j`` (rows 3-5), in one fixed frame
    (body frame B for the arm). Joints are in chain order (base to tip).

    .. math::

        \frac{\partial v_j}{\partial q_i} =
        \begin{cases} \omega_i \times v_j & i \le j \\
                        \omega_j \times v_i & i > j \end{cases}

    Returns:
        ``D`` with ``D[i, :, j] = d v_j / d q_i`` [m/rad²].
    """
    v, om = J6[:3].T, J6[3:].T  # (n, 3) columns
    n = v.shape[0]
    C = np.cross(om[:, None, :], v[None, :, :])  # C[i, j] = omega_i x v_j
    upper = np.arange(n)[None, :] >= np.arange(n)[:, None]  # j >= i
    D = np.where(upper[:, :, None], C, C.transpose(1, 0, 2))  # D[i, j] = dv_j/dq_i
    return D.transpose(0, 2, 1)


class UserObjective(Objective):
    """A user objective ``w(q)`` of the joint angles, with its gradient.

    Args:
        fun: ``fun(q_arm) -> float`` (``q_arm`` the n joint angles [rad]).
        grad: ``grad(q_arm) -> (n,)`` array; when ``None``, central finite
            differences of ``fun`` with step ``epsilon`` (2n evaluations per step).
        epsilon: Finite-difference step [rad].
        name: Display name.

    Raises:
        ControllerError: ``fun`` or ``grad`` not callable, bad ``epsilon``.
    """

    def __init__(
        self,
        fun: Callable[[np.ndarray], float],
        grad: Callable[[np.ndarray], np.ndarray] | None = None,
        *,
        epsilon: float = 1e-6,
        name: str = "user",
    ) -> None:
        """Wrap ``fun`` (and ``grad``) as an objective."""
        if not callable(fun) or (grad is not None and not callable(grad)):
            raise ControllerError("UserObjective needs a callable fun(q) and optional grad(q)")
        self.fun = fun
        self.grad = grad
        self.epsilon = _check_epsilon(epsilon)
        self.name = str(name)

    def value(self, kin: StepKinematics) -> float:
        """``fun(q_arm)``."""
        return float(self.fun(np.array(kin.q_arm)))

    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``grad(q_arm)``, or central finite differences of ``fun``."""
        q = np.array(kin.q_arm)
        if self.grad is None:
            return finite_difference_gradient(self.fun, q, self.epsilon)
        g = np.asarray(self.grad(q), dtype=float).reshape(-1)
        if g.shape != q.shape:
            raise ControllerError(
                f"{self.name}: grad(q) returned {g.size} values for {q.size} joints"
            )
        return g


class WeightedSum(Objective):
    """``w(q) = sum_i c_i w_i(q)`` of objectives, with the matching gradient.

    Example: ``WeightedSum([(1.0, CogOffset(axes=(0, 1))), (0.003, JointLimitDistance(uam=uam))])``.

    Args:
        terms: ``(weight, objective)`` pairs; weights finite (negative ones minimise).

    Raises:
        ControllerError: empty, non-finite weight, or an item that is not an
            :class:`~pinuam.control.base.Objective`.
        ParameterError: a weight beyond :data:`~pinuam.params.MAX_MAGNITUDE`.
    """

    def __init__(self, terms: Sequence[tuple[float, Objective]]) -> None:
        """Create the sum of ``(weight, objective)`` terms."""
        pairs = [(float(c), o) for c, o in terms]
        if not pairs:
            raise ControllerError("WeightedSum needs at least one (weight, objective) term")
        for c, o in pairs:
            if not math.isfinite(c):
                raise ControllerError(f"objective weight must be finite, got {c}")
            check_magnitude("objective weight", c)
            if not isinstance(o, Objective):
                raise ControllerError(
                    f"{o!r} is not an Objective (subclass pinuam.control.Objective)"
                )
        self.terms = pairs
        self.name = " + ".join(f"{c:g}*{o.name}" for c, o in pairs)

    def reset(self, kin: StepKinematics) -> None:
        """Reset every term."""
        for _, o in self.terms:
            o.reset(kin)

    def value(self, kin: StepKinematics) -> float:
        """``sum_i c_i w_i(q)``."""
        return float(sum(c * o.value(kin) for c, o in self.terms))

    def gradient(self, kin: StepKinematics) -> np.ndarray:
        """``sum_i c_i dw_i/dq`` (n)."""
        g = np.zeros(kin.q_arm.size)
        for c, o in self.terms:
            g += c * np.asarray(o.gradient(kin), dtype=float)
        return g


#: Objectives by CLI name.
OBJECTIVES: dict[str, type[Objective]] = {
    "cog": CogOffset,
    "joint-limits": JointLimitDistance,
    "manipulability": Manipulability,
}


def make_objective(
    spec: str,
    uam: UAM | None = None,
    *,
    planar: bool = False,
    gradient: str | GradientMode = GradientMode.ANALYTIC,
) -> Objective:
    """An objective from a CLI spec such as ``"cog"`` or ``"cog:1,joint-limits:0.1"``.

    ``cog`` is :class:`CogOffset` on x (``planar``) or x and y, with ``gradient``
    (``"analytic"`` or the eq. 15 ``"finite-difference"``); ``joint-limits`` uses the
    URDF limits of ``uam``; ``manipulability`` the task Jacobian.

    Raises:
        ControllerError: unknown name or bad weight.
    """
    terms: list[tuple[float, Objective]] = []
    for item in str(spec).split(","):
        item = item.strip()
        if not item:
            continue
        name, _, weight = item.partition(":")
        name = normalize_name(name)
        obj: Objective
        if name == "cog":
            obj = CogOffset(axes=(0,) if planar else (0, 1), gradient=gradient, uam=uam)
        elif name == "joint-limits":
            obj = JointLimitDistance(uam=uam)
        elif name == "manipulability":
            obj = Manipulability()
        else:
            raise ControllerError(
                f"unknown objective {name!r}; choose among: {', '.join(OBJECTIVES)}"
            )
        try:
            c = float(weight) if weight.strip() else 1.0
        except ValueError:
            raise ControllerError(f"bad weight {weight!r} for objective {name!r}") from None
        terms.append((c, obj))
    if not terms:
        raise ControllerError(f"empty objective spec {spec!r}")
    if len(terms) == 1 and terms[0][0] == 1.0:
        return terms[0][1]
    return WeightedSum(terms)
