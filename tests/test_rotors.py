"""Rotors: validation, allocation matrix, layouts, motor response, hover check."""

from __future__ import annotations

import json
import math

import numpy as np
import pinocchio as pin
import pytest

from pinuam import ParameterError
from pinuam.actuation import (
    MotorState,
    Rotor,
    RotorSet,
    for_robot,
    hexa,
    motor_step,
    octo,
    paper_default,
    quad_plus,
    quad_x,
)


def _rotor(**kw):
    args = dict(position_B=[0.1, 0.0, 0.0], axis_B=[0, 0, 1], spin=1)
    args.update(kw)
    return Rotor(**args)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(axis_B=[0, 0, 0]), "axis_B must be a non-zero"),
        (dict(thrust_min=5.0, thrust_max=4.0), "thrust_min = 5.0 N must be <= thrust_max"),
        (dict(thrust_min=-1.0), "thrust_min must be >= 0"),
        (dict(tau_up=0.0), "tau_up must be > 0"),
        (dict(tau_down=-0.1), "tau_down must be > 0"),
        (dict(spin=0), "spin must be"),
        (dict(spin=2), "spin must be"),
        (dict(k_torque=-0.01), "k_torque must be >= 0"),
        (dict(position_B=[1, 2]), "position_B must be a finite 3-vector"),
        (dict(kf=0.0), "kf must be > 0"),
    ],
)
def test_bad_rotor_inputs(kw, match):
    with pytest.raises(ParameterError, match=match) as exc:
        _rotor(**kw)
    assert "\n" not in str(exc.value)


def test_axis_is_normalised_and_speed_round_trip():
    r = _rotor(axis_B=[0, 0, 2.0], kf=8.54858e-06)
    np.testing.assert_allclose(r.axis_B, [0, 0, 1])
    np.testing.assert_allclose(r.thrust_of(r.speed_of(3.0)), 3.0)
    assert r.thrust_of(1100.0) == pytest.approx(10.3437818, rel=1e-7)  # eagle-mpc hextilt
    with pytest.raises(ParameterError, match="no kf"):
        _rotor().speed_of(1.0)


def test_quad_x_allocation_matrix_by_hand():
    L, k = 0.3, 0.02
    A = quad_x(L, k_torque=k).allocation_matrix()
    d = L / math.sqrt(2)
    # rotors at 45, 135, 225, 315 deg; spins +, -, +, -
    # torque of thrust at (x, y, 0) along z: (y, -x, 0); yaw: spin * k
    expected = np.array(
        [
            [0, 0, 0, 0],
            [0, 0, 0, 0],
            [1, 1, 1, 1],
            [d, d, -d, -d],
            [-d, d, d, -d],
            [k, -k, k, -k],
        ]
    )
    np.testing.assert_allclose(A, expected, atol=1e-15)
    assert np.linalg.matrix_rank(A) == 4


def test_hextilt_rotor_column_by_hand():
    rs = for_robot("hextilt_flying_arm_5")
    assert len(rs) == 6
    # eagle-mpc yaml/hextilt/platform/hextilt.yaml, rotor 1: R(q) e3 with q = (x, y, z, w)
    x, y, z, w = 0.2995615231515963, 0.0831219092134935, 0.0262082373043233, 0.9500877698156101
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    a = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    p = np.array([0.3907966465836527, 0.0299377136375720, -0.0427554860579147])
    k = 1.3677728e-7 / 8.54858e-06
    tau = np.array(
        [p[1] * a[2] - p[2] * a[1], p[2] * a[0] - p[0] * a[2], p[0] * a[1] - p[1] * a[0]]
    )
    col = np.concatenate([a, tau - k * a])  # spin_direction -1
    np.testing.assert_allclose(rs.allocation_matrix()[:, 0], col, atol=1e-14)
    assert math.degrees(math.acos(a[2])) == pytest.approx(36.2, abs=0.1)  # tilted
    assert np.linalg.matrix_rank(rs.allocation_matrix()) == 6


def _wrench_by_pinocchio(rs, thrust):
    """Sum of the rotor forces moved to the B origin with pin.SE3.act (independent path)."""
    total = pin.Force.Zero()
    for r, t in zip(rs.rotors, thrust, strict=True):
        f = pin.Force(t * r.axis_B, r.spin * r.k_torque * t * r.axis_B)
        total += pin.SE3(np.eye(3), r.position_B).act(f)
    return total.vector


@pytest.mark.parametrize("name", ["quad_x", "hextilt", "borinot", "octo"])
def test_allocation_matrix_is_the_finite_difference_jacobian(name):
    rs = {
        "quad_x": quad_x(0.25, height=0.05),
        "hextilt": for_robot("hextilt_flying_arm_5"),
        "borinot": for_robot("borinot_flying_arm_2"),
        "octo": octo(0.4),
    }[name]
    A = rs.allocation_matrix()
    T0 = np.linspace(1.0, 3.0, len(rs))
    np.testing.assert_allclose(_wrench_by_pinocchio(rs, T0), A @ T0, atol=1e-12)
    eps = 1e-6
    J = np.column_stack(
        [
            (_wrench_by_pinocchio(rs, T0 + eps * e) - _wrench_by_pinocchio(rs, T0 - eps * e))
            / (2 * eps)
            for e in np.eye(len(rs))
        ]
    )
    np.testing.assert_allclose(J, A, atol=1e-8)


@pytest.mark.parametrize("rs", [quad_x(0.3), quad_plus(0.3), hexa(0.3), octo(0.3)])
def test_layouts_cancel_yaw_and_torque_at_equal_thrust(rs):
    w = rs.allocation_matrix() @ np.full(len(rs), 2.0)
    np.testing.assert_allclose(w, [0, 0, 2.0 * len(rs), 0, 0, 0], atol=1e-12)


def test_quad_plus_pitches_with_the_x_pair_only():
    A = quad_plus(0.3).allocation_matrix()
    np.testing.assert_allclose(A[4], [-0.3, 0, 0.3, 0], atol=1e-15)  # rotors on +x and -x
    np.testing.assert_allclose(A[3], [0, 0.3, 0, -0.3], atol=1e-15)


def test_borinot_and_paper_default_numbers():
    b = for_robot("borinot_flying_arm_2")
    assert len(b) == 6
    np.testing.assert_allclose(b.thrust_max, 3.847e-6 * 2236**2)
    assert [r.spin for r in b.rotors] == [-1, 1, -1, 1, 1, -1]
    p = paper_default()
    assert len(p) == 4
    assert p.max_vertical_thrust() == pytest.approx(2 * 6.7 * 9.81)
    assert p.check_hover(6.7, 9.81) == pytest.approx(2.0)
    with pytest.raises(ParameterError, match="no rotor layout for robot 'x'"):
        for_robot("x")


def test_hover_check_error():
    rs = quad_x(0.3, thrust_max=10.0)
    assert rs.check_hover(3.0, 9.81) == pytest.approx(40 / 29.43)
    with pytest.raises(ParameterError, match=r"40.00 N .* 9.05 N short of the 49.05 N") as e:
        rs.check_hover(5.0, 9.81)
    assert "\n" not in str(e.value) and "thrust-to-weight 0.82" in str(e.value)
    tilted = for_robot("hextilt_flying_arm_5")
    assert tilted.check_hover(1.686, 9.81) > 2.5


def test_json_round_trip():
    for rs in (for_robot("hextilt_flying_arm_5"), paper_default()):
        d = json.loads(json.dumps(rs.to_dict()))
        keys = {"position_B", "axis_B", "spin", "k_torque", "thrust_min", "thrust_max"}
        assert keys | {"tau_up", "tau_down"} <= set(d["rotors"][0])
        back = RotorSet.from_dict(d)
        assert back == rs
        np.testing.assert_array_equal(back.allocation_matrix(), rs.allocation_matrix())
    with pytest.raises(ParameterError, match="lacks tau_up"):
        Rotor.from_dict({k: v for k, v in _rotor().to_dict().items() if k != "tau_up"})


def test_motor_step_time_constants():
    tau_up, tau_down = 1 / 80, 1 / 40
    lim = dict(tau_up=tau_up, tau_down=tau_down, thrust_min=0.0, thrust_max=10.0)
    up = motor_step(np.array([0.0]), np.array([10.0]), tau_up, **lim)
    assert up[0] == pytest.approx(10 * (1 - math.exp(-1)))  # 63.2 %
    down = motor_step(np.array([10.0]), np.array([0.0]), tau_down, **lim)
    assert down[0] == pytest.approx(10 * math.exp(-1))
    # many small steps agree with one large step (exact discretisation)
    t = np.array([2.0, 8.0])
    for _ in range(100):
        t = motor_step(t, np.array([20.0, -5.0]), 1e-4, **lim)  # commands clipped to limits
    np.testing.assert_allclose(
        t, [10 - 8 * math.exp(-0.01 / tau_up), 8 * math.exp(-0.01 / tau_down)], rtol=1e-12
    )
    with pytest.raises(ParameterError, match="dt must be >= 0"):
        motor_step(t, t, -1.0, **lim)


def test_motor_state_steps_towards_command():
    rs = paper_default()
    s = MotorState.hover(rs, 5.0)
    s2 = s.step(rs, [40.0, 5.0, 0.0, 5.0], rs.rotors[0].tau_up)
    assert s2.thrust[0] == pytest.approx(5 + (rs.thrust_max[0] - 5) * (1 - math.exp(-1)))
    assert s2.thrust[1] == 5.0
    assert s2.thrust[2] == pytest.approx(5 * math.exp(-0.5))
