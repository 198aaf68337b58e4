"""Secondary objectives: every gradient against finite differences, sums, parsing, errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pinuam import UAM, ControllerError, simulate
from pinuam.control import (
    CogOffset,
    JointLimitDistance,
    Manipulability,
    NullSpace,
    UserObjective,
    WeightedSum,
    finite_difference_gradient,
    make_objective,
    step_kinematics,
)


@pytest.fixture(scope="module")
def hextilt():
    return UAM.from_example_robot_data("hextilt_flying_arm_5")


def fd_check(uam, objective, q, task_axes, rtol=1e-6, atol=1e-9):
    """The analytic gradient equals the central difference of value()."""
    kin = step_kinematics(uam, q, task_axes=task_axes)
    g = objective.gradient(kin)

    def w(qq):
        return objective.value(step_kinematics(uam, qq, task_axes=task_axes))

    g_fd = finite_difference_gradient(w, q, 1e-6)
    np.testing.assert_allclose(g, g_fd, rtol=rtol, atol=atol)
    return g


def test_step_kinematics_matches_the_loop(uam4):
    """The helper hands objectives what the loop hands them (first step of a run)."""
    seen = {}

    class Spy(NullSpace):
        def joint_velocity(self, kin, v):
            if kin.k == 1:
                seen.update(
                    J=kin.B_J_task.copy(),
                    pG=kin.B_p_G.copy(),
                    JG=kin.B_J_G.copy(),
                    Jf=kin.B_J_full.copy(),
                    q=kin.q_arm.copy(),
                )
            return super().joint_velocity(kin, v)

    simulate(uam4, "circle", Spy(CogOffset()), t_max=0.01)
    kin = step_kinematics(uam4, seen["q"], task_axes=(0, 2))
    np.testing.assert_allclose(kin.B_J_task, seen["J"], atol=1e-14)
    np.testing.assert_allclose(kin.B_p_G, seen["pG"], atol=1e-14)
    np.testing.assert_allclose(kin.B_J_G, seen["JG"], atol=1e-14)
    np.testing.assert_allclose(kin.B_J_full, seen["Jf"], atol=1e-14)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(-1.2, 1.2), min_size=5, max_size=5))
def test_cog_offset_gradient_is_the_finite_difference(q):
    uam = UAM.from_example_robot_data("hextilt_flying_arm_5")
    fd_check(uam, CogOffset(axes=(0, 1)), np.array(q), (0, 1, 2))
    fd_check(uam, CogOffset(axes=(0,)), np.array(q), (0, 1, 2))


def test_cog_offset_paper_fd_gradient_is_first_order_close(uam4):
    q = np.array([0.3, -0.8, 1.2, -0.5])
    kin = step_kinematics(uam4, q, task_axes=(0, 2))
    a = CogOffset().gradient(kin)
    f = CogOffset(gradient="finite-difference", uam=uam4).gradient(kin)  # eq. 15, forward
    np.testing.assert_allclose(f, a, atol=1e-6)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.floats(-1.5, 1.5), min_size=5, max_size=5))
def test_manipulability_gradient_is_the_finite_difference_3d(q):
    uam = UAM.from_example_robot_data("hextilt_flying_arm_5")
    q = np.array(q)
    kin = step_kinematics(uam, q, task_axes=(0, 1, 2))
    if Manipulability().value(kin) < 1e-5:
        return  # next to a singularity the finite difference is ill-conditioned
    fd_check(uam, Manipulability(), q, (0, 1, 2), rtol=1e-5, atol=1e-10)


@pytest.mark.parametrize("n", [3, 4])
def test_manipulability_gradient_planar_and_fd_mode(n):
    uam = UAM.planar(n)
    q = np.linspace(0.4, -0.9, n)
    g = fd_check(uam, Manipulability(), q, (0, 2), rtol=1e-6)
    kin = step_kinematics(uam, q, task_axes=(0, 2))
    g_fd = Manipulability("finite-difference", uam=uam).gradient(kin)
    np.testing.assert_allclose(g_fd, g, rtol=1e-6, atol=1e-12)
    # Yoshikawa's index of a planar chain does not depend on the first joint
    assert abs(g[0]) < 1e-12


def test_manipulability_is_zero_when_stretched(uam4):
    kin = step_kinematics(uam4, np.zeros(4), task_axes=(0, 2))
    assert Manipulability().value(kin) == pytest.approx(0.0, abs=1e-12)
    assert np.all(Manipulability().gradient(kin) == 0.0)


def test_joint_limit_distance_value_gradient_and_optimum(hextilt):
    obj = JointLimitDistance(uam=hextilt)
    q = np.array([0.5, -1.0, 0.2, 1.5, -0.3])
    fd_check(hextilt, obj, q, (0, 1, 2))
    mid = step_kinematics(hextilt, np.zeros(5))
    assert obj.value(mid) == 0.0 and np.all(obj.gradient(mid) == 0.0)
    # the gradient points back toward the middle of each range
    g = obj.gradient(step_kinematics(hextilt, q))
    assert np.all(np.sign(g) == -np.sign(q))
    # Liégeois' normalisation: a joint at its limit costs 1 / (8 n)
    at_limit = step_kinematics(hextilt, np.array([hextilt.q_upper[0], 0, 0, 0, 0]))
    assert obj.value(at_limit) == pytest.approx(-1.0 / (8 * 5))


def test_joint_limit_distance_ignores_unlimited_joints():
    obj = JointLimitDistance([-1.0, -np.inf], [1.0, np.inf])

    class K:
        q_arm = np.array([0.5, 7.0])

    assert obj.gradient(K())[1] == 0.0 and obj.gradient(K())[0] < 0


def test_user_objective_with_and_without_gradient(hextilt):
    a = np.array([1.0, -2.0, 0.5, 0.0, 3.0])

    def fun(q):
        return float(np.sin(q) @ a)

    def grad(q):
        return np.cos(q) * a

    q = np.array([0.1, 0.2, -0.3, 0.4, 0.5])
    kin = step_kinematics(hextilt, q)
    exact = UserObjective(fun, grad, name="sines")
    numeric = UserObjective(fun)
    np.testing.assert_allclose(exact.gradient(kin), grad(q))
    np.testing.assert_allclose(numeric.gradient(kin), grad(q), atol=1e-8)
    assert exact.value(kin) == pytest.approx(fun(q))
    with pytest.raises(ControllerError, match="returned 2 values"):
        UserObjective(fun, lambda q: np.zeros(2)).gradient(kin)
    with pytest.raises(ControllerError, match="callable"):
        UserObjective(3.0)
    with pytest.raises(ControllerError, match="epsilon"):
        UserObjective(fun, epsilon=0.0)


def test_weighted_sum_is_linear_in_its_terms(hextilt):
    q = np.array([0.3, -0.5, -0.7, 0.4, 0.0])
    kin = step_kinematics(hextilt, q)
    cog, lim, man = CogOffset(axes=(0, 1)), JointLimitDistance(uam=hextilt), Manipulability()
    s = WeightedSum([(1.0, cog), (0.1, lim), (-2.0, man)])
    expected = cog.gradient(kin) + 0.1 * lim.gradient(kin) - 2.0 * man.gradient(kin)
    np.testing.assert_allclose(s.gradient(kin), expected)
    assert s.value(kin) == pytest.approx(
        cog.value(kin) + 0.1 * lim.value(kin) - 2.0 * man.value(kin)
    )
    fd_check(hextilt, s, q, (0, 1, 2), rtol=1e-5, atol=1e-9)
    assert "0.1*joint-limits" in s.name
    with pytest.raises(ControllerError):
        WeightedSum([])
    with pytest.raises(ControllerError, match="finite"):
        WeightedSum([(np.nan, cog)])
    with pytest.raises(ControllerError, match="not an Objective"):
        WeightedSum([(1.0, "cog")])


def test_make_objective_parses_cli_specs(hextilt):
    assert isinstance(make_objective("cog", hextilt), CogOffset)
    assert make_objective("cog", hextilt).axes == (0, 1)
    assert make_objective("cog", hextilt, planar=True).axes == (0,)
    s = make_objective("cog:1, joint-limits:0.1", hextilt)
    assert isinstance(s, WeightedSum) and [c for c, _ in s.terms] == [1.0, 0.1]
    assert isinstance(make_objective("manipulability", hextilt), Manipulability)
    with pytest.raises(ControllerError, match="unknown objective"):
        make_objective("comfort", hextilt)
    with pytest.raises(ControllerError, match="bad weight"):
        make_objective("cog:heavy", hextilt)


def test_a_pluggable_objective_acts_through_the_null_space(uam4):
    """Maximising manipulability in the null space raises it against the pseudoinverse."""
    man = Manipulability()
    r0 = simulate(uam4, "horizontal-line", "pseudoinverse", t_max=4.0)
    r1 = simulate(uam4, "horizontal-line", NullSpace(man, k0=20.0), t_max=4.0)
    assert r1.stop_reason == "time_cap" and r1.metrics().as_dict()["max_ee_error_m"] < 1e-3

    def w_end(r):
        return man.value(step_kinematics(uam4, r.q[-1], task_axes=(0, 2)))

    assert w_end(r1) > 1.05 * w_end(r0)
