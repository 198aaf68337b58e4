r"""Control allocation: from a desired body wrench to rotor thrusts within their limits.

Given the allocation matrix :math:`A` (6 x r, :meth:`RotorSet.allocation_matrix`) and a
desired wrench :math:`w_d` at the base origin in B, the thrusts solve the weighted,
bounded least-squares problem

.. math::

    \min_{T_{min} \le T \le T_{max}} \; \| W (A T - w_d) \|^2, \qquad
    W = \mathrm{diag}(1, 1, 1, w_\tau, w_\tau, w_\tau),\ w_\tau = 10^3 .

1. If the (weighted) pseudoinverse solution :math:`T = (W A)^+ W w_d` is within the
   limits it is the answer (it fits every wrench direction the rotors can make).
2. Otherwise a bounded-variable least-squares active-set method (Stark & Parker 1995,
   "Bounded-Variable Least-Squares: an Algorithm and Applications", Computational
   Statistics 10) solves the problem; the torque weight makes **attitude win over
   altitude**: the torque is met first and the force (for a flat multirotor, the
   collective thrust) is reduced or raised within what remains. When the torque can be
   met, a final step solves the torque rows exactly (least squares of the force rows in
   the null space of the torque rows on the rotors that are not at a limit).

Uncontrollable directions: a flat multirotor (all axes along :math:`z_B`) has
:math:`A` rows :math:`f_x = f_y = 0` (rank 4: thrust along :math:`z_B` and three
torques). Those components of :math:`w_d` contribute a constant to the objective and are
ignored in the fit; ``feasible`` only judges the part of :math:`w_d` in the range of
:math:`A` (the attitude/position controller must tilt the base to make lateral force).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from pinuam.errors import ParameterError

from .rotors import RotorSet

__all__ = ["Allocation", "Allocator", "bounded_least_squares"]

Array = NDArray[np.float64]

#: Weight of the torque rows relative to the force rows (attitude over altitude).
TORQUE_WEIGHT = 1e3


class Allocation(NamedTuple):
    """The result of :meth:`Allocator.allocate`.

    Attributes:
        thrust: Rotor thrusts within their limits [N], shape (r,).
        wrench: The wrench the thrusts produce, ``A @ thrust`` (6, [N; N·m], at the base
            origin in B).
        saturated: The pseudoinverse solution violated a limit and the bounded solver ran.
        feasible: The command's part in the range of ``A`` is met (within 1e-6 relative).
    """

    thrust: Array
    wrench: Array
    saturated: bool
    feasible: bool


def bounded_least_squares(
    C: Array, d: Array, lb: Array, ub: Array, x0: Array | None = None, max_iter: int = 0
) -> Array:
    r"""Solve :math:`\min_{lb \le x \le ub} \tfrac12\|C x - d\|^2` by an active set (BVLS).

    Stark & Parker (1995): an inner loop solves the unconstrained problem on the free
    variables and steps towards it as far as the bounds allow, fixing a blocking
    variable at its bound; the outer loop frees the bound variable whose Lagrange
    multiplier (the gradient :math:`g = C^T (C x - d)`) has the wrong sign, until the KKT
    conditions hold (:math:`g_j \ge 0` at a lower bound, :math:`\le 0` at an upper one).

    Args:
        C: (m, n) matrix.
        d: (m,) target.
        lb: (n,) lower bounds.
        ub: (n,) upper bounds (``lb <= ub``).
        x0: Feasible start (default the box centre).
        max_iter: Iteration cap (default ``10 n + 20``).

    Returns:
        The minimiser (n,), within the bounds.
    """
    n = C.shape[1]
    x = np.clip((lb + ub) / 2 if x0 is None else np.array(x0, dtype=float), lb, ub)
    at_lb = ub - lb <= 1e-12
    at_ub = np.zeros(n, dtype=bool)
    x[at_lb] = lb[at_lb]
    scale = max(1.0, float(np.abs(C).max(initial=0.0)) ** 2 * max(1.0, float(np.abs(d).max())))
    tol_g = 1e-11 * scale
    for _ in range(max_iter or 10 * n + 20):
        _bvls_inner(C, d, lb, ub, x, at_lb, at_ub)
        g = C.T @ (C @ x - d)
        score = np.where(at_lb, -g, 0.0) + np.where(at_ub, g, 0.0)
        score[ub - lb <= 1e-12] = 0.0
        j = int(np.argmax(score))
        if score[j] <= tol_g:
            break
        at_lb[j] = at_ub[j] = False
    return x


def _bvls_inner(
    C: Array, d: Array, lb: Array, ub: Array, x: Array, at_lb: NDArray, at_ub: NDArray
) -> None:
    """BVLS inner loop: move ``x`` (in place) to the free-set optimum or a new bound."""
    for _ in range(C.shape[1] + 1):
        free = ~(at_lb | at_ub)
        if not free.any():
            return
        rhs = d - C[:, ~free] @ x[~free]
        z = np.linalg.lstsq(C[:, free], rhs, rcond=None)[0]
        lo, hi = lb[free], ub[free]
        if np.all(z >= lo - 1e-12) and np.all(z <= hi + 1e-12):
            x[free] = np.clip(z, lo, hi)
            return
        xf = x[free]
        dz = z - xf
        with np.errstate(divide="ignore", invalid="ignore"):
            alpha = np.where(z < lo, (lo - xf) / dz, np.where(z > hi, (hi - xf) / dz, np.inf))
        a = float(np.clip(np.nanmin(alpha), 0.0, 1.0))
        xf = np.clip(xf + a * dz, lo, hi)
        x[free] = xf
        idx = np.flatnonzero(free)
        hit_lo = (z < lo) & (xf <= lo + 1e-12)
        hit_hi = (z > hi) & (xf >= hi - 1e-12)
        if not (hit_lo.any() or hit_hi.any()):  # numerical safety: fix the first blocker
            k = int(np.nanargmin(alpha))
            hit_lo[k], hit_hi[k] = z[k] < lo[k], z[k] > hi[k]
            xf[k] = lo[k] if hit_lo[k] else hi[k]
            x[free] = xf
        at_lb[idx[hit_lo]] = True
        at_ub[idx[hit_hi]] = True


class Allocator:
    r"""Maps a desired body wrench to rotor thrusts within their limits (module docstring).

    Args:
        rotors: The rotor set.
        torque_weight: Weight :math:`w_\tau` of the torque rows over the force rows.

    Attributes:
        rotors: The rotor set.
        A: Allocation matrix (6, r).
        rank: Rank of ``A`` (4 for a flat multirotor, 6 with full 6-D authority).
    """

    def __init__(self, rotors: RotorSet, torque_weight: float = TORQUE_WEIGHT) -> None:
        self.rotors = rotors
        self.A = rotors.allocation_matrix()
        self.rank = int(np.linalg.matrix_rank(self.A))
        self.W = np.diag([1.0, 1.0, 1.0, torque_weight, torque_weight, torque_weight])
        self._WA = self.W @ self.A
        self._WA_pinv = np.linalg.pinv(self._WA)
        self.lb = rotors.thrust_min
        self.ub = rotors.thrust_max
        # orthogonal projector on the range of W A (the directions the rotors can make)
        self._P = self._WA @ self._WA_pinv

    def wrench_of(self, thrust: ArrayLike) -> Array:
        """The wrench ``A @ thrust`` (6, at the base origin in B) of rotor thrusts [N]."""
        return np.asarray(self.A @ np.asarray(thrust, dtype=float), dtype=float)

    def as_wrench(self, command: ArrayLike) -> Array:
        """A 6-vector wrench from a 6-vector or a 4-vector ``[U1, tau_x, tau_y, tau_z]``.

        ``U1`` is the thrust along :math:`z_B` [N], the torques are in B [N·m].

        Raises:
            ParameterError: not 4 or 6 finite numbers.
        """
        w = np.asarray(command, dtype=float).reshape(-1)
        if w.shape == (4,):
            w = np.array([0.0, 0.0, w[0], w[1], w[2], w[3]])
        if w.shape != (6,) or not np.all(np.isfinite(w)):
            raise ParameterError(
                f"a wrench command is 6 numbers [f; tau] or 4 [U1; tau], got {command!r}"
            )
        return w

    def allocate(self, command: ArrayLike) -> Allocation:
        """Rotor thrusts for a wrench command (6-vector, or 4-vector ``[U1, tau]``).

        Returns:
            An :class:`Allocation` with the thrusts, the wrench they produce, whether the
            limits were active and whether the command (its controllable part) is met.
        """
        w = self.as_wrench(command)
        Ww = self.W @ w
        T = self._WA_pinv @ Ww
        saturated = bool(np.any(T < self.lb - 1e-9) or np.any(T > self.ub + 1e-9))
        if saturated:
            T = bounded_least_squares(self._WA, Ww, self.lb, self.ub, np.clip(T, self.lb, self.ub))
            T = self._torque_exact(T, w)
        T = np.clip(T, self.lb, self.ub)
        target = self._P @ Ww
        err = float(np.linalg.norm(self._WA @ T - target))
        feasible = err <= 1e-6 * max(1.0, float(np.linalg.norm(target)))
        return Allocation(T, self.A @ T, saturated, feasible)

    def _torque_exact(self, T: Array, w: Array) -> Array:
        """Refine a bounded solution so the torque rows hold exactly, if they can.

        On the rotors not at a limit, solve the torque rows exactly and fit the force
        rows in their null space (lexicographic least squares); keep ``T`` if the torque
        cannot be met there or a limit would be crossed.
        """
        free = (T > self.lb + 1e-9) & (T < self.ub - 1e-9)
        if not free.any():
            return T
        At, Af = self.A[3:], self.A[:3]
        rt = w[3:] - At[:, ~free] @ T[~free]
        rf = w[:3] - Af[:, ~free] @ T[~free]
        Atf = At[:, free]
        xp = np.linalg.lstsq(Atf, rt, rcond=None)[0]
        if np.linalg.norm(Atf @ xp - rt) > 1e-9 * max(1.0, float(np.linalg.norm(w[3:]))):
            return T
        _, s, vt = np.linalg.svd(Atf)
        null = vt[int(np.sum(s > 1e-10 * max(1.0, s.max(initial=0.0)))) :].T
        if null.shape[1]:
            y = np.linalg.lstsq(Af[:, free] @ null, rf - Af[:, free] @ xp, rcond=None)[0]
            xp = xp + null @ y
        if np.any(xp < self.lb[free] - 1e-9) or np.any(xp > self.ub[free] + 1e-9):
            return T
        out = T.copy()
        out[free] = xp
        return out
