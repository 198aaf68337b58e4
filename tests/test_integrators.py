"""The full plant's integrators (pinuam.sim.integrators, csrc/integrators.hpp): a torque-free
tumbling body, the convergence orders, and the two engines on the same step."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.sim import fast
from pinuam.sim.full_plant import FullPlant
from pinuam.sim.integrators import euler_step, jr_inv, rk4_step
from pinuam.trajectories import Waypoints

I_B = np.diag([0.02, 0.03, 0.05])  # a box's principal inertia [kg m^2]
MASS = 2.0


def _body() -> pin.Model:
    """One free rigid body, its CoM at the origin, no gravity."""
    m = pin.Model()
    j = m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "free")
    m.appendBodyToJoint(j, pin.Inertia(MASS, np.zeros(3), I_B), pin.SE3.Identity())
    m.gravity = pin.Motion.Zero()
    return m


def _tumble(method: str, v0: np.ndarray, h: float = 1e-3, T: float = 1.0):
    """(speed, kinetic energy, W angular momentum) at 0 and T, torque-free."""
    m = _body()
    d = m.createData()
    q, v = pin.neutral(m), v0.copy()

    def acc(qq, vv):
        return pin.aba(m, d, qq, vv, np.zeros(6))

    def stats(q, v):
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
        w = v[3:]
        return np.linalg.norm(v[:3]), 0.5 * w @ I_B @ w + 0.5 * MASS * v[:3] @ v[:3], R @ I_B @ w

    s0 = stats(q, v)
    for _ in range(round(T / h)):
        if method == "explicit-local":  # the former step: B_v += h a, w x v explicit
            v = v + h * acc(q, v)
            q = pin.integrate(m, q, v * h)
        elif method == "euler":
            q, v = euler_step(m, q, v, acc(q, v), h)
        else:
            q, v = rk4_step(m, q, v, h, acc)
    return s0, stats(q, v)


SPIN = np.array([1.0, 0.0, 0.0, 0.0, 0.0, 10.0])  # 1 m/s across a 10 rad/s spin about z
TUMBLE = np.r_[1.0, 0.5, 0.0, 10.0 * np.array([6.0, 7.0, 4.0]) / np.linalg.norm([6, 7, 4])]


def test_the_local_twist_update_gained_speed_on_a_spinning_body():
    """The bug of issue 19: sqrt(1 + (w h)^2) per step, 5.1 % in 1 s at 10 rad/s."""
    (s0, _, _), (s1, _, _) = _tumble("explicit-local", SPIN)
    assert s1 / s0 - 1 == pytest.approx(np.sqrt(1 + 1e-4) ** 1000 - 1, rel=1e-3)
    assert s1 / s0 - 1 > 0.05


@pytest.mark.parametrize("method", ["euler", "rk4"])
@pytest.mark.parametrize("v0", [SPIN, TUMBLE], ids=["spin", "tumble"])
def test_a_torque_free_body_keeps_its_speed_energy_and_momentum(method, v0):
    (s0, E0, L0), (s1, E1, L1) = _tumble(method, v0)
    assert abs(s1 / s0 - 1) < 1e-3  # the bound; in fact ~1e-13
    assert abs(s1 / s0 - 1) < 1e-10
    # the rotation: exact for a spin about a principal axis; a general tumble under
    # semi-implicit Euler (explicit in w x I w) drifts at first order: 0.6 % energy and
    # 0.5 % angular momentum in 1 s at h = 1 ms; RK4 holds them to 1e-9
    tol = 1e-9 if (method == "rk4" or v0 is SPIN) else 1e-2
    assert abs(E1 / E0 - 1) < tol
    assert np.linalg.norm(L1 - L0) / np.linalg.norm(L0) < tol


def test_the_inverse_right_jacobian_of_so3():
    """theta' = J_r^-1 w: R0 exp(theta(t)) follows R' = R [w] for a constant w."""
    rng = np.random.default_rng(3)
    for theta in (rng.normal(size=3), 1e-6 * rng.normal(size=3), np.zeros(3)):
        w = rng.normal(size=3)
        eps = 1e-6
        R1 = pin.exp3(theta + eps * jr_inv(theta) @ w)
        R2 = pin.exp3(theta) @ pin.exp3(eps * w)
        assert np.abs(R1 - R2).max() < 1e-10


def _open_loop(uam, method, h, T=0.2, dt=2e-3, stepper=None):
    """Joint torques and the base wrench held over each 2 ms control step, from a tumble."""
    m = uam.model
    d = m.createData()
    q = uam.configuration(np.full(uam.n_dof, 0.3))
    v = np.zeros(m.nv)
    v[:6] = [0.2, 0.1, -0.1, 0.5, -0.3, 1.0]
    fext = [pin.Force.Zero() for _ in range(m.njoints)]
    scale = 0.05 if uam.is_planar else 0.002
    for k in range(round(T / dt)):
        t = k * dt
        tau = np.zeros(m.nv)
        tau[6:] = scale * np.sin(2 * np.pi * t + np.arange(uam.n_dof))
        B_f = np.r_[0.0, 0.0, uam.m_total * 9.81 * (1 + 0.1 * np.sin(3 * t)), 0.01, 0.0, 0.0]
        fext[1] = pin.Force(B_f)

        def acc(qq, vv, tau=tau):
            return pin.aba(m, d, qq, vv, tau, fext)

        for _ in range(round(dt / h)):
            if stepper is not None:
                q, v = stepper(q, v, tau, B_f, h, method)
            elif method == "euler":
                q, v = euler_step(m, q, v, acc(q, v), h)
            else:
                q, v = rk4_step(m, q, v, h, acc)
    R = pin.Quaternion(q[6], q[3], q[4], q[5]).toRotationMatrix()
    return np.concatenate([q[:3], pin.log3(R), q[7:], v])


def _orders(uam, method, stepper=None):
    ref = _open_loop(uam, "rk4", 2e-3 / 64)
    errs = [np.linalg.norm(_open_loop(uam, method, 2e-3 / 2**i, stepper=stepper) - ref)
            for i in range(1, 4)]  # fmt: skip
    return [np.log2(errs[i] / errs[i + 1]) for i in range(len(errs) - 1)]


@pytest.mark.parametrize("robot", ["planar-4", "hextilt_flying_arm_5"])
def test_open_loop_convergence_orders_are_one_and_four(robot):
    """Held inputs (smooth within each control step): order 1 (Euler) and 4 (RK4).

    ``docs/real_plant.md`` table 5 has the numbers and the closed loop.
    """
    uam = pinuam.UAM.planar(4) if robot == "planar-4" else pinuam.UAM.from_example_robot_data(robot)
    euler, rk4 = _orders(uam, "euler"), _orders(uam, "rk4")
    assert all(0.85 < p < 1.25 for p in euler), euler
    assert all(3.7 < p < 4.3 for p in rk4), rk4


@pytest.mark.skipif(not fast.available(), reason="compiled loop not built")
@pytest.mark.parametrize("method", ["euler", "rk4"])
def test_the_compiled_step_is_the_python_step(method):
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    dyn = fast._dynamics(uam, uam.model)

    def stepper(q, v, tau, B_f, h, name):
        return dyn.step(q, v, tau, B_f, h, name)

    py = _open_loop(uam, method, 5e-4, T=0.1)
    c = _open_loop(uam, method, 5e-4, T=0.1, stepper=stepper)
    np.testing.assert_allclose(c, py, rtol=1e-10, atol=1e-12)


@pytest.mark.skipif(not fast.available(), reason="compiled loop not built")
def test_rk4_full_plant_runs_agree_in_both_engines():
    uam = pinuam.UAM.planar(4)  # no URDF friction: RK4 is stable at 1 ms
    traj = Waypoints([[0.0, 0.0], [0.05, 0.02]], durations=(1.0,), ta=0.3)
    runs = [pinuam.simulate(uam, traj, "nullspace", plant=FullPlant(integrator="rk4"), engine=e)
            for e in ("python", "compiled")]  # fmt: skip
    py, c = runs
    assert py.meta.plant_spec["integrator"] == "rk4" and py.stop_reason == "completed"
    np.testing.assert_allclose(c.q, py.q, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(c.W_p_B, py.W_p_B, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(c.extras["a"], py.extras["a"], rtol=1e-9, atol=1e-10)
