"""The geometric SE(3) controller (Lee, Leok, McClamroch 2010): signs and hover."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from pinuam.control.se3 import GeometricController, SE3Gains
from pinuam.errors import ParameterError

J = np.diag([0.02, 0.02, 0.004])


def command(dp=(0.0, 0.0, 0.0), R=None, v=None):
    R = np.eye(3) if R is None else R
    v = np.zeros(6) if v is None else v
    c = GeometricController(1.7, 9.81, J, np.zeros(3))
    q = np.concatenate([np.asarray(dp, float), pin.Quaternion(R).coeffs(), np.zeros(2)])
    return c.command(q, list(v), R.tolist(), 2e-3)


def test_hover_at_the_reference_is_the_weight_and_no_torque():
    f, tx, ty, tz = command()
    assert f == pytest.approx(1.7 * 9.81) and tx == ty == tz == 0.0


def test_position_errors_tilt_the_thrust_back_toward_the_reference():
    # +x of the reference: thrust must lean to -x, i.e. a negative torque about +y
    assert command(dp=(0.1, 0, 0))[2] < 0
    # +y of it: lean to -y, a positive torque about +x (R_x(+a) e_z = (0, -sin a, cos a))
    assert command(dp=(0, 0.1, 0))[1] > 0
    # below it: more thrust
    assert command(dp=(0, 0, -0.1))[0] > 1.7 * 9.81


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_attitude_errors_and_rates_are_resisted(axis):
    w = np.zeros(3)
    w[axis] = 0.1
    tau = np.array(command(R=pin.exp3(w))[1:])
    assert tau[axis] < 0 and abs(tau[axis]) > 10 * np.abs(np.delete(tau, axis)).max(initial=1e-12)
    v = np.zeros(6)
    v[3 + axis] = 0.5
    assert command(v=v)[1 + axis] < 0  # rate damping


def test_gains_follow_mass_and_inertia():
    g = SE3Gains.from_bandwidth(2.0, (0.1, 0.2, 0.3), omega_x=3.0, omega_R=20.0)
    assert g.k_x == (18.0,) * 3 and g.k_v == (12.0,) * 3
    assert g.k_R == pytest.approx((40.0, 80.0, 120.0)) and g.k_Omega == pytest.approx((4, 8, 12))
    with pytest.raises(ParameterError, match="k_x must be 3 non-negative"):
        SE3Gains((-1.0, 0, 0), (0, 0, 0), (0, 0, 0), (0, 0, 0))
