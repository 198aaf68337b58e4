"""The one finite-difference checker of the test suite (central differences)."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def numeric_jacobian(f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, eps: float = 1e-6):
    """Central-difference Jacobian ``df/dx`` (m x n) of a vector function at ``x``."""
    x = np.asarray(x, dtype=float)
    cols = []
    for i in range(x.size):
        e = np.zeros_like(x)
        e[i] = eps
        cols.append((np.asarray(f(x + e), float) - np.asarray(f(x - e), float)) / (2 * eps))
    return np.stack(cols, axis=-1)


def assert_jacobian(f, J, x, eps: float = 1e-6, rtol: float = 1e-6, atol: float = 1e-8) -> None:
    """Assert that ``J`` is the Jacobian of ``f`` at ``x`` (central differences)."""
    np.testing.assert_allclose(J, numeric_jacobian(f, x, eps), rtol=rtol, atol=atol)
