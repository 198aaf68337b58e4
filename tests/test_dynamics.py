"""Floating-base dynamics (eq. 7, 12-14, 16-19): invariants and independent computations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pinuam
from pinuam import UAM, PaperParams
from pinuam import dynamics as dyn

G = 9.81


def random_state(uam, rng, base_pose=True):
    q_arm = rng.uniform(-1.5, 1.5, uam.n_dof)
    R = pin.rpy.rpyToMatrix(*rng.uniform(-0.3, 0.3, 3)) if base_pose else np.eye(3)
    q = uam.configuration(q_arm, W_p_B=rng.uniform(-1, 1, 3), W_R_B=R)
    v = rng.normal(size=uam.model.nv)
    return q, v


def test_H_is_symmetric_positive_definite(uam4):
    rng = np.random.default_rng(0)
    for _ in range(20):
        q, v = random_state(uam4, rng)
        M = pin.crba(uam4.model, uam4.data, q)
        np.testing.assert_allclose(M, M.T, atol=1e-12)
        assert np.linalg.eigvalsh(M).min() > 0
        part = dyn.partition(uam4, q, v)
        assert part.H_b.shape == (6, 6) and part.H_bm.shape == (6, 4)
        np.testing.assert_allclose(part.H_b[:3, :3], uam4.m_total * np.eye(3), atol=1e-12)


def test_partition_is_independent_of_base_pose(uam3):
    # in LOCAL base coordinates H_b, H_bm, c_b depend on the joint angles only
    rng = np.random.default_rng(1)
    q, v = random_state(uam3, rng)
    q2 = q.copy()
    q2[:7] = uam3.configuration(
        np.zeros(3), W_p_B=[3, -2, 1], W_R_B=pin.rpy.rpyToMatrix(0.2, -0.4, 1.0)
    )[:7]
    a, b = dyn.partition(uam3, q, v), dyn.partition(uam3, q2, v)
    np.testing.assert_allclose(a.H_b, b.H_b, atol=1e-12)
    np.testing.assert_allclose(a.H_bm, b.H_bm, atol=1e-12)
    np.testing.assert_allclose(a.c_b, b.c_b, atol=1e-10)


def test_composite_inertia_inverse_is_H_b_inverse(uam4):
    # the loop's eq. 16 uses data.Ycrb[1].inverse() after CRBA instead of a 6x6 solve
    rng = np.random.default_rng(11)
    for _ in range(5):
        q, _ = random_state(uam4, rng)
        M = pin.crba(uam4.model, uam4.data, q)
        f = rng.normal(size=6)
        np.testing.assert_allclose(
            uam4.data.Ycrb[1].inverse() @ f, np.linalg.solve(M[:6, :6], f), atol=1e-10
        )


def test_body_frame_kinematics_do_not_depend_on_the_base_pose():
    # the loop evaluates EE Jacobian/position and arm CoG with the base at the identity;
    # at a real pose the same quantities, rotated into B, must be equal
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")  # CoG off the axes
    model, data = uam.model, uam.data
    rng = np.random.default_rng(12)
    q_arm = rng.uniform(-1, 1, uam.n_dof)
    fid = uam.ee_frame_id
    q_id = uam.configuration(q_arm)
    J_id = pin.computeFrameJacobian(model, data, q_id, fid, pin.LOCAL_WORLD_ALIGNED).copy()
    r_id = data.oMf[fid].translation.copy()
    pG_id, JG_id = dyn.arm_cog(uam, q_id)
    R = pin.rpy.rpyToMatrix(0.3, -0.2, 0.9)
    q = uam.configuration(q_arm, W_p_B=[1.0, -2.0, 0.5], W_R_B=R)
    J = pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)
    np.testing.assert_allclose(R.T @ J[:3], J_id[:3], atol=1e-12)  # base and arm columns
    np.testing.assert_allclose(R.T @ (data.oMf[fid].translation - q[:3]), r_id, atol=1e-12)
    pG, JG = dyn.arm_cog(uam, q)
    np.testing.assert_allclose(pG, pG_id, atol=1e-12)
    np.testing.assert_allclose(JG, JG_id, atol=1e-12)


def test_nle_is_coriolis_plus_gravity_counted_once(uam4):
    rng = np.random.default_rng(2)
    q, v = random_state(uam4, rng)
    part = dyn.partition(uam4, q, v)
    nle = pin.nonLinearEffects(uam4.model, uam4.data, q, v)[:6]
    np.testing.assert_allclose(part.c_b + part.g_b, nle, atol=1e-12)
    # generalized gravity on the base rows = minus the weight of the whole UAM, in B
    R = pin.Quaternion(q[3:7]).toRotationMatrix()
    np.testing.assert_allclose(part.g_b[:3], -uam4.m_total * R.T @ [0, 0, -G], atol=1e-10)
    # and c_b vanishes at rest
    assert np.abs(dyn.partition(uam4, q, 0 * v).c_b).max() < 1e-12


def test_hover_equilibrium_gives_zero_base_acceleration(uam4):
    from pinuam.posture import paper_posture

    q = uam4.configuration(paper_posture(uam4))
    assert abs(dyn.arm_cog(uam4, q)[0][0]) < 1e-12
    f = dyn.thrust_wrench(uam4.m_total * G, np.zeros(3))
    a = dyn.base_acceleration(uam4, q, np.zeros(uam4.model.nv), np.zeros(4), f)
    assert np.abs(a).max() < 1e-12


def test_cog_offset_gives_the_static_torque_pitch_acceleration(uam4):
    q = uam4.configuration([0.4, -0.3, 0.5, 0.2])
    x_G = dyn.arm_cog(uam4, q)[0][0]
    assert abs(x_G) > 0.01
    f = dyn.thrust_wrench(uam4.m_total * G, np.zeros(3))
    v = np.zeros(uam4.model.nv)
    a = dyn.base_acceleration(uam4, q, v, np.zeros(4), f)
    H_b = dyn.partition(uam4, q, v).H_b
    # the resultant on the base rows is the static gravity torque of eq. 12 about +y
    expected = np.array([0, 0, 0, 0, uam4.m_man * G * x_G, 0])
    np.testing.assert_allclose(H_b @ a, expected, atol=1e-10)
    # and the pitch acceleration has the sign of the torque (+x CoG tilts toward +x)
    assert np.sign(a[4]) == np.sign(x_G)
    # eq. 19's gravity torque in inertial coordinates agrees
    tau_W = dyn.arm_gravity_torque(uam4, q)
    assert tau_W[1] == pytest.approx(uam4.m_man * G * x_G)


def test_inertial_base_acceleration_matches_finite_difference(uam3):
    rng = np.random.default_rng(3)
    q, v = random_state(uam3, rng)
    qdd = rng.normal(size=3)
    f = dyn.thrust_wrench(50.0, np.array([0.1, -0.2, 0.05]))
    a = dyn.base_acceleration(uam3, q, v, qdd, f)
    W_a = dyn.inertial_base_acceleration(q, v, a)

    def world_vel(q_, v_):
        R = pin.Quaternion(q_[3:7]).toRotationMatrix()
        return np.concatenate([R @ v_[:3], R @ v_[3:6]])

    h = 1e-6
    acc = np.concatenate([a, qdd])
    vp = v + h * acc
    qp = pin.integrate(uam3.model, q, v * h)
    fd = (world_vel(qp, vp) - world_vel(q, v)) / h
    np.testing.assert_allclose(W_a, fd, atol=1e-4)


def test_eq16_is_the_base_rows_of_eq7(uam4):
    # with the joint torque of the second row of eq. 7, Pinocchio's ABA gives the same base accel
    rng = np.random.default_rng(4)
    q, v = random_state(uam4, rng)
    qdd = rng.normal(size=4)
    f = dyn.thrust_wrench(70.0, np.array([0.0, 0.3, 0.0]))
    a_b = dyn.base_acceleration(uam4, q, v, qdd, f)
    tau = pin.rnea(uam4.model, uam4.data, q, v, np.concatenate([a_b, qdd]))
    np.testing.assert_allclose(tau[:6], f, atol=1e-9)  # the base rows balance
    ddq = pin.aba(uam4.model, uam4.data, q, v, np.concatenate([f, tau[6:]]))
    np.testing.assert_allclose(ddq, np.concatenate([a_b, qdd]), atol=1e-8)


def test_arm_wrench_equals_the_joint_1_transmitted_force(uam4):
    # independent computation: RNEA's force across joint 1, moved to the UAV CoG
    rng = np.random.default_rng(5)
    q, v = random_state(uam4, rng)
    qdd = rng.normal(size=4)
    f_ctrl = dyn.thrust_wrench(66.0, np.array([0.0, 0.2, 0.0]))
    a_b = dyn.base_acceleration(uam4, q, v, qdd, f_ctrl)
    w = dyn.arm_wrench_on_base(uam4, q, v, a_b, f_ctrl)
    model, data = uam4.model, uam4.data
    pin.rnea(model, data, q, v, np.concatenate([a_b, qdd]))
    j1 = uam4.arm_root_joint
    # data.f[j1]: wrench the base applies to the arm subtree, in joint-1 frame
    on_arm = data.liMi[j1].act(data.f[j1])  # expressed in B at the base origin
    np.testing.assert_allclose(w, -on_arm.vector, atol=1e-9)


def _free_floating_drift(dt: float, T: float = 5.0):
    """Max |momentum| [N·s] and CoM drift [m] with gravity and base wrench off."""
    uam = UAM.planar(4)
    uam.model.gravity.linear = np.zeros(3)
    model, data = uam.model, uam.data
    q = uam.configuration([0.3, -0.6, 0.9, -0.4])
    v = np.zeros(model.nv)
    pin.centerOfMass(model, data, q)
    c0 = data.com[0].copy()
    w = np.array([1.1, -0.7, 1.9, 0.5])
    amp = np.array([0.6, 0.8, 0.5, 0.9])
    drift_h, drift_c = 0.0, 0.0
    steps = int(round(T / dt))
    for k in range(1, steps + 1):
        qd = amp * w * np.cos(w * k * dt)  # q_arm(t) = q0 + amp sin(w t), large motions
        qdd = (qd - v[6:]) / dt
        v[6:] = qd
        a_b = dyn.base_acceleration(uam, q, v, qdd, np.zeros(6))
        v[:6] += a_b * dt
        q = pin.integrate(model, q, v * dt)
        if k % max(1, steps // 50) == 0:
            h = pin.computeCentroidalMomentum(model, data, q, v)
            drift_h = max(drift_h, np.linalg.norm(h.linear), np.linalg.norm(h.angular))
            pin.centerOfMass(model, data, q)
            drift_c = max(drift_c, np.linalg.norm(data.com[0] - c0))
    return drift_h, drift_c, q


def test_momentum_and_com_conserved_without_gravity_and_control():
    """(a) gravity and base wrench off, arbitrary joint motion for 5 s.

    Eq. 16 conserves momentum exactly in continuous time; what remains is the
    first-order error of the semi-implicit Euler integrator (the loop's). At
    dt = 1 ms over 5 s: |h| < 3e-4 N·s (the arm's momentum is ~1 N·s) and the
    CoM drifts < 0.2 mm (measured: 1.4e-4 N·s, 0.14 mm); halving dt halves both.
    """
    h1, c1, q = _free_floating_drift(1e-3)
    h2, c2, _ = _free_floating_drift(5e-4)
    assert h1 < 3e-4 and c1 < 2e-4, (h1, c1)
    assert 1.6 < h1 / h2 < 2.4, "first-order convergence of the integrator"
    assert c2 < c1
    assert np.linalg.norm(q[:3]) > 1e-3, "the base really moved: the test is not vacuous"


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 8), seed=st.integers(0, 10_000))
def test_eq14_closed_form_equals_pinocchio_subtree_com(n, seed):
    rng = np.random.default_rng(seed)
    p = PaperParams(n_dof=n, x0=rng.uniform(-0.05, 0.05))
    uam = UAM.planar(n, p)
    q_arm = rng.uniform(-np.pi, np.pi, n)
    q, _ = (
        uam.configuration(
            q_arm, W_p_B=rng.normal(size=3), W_R_B=pin.rpy.rpyToMatrix(0, rng.uniform(-1, 1), 0)
        ),
        None,
    )
    B_p_G, _ = dyn.arm_cog(uam, q)
    assert B_p_G[0] == pytest.approx(dyn.x_G_closed_form(q_arm, p), abs=1e-12)
    assert abs(B_p_G[1]) < 1e-12


@settings(max_examples=30, deadline=None)
@given(n=st.integers(2, 8), seed=st.integers(0, 10_000))
def test_analytic_cog_gradient_equals_finite_differences(n, seed):
    rng = np.random.default_rng(seed)
    uam = UAM.planar(n)
    q_arm = rng.uniform(-np.pi, np.pi, n)
    _, B_J_G = dyn.arm_cog(uam, uam.configuration(q_arm))
    h = 1e-6
    fd = np.array(
        [
            (
                dyn.x_G_closed_form(q_arm + h * e, uam.params)
                - dyn.x_G_closed_form(q_arm - h * e, uam.params)
            )
            / (2 * h)
            for e in np.eye(n)
        ]
    )
    np.testing.assert_allclose(B_J_G[0], fd, atol=1e-8)
