"""Secondary objectives w(q) for the null-space term (eq. 11, 13-15).

An objective maps the per-step kinematics (:class:`pinuam.sim.StepKinematics`)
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
import weakref
from collections.abc import Callable, Sequence
from typing import Protocol

import numpy as np

from ..errors import ControllerError


class Objective(Protocol):
    """What the null-space controller needs from a secondary objective."""

    name: str

    def value(self, kin) -> float:
        """w(q) at the current kinematics."""

    def gradient(self, kin) -> np.ndarray:
        """dw/dq (n,) at the current kinematics [1/rad for w in m² → m²/rad]."""


class CogOffset:
    """Eq. 13: ``w = -(x_G,man)^2`` (planar) or ``-(x_G^2 + y_G^2)`` (3D).

    ``x_G,man`` is the arm-only CoG relative to the UAV CoG in the UAV body
    frame (eq. 14) — not the whole-robot CoM — so that ``k0 = 2e3`` keeps the
    paper's meaning. The analytic gradient uses Pinocchio's subtree CoM
    Jacobian (``kin.B_J_G``):

    .. math::

        \\frac{\\partial w}{\\partial q} =
        -2 \\sum_a p_{G,a}\\, \\frac{\\partial p_{G,a}}{\\partial q}

    Args:
        axes: Body axes whose CoG offset is penalised: ``(0,)`` planar, ``(0, 1)`` 3D.
        gradient: ``"analytic"`` (default) or ``"finite-difference"``, the paper's
            forward difference of eq. 15 with step ``epsilon``.
        uam: Needed for the finite-difference gradient (it re-evaluates the CoG).
        epsilon: Perturbation of eq. 15 [rad].
    """

    name = "cog"

    def __init__(self, axes=(0,), gradient: str = "analytic", uam=None, epsilon: float = 1e-6):
        self.axes = tuple(int(a) for a in axes)
        if not self.axes or any(a not in (0, 1, 2) for a in self.axes):
            raise ControllerError(f"CoG objective axes must be a subset of (0, 1, 2), got {axes}")
        if gradient not in ("analytic", "finite-difference"):
            raise ControllerError(
                f"unknown gradient {gradient!r}; use 'analytic' or 'finite-difference'"
            )
        if gradient == "finite-difference":
            if uam is None:
                raise ControllerError("the finite-difference CoG gradient needs the uam")
            if not epsilon > 0:
                raise ControllerError(f"epsilon must be positive, got {epsilon}")
            self._fd = _CogEvaluator(uam)
        self.mode = gradient
        self.epsilon = float(epsilon)
        self._single = self.axes[0] if len(self.axes) == 1 else None

    def value(self, kin) -> float:
        p = kin.B_p_G
        return -float(sum(p[a] * p[a] for a in self.axes))

    def gradient(self, kin) -> np.ndarray:
        if self.mode == "finite-difference":
            return self._fd_gradient(kin.q_arm)
        a = self._single
        if a is not None:  # planar fast path of the same formula
            return (-2.0 * kin.B_p_G[a]) * kin.B_J_G[a]
        return -2.0 * (kin.B_p_G[list(self.axes)] @ kin.B_J_G[list(self.axes)])

    def scaled_gradient(self, kin, scale: float) -> np.ndarray:
        """``scale * dw/dq`` with the scale folded into the scalar (one array op, hot loop)."""
        a = self._single
        if a is not None and self.mode == "analytic":
            return (-2.0 * scale * kin.B_p_G[a]) * kin.B_J_G[a]
        return scale * self.gradient(kin)

    def _w(self, q_arm) -> float:
        p = self._fd.cog(q_arm)
        return -float(sum(p[a] * p[a] for a in self.axes))

    def _fd_gradient(self, q_arm) -> np.ndarray:
        # eq. 15: forward difference, one coordinate at a time
        w0 = self._w(q_arm)
        g = np.empty(q_arm.size)
        for i in range(q_arm.size):
            qp = q_arm.copy()
            qp[i] += self.epsilon
            g[i] = (self._w(qp) - w0) / self.epsilon
        return g


class _CogEvaluator:
    """Arm CoG in the body frame for given joint angles (base pose irrelevant)."""

    def __init__(self, uam):
        import pinocchio as pin

        self._pin = pin
        self.uam = uam
        self.data = uam.model.createData()
        self.q = pin.neutral(uam.model)

    def cog(self, q_arm) -> np.ndarray:
        pin = self._pin
        self.q[7:] = q_arm
        pin.jacobianSubtreeCenterOfMass(self.uam.model, self.data, self.q, self.uam.arm_root_joint)
        # base at identity: world = body coordinates; data.com[j] is in WORLD here
        return self.data.com[self.uam.arm_root_joint] - self.uam.B_p_CoGbase


def step_kinematics(uam, q_arm, *, task_axes=(0, 1, 2), W_R_B=None, W_p_B=(0.0, 0.0, 0.0),
                    B_nu_B=None, qd=None, dt: float = 2e-3, k: int = 1):
    """The :class:`pinuam.sim.StepKinematics` the loop would hand over at ``q_arm``.

    Body-frame quantities are computed with the base at the identity (as in the
    loop); the base pose and twist only fill :attr:`W_R_B`, ``q`` and ``v``.

    Args:
        uam: The model.
        q_arm: Joint angles (n) [rad].
        task_axes: Body axes of the EE position task (its rows of ``B_J_task``).
        W_R_B: Base orientation (identity by default); W_p_B: base position [m].
        B_nu_B: Base twist in B (6) [m/s, rad/s]; qd: joint rates (n) [rad/s].
        dt: Time step [s]; k: step index.
    """
    import pinocchio as pin

    from ..sim import StepKinematics  # late import: the loop imports this module

    model = uam.model
    data = _private_data(uam)
    q_arm = np.asarray(q_arm, dtype=float).reshape(-1)
    q_body = pin.neutral(model)
    q_body[7:] = q_arm
    pin.computeJointJacobians(model, data, q_body)
    B_J_full = pin.getFrameJacobian(model, data, uam.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    B_r_EE = pin.updateFramePlacement(model, data, uam.ee_frame_id).translation.copy()
    J_G = pin.jacobianSubtreeCenterOfMass(model, data, uam.arm_root_joint)
    kin = StepKinematics()
    R = np.eye(3) if W_R_B is None else np.asarray(W_R_B, dtype=float)
    kin.W_R_B = R
    kin.B_J_full = B_J_full.copy()
    rows = list(task_axes)
    kin.B_J_task = kin.B_J_full[:3, 6:][rows]
    kin.B_r_EE = B_r_EE
    kin.B_p_G = data.com[uam.arm_root_joint] - uam.B_p_CoGbase
    kin.B_J_G = J_G[:, 6:].copy()
    kin.uam = uam
    kin.q = uam.configuration(q_arm, W_p_B, R)
    v = np.zeros(model.nv)
    if B_nu_B is not None:
        v[:6] = B_nu_B
    if qd is not None:
        v[6:] = qd
    kin.v = v
    kin.dt = float(dt)
    kin.task_rows = rows
    kin.k = int(k)
    return kin


_DATA: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _private_data(uam):
    """A Pinocchio data of ``uam.model`` kept for objectives (never the loop's ``uam.data``)."""
    data = _DATA.get(uam)
    if data is None:
        data = _DATA[uam] = uam.model.createData()
    return data


def finite_difference_gradient(fun: Callable[[np.ndarray], float], q_arm,
                               epsilon: float = 1e-6) -> np.ndarray:
    """Central finite-difference gradient of ``fun(q)`` at ``q_arm`` (n).

    .. math:: \\frac{\\partial w}{\\partial q_i} \\approx
              \\frac{w(q + \\epsilon e_i) - w(q - \\epsilon e_i)}{2\\epsilon}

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


class JointLimitDistance:
    """Distance from the middle of the joint ranges (Liégeois 1977), to be maximised.

    .. math::

        w(q) = -\\frac{1}{2n} \\sum_i \\left(\\frac{q_i - \\bar q_i}{q_{M,i} - q_{m,i}}\\right)^2,
        \\qquad
        \\frac{\\partial w}{\\partial q_i} = -\\frac{1}{n}\\,
        \\frac{q_i - \\bar q_i}{(q_{M,i} - q_{m,i})^2}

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

    def __init__(self, q_lower=None, q_upper=None, *, uam=None) -> None:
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

    def value(self, kin) -> float:
        d = kin.q_arm - self.q_mid
        return -0.5 * float(np.sum(self._c * d * d))

    def gradient(self, kin) -> np.ndarray:
        return -self._c * (kin.q_arm - self.q_mid)


class Manipulability:
    """Yoshikawa's manipulability of the EE position task, to be maximised (away from
    singularities).

    .. math::

        w(q) = \\sqrt{\\det(J J^T)}, \\qquad
        \\frac{\\partial w}{\\partial q_i} = w\\,
        \\operatorname{tr}\\left((J J^T)^{-1} J\\,
        \\left(\\frac{\\partial J}{\\partial q_i}\\right)^T\\right)

    with ``J = kin.B_J_task`` (m x n, body frame, [m/rad]); ``w`` is in m^m. The
    analytic derivative of a Jacobian column of a serial chain (1-DoF joints,
    ``omega_j`` and ``v_j`` the angular and EE-point linear parts of column j) is

    .. math::

        \\frac{\\partial v_j}{\\partial q_i} =
        \\begin{cases} \\omega_i \\times v_j & i \\le j \\\\
                        \\omega_j \\times v_i & i > j \\end{cases}

    (the first: joint i rotates the distal part carrying column j; the second:
    joint i only moves the EE point along ``v_i``).

    Args:
        gradient: ``"analytic"`` (default) or ``"finite-difference"`` (central
            differences, needs ``uam``).
        uam: The model (finite-difference mode).
        epsilon: Finite-difference step [rad].
    """

    name = "manipulability"

    def __init__(self, gradient: str = "analytic", *, uam=None, epsilon: float = 1e-6) -> None:
        if gradient not in ("analytic", "finite-difference"):
            raise ControllerError(
                f"unknown gradient {gradient!r}; use 'analytic' or 'finite-difference'"
            )
        if gradient == "finite-difference" and uam is None:
            raise ControllerError("the finite-difference manipulability gradient needs the uam")
        self.mode = gradient
        self.uam = uam
        self.epsilon = _check_epsilon(epsilon)

    @staticmethod
    def _w(J: np.ndarray) -> float:
        d = float(np.linalg.det(J @ J.T))
        return math.sqrt(d) if d > 0 else 0.0

    def value(self, kin) -> float:
        return self._w(kin.B_J_task)

    def gradient(self, kin) -> np.ndarray:
        if self.mode == "finite-difference":
            rows = kin.task_rows
            uam = self.uam

            def w_of(q):
                return self._w(step_kinematics(uam, q, task_axes=_axes(rows)).B_J_task)

            return finite_difference_gradient(w_of, kin.q_arm, self.epsilon)
        J = kin.B_J_task
        A = J @ J.T
        w = math.sqrt(max(float(np.linalg.det(A)), 0.0))
        if w == 0.0:
            return np.zeros(J.shape[1])
        K = np.linalg.solve(A, J)  # (J J^T)^-1 J, m x n
        D = position_jacobian_derivatives(kin.B_J_full[:, 6:])[:, _axes(kin.task_rows)]
        return w * np.einsum("aj,iaj->i", K, D)


def position_jacobian_derivatives(J6: np.ndarray) -> np.ndarray:
    """``dJ_v / dq_i`` (n, 3, n) of a serial chain of 1-DoF joints, from its 6 x n Jacobian.

    ``J6`` holds, per joint column j, the EE point's linear velocity ``v_j``
    (rows 0-2) and the angular velocity ``omega_j`` (rows 3-5), in one fixed frame
    (body frame B for the arm). Joints are in chain order (base to tip).

    .. math::

        \\frac{\\partial v_j}{\\partial q_i} =
        \\begin{cases} \\omega_i \\times v_j & i \\le j \\\\
                        \\omega_j \\times v_i & i > j \\end{cases}

    Returns:
        ``D`` with ``D[i, :, j] = d v_j / d q_i`` [m/rad²].
    """
    v, om = J6[:3].T, J6[3:].T  # (n, 3) columns
    n = v.shape[0]
    C = np.cross(om[:, None, :], v[None, :, :])  # C[i, j] = omega_i x v_j
    upper = np.arange(n)[None, :] >= np.arange(n)[:, None]  # j >= i
    D = np.where(upper[:, :, None], C, C.transpose(1, 0, 2))  # D[i, j] = dv_j/dq_i
    return D.transpose(0, 2, 1)


def _axes(rows) -> list:
    """Task rows (a slice or index list) as a list of axes."""
    if isinstance(rows, slice):
        return list(range(3))[rows]
    return [int(r) for r in rows]


class UserObjective:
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

    def __init__(self, fun: Callable[[np.ndarray], float],
                 grad: Callable[[np.ndarray], np.ndarray] | None = None, *,
                 epsilon: float = 1e-6, name: str = "user") -> None:
        if not callable(fun) or (grad is not None and not callable(grad)):
            raise ControllerError("UserObjective needs a callable fun(q) and optional grad(q)")
        self.fun = fun
        self.grad = grad
        self.epsilon = _check_epsilon(epsilon)
        self.name = str(name)

    def value(self, kin) -> float:
        return float(self.fun(np.array(kin.q_arm)))

    def gradient(self, kin) -> np.ndarray:
        q = np.array(kin.q_arm)
        if self.grad is None:
            return finite_difference_gradient(self.fun, q, self.epsilon)
        g = np.asarray(self.grad(q), dtype=float).reshape(-1)
        if g.shape != q.shape:
            raise ControllerError(
                f"{self.name}: grad(q) returned {g.size} values for {q.size} joints"
            )
        return g


class WeightedSum:
    """``w(q) = sum_i c_i w_i(q)`` of objectives, with the matching gradient.

    Example: ``WeightedSum([(1.0, CogOffset(axes=(0, 1))), (0.003, JointLimitDistance(uam=uam))])``.

    Args:
        terms: ``(weight, objective)`` pairs; weights finite (negative ones minimise).

    Raises:
        ControllerError: empty, non-finite weight, or an item without value/gradient.
    """

    def __init__(self, terms: Sequence) -> None:
        terms = [(float(c), o) for c, o in terms]
        if not terms:
            raise ControllerError("WeightedSum needs at least one (weight, objective) term")
        for c, o in terms:
            if not math.isfinite(c):
                raise ControllerError(f"objective weight must be finite, got {c}")
            if not (hasattr(o, "value") and hasattr(o, "gradient")):
                raise ControllerError(f"{o!r} is not an objective (value/gradient)")
        self.terms = terms
        self.name = " + ".join(f"{c:g}*{getattr(o, 'name', 'w')}" for c, o in terms)

    def value(self, kin) -> float:
        return float(sum(c * o.value(kin) for c, o in self.terms))

    def gradient(self, kin) -> np.ndarray:
        g = None
        for c, o in self.terms:
            gi = c * np.asarray(o.gradient(kin), dtype=float)
            g = gi if g is None else g + gi
        return g


OBJECTIVES = {
    "cog": CogOffset,
    "joint-limits": JointLimitDistance,
    "manipulability": Manipulability,
}


def make_objective(
    spec: str, uam, *, planar: bool = False, gradient: str = "analytic"
) -> Objective:
    """An objective from a CLI spec such as ``"cog"`` or ``"cog:1,joint-limits:0.1"``.

    ``cog`` is :class:`CogOffset` on x (``planar``) or x and y, with ``gradient``
    (``"analytic"`` or the eq. 15 ``"finite-difference"``); ``joint-limits`` uses the
    URDF limits of ``uam``; ``manipulability`` the task Jacobian.

    Raises:
        ControllerError: unknown name or bad weight.
    """
    terms = []
    for item in str(spec).split(","):
        item = item.strip()
        if not item:
            continue
        name, _, weight = item.partition(":")
        name = name.strip().lower().replace("_", "-")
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
