"""The Gram solves of eq. 9-10 (pinuam.control.linalg), against numpy's pseudoinverse."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from pinuam.control.linalg import SINGULAR_TOL, min_norm_solution, pseudoinverse, solve_gram

#: Entries of a Jacobian: O(1) or exactly zero. Tiny ones (1e-152, subnormals) make J J^T
#: underflow, where neither numpy's SVD nor any solve has a meaningful answer to compare.
EL = st.floats(-1.0, 1.0, allow_nan=False).map(lambda x: 0.0 if abs(x) < 1e-6 else x)


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 3), st.integers(0, 9), st.booleans(), st.data())
def test_min_norm_solution_is_the_pseudoinverse_solution(m, extra, with_qd0, data) -> None:
    """Eq. 10: qd0 + J^+ (b - J qd0), the rates nearest qd0 that meet J qd = b (eq. 9: qd0 = 0)."""
    n = m + extra
    J = data.draw(arrays(np.float64, (m, n), elements=EL))
    b = data.draw(arrays(np.float64, (m,), elements=EL))
    qd0 = data.draw(arrays(np.float64, (n,), elements=EL)) if with_qd0 else None
    got = min_norm_solution(J, b, qd0)
    A = J @ J.T
    tr = np.trace(A) / m
    if got is None:  # refused: the determinant test of solve_gram
        assert not np.linalg.det(A) > SINGULAR_TOL * tr**m
        return
    base = np.zeros(n) if qd0 is None else qd0
    ref = base + np.linalg.pinv(J) @ (b - J @ base)
    cond = np.linalg.cond(A)
    assert np.allclose(got, ref, rtol=1e-12 * cond, atol=1e-12 * cond)
    assert np.allclose(J @ got, b, atol=1e-11 * cond)
    # the minimum distance to qd0: the correction is in the row space of J
    assert np.allclose(np.linalg.lstsq(J.T, got - base, rcond=None)[1], 0.0, atol=1e-12 * cond)


def test_singular_tasks_are_refused() -> None:
    """A zero row, two equal rows, a rank-1 3-row task: det(J J^T) below the threshold."""
    J = np.array([[1.0, 2.0, 0.5, -1.0]])
    assert min_norm_solution(0.0 * J, np.ones(1)) is None
    assert min_norm_solution(np.vstack([J, J]), np.ones(2)) is None
    assert min_norm_solution(np.vstack([J, 2.0 * J, -J]), np.ones(3), np.ones(4)) is None
    assert solve_gram(np.vstack([J, J]), np.ones(2)) is None


def test_solve_gram_takes_a_matrix_right_hand_side() -> None:
    """(J J^T)^-1 B column by column, as the SNS solver (control.limits) uses it."""
    rng = np.random.default_rng(3)
    J = rng.normal(size=(3, 7))
    B = rng.normal(size=(3, 2))
    got = solve_gram(J, B)
    assert got is not None
    np.testing.assert_allclose((J @ J.T) @ got, B, atol=1e-12)
    np.testing.assert_allclose(pseudoinverse(J), np.linalg.pinv(J), atol=1e-12)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_the_threshold_is_relative_to_the_scale_of_the_task(m) -> None:
    """Scaling J scales det(J J^T) and (tr/m)^m alike: a task refused at one scale is at all."""
    rng = np.random.default_rng(m)
    J = rng.normal(size=(m, 5))
    for s in (1e-6, 1.0, 1e6):
        assert min_norm_solution(s * J, np.ones(m)) is not None
    J[-1] = J[0] * (1 + 1e-9) if m > 1 else 0.0
    for s in (1e-6, 1.0, 1e6):
        assert min_norm_solution(s * J, np.ones(m)) is None
