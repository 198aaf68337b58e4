"""Small matrix products in a fixed order of floating-point operations.

``numpy``'s ``@`` goes to BLAS, whose kernels (chosen at run time by CPU: Haswell,
SkylakeX, ...) sum in blocks and use fused multiply-adds, so the last bits of a product
depend on the machine. The plants' base position is an open-loop double integrator
(the paper's UAV controls altitude and attitude, not x), so those bits grow about a
million-fold over a 15 s run: enough to make two correct implementations disagree at
1e-12. The plants therefore form their small products here, in one documented order,
which the compiled loop (``csrc/fastloop.cpp``, ``fixed_mv`` / ``fixed_mm``) repeats:

* :func:`matvec`: ``out = M[:, 0] x_0``, then ``out = out + M[:, j] x_j`` for
  ``j = 1, 2, ...`` (one rounding per multiply and per add, no fused multiply-add);
* :func:`matmul`: the same, with the outer products of the columns of ``A`` and the
  rows of ``B``.

Both are an elementwise product and ``np.add.accumulate``, whose result is that
recurrence by definition (a running sum, left to right), whatever the numpy build:
about 1.6 us for a 6 x 6 matrix times a vector, against 0.7 us for ``@``.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "matmul", "matvec"]


def matvec(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``M @ x`` (m x n times n), summed over the columns in order (module docstring)."""
    return np.add.accumulate(M * x, axis=1)[:, -1]


def matmul(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A @ B`` (m x k times k x n), summed over ``k`` in order (module docstring)."""
    return np.add.accumulate(A[:, :, None] * B[None, :, :], axis=1)[:, -1, :]


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``np.cross(a, b)`` of 3-vectors, by rows for (N, 3) arrays: the same products.

    Written out because ``np.cross`` costs about 10 us of set-up per call, a lot in a
    loop step (the full plant's wind, the SE(3) controller) or a series of rows.
    """
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)
