"""Controllers: hover PID (eq. 4-5) and IK (eq. 9-11) against independent computations."""

from __future__ import annotations

import numpy as np
import pytest

from pinuam import ControllerError, HoverGains, PIDGains
from pinuam.control import CogOffset, HoverController, NullSpace, Pseudoinverse, make_controller
from pinuam.control.linalg import pseudoinverse, solve_gram


class Kin:
    pass


def kin_for(J, p_G=None, J_G=None):
    k = Kin()
    k.k = 1
    k.B_J_task = J
    k.B_p_G = p_G if p_G is not None else np.zeros(3)
    k.B_J_G = J_G if J_G is not None else np.zeros((3, J.shape[1]))
    return k


def test_hover_pid_feedforward_and_signs():
    c = HoverController(6.7, 9.81)
    U1, tx, ty, tz = c.update(0.0, 0.0, np.eye(3), np.zeros(3), 0.002)
    assert U1 == pytest.approx(6.7 * 9.81) and ty == 0.0 and tx == tz == 0.0
    # below the reference: more thrust; pitched +phi: negative torque about +y
    phi = 0.01
    R = np.array([[np.cos(phi), 0, np.sin(phi)], [0, 1, 0], [-np.sin(phi), 0, np.cos(phi)]])
    U1, _, ty, _ = c.update(-0.1, 0.0, R, np.array([0, 0.2, 0]), 0.002)
    assert U1 > 6.7 * 9.81
    expected = -40 * phi - 3 * 0.2 - 35 * (phi * 0.002)
    assert ty == pytest.approx(expected)
    assert c.int_z == pytest.approx(-0.1 * 0.002)


def test_hover_pid_3d_equals_planar_for_pitch_only():
    a = HoverController(6.7, 9.81, planar=True)
    b = HoverController(6.7, 9.81, planar=False)
    phi = -0.03
    R = np.array([[np.cos(phi), 0, np.sin(phi)], [0, 1, 0], [-np.sin(phi), 0, np.cos(phi)]])
    for _ in range(5):
        ua = a.update(0.01, -0.02, R, np.array([0, 0.1, 0]), 0.002)
        ub = b.update(0.01, -0.02, R, np.array([0, 0.1, 0]), 0.002)
        np.testing.assert_allclose(ua, ub, atol=1e-14)


def test_gains_are_overridable_and_validated():
    g = HoverGains(z=PIDGains(1, 2, 3))
    c = HoverController(1.0, 9.81, g)
    U1, *_ = c.update(1.0, 0.0, np.eye(3), np.zeros(3), 1.0)
    assert U1 == pytest.approx(9.81 - 1 - 3)
    with pytest.raises(ValueError, match="kP"):
        PIDGains(-1, 0, 0)


def test_pseudoinverse_is_minimum_norm():
    rng = np.random.default_rng(0)
    J = rng.normal(size=(2, 4))
    v = rng.normal(size=2)
    qd = Pseudoinverse().joint_velocity(kin_for(J), v)
    np.testing.assert_allclose(qd, np.linalg.pinv(J) @ v, atol=1e-12)
    np.testing.assert_allclose(pseudoinverse(J), np.linalg.pinv(J), atol=1e-12)
    J3 = rng.normal(size=(3, 5))
    np.testing.assert_allclose(J3.T @ solve_gram(J3, np.ones(3)), np.linalg.pinv(J3) @ np.ones(3))


def test_nullspace_is_eq10():
    rng = np.random.default_rng(1)
    J = rng.normal(size=(2, 4))
    v = rng.normal(size=2)
    p_G = np.array([0.03, 0.0, -0.4])
    J_G = rng.normal(size=(3, 4))
    ctrl = NullSpace(CogOffset(), k0=2e3)
    qd = ctrl.joint_velocity(kin_for(J, p_G, J_G), v)
    Jp = np.linalg.pinv(J)
    qd0 = 2e3 * (-2 * p_G[0] * J_G[0])  # eq. 11 with the gradient of eq. 13
    np.testing.assert_allclose(qd, Jp @ v + (np.eye(4) - Jp @ J) @ qd0, atol=1e-9)
    np.testing.assert_allclose(J @ qd, v, atol=1e-10)  # the task is untouched


def test_singular_jacobian_raises_singular_task():
    from pinuam.errors import SingularTask, StopSimulation

    J = np.array([[1.0, 2.0, 3.0], [2.0, 4.0, 6.0]])
    with pytest.raises(SingularTask) as info:
        Pseudoinverse().joint_velocity(kin_for(J), np.ones(2))
    assert isinstance(info.value, StopSimulation) and info.value.reason == "singular"


def test_make_controller_names():
    assert isinstance(make_controller("pseudoinverse"), Pseudoinverse)
    assert make_controller("nullspace", k0=5.0).k0 == 5.0
    with pytest.raises(ControllerError, match="unknown controller 'magic'"):
        make_controller("magic")
    with pytest.raises(ValueError, match="k0"):
        make_controller("nullspace", k0=-1)


def test_finite_difference_gradient_matches_analytic(uam4):
    import pinocchio as pin

    from pinuam import dynamics as dyn

    q_arm = np.array([0.3, -0.5, 0.8, 0.1])
    k = Kin()
    k.k = 1
    k.q_arm = q_arm
    k.B_p_G, k.B_J_G = dyn.arm_cog(uam4, uam4.configuration(q_arm))
    fd = CogOffset(gradient="finite-difference", uam=uam4, epsilon=1e-7).gradient(k)
    an = CogOffset().gradient(k)
    np.testing.assert_allclose(fd, an, rtol=1e-4, atol=1e-8)
    assert pin is not None


@pytest.mark.parametrize("m, n", [(2, 3), (2, 4), (2, 8), (3, 5)])
def test_min_norm_solution_equals_eq10_with_numpy(m, n):
    from pinuam.control.linalg import min_norm_solution

    rng = np.random.default_rng(m * 10 + n)
    J = rng.normal(size=(m, n))
    b = rng.normal(size=m)
    qd0 = rng.normal(size=n)
    Jp = np.linalg.pinv(J)
    np.testing.assert_allclose(min_norm_solution(J, b), Jp @ b, atol=1e-12)
    np.testing.assert_allclose(
        min_norm_solution(J, b, qd0), Jp @ b + (np.eye(n) - Jp @ J) @ qd0, atol=1e-12
    )
    assert min_norm_solution(np.zeros((m, n)), b) is None
