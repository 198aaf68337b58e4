"""Small dense linear algebra of the IK controllers (eq. 9-10), in plain numpy.

The minimum-norm pseudoinverse is computed as ``J^T (J J^T)^{-1}``, never
``np.linalg.pinv``: the m x m Gram system (m = 1 to 3 task rows) is solved by LAPACK
after a relative singularity test on its determinant, which the compiled loop
(``csrc/ik.hpp``, ``MinNorm``) repeats.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "SINGULAR_TOL",
    "min_norm_solution",
    "pseudoinverse",
    "solve_gram",
]

#: Relative singularity threshold on ``det(J J^T) / (tr(J J^T)/m)^m``.
SINGULAR_TOL = 1e-10


def solve_gram(J: np.ndarray, b: np.ndarray):
    """``(J J^T)^{-1} b`` for a vector or matrix ``b``; ``None`` when ``J J^T`` is singular.

    Singular: ``det(J J^T) <= SINGULAR_TOL (tr(J J^T)/m)^m`` (a zero row included).
    """
    A = J @ J.T
    m = A.shape[0]
    tr = np.trace(A) / m
    if not np.linalg.det(A) > SINGULAR_TOL * tr**m:
        return None
    return np.linalg.solve(A, b)


def min_norm_solution(J: np.ndarray, b: np.ndarray, qd0: np.ndarray | None = None):
    """``qd0 + J^T (J J^T)^{-1} (b - J qd0)`` — eq. 10 (eq. 9 when ``qd0`` is None).

    The joint rates closest to ``qd0`` that give ``J qd = b``; ``None`` when ``J J^T``
    is singular (:func:`solve_gram`).
    """
    if qd0 is None:
        y = solve_gram(J, b)
        return None if y is None else J.T @ y
    y = solve_gram(J, b - J @ qd0)
    return None if y is None else qd0 + J.T @ y


def pseudoinverse(J: np.ndarray) -> np.ndarray:
    """Moore-Penrose pseudoinverse of a full-row-rank wide matrix, eq. 9: ``J^T (J J^T)^-1``."""
    return J.T @ np.linalg.inv(J @ J.T)
