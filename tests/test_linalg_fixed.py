"""Fixed-order products (pinuam.linalg) and the closed-form Gram solves of eq. 9-10."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pinuam.control.linalg import min_norm_solution, solve_gram
from pinuam.linalg import matmul, matvec

FLOATS = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False)


def _recurrence_mv(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """out = M[:, 0] x0, then out = out + M[:, j] x_j, in Python floats."""
    out = []
    for i in range(M.shape[0]):
        s = M[i, 0] * x[0]
        for j in range(1, M.shape[1]):
            s = s + M[i, j] * x[j]
        out.append(s)
    return np.array(out)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 8), st.integers(1, 12), st.data())
def test_matvec_is_the_documented_recurrence_bit_for_bit(m, n, data) -> None:
    M = data.draw(arrays(np.float64, (m, n), elements=FLOATS))
    x = data.draw(arrays(np.float64, (n,), elements=FLOATS))
    got = matvec(M, x)
    assert np.array_equal(got, _recurrence_mv(M, x))
    assert np.allclose(got, M @ x, rtol=1e-12, atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 6), st.integers(1, 6), st.integers(1, 6), st.data())
def test_matmul_is_matvec_column_by_column(m, k, n, data) -> None:
    A = data.draw(arrays(np.float64, (m, k), elements=FLOATS))
    B = data.draw(arrays(np.float64, (k, n), elements=FLOATS))
    got = matmul(A, B)
    for col in range(n):
        assert np.array_equal(got[:, col], _recurrence_mv(A, B[:, col]))
    assert np.allclose(got, A @ B, rtol=1e-12, atol=1e-9)


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 12), st.booleans(), st.data())
def test_three_row_closed_form_equals_the_lapack_solve(n, with_qd0, data) -> None:
    """The 3 x 3 adjugate path gives LAPACK's minimum-norm solution, and J qd = b."""
    el = st.floats(-1.0, 1.0, allow_nan=False)
    J = data.draw(arrays(np.float64, (3, n), elements=el))
    b = data.draw(arrays(np.float64, (3,), elements=el))
    qd0 = data.draw(arrays(np.float64, (n,), elements=el)) if with_qd0 else None
    got = min_norm_solution(J, b, qd0)
    y = solve_gram(J, b - (J @ qd0 if qd0 is not None else 0.0))
    if y is None or got is None:  # the same threshold on two determinants
        assert (y is None and got is None) or np.linalg.cond(J @ J.T) > 1e8
        return
    ref = (qd0 if qd0 is not None else 0.0) + J.T @ y
    cond = np.linalg.cond(J @ J.T)
    assert np.allclose(got, ref, rtol=1e-13 * cond, atol=1e-13 * cond)
    assert np.allclose(J @ got, b, atol=1e-12 * cond)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 5), st.data())
def test_cross_is_numpys_cross_bit_for_bit(n, data) -> None:
    from pinuam.linalg import cross

    a = data.draw(arrays(np.float64, (n, 3), elements=FLOATS))
    b = data.draw(arrays(np.float64, (n, 3), elements=FLOATS))
    assert np.array_equal(cross(a, b), np.cross(a, b))
    assert np.array_equal(cross(a[0], b), np.cross(a[0], b))
    assert np.array_equal(cross(a[0], b[0]), np.cross(a[0], b[0]))
