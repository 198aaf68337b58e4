"""The joint servos' friction feed-forward (pinuam.actuation.servos), in both engines."""

from __future__ import annotations

import numpy as np
import pytest

import pinuam
from pinuam.actuation.servos import JointServos
from pinuam.errors import ParameterError
from pinuam.sim.disturbances import ModelMismatch
from pinuam.sim.full_plant import FullPlant
from pinuam.trajectories import Waypoints

RATE = 0.2  # [rad/s], well above v_s = 0.01 rad/s: the Coulomb torque is f tanh(20) ~ f


@pytest.fixture(scope="module")
def hextilt():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def _constant_rate(uam, joint, rate, t_end=2.5, **kw):
    """The plant alone, hover thrust held, joint ``joint`` commanded at ``rate`` from rest.

    Returns the plant and the joint's tracking error ``q_ref - q`` [rad] per control step.
    """
    plant = FullPlant(**kw)
    dt = 5e-4
    n_steps = int(round(t_end / dt))
    q = uam.configuration(np.zeros(uam.n_dof))
    plant.reset(uam, q, dt, n_steps)
    v = np.zeros(uam.model.nv)
    B_f = np.array([0.0, 0.0, uam.m_total * uam.gravity, 0.0, 0.0, 0.0])
    plant.initial_acceleration(q, v, B_f)
    cmd = np.zeros(uam.n_dof)
    cmd[joint] = rate
    err = []
    for k in range(1, n_steps + 1):
        q, _ = plant.step(k, q, v, cmd, B_f)
        err.append(plant.q_ref[joint] - q[7 + joint])
    plant.records(n_steps)
    return plant, np.array(err)


@pytest.mark.parametrize("joint", [0, 1])  # the two heaviest: a wrist lags 0.3 rad, slow to settle
def test_the_feed_forward_removes_the_friction_lag_of_a_constant_rate(joint):
    hextilt = _one_joint_friction(joint)  # the steady state is then the linear one below
    off, e_off = _constant_rate(hextilt, joint, RATE, servo_friction_ff=False)
    on, e_on = _constant_rate(hextilt, joint, RATE)
    assert on.servo_friction_ff and not off.servo_friction_ff
    # without it: the computed-torque error dynamics M_eff (e'' + kd e' + kp e) = tau_fric
    # (servos module docstring) settle at e = (M_eff^-1 (d qd + f tanh(qd / v_s)))_j / kp
    tau_f = np.zeros(hextilt.n_dof)
    tau_f[joint] = 0.1 * RATE + 0.1 * np.tanh(RATE / 0.01)
    kp = off.servos.gains.kp
    expect = np.linalg.solve(off._servo_model.M_eff, tau_f)[joint] / kp
    assert e_off[-1] == pytest.approx(expect, rel=0.05)
    assert abs(e_off[-1]) > 1e-2  # a lag of centiradians
    # with it: the friction is cancelled at qd = qd_ref; what is left is the discrete
    # loop's (the model terms at the control rate, the implicit friction step)
    assert abs(e_on[-1]) < 1e-3 * abs(e_off[-1])
    # the same friction acted in both (the joint at the commanded rate); one servo
    # supplied it from its model, the other from its error; within the effort limit
    for p in (on, off):
        assert p.rows.joint_friction_torque[-2, joint] == pytest.approx(-tau_f[joint], rel=0.05)
        assert np.all(np.abs(p.rows.joint_servo_torque) <= p.servos.effort_limit)


def _one_joint_friction(joint):
    """The hextilt with the URDF's d = f = 0.1 on ``joint`` only (the others frictionless,
    so that they settle at their steady error: with friction their near-rest slope f / v_s
    would hold them for minutes)."""
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    for name in ("damping", "friction"):
        x = np.array(getattr(uam.model, name))
        x[6:] = 0.0
        x[6 + joint] = 0.1
        setattr(uam.model, name, x)
    return uam


def test_under_a_friction_mismatch_the_servo_compensates_what_it_knows():
    """The plant's friction twice the model's: the uncompensated half lags as the whole
    friction of the model does without the feed-forward."""
    uam = _one_joint_friction(0)
    _, e_off = _constant_rate(uam, 0, RATE, servo_friction_ff=False)
    plant, e_mis = _constant_rate(uam, 0, RATE, mismatch=ModelMismatch(friction=2.0))
    assert plant.passive.friction[0] == pytest.approx(0.2)  # the plant's: twice the URDF's
    assert plant.servos.ff_friction[0] == pytest.approx(0.1)  # the servos': the URDF's
    assert plant.describe()["mismatch"]["friction"] == 2.0
    assert e_mis[-1] == pytest.approx(e_off[-1], rel=0.02)
    assert ModelMismatch.parse("friction=2").friction == 2.0
    with pytest.raises(ParameterError, match="use mass=, inertia=, cog=, friction="):
        ModelMismatch.parse("stiction=2")


def test_the_feed_forward_is_the_controllers_friction_at_the_reference_rate(hextilt):
    on = JointServos(hextilt, friction_compensation=True)
    off = JointServos(hextilt)
    q = hextilt.configuration(np.full(hextilt.n_dof, 0.1))
    v = np.zeros(hextilt.model.nv)
    v[6:] = 0.05
    qd_ref = np.array([0.3, -0.2, 0.0, 0.004, -1.0])
    zero = np.zeros(hextilt.n_dof)
    F = np.array([0.0, 0.0, hextilt.m_total * hextilt.gravity, 0.0, 0.0, 0.0])
    a = on.floating_base_torque(q, v, q[7:], qd_ref, zero, F).tau_unsaturated
    b = off.floating_base_torque(q, v, q[7:], qd_ref, zero, F).tau_unsaturated
    np.testing.assert_allclose(a - b, 0.1 * qd_ref + 0.1 * np.tanh(qd_ref / 0.01), atol=1e-14)
    assert on.to_dict()["enabled"] and not off.to_dict()["enabled"]
    assert off.to_dict()["friction_Nm"] == [0.0] * 5
    with pytest.raises(ParameterError, match="friction_compensation must be True or False"):
        JointServos(hextilt, friction_compensation=1)  # type: ignore[arg-type]


def test_it_follows_the_plants_friction_by_default_and_is_recorded(hextilt):
    for kw, expect in (({}, True), ({"joint_friction": False}, False),
                       ({"servo_friction_ff": False}, False),
                       ({"joint_friction": False, "servo_friction_ff": True}, True)):  # fmt: skip
        plant = FullPlant(**kw)
        plant.reset(hextilt, hextilt.configuration(np.zeros(hextilt.n_dof)), 5e-4, 10)
        spec = plant.describe()["servo_friction_ff"]
        assert spec["enabled"] is expect
        assert spec["damping_Nms_per_rad"] == ([0.1] * 5 if expect else [0.0] * 5)
    with pytest.raises(ParameterError, match="servo_friction_ff must be True or False"):
        FullPlant(servo_friction_ff="yes")  # type: ignore[arg-type]


def test_switching_it_off_restores_the_lag(hextilt):
    """The friction test of test_joint_physics: the lag of about f / (kp m) comes back."""
    traj = Waypoints([[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]], durations=(1.0,), ta=0.3)
    on = pinuam.simulate(hextilt, traj, "pseudoinverse", plant="full", engine="python")
    off = pinuam.simulate(hextilt, traj, "pseudoinverse", engine="python",
                          plant=FullPlant(servo_friction_ff=False))  # fmt: skip
    frictionless = pinuam.simulate(hextilt, traj, "pseudoinverse", plant="full",
                                   joint_friction=False, engine="python")  # fmt: skip
    assert on.ee_error.max() < 1e-4 < 1e-3 < off.ee_error.max()
    assert frictionless.ee_error.max() < 1e-4
    assert off.meta.plant_spec["servo_friction_ff"]["enabled"] is False


def test_the_cli_flag(tmp_path):
    import subprocess
    import sys

    out = tmp_path / "f.npz"
    p = subprocess.run(
        [sys.executable, "-m", "pinuam", "simulate", "--dof", "4", "--plant", "full",
         "--t-max", "0.1", "--no-servo-friction-ff", "--output", str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert pinuam.Result.load(out).meta.plant_spec["servo_friction_ff"]["enabled"] is False
    p = subprocess.run([sys.executable, "-m", "pinuam", "simulate", "--dof", "4",
                        "--no-servo-friction-ff"], capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 2 and "only apply to --plant full" in p.stderr


def test_the_experiment_key():
    from pinuam.experiment import parse_experiment

    def build(extra):
        exp = parse_experiment({"robot": "planar-4dof", "plant": {"kind": "full", **extra}})
        return exp.plant.build(0)

    assert build({}).servo_friction_ff is True
    assert build({"joint_friction": False}).servo_friction_ff is False
    assert build({"servo_friction_ff": False}).servo_friction_ff is False
    with pytest.raises(ParameterError, match="plant.servo_friction_ff must be true or false"):
        build({"servo_friction_ff": 0})
