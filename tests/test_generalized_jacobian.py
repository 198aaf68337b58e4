"""The generalized-Jacobian controller: its terms, its one-step prediction, its tracking."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest

from pinuam import UAM, ControllerError, HoverGains, PIDGains, simulate
from pinuam.control import CogOffset, GeneralizedJacobian, make_controller, step_kinematics
from pinuam.dynamics import partition

PAPER_CASES = [(n, t) for n in (3, 4) for t in ("horizontal-line", "tilted-line", "circle")]


def test_momentum_coupling_term_is_umetani_yoshida():
    """J* = J_m - J_b H_b^-1 H_bm with H from the CRBA partition of eq. 7 (any base pose)."""
    uam = UAM.from_example_robot_data("hextilt_flying_arm_5")
    q_arm = np.array([0.3, -0.7, 0.4, 0.5, -0.2])
    R = pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)
    kin = step_kinematics(uam, q_arm, W_R_B=R, W_p_B=(1.0, 2.0, 3.0))
    part = partition(uam, kin.q, np.zeros(uam.model.nv))
    gj = GeneralizedJacobian(second_order=False, drift="momentum")
    np.testing.assert_allclose(gj.coupling(kin), np.linalg.solve(part.H_b, part.H_bm), atol=1e-12)
    J_star, v_star = gj.task(kin, np.array([0.01, 0.02, -0.03]))
    B_J = kin.B_J_full
    expected = B_J[:3, 6:] - B_J[:3, :6] @ np.linalg.solve(part.H_b, part.H_bm)
    np.testing.assert_allclose(J_star, expected, atol=1e-12)
    np.testing.assert_allclose(v_star, [0.01, 0.02, -0.03])  # at rest: nothing to remove


def _free_floating(n):
    """No gravity, no thrust, no PID: the momentum exchanged with the arm is all there is."""
    uam = UAM.planar(n)
    uam.model.gravity.linear = np.zeros(3)
    uam.gravity = 0.0
    off = PIDGains(0.0, 0.0, 0.0)
    return uam, HoverGains(z=off, phi=off, roll=off, yaw=off)


@pytest.mark.parametrize("case", ["hover-pid", "free-floating"])
def test_one_step_base_prediction_matches_the_loop(case):
    """The predicted nu_k is far closer to the loop's than nu_{k-1} (the fixed-base guess);
    free floating, momentum conservation alone (Umetani-Yoshida) predicts it."""
    if case == "free-floating":
        uam, gains = _free_floating(4)
        drift = "momentum"
    else:
        uam, gains, drift = UAM.planar(4), None, "previous-step"
    pred, prev = [], []

    class Rec(GeneralizedJacobian):
        def task(self, kin, v):
            G = self.coupling(kin)
            nu, qd_prev = np.array(kin.v[:6]), np.array(kin.v[6:])
            had = drift != "momentum" and self._nu_prev is not None and kin.k > 1
            d = ((nu - self._nu_prev + G @ (qd_prev - self._qd_prev)) / kin.dt) if had else 0
            self._pending = (nu, G, qd_prev, d)
            return super().task(kin, v)

        def joint_velocity(self, kin, v):
            qd = super().joint_velocity(kin, v)
            nu, G, qd_prev, d = self._pending
            pred.append(nu + kin.dt * d - G @ (qd - qd_prev))
            prev.append(nu)
            return qd

    r = simulate(uam, "circle", Rec(second_order=False, drift=drift), gains=gains, t_max=3.0)
    realised = r.B_nu_B[1:]
    err_pred = np.abs(np.array(pred) - realised)[:, [0, 2, 4]].max()
    err_prev = np.abs(np.array(prev) - realised)[:, [0, 2, 4]].max()
    # what is left: G at q_{k-1} for q_{k-1} + qd_k dt, velocity terms with qd_{k-1}
    assert err_pred < (0.1 if case == "free-floating" else 0.02) * err_prev
    if case == "free-floating":  # the base did move, the CoM did not (momentum is zero)
        data = uam.model.createData()
        c0, c1 = (
            pin.centerOfMass(uam.model, data, np.concatenate([r.W_p_B[i], r.W_quat_B[i], r.q[i]]))
            for i in (0, -1)
        )
        assert np.abs(r.W_p_B[-1] - r.W_p_B[0]).max() > 1e-3
        np.testing.assert_allclose(c1, c0, atol=1e-4)


@pytest.mark.parametrize("n, trajectory", PAPER_CASES)
def test_generalized_jacobian_tracks_better_than_the_pseudoinverse(n, trajectory):
    uam = UAM.planar(n)
    pinv = simulate(uam, trajectory, "pseudoinverse")
    gj = simulate(uam, trajectory, "generalized-jacobian")
    assert gj.stop_reason == pinv.stop_reason == "completed"
    assert (
        gj.metrics().as_dict()["max_ee_error_m"] < 0.5 * pinv.metrics().as_dict()["max_ee_error_m"]
    )
    # and with the null-space term on top, against eq. 10-11
    ns = simulate(uam, trajectory, "nullspace")
    gjn = simulate(uam, trajectory, "generalized-jacobian-nullspace")
    assert (
        gjn.metrics().as_dict()["max_ee_error_m"] < 0.5 * ns.metrics().as_dict()["max_ee_error_m"]
    )
    # the CoG objective still works through the generalized null space
    left = lambda r: r.metrics().as_dict()["max_translation_left_m"]  # noqa: E731
    assert left(gjn) < 0.6 * left(pinv)


def test_the_controller_resets_between_runs(uam3):
    c = GeneralizedJacobian()
    a = simulate(uam3, "tilted-line", c, t_max=1.0)
    b = simulate(uam3, "tilted-line", c, t_max=1.0)
    np.testing.assert_array_equal(a.q, b.q)


def test_control_drift_uses_the_loops_control_wrench(uam4):
    base = step_kinematics(uam4, np.array([0.3, -1.3, 2.0, -1.2]), task_axes=(0, 2))
    kin = dataclasses.replace(base)
    g_b = pin.computeGeneralizedGravity(uam4.model, uam4.model.createData(), kin.q)[:6]
    delta = np.array([0.0, 0.0, 0.0, 0.0, 0.05, 0.0])  # 0.05 N m more pitch torque
    kin.B_f_ctrl = g_b + delta
    gj = GeneralizedJacobian(drift="control", second_order=False)
    v = np.array([0.01, -0.02])
    _, v_star = gj.task(kin, v)
    H_b = partition(uam4, kin.q, kin.v).H_b
    expected = v - kin.dt * (kin.B_J_full[:3, :6] @ np.linalg.solve(H_b, delta))[[0, 2]]
    np.testing.assert_allclose(v_star, expected, atol=1e-14)
    with pytest.raises(ControllerError, match="B_f_ctrl"):
        GeneralizedJacobian(drift="control").task(base, v)


def test_names_options_and_errors():
    assert make_controller("generalized-jacobian").name == "generalized-jacobian"
    assert make_controller("gj").uses_objective is False
    c = make_controller("generalized-jacobian-nullspace", k0=100.0, objective=CogOffset())
    assert c.name == "generalized-jacobian-nullspace" and c.uses_objective and c.k0 == 100.0
    assert c.describe()["objective"] == "cog"
    with pytest.raises(ControllerError, match="drift"):
        GeneralizedJacobian(drift="guess")
    with pytest.raises(ValueError, match="k0"):
        GeneralizedJacobian(k0=-1.0)
    with pytest.raises(ControllerError, match="unknown controller"):
        make_controller("generalised")
