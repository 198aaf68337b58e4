"""BodyKinematics: the one place body-frame kinematics is evaluated, checked against
finite differences and against the dynamics module."""

from __future__ import annotations

import numpy as np
import pytest
from fd import assert_jacobian
from hypothesis import given, settings
from hypothesis import strategies as st

import pinuam
from pinuam import dynamics
from pinuam.kinematics import BodyKinematics, StepKinematics, rows_as_axes, task_rows

angles = st.lists(st.floats(-2.5, 2.5), min_size=4, max_size=4).map(np.array)


@pytest.fixture(scope="module")
def body4(uam4):
    return BodyKinematics(uam4, (0, 2))


@given(q=angles)
@settings(max_examples=25, deadline=None)
def test_ee_jacobian_arm_columns_are_the_derivative_of_the_ee_position(body4, q):
    f = body4.frame(q)
    assert_jacobian(lambda x: body4.frame(x).B_r_EE, f.B_J_full[:3, 6:], q)


@given(q=angles)
@settings(max_examples=25, deadline=None)
def test_cog_jacobian_is_the_derivative_of_the_arm_cog(body4, q):
    f = body4.frame(q)
    assert_jacobian(body4.cog, f.B_J_G, q)
    np.testing.assert_allclose(body4.cog(q), f.B_p_G, atol=1e-15)


@given(q=angles)
@settings(max_examples=15, deadline=None)
def test_body_frame_quantities_agree_with_the_dynamics_module(uam4, body4, q):
    B_p_G, B_J_G = dynamics.arm_cog(uam4, uam4.configuration(q))
    f = body4.frame(q)
    np.testing.assert_allclose(f.B_p_G, B_p_G, atol=1e-14)
    np.testing.assert_allclose(f.B_J_G, B_J_G, atol=1e-14)
    part = dynamics.partition(uam4, uam4.configuration(q), np.zeros(uam4.model.nv))
    np.testing.assert_allclose(
        body4.coupling(q), np.linalg.solve(part.H_b, part.H_bm), rtol=1e-10, atol=1e-12
    )
    np.testing.assert_allclose(body4.ee_jacobian(q), f.B_J_full, atol=1e-14)


def test_update_at_and_frame_give_the_same_numbers(uam4, body4):
    q_arm = np.array([0.3, -1.1, 0.9, -0.4])
    R = pinuam.UAM.planar(4).configuration(q_arm)  # any pose: body quantities ignore it
    kin = body4.at(q_arm, W_R_B=np.eye(3), W_p_B=(1.0, 2.0, 3.0), qd=np.ones(4), k=7)
    f = body4.frame(q_arm)
    np.testing.assert_array_equal(kin.B_r_EE, f.B_r_EE)
    np.testing.assert_array_equal(kin.B_J_task, f.B_J_full[[0, 2]][:, 6:])
    assert kin.k == 7 and kin.q[0] == 1.0 and np.all(kin.v[6:] == 1.0)
    assert kin.W_p_EE == pytest.approx(np.array([1.0, 2.0, 3.0]) + f.B_r_EE)
    live = StepKinematics(uam=uam4, dt=2e-3, task_rows=body4.rows, q=R, v=np.zeros(10))
    body4.update(live, R, 3)
    np.testing.assert_array_equal(live.B_J_full, f.B_J_full)
    assert live.k == 3


def test_at_returns_copies_that_later_evaluations_do_not_change(body4):
    a = body4.at(np.zeros(4) + 0.2)
    before = a.B_J_full.copy(), a.B_r_EE.copy(), a.B_p_G.copy()
    body4.at(np.zeros(4) - 0.7)
    for x, y in zip((a.B_J_full, a.B_r_EE, a.B_p_G), before, strict=True):
        np.testing.assert_array_equal(x, y)


def test_task_rows_are_slices_where_possible():
    assert task_rows((0, 2)) == slice(0, 3, 2)
    assert task_rows((0, 1, 2)) == slice(0, 3)
    assert task_rows((2, 0)) == [2, 0]
    assert rows_as_axes(slice(0, 3, 2)) == [0, 2]
    assert rows_as_axes([1]) == [1]
