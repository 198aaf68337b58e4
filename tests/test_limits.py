"""Joint limits: SNS solutions stay within their bounds, runs never leave the limits."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pinuam import UAM, ControllerError, ParameterError, simulate
from pinuam.control import (
    CogOffset,
    GeneralizedJacobian,
    JointLimits,
    NullSpace,
    Pseudoinverse,
    make_controller,
    sns_solve,
)
from pinuam.posture import paper_posture


def test_limits_are_validated():
    with pytest.raises(ParameterError, match="q_lower < q_upper"):
        JointLimits([0.0, 1.0], [1.0, 0.5])
    with pytest.raises(ParameterError, match="one size"):
        JointLimits([0.0], [1.0, 2.0])
    with pytest.raises(ParameterError, match="positive"):
        JointLimits([0.0], [1.0], qd_max=0.0)
    with pytest.raises(ParameterError, match="min_task_scale"):
        JointLimits([0.0], [1.0], min_task_scale=1.5)
    with pytest.raises(ControllerError, match="JointLimits"):
        Pseudoinverse(limits=(0.0, 1.0))


def test_limits_from_the_urdf():
    uam = UAM.from_example_robot_data("hextilt_flying_arm_5")
    lim = JointLimits.from_uam(uam, qd_max=2.0, margin=0.1)
    np.testing.assert_allclose(lim.q_upper, uam.q_upper - 0.1)
    np.testing.assert_allclose(lim.q_lower, uam.q_lower + 0.1)
    assert np.all(lim.qd_max == 2.0)  # tighter than the URDF's 10000 rad/s


def test_rate_bounds_keep_the_next_angle_inside_and_slow_down_near_a_limit():
    lim = JointLimits([-1.0, -1.0], [1.0, 1.0], qd_max=5.0, horizon=0.05)
    lo, hi = lim.bounds(np.array([0.0, 0.99]), dt=0.002)
    assert hi[0] == 5.0 and lo[0] == -5.0  # far from the limits: the speed limit
    assert hi[1] == pytest.approx(0.01 / 0.05)  # 10 mrad from the limit: 0.2 rad/s
    assert 0.99 + hi[1] * 0.002 <= 1.0
    # beyond a limit (round-off): only motion back inside is allowed
    lo, hi = lim.bounds(np.array([0.0, 1.001]), dt=0.002)
    assert hi[1] < 0 and lo[1] <= hi[1]


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(0, 10_000),
    m=st.sampled_from([2, 3]),
    extra=st.integers(1, 3),
    scale=st.floats(0.05, 3.0),
)
def test_sns_solution_is_within_bounds_and_realises_the_scaled_task(seed, m, extra, scale):
    rng = np.random.default_rng(seed)
    n = m + extra
    J = rng.normal(size=(m, n))
    v = rng.normal(size=m)
    qd0 = rng.normal(size=n)
    lo = -scale * rng.uniform(0.2, 1.0, n)
    hi = scale * rng.uniform(0.2, 1.0, n)
    qd, s = sns_solve(J, v, qd0, lo, hi)
    assert qd is not None and 0.0 <= s <= 1.0
    assert np.all(qd >= lo - 1e-12) and np.all(qd <= hi + 1e-12)
    if s > 0:
        np.testing.assert_allclose(J @ qd, s * v, atol=1e-8)


def test_sns_without_active_bounds_is_eq_10():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(2, 4))
    v, qd0 = rng.normal(size=2), 0.1 * rng.normal(size=4)
    qd, s = sns_solve(J, v, qd0, -10 * np.ones(4), 10 * np.ones(4))
    expected = qd0 + J.T @ np.linalg.solve(J @ J.T, v - J @ qd0)
    assert s == 1.0
    np.testing.assert_allclose(qd, expected, atol=1e-13)


def test_sns_gives_up_the_null_space_motion_before_the_task():
    # eq. 10 would give (-2/3, -2/3, 7/3): joint 3 is saturated, the others keep the task
    J = np.array([[1.0, 1.0, 1.0]])
    qd, s = sns_solve(J, np.array([1.0]), np.array([0.0, 0.0, 3.0]), -np.ones(3), np.ones(3))
    assert s == 1.0
    np.testing.assert_allclose(qd, [0.0, 0.0, 1.0], atol=1e-14)


def test_sns_scales_an_infeasible_task():
    J = np.array([[1.0, 1.0]])
    qd, s = sns_solve(J, np.array([4.0]), None, -np.ones(2), np.ones(2))
    assert s == pytest.approx(0.5) and np.allclose(qd, [1.0, 1.0])


@pytest.fixture(scope="module")
def tight():
    """Position limits 0.15 rad around the 4-DOF paper posture, 0.3 rad/s."""
    uam = UAM.planar(4)
    q0 = paper_posture(uam)
    return uam, JointLimits(q0 - 0.15, q0 + 0.15, qd_max=0.3)


@pytest.mark.parametrize(
    "make, qd_max",
    [
        (lambda lim: NullSpace(CogOffset(), 2e3, limits=lim), 0.3),
        (lambda lim: GeneralizedJacobian(CogOffset(), k0=2e3, limits=lim), 0.3),
        (lambda lim: Pseudoinverse(limits=lim), 0.04),
    ],
)
def test_tight_limits_are_never_exceeded(make, qd_max):
    uam = UAM.planar(4)
    q0 = paper_posture(uam)
    lim = JointLimits(q0 - 0.15, q0 + 0.15, qd_max=qd_max)
    free = simulate(uam, "horizontal-line", make(None), t_max=6.0)
    # unconstrained, the run leaves the box (by speed, or by angle)
    assert np.abs(free.qd).max() > qd_max or np.any(np.abs(free.q - q0) > 0.15)
    r = simulate(uam, "horizontal-line", make(lim), t_max=6.0)
    assert r.stop_reason in ("time_cap", "joint_limit")
    assert np.all(np.abs(r.qd) <= qd_max + 1e-12)
    assert np.all(r.q >= lim.q_lower - 1e-12) and np.all(r.q <= lim.q_upper + 1e-12)
    assert r.metrics().as_dict()["max_ee_error_m"] < 1e-3  # the rows kept are on track


def test_a_task_the_limits_forbid_stops_with_joint_limit(tight):
    uam, _ = tight
    q0 = paper_posture(uam)
    lim = JointLimits(q0 - 0.15, q0 + 0.15, qd_max=0.02)  # slower than the line needs
    r = simulate(uam, "horizontal-line", Pseudoinverse(limits=lim))
    assert r.stop_reason == "joint_limit"
    assert 0 < r.t[-1] < 3.95  # during the first stage
    assert np.all(np.abs(r.qd) <= 0.02 + 1e-12)
    assert r.metrics().as_dict()["max_ee_error_m"] < 1e-3  # rows kept up to the stop are on track


def test_starting_outside_the_limits_is_a_clear_error(tight):
    uam, _ = tight
    q0 = paper_posture(uam)
    lim = JointLimits(q0 + 0.1, q0 + 0.3)
    with pytest.raises(ParameterError, match="outside its limits"):
        simulate(uam, "horizontal-line", Pseudoinverse(limits=lim), t_max=0.1)


def test_make_controller_passes_limits(tight):
    _, lim = tight
    for name in (
        "pseudoinverse",
        "nullspace",
        "generalized-jacobian",
        "generalized-jacobian-nullspace",
    ):
        c = make_controller(name, limits=lim)
        assert c.limits is lim and "limits" in c.describe()
    assert make_controller("nullspace").limits is None
