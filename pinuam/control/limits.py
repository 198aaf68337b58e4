r"""Joint position and velocity limits for the IK: Saturation in the Null Space (SNS).

A :class:`JointLimits` turns the joint position limits ``[q_lower, q_upper]``
[rad] and the speed limits ``qd_max`` [rad/s] into per-step bounds on the joint
rates of step ``k`` (the loop integrates ``q_k = q_{k-1} + qd_k dt``):

.. math::

    \dot q^{lo}_i = \max\left(-\dot q_{max,i},\ \frac{q_{lower,i} - q_i}{\tau}\right),
    \qquad
    \dot q^{hi}_i = \min\left(\dot q_{max,i},\ \frac{q_{upper,i} - q_i}{\tau}\right),
    \qquad \tau = \max(\text{horizon}, dt)

With ``tau >= dt`` the next angle never leaves the position limits, and a
joint approaching a limit slows down exponentially (time constant ``tau``)
instead of stopping in one step (which would kick the UAV through the
coupling inertia ``H_bm qdd``).

:func:`sns_solve` is the Saturation-in-the-Null-Space algorithm of Flacco,
De Luca and Khatib (ICRA 2012), for one task with a preferred null-space
velocity ``qd0``. Joints that would leave their bounds are fixed at the bound
one at a time (the most critical first), the remaining joints realise the task
with the minimum deviation from ``qd0``:

.. math::

    \dot q = \dot q_N + (J W)^+ (s\,v - J \dot q_N), \qquad
    \dot q_N = (I - W)\,\dot q_{sat} + W \dot q_0

(``W`` selects the free joints, ``s`` in ``(0, 1]`` scales the task). When no
bound is active this is exactly eq. 10 (and eq. 9 for ``qd0 = 0``). When the
free joints cannot realise the whole task, the largest feasible ``s`` found is
returned; the controllers stop the run (``StopSimulation("joint_limit")``) when
it is below :attr:`JointLimits.min_task_scale`.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ParameterError
from .linalg import solve_gram

__all__ = [
    "BOUND_TOL",
    "JointLimits",
    "sns_solve",
]

#: Numerical slack on the bounds [rad/s] (round-off of the m x m solves).
BOUND_TOL = 1e-12


class JointLimits:
    """Joint position and speed limits respected by the IK controllers.

    Args:
        q_lower: Lower position limits (n) [rad]; ``-inf`` for none.
        q_upper: Upper position limits (n) [rad]; ``+inf`` for none.
        qd_max: Speed limits (n, or a scalar for all joints) [rad/s]; ``inf`` for none.
        horizon: Time constant ``tau`` of the approach to a position limit [s]
            (``max(horizon, dt)`` is used; see module docstring).
        min_task_scale: Smallest task scaling ``s`` accepted before the run stops
            with ``"joint_limit"`` (1 = the task must be met exactly; 0 = always
            continue, the EE falling behind its trajectory).

    Raises:
        ParameterError: sizes differ, ``q_lower >= q_upper``, non-positive speeds,
            ``horizon < 0`` or ``min_task_scale`` outside ``[0, 1]``.
    """

    def __init__(
        self,
        q_lower,
        q_upper,
        qd_max=math.inf,
        *,
        horizon: float = 0.05,
        min_task_scale: float = 1.0,
    ) -> None:
        lo = np.array(q_lower, dtype=float).reshape(-1)
        hi = np.array(q_upper, dtype=float).reshape(-1)
        if lo.shape != hi.shape or lo.size == 0:
            raise ParameterError(
                f"q_lower and q_upper must be non-empty and of one size, got {lo.size} and "
                f"{hi.size}"
            )
        vmax = np.broadcast_to(np.asarray(qd_max, dtype=float), lo.shape).copy()
        if np.any(np.isnan(lo)) or np.any(np.isnan(hi)) or not np.all(lo < hi):
            raise ParameterError(f"joint limits need q_lower < q_upper, got {lo} and {hi}")
        if not np.all(vmax > 0):
            raise ParameterError(f"joint speed limits must be positive, got {vmax} rad/s")
        if not (horizon >= 0 and math.isfinite(horizon)):
            raise ParameterError(f"horizon must be non-negative and finite, got {horizon} s")
        if not 0.0 <= min_task_scale <= 1.0:
            raise ParameterError(f"min_task_scale must be in [0, 1], got {min_task_scale}")
        self.q_lower = lo
        self.q_upper = hi
        self.qd_max = vmax
        self.horizon = float(horizon)
        self.min_task_scale = float(min_task_scale)

    @classmethod
    def from_uam(
        cls,
        uam,
        *,
        qd_max=None,
        margin: float = 0.0,
        horizon: float = 0.05,
        min_task_scale: float = 1.0,
    ) -> JointLimits:
        """The URDF limits of ``uam`` (:attr:`UAM.q_lower`, ``q_upper``, ``qd_limit``).

        Args:
            uam: The model whose URDF limits are used.
            qd_max: Overrides the URDF speed limits [rad/s] (scalar or n values);
                the smaller of the two is used.
            margin: Shrinks the position range by this much at each end [rad].
            horizon: See :class:`JointLimits`.
            min_task_scale: See :class:`JointLimits`.
        """
        if not margin >= 0:
            raise ParameterError(f"margin must be non-negative, got {margin} rad")
        vmax = np.asarray(uam.qd_limit, dtype=float)
        if qd_max is not None:
            vmax = np.minimum(vmax, np.broadcast_to(np.asarray(qd_max, float), vmax.shape))
        return cls(
            np.asarray(uam.q_lower) + margin,
            np.asarray(uam.q_upper) - margin,
            vmax,
            horizon=horizon,
            min_task_scale=min_task_scale,
        )

    @property
    def n(self) -> int:
        """Number of joints."""
        return self.q_lower.size

    def check(self, q_arm) -> None:
        """Raise :class:`ParameterError` when ``q_arm`` is outside the position limits."""
        q = np.asarray(q_arm, dtype=float)
        if q.shape != self.q_lower.shape:
            raise ParameterError(f"joint limits are for {self.n} joints, the arm has {q.size}")
        bad = np.flatnonzero((q < self.q_lower - 1e-9) | (q > self.q_upper + 1e-9))
        if bad.size:
            i = int(bad[0])
            raise ParameterError(
                f"joint {i + 1} starts at {q[i]:.4f} rad, outside its limits "
                f"[{self.q_lower[i]:.4f}, {self.q_upper[i]:.4f}] rad"
            )

    def bounds(self, q_arm: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
        """Rate bounds ``(lo, hi)`` (n) [rad/s] for the step from ``q_arm`` (module docstring)."""
        tau = max(self.horizon, dt)
        lo = np.maximum(-self.qd_max, (self.q_lower - q_arm) / tau)
        hi = np.minimum(self.qd_max, (self.q_upper - q_arm) / tau)
        # outside a position limit (round-off): only motion back toward the range
        np.minimum(lo, np.maximum(hi, 0.0), out=lo)
        return lo, hi

    def describe(self) -> dict[str, Any]:
        """The limits, JSON-ready."""
        return {
            "q_lower": self.q_lower.tolist(),
            "q_upper": self.q_upper.tolist(),
            "qd_max": self.qd_max.tolist(),
            "horizon_s": self.horizon,
            "min_task_scale": self.min_task_scale,
        }


def _scaling(a: np.ndarray, b: np.ndarray, lo, hi, free: np.ndarray) -> tuple[float, int]:
    """Largest task scaling ``s`` in [0, 1] and the joint that limits it.

    The largest ``s`` with ``lo <= b + s a <= hi`` on the free joints (Flacco et al.'s
    ``getTaskScalingFactor``); ``(0, j)`` when infeasible.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lo = (lo - b) / a
        s_hi = (hi - b) / a
    neg = a < 0
    s_lo[neg], s_hi[neg] = s_hi[neg], s_lo[neg].copy()
    zero = (a == 0) | ~free
    s_lo[zero] = -np.inf
    s_hi[zero] = np.inf
    j = int(np.argmin(s_hi))
    s_max = float(s_hi[j])
    s_min = float(np.max(s_lo))
    infeasible_b = np.any(free & (a == 0) & ((b < lo - BOUND_TOL) | (b > hi + BOUND_TOL)))
    if infeasible_b or s_min > s_max or s_max < 0 or s_min > 1:
        return 0.0, j
    return min(s_max, 1.0), j


def sns_solve(J: np.ndarray, v: np.ndarray, qd0: np.ndarray | None, lo: np.ndarray, hi: np.ndarray):
    """Joint rates within ``[lo, hi]`` that realise ``s v`` with the largest ``s`` (module doc).

    Args:
        J: Task Jacobian (m x n).
        v: Task velocity (m).
        qd0: Preferred joint velocity (n) projected in the null space, or ``None`` (0).
        lo: Lower rate bounds (n) [rad/s].
        hi: Upper rate bounds (n) [rad/s], ``lo <= hi``.

    Returns:
        ``(qd, s)``: the rates (n) and the task scaling in [0, 1]; ``(None, 0)`` when
        ``J`` itself is singular (no bound active).
    """
    m, n = J.shape
    qdN = np.zeros(n) if qd0 is None else np.array(qd0, dtype=float)
    free = np.ones(n, dtype=bool)
    best = None  # (s, free, qdN)
    s = 1.0
    for _ in range(n + 1):
        Jw = J[:, free]
        y = solve_gram(Jw, np.column_stack((s * v - J @ qdN, v)))
        if y is None:
            if free.all():
                return None, 0.0
            break
        qd = qdN.copy()
        qd[free] += Jw.T @ y[:, 0]
        if np.all(qd >= lo - BOUND_TOL) and np.all(qd <= hi + BOUND_TOL):
            return np.clip(qd, lo, hi), s
        a = np.zeros(n)
        a[free] = Jw.T @ y[:, 1]
        b = qd - s * a
        s_tmp, j = _scaling(a, b, lo, hi, free)
        if best is None or s_tmp > best[0]:
            best = (s_tmp, free.copy(), qdN.copy())
        if not free[j] or s_tmp == 0.0:
            # no scaling helps: saturate the joint that is furthest outside its bounds
            over = np.where(free, np.maximum(qd - hi, lo - qd), -np.inf)
            j = int(np.argmax(over))
        free[j] = False
        qdN[j] = hi[j] if qd[j] > hi[j] or (qd[j] >= lo[j] and a[j] > 0) else lo[j]
        if free.sum() < m:
            break
    assert best is not None  # the first iteration records one
    s, free, qdN = best
    Jw = J[:, free]
    y = solve_gram(Jw, s * v - J @ qdN)
    if y is None:  # pragma: no cover - best W was full rank when recorded
        return np.clip(qdN, lo, hi), 0.0
    qd = qdN.copy()
    qd[free] += Jw.T @ y
    return np.clip(qd, lo, hi), s
