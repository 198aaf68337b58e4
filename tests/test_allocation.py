"""Allocation: reproduces feasible wrenches, respects limits, attitude over altitude."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pinuam import ParameterError
from pinuam.actuation import Allocator, bounded_least_squares, for_robot, hexa, paper_default

ALLOCATORS = {
    "paper_quad_x": Allocator(paper_default()),
    "hextilt": Allocator(for_robot("hextilt_flying_arm_5")),
    "borinot": Allocator(for_robot("borinot_flying_arm_2")),
}
fractions = st.lists(st.floats(0.0, 1.0), min_size=8, max_size=8)


@settings(max_examples=60, deadline=None)
@given(name=st.sampled_from(sorted(ALLOCATORS)), frac=fractions)
def test_feasible_wrench_is_reproduced(name, frac):
    al = ALLOCATORS[name]
    lb, ub = al.lb, al.ub
    T = lb + np.array(frac[: len(lb)]) * (ub - lb)
    w = al.wrench_of(T)
    out = al.allocate(w)
    assert out.feasible
    np.testing.assert_allclose(out.wrench, w, atol=1e-6 * max(1.0, np.linalg.norm(w)))
    assert np.all(out.thrust >= lb) and np.all(out.thrust <= ub)


@settings(max_examples=60, deadline=None)
@given(
    name=st.sampled_from(sorted(ALLOCATORS)),
    w=st.lists(st.floats(-200.0, 200.0), min_size=6, max_size=6),
)
def test_thrusts_always_within_limits(name, w):
    al = ALLOCATORS[name]
    out = al.allocate(np.array(w) * np.array([1, 1, 1, 0.05, 0.05, 0.05]))
    assert np.all(out.thrust >= al.lb) and np.all(out.thrust <= al.ub)
    np.testing.assert_allclose(out.wrench, al.A @ out.thrust)
    if not out.saturated:
        assert out.feasible or al.rank == 6  # a flat set ignores f_x, f_y only


def test_attitude_wins_over_altitude():
    al = ALLOCATORS["paper_quad_x"]
    torque = np.array([0.5, 2.0, 0.1])
    out = al.allocate([300.0, *torque])  # far more than the 131 N the rotors make
    assert out.saturated and not out.feasible
    np.testing.assert_allclose(out.wrench[3:], torque, atol=1e-9)  # torque exact
    assert out.wrench[2] < 131.0  # thrust given up
    # and no thrust above what the torque leaves: the bound is reached by some rotor
    assert np.isclose(out.thrust, al.ub).any()
    low = al.allocate([0.5, *torque])  # too little thrust: raised to make the torque
    np.testing.assert_allclose(low.wrench[3:], torque, atol=1e-9)
    assert low.wrench[2] > 0.5


def test_attitude_priority_tilted_hexarotor():
    al = ALLOCATORS["hextilt"]
    w = np.array([1.0, -0.5, 200.0, 0.3, -0.2, 0.05])
    out = al.allocate(w)
    assert out.saturated and not out.feasible
    np.testing.assert_allclose(out.wrench[3:], w[3:], atol=1e-8)
    assert out.wrench[2] < 200.0


def test_flat_rotors_ignore_lateral_force():
    al = Allocator(hexa(0.3, thrust_max=10.0))
    assert al.rank == 4
    out = al.allocate([3.0, -2.0, 30.0, 0.1, 0.0, 0.0])
    assert out.feasible and not out.saturated
    np.testing.assert_allclose(out.wrench, [0, 0, 30.0, 0.1, 0, 0], atol=1e-12)


def test_four_vector_command_and_errors():
    al = ALLOCATORS["paper_quad_x"]
    a4 = al.allocate([65.727, 0.1, 0.2, 0.01])
    a6 = al.allocate([0, 0, 65.727, 0.1, 0.2, 0.01])
    np.testing.assert_allclose(a4.thrust, a6.thrust)
    with pytest.raises(ParameterError, match="6 numbers"):
        al.allocate([1.0, 2.0])
    with pytest.raises(ParameterError, match="6 numbers"):
        al.allocate([np.nan, 0, 0, 0])


def test_bvls_matches_kkt_and_gradient():
    rng = np.random.default_rng(0)
    for _ in range(20):
        C = rng.normal(size=(6, 5))
        d = rng.normal(size=6) * 3
        lb, ub = -np.ones(5) * 0.3, np.ones(5) * 0.5
        x = bounded_least_squares(C, d, lb, ub)
        f = lambda z, C=C, d=d: 0.5 * np.sum((C @ z - d) ** 2)  # noqa: E731
        g = C.T @ (C @ x - d)
        eps = 1e-6
        g_fd = np.array([(f(x + eps * e) - f(x - eps * e)) / (2 * eps) for e in np.eye(5)])
        np.testing.assert_allclose(g, g_fd, atol=1e-6)  # the gradient the KKT test uses
        free = (x > lb + 1e-9) & (x < ub - 1e-9)
        assert np.all(np.abs(g[free]) < 1e-8)
        assert np.all(g[x <= lb + 1e-9] >= -1e-8) and np.all(g[x >= ub - 1e-9] <= 1e-8)
        # no feasible random point does better
        for z in rng.uniform(lb, ub, size=(200, 5)):
            assert f(z) >= f(x) - 1e-10
