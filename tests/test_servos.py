"""Joint servos: computed torque against Pinocchio's forward dynamics, limits, gains."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam import ParameterError
from pinuam.actuation import JointServos, ServoGains


@pytest.fixture(scope="module")
def hextilt():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def _state(uam, seed):
    rng = np.random.default_rng(seed)
    q = pin.randomConfiguration(uam.model, -np.ones(uam.model.nq), np.ones(uam.model.nq))
    q[uam.arm_q_index] = rng.uniform(-1.0, 1.0, uam.n_dof)
    v = rng.normal(size=uam.model.nv) * 0.5  # base twist in LOCAL, arm rates
    return q, v, rng


def test_gains_from_bandwidth_and_default():
    g = ServoGains.from_bandwidth(10.0, 0.5)
    assert (g.kp, g.kd) == (100.0, 10.0)
    d = ServoGains.default()
    w = 2 * math.pi * 10
    assert d.kp == pytest.approx(w * w) and d.kd == pytest.approx(2 * w)
    with pytest.raises(ParameterError, match="omega_n must be positive"):
        ServoGains.from_bandwidth(0.0)
    with pytest.raises(ParameterError, match="kd must be non-negative"):
        ServoGains(1.0, -1.0)


@pytest.mark.parametrize("model", ["planar", "hextilt"])
@pytest.mark.parametrize("with_base_acc", [False, True])
def test_computed_torque_gives_reference_acceleration_through_aba(model, with_base_acc, hextilt):
    uam = pinuam.UAM.planar(4) if model == "planar" else hextilt
    servos = JointServos(uam, ServoGains.from_bandwidth(20.0), effort_limit=np.inf)
    q, v, rng = _state(uam, 1)
    iv, iq = uam.arm_v_index, uam.arm_q_index
    q_ref = q[iq] + rng.normal(size=uam.n_dof) * 0.1
    qd_ref = rng.normal(size=uam.n_dof)
    qdd_ref = rng.normal(size=uam.n_dof)
    a_base = rng.normal(size=6) if with_base_acc else np.zeros(6)
    out = servos.torque(q, v, q_ref, qd_ref, qdd_ref, a_base if with_base_acc else None)
    assert not out.saturated.any()
    a_arm = qdd_ref + servos.gains.kp * (q_ref - q[iq]) + servos.gains.kd * (qd_ref - v[iv])
    # the base wrench that makes ABA's base acceleration a_base (rows 0-5 of M a + h)
    d = uam.model.createData()
    M = pin.crba(uam.model, d, q)
    h = pin.nonLinearEffects(uam.model, d, q, v)
    f_base = M[:6, :6] @ a_base + M[:6, iv] @ a_arm + h[:6]
    a = pin.aba(uam.model, d, q, v, np.concatenate([f_base, out.tau]))
    np.testing.assert_allclose(a[:6], a_base, atol=1e-8)
    np.testing.assert_allclose(a[iv], a_arm, atol=1e-8)


def test_saturation_at_the_effort_limit(hextilt):
    servos = JointServos(hextilt)
    q, v, _ = _state(hextilt, 2)
    iq = hextilt.arm_q_index
    big = np.array([1.0, -1.0, 1.0, -1.0, 1.0])
    out = servos.torque(q, v, q[iq] + big, np.zeros(5), np.zeros(5))
    lim = servos.effort_limit
    np.testing.assert_array_equal(out.saturated, np.abs(out.tau_unsaturated) > lim)
    assert out.saturated[:3].all()  # the heavy joints; joint 5 only spins the gripper
    np.testing.assert_allclose(np.abs(out.tau[out.saturated]), lim[out.saturated])
    np.testing.assert_allclose(out.tau[~out.saturated], out.tau_unsaturated[~out.saturated])
    np.testing.assert_array_equal(np.sign(out.tau), np.sign(out.tau_unsaturated))
    small = JointServos(hextilt, effort_limit=[0.1, 0.1, 0.1, 0.1, 1e3])
    out2 = small.torque(q, v, q[iq] + big, np.zeros(5), np.zeros(5))
    assert np.abs(out2.tau[:4]).max() <= 0.1 and out2.saturated[:4].all()


def test_urdf_limits_are_read(hextilt):
    s = JointServos(hextilt)
    np.testing.assert_allclose(s.effort_limit, [1.0, 1.0, 0.3, 0.3, 0.3])
    np.testing.assert_allclose(s.velocity_limit, 1e4)
    clip = s.clip_rate([2e4, 0, -3e4, 1, 2])
    np.testing.assert_allclose(clip.qd, [1e4, 0, -1e4, 1, 2])
    np.testing.assert_array_equal(clip.clipped, [True, False, True, False, False])
    planar = pinuam.UAM.planar(4)
    np.testing.assert_allclose(JointServos(planar).effort_limit, 100.0)
    model = planar.model.copy()
    model.effortLimit[:] = 0.0  # 0 means 'no limit'
    fake = pinuam.UAM(model, planar.urdf_text, "ee", planar=True)
    assert np.isinf(JointServos(fake).effort_limit).all()
    with pytest.raises(ParameterError, match="effort_limit must be > 0"):
        JointServos(planar, effort_limit=0.0)


def test_gravity_is_counted_once(hextilt):
    servos = JointServos(hextilt, effort_limit=np.inf)
    q, _, _ = _state(hextilt, 3)
    v = np.zeros(hextilt.model.nv)
    iq, iv = hextilt.arm_q_index, hextilt.arm_v_index
    out = servos.torque(q, v, q[iq], np.zeros(5), np.zeros(5))
    g = pin.computeGeneralizedGravity(hextilt.model, hextilt.model.createData(), q)
    np.testing.assert_allclose(out.tau, g[iv], atol=1e-12)


@pytest.mark.parametrize("robot", ["planar", "hextilt_flying_arm_5"])
def test_floating_base_torque_gives_the_commanded_acceleration_through_aba(robot):
    """With the exact model and the actual base wrench, ABA returns qdd = a_cmd."""
    import pinocchio as pin

    import pinuam
    from pinuam.actuation.servos import JointServos, ServoGains

    uam = pinuam.UAM.planar(4) if robot == "planar" else pinuam.UAM.from_example_robot_data(robot)
    servos = JointServos(uam, ServoGains(kp=400.0, kd=40.0), effort_limit=1e6)
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = pin.randomConfiguration(uam.model, -np.ones(uam.model.nq), np.ones(uam.model.nq))
        q[3:7] /= np.linalg.norm(q[3:7])
        v = rng.normal(size=uam.model.nv)
        q_ref, qd_ref, qdd_ref = (rng.normal(size=uam.n_dof) for _ in range(3))
        F = rng.normal(size=6) * np.array([1, 1, 20, 0.1, 0.1, 0.1])  # a rotor wrench, B
        tau = servos.floating_base_torque(q, v, q_ref, qd_ref, qdd_ref, F).tau
        fext = [pin.Force.Zero() for _ in range(uam.model.njoints)]
        fext[1] = pin.Force(F)
        a = pin.aba(uam.model, uam.model.createData(), q, v, np.r_[np.zeros(6), tau], fext)
        a_cmd = qdd_ref + 400.0 * (q_ref - q[7:]) + 40.0 * (qd_ref - v[6:])
        np.testing.assert_allclose(a[6:], a_cmd, rtol=1e-8, atol=1e-8)
