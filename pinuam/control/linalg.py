"""Small dense linear algebra of the IK controllers (eq. 9-10), fast for 2-row tasks.

The minimum-norm pseudoinverse is computed as ``J^T (J J^T)^{-1}``, never
``np.linalg.pinv``: the m x m Gram system is solved in closed form (Python floats)
for m = 2 — the planar arm, in the hot loop — and by LAPACK otherwise.
"""

from __future__ import annotations

import operator
from functools import reduce

import numpy as np

__all__ = [
    "SINGULAR_TOL",
    "min_norm_solution",
    "pseudoinverse",
    "solve_gram",
]


def _dot(a: list[float], b: list[float]) -> float:
    """``sum(a_i b_i)`` left to right from 0.0, in plain float adds.

    Not ``sum``: it compensates float sums since Python 3.12. This is the order the
    compiled loop repeats, on every Python.
    """
    return reduce(operator.add, map(operator.mul, a, b), 0.0)


#: Relative singularity threshold on ``det(J J^T) / (tr(J J^T)/m)^m``.
SINGULAR_TOL = 1e-10


def solve_gram(J: np.ndarray, b: np.ndarray):
    """``(J J^T)^{-1} b`` for a vector or matrix ``b``; ``None`` when ``J J^T`` is singular."""
    A = J @ J.T
    if A.shape[0] == 2 and b.ndim == 1:  # closed form in floats: ~1 us, LAPACK ~4 us
        (a00, a01), (_, a11) = A.tolist()
        det = a00 * a11 - a01 * a01
        tr = 0.5 * (a00 + a11)
        if not det > SINGULAR_TOL * tr * tr:
            return None
        b0, b1 = b.tolist()
        inv = 1.0 / det
        return np.array(((a11 * b0 - a01 * b1) * inv, (a00 * b1 - a01 * b0) * inv))
    m = A.shape[0]
    tr = np.trace(A) / m
    if not np.linalg.det(A) > SINGULAR_TOL * tr**m:
        return None
    return np.linalg.solve(A, b)


def min_norm_solution(J: np.ndarray, b: np.ndarray, qd0: np.ndarray | None = None):
    """``qd0 + J^T (J J^T)^{-1} (b - J qd0)`` — eq. 10 (eq. 9 when ``qd0`` is None).

    The joint rates closest to ``qd0`` that give ``J qd = b``; ``None`` when ``J J^T``
    is singular. For a 2-row task (the planar arm) the whole expression is evaluated
    in Python floats: about 1 us against 4 us for the same numpy operations, in the
    hot loop; a 3-row task (the 3-D EE position) likewise by the adjugate of the 3 x 3
    Gram matrix (:func:`_min_norm_3`), a 1-row task by a division. All are sums in a
    fixed order that the compiled loop repeats bit for bit. Other task sizes (none: a
    task has 1 to 3 rows) would go through :func:`solve_gram`.
    """
    if J.shape[0] == 3:
        return _min_norm_3(J, b, qd0)
    if J.shape[0] == 1:
        return _min_norm_1(J, b, qd0)
    if J.shape[0] != 2:
        if qd0 is None:
            y = solve_gram(J, b)
            return None if y is None else J.T @ y
        y = solve_gram(J, b - J @ qd0)
        return None if y is None else qd0 + J.T @ y
    r0, r1 = J.tolist()
    b0, b1 = b.tolist()
    a00 = _dot(r0, r0)
    a11 = _dot(r1, r1)
    a01 = _dot(r0, r1)
    det = a00 * a11 - a01 * a01
    tr = 0.5 * (a00 + a11)
    if not det > SINGULAR_TOL * tr * tr:
        return None
    if qd0 is not None:
        q0 = qd0.tolist()
        b0 -= _dot(r0, q0)
        b1 -= _dot(r1, q0)
    inv = 1.0 / det
    y0 = (a11 * b0 - a01 * b1) * inv
    y1 = (a00 * b1 - a01 * b0) * inv
    if qd0 is None:
        return np.array([y0 * x + y1 * z for x, z in zip(r0, r1)])  # noqa: B905 (same length)
    return np.array([q + y0 * x + y1 * z for q, x, z in zip(q0, r0, r1)])  # noqa: B905


def _min_norm_1(J: np.ndarray, b: np.ndarray, qd0: np.ndarray | None):
    """:func:`min_norm_solution` for a 1-row task, in Python floats: ``y = b / (J J^T)``."""
    (r0,) = J.tolist()
    a = _dot(r0, r0)
    if not a > SINGULAR_TOL * a:  # solve_gram's test for m = 1 (zero row)
        return None
    if qd0 is None:
        y = float(b[0]) / a
        return np.array([y * x for x in r0])
    q0 = qd0.tolist()
    y = (float(b[0]) - _dot(r0, q0)) / a
    return np.array([q + y * x for q, x in zip(q0, r0)])  # noqa: B905


def _min_norm_3(J: np.ndarray, b: np.ndarray, qd0: np.ndarray | None):
    """:func:`min_norm_solution` for a 3-row task, in Python floats.

    ``(J J^T)^{-1} = adj(A) / det(A)`` for the symmetric ``A = J J^T``; the singularity
    test is :func:`solve_gram`'s (``det(A) > SINGULAR_TOL (tr(A)/3)^3``).
    """
    r0, r1, r2 = J.tolist()
    b0, b1, b2 = b.tolist()
    a00, a11, a22 = _dot(r0, r0), _dot(r1, r1), _dot(r2, r2)
    a01, a02, a12 = _dot(r0, r1), _dot(r0, r2), _dot(r1, r2)
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    tr = (a00 + a11 + a22) / 3.0
    if not det > SINGULAR_TOL * (tr * tr * tr):
        return None
    if qd0 is not None:
        q0 = qd0.tolist()
        b0 -= _dot(r0, q0)
        b1 -= _dot(r1, q0)
        b2 -= _dot(r2, q0)
    inv = 1.0 / det
    y0 = (c00 * b0 + c01 * b1 + c02 * b2) * inv
    y1 = (c01 * b0 + c11 * b1 + c12 * b2) * inv
    y2 = (c02 * b0 + c12 * b1 + c22 * b2) * inv
    if qd0 is None:
        return np.array([y0 * x + y1 * y + y2 * z for x, y, z in zip(r0, r1, r2)])  # noqa: B905
    return np.array(
        [q + y0 * x + y1 * y + y2 * z for q, x, y, z in zip(q0, r0, r1, r2)]  # noqa: B905
    )


def pseudoinverse(J: np.ndarray) -> np.ndarray:
    """Moore-Penrose pseudoinverse of a full-row-rank wide matrix, eq. 9: ``J^T (J J^T)^-1``."""
    return J.T @ np.linalg.inv(J @ J.T)
