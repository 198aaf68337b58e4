"""The full plant: hover, limits, wind, replay, convergence, disturbances, bad input, and
a replay of its recorded rows in MuJoCo."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.actuation.rotors import RotorSet, for_robot
from pinuam.errors import ParameterError
from pinuam.result import Result
from pinuam.sim.disturbances import ModelMismatch, SensorNoise, Wind
from pinuam.sim.full_plant import FullPlant
from pinuam.sim.integrators import euler_step
from pinuam.trajectories import Waypoints
from pinuam.violations import ViolationKind

STILL = Waypoints([[0.0, 0.0], [0.0, 0.0]], durations=(10.0,), ta=1.0)


@pytest.fixture(scope="module")
def hextilt():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


@pytest.fixture(scope="module")
def hextilt_circle(hextilt):
    return pinuam.simulate(hextilt, "circle", "nullspace", plant="full", t_max=6.0)


@pytest.mark.parametrize("robot", ["planar-4", "hextilt_flying_arm_5", "borinot_flying_arm_2"])
def test_a_hover_with_no_arm_motion_stays_put_for_10_s(robot):
    uam = pinuam.UAM.planar(4) if robot == "planar-4" else pinuam.UAM.from_example_robot_data(robot)
    r = pinuam.simulate(uam, STILL, "pseudoinverse", plant="full")
    assert r.stop_reason == "completed" and r.t[-1] == pytest.approx(10.0)
    assert np.max(np.abs(r.W_p_B - r.W_p_B[0])) < 1e-9
    assert np.max(r.tilt) < 1e-9 and np.max(np.abs(r.q - r.q[0])) < 1e-9
    assert not r.violations


def test_thrusts_stay_within_their_limits_at_every_row(hextilt_circle):
    r = hextilt_circle
    rs = RotorSet.from_dict(r.meta.plant_spec["rotors"])
    T = r.extras["rotor_thrust"]
    assert np.all(T >= rs.thrust_min - 1e-12) and np.all(T <= rs.thrust_max + 1e-12)
    S = r.extras["rotor_thrust_setpoint"]
    assert np.all(S >= rs.thrust_min - 1e-12) and np.all(S <= rs.thrust_max + 1e-12)
    # the unsaturated demand left the limits: that is the reported saturation
    demand = r.extras["rotor_thrust_cmd"]
    saturated = np.any((demand < rs.thrust_min - 1e-9) | (demand > rs.thrust_max + 1e-9))
    reported = any(v.kind == ViolationKind.ROTOR_SATURATION for v in r.violations)
    assert saturated == reported


def test_wind_pushes_the_uav_downwind(hextilt):
    calm = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant="full", t_max=4.0)
    wind = FullPlant(wind=Wind((1.0, 0.0, 0.0)))
    r = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=wind, t_max=4.0)
    dx = r.W_p_B[:, 0] - r.W_p_B[0, 0]
    assert np.max(np.abs(calm.W_p_B[:, 0] - calm.W_p_B[0, 0])) < 1e-9
    assert dx[-1] > 0.01 and np.min(dx) > -1e-6  # downwind (+x), never upwind
    # the SE(3) position loop holds it at the static offset F / k_x
    k_x = pinuam.control.se3.SE3Gains.from_bandwidth(hextilt.m_total, (1, 1, 1)).k_x[0]
    assert dx[-1] == pytest.approx(1.0 / k_x, rel=0.2)
    assert np.allclose(r.extras["B_f_ext"][0, :3], r.W_R_B[0].T @ [1.0, 0.0, 0.0])


def test_gusts_are_seeded_and_reproducible(hextilt):
    def run(seed):
        p = FullPlant(wind=Wind((0.5, 0.0, 0.0), gust_std=0.5, gust_tau=0.5, seed=seed))
        return pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=p, t_max=1.0)

    a, b, c = run(1), run(1), run(2)
    np.testing.assert_array_equal(a.W_p_B, b.W_p_B)
    assert np.max(np.abs(a.W_p_B - c.W_p_B)) > 1e-6


def test_sensor_noise_reaches_the_controllers_not_the_physics(hextilt):
    noisy = FullPlant(noise=SensorNoise.preset("low", seed=3))
    r = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=noisy, t_max=1.0)
    again = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=noisy, t_max=1.0)
    np.testing.assert_array_equal(r.q, again.q)  # seeded: reset restarts the stream
    assert 1e-6 < np.max(np.abs(r.q - r.q[0])) < 0.2  # it reacts, and stays near hover
    assert r.stop_reason == "time_cap"
    # the recorded EE is the true one (forward kinematics of the recorded state)
    data = hextilt.model.createData()
    for k in (0, len(r.t) // 2, len(r.t) - 1):
        q = np.concatenate([r.W_p_B[k], r.W_quat_B[k], r.q[k]])
        pin.framesForwardKinematics(hextilt.model, data, q)
        np.testing.assert_allclose(data.oMf[hextilt.ee_frame_id].translation, r.W_p_EE[k],
                                   atol=1e-12)  # fmt: skip


def test_model_mismatch_changes_the_plant_not_the_controllers(hextilt):
    heavy = FullPlant(mismatch=ModelMismatch(mass=1.1))
    r = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=heavy, t_max=2.0)
    # 10 % more mass than the controllers know: the UAV sinks before the loops catch up
    assert r.W_p_B[-1, 2] - r.W_p_B[0, 2] < -1e-3
    assert r.meta.plant_spec["mismatch"] == {"mass": 1.1, "inertia": 1.0, "cog": 1.0,
                                             "friction": 1.0}  # fmt: skip


def test_rows_replay_exactly_and_agree_with_pinocchio(tmp_path):
    """a[k] = ABA(state k, inputs k); with h = dt the rows integrate to the next state.

    ``joint_torque`` is what acted (servo, friction and stops): ABA on the plain model
    with it gives the recorded ``a`` although the step treated friction implicitly.
    """
    uam = pinuam.UAM.planar(4)
    plant = FullPlant(physics_dt=2e-3)
    r = pinuam.simulate(uam, "circle", "nullspace", plant=plant, t_max=0.4)
    back = Result.load(r.save(tmp_path / "full.npz"))
    Q = np.column_stack([back.W_p_B, back.W_quat_B, back.q])
    V = np.column_stack([back.B_nu_B, back.qd])
    rs = RotorSet.from_dict(back.meta.plant_spec["rotors"])
    A = rs.allocation_matrix()
    model = pin.buildModelFromXML(back.meta.plant_spec["urdf_text"], pin.JointModelFreeFlyer())
    model.gravity.linear = np.array(back.meta.plant_spec["gravity_mps2"])
    data = model.createData()
    dt = back.meta.dt
    for k in range(len(back.t) - 1):
        fext = [pin.Force.Zero() for _ in range(model.njoints)]
        w = A @ back.extras["rotor_thrust"][k] + back.extras["B_f_ext"][k]
        fext[1] = pin.Force(w)
        tau = np.concatenate([np.zeros(6), back.extras["joint_torque"][k]])
        a = pin.aba(model, data, Q[k], V[k], tau, fext)
        np.testing.assert_allclose(a, back.extras["a"][k], rtol=1e-12, atol=1e-12)
        # the semi-implicit Euler step with the base's linear velocity in W
        q_next, v_next = euler_step(model, Q[k], V[k], a, dt)
        np.testing.assert_allclose(v_next, V[k + 1], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(q_next, Q[k + 1], rtol=1e-12, atol=1e-12)
    for key, cols in (("rotor_thrust", 4), ("rotor_thrust_cmd", 4), ("joint_torque", 4),
                      ("B_f_ext", 6), ("a", model.nv)):  # fmt: skip
        assert back.extras[key].shape == (len(back.t), cols), key
    rotor = back.meta.plant_spec["rotors"]["rotors"][0]
    assert {"position_B", "axis_B", "spin", "k_torque", "thrust_min", "thrust_max", "tau_up",
            "tau_down"} <= set(rotor)  # fmt: skip


def test_the_recorded_rows_agree_with_mujoco(hextilt_circle):
    """An independent engine: MuJoCo's qacc for the recorded state and inputs.

    MuJoCo's own joint damping and limits are off (tests/test_mujoco_crosscheck.py); the
    recorded ``joint_torque`` carries the full plant's friction and stop torques, so both
    see the same generalized forces. Only forward dynamics is compared: MuJoCo's Euler
    also integrates its free joint's linear velocity in the world frame, but treats
    damping implicitly in its own way, so trajectories would differ at O(h).
    """
    mujoco = pytest.importorskip("mujoco")
    from test_mujoco_crosscheck import Pair

    r, pair = hextilt_circle, Pair("hextilt_flying_arm_5")
    A = RotorSet.from_dict(r.meta.plant_spec["rotors"]).allocation_matrix()
    worst = 0.0
    for k in range(0, len(r.t), 250):
        q = np.concatenate([r.W_p_B[k], r.W_quat_B[k], r.q[k]])
        v = np.concatenate([r.B_nu_B[k], r.qd[k]])
        T, Tdv = pair.set(q, v)
        w = A @ r.extras["rotor_thrust"][k] + r.extras["B_f_ext"][k]
        mujoco.mj_kinematics(pair.m, pair.d)
        R = pin.Quaternion(q[3:7]).toRotationMatrix()
        f_W, n_W = R @ w[:3], R @ w[3:]
        lever = pair.d.xipos[pair.base_body] - pair.d.xpos[pair.base_body]
        pair.d.xfrc_applied[pair.base_body] = np.concatenate([f_W, n_W - np.cross(lever, f_W)])
        pair.d.qfrc_applied[pair.v_mj[6:]] = r.extras["joint_torque"][k]
        mujoco.mj_forward(pair.m, pair.d)
        qacc = pair.to_pin(pair.d.qacc)
        expected = T @ r.extras["a"][k] + Tdv
        worst = max(worst, np.linalg.norm(expected - qacc) / np.linalg.norm(qacc))
    assert worst < 1e-9, worst


def test_physics_converges_at_first_order_in_its_step(hextilt):
    """Semi-implicit Euler: halving the physics step halves the state error."""
    traj = Waypoints([[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]], durations=(1.5,), ta=0.5)

    def final(h):
        r = pinuam.simulate(hextilt, traj, "pseudoinverse", plant=FullPlant(physics_dt=h))
        return np.concatenate([r.W_p_B[-1], r.q[-1]])

    ref = final(2.5e-5)  # docs/real_plant.md table 5c: first order in the closed loop
    e1, e2 = (np.linalg.norm(final(h) - ref) for h in (5e-4, 2.5e-4))
    assert 1.7 < e1 / e2 < 2.4, (e1, e2)


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: FullPlant(rotors=_weak_rotors()), "hover"),
        (lambda: FullPlant(physics_dt=0.0015), "whole multiple"),
        (lambda: FullPlant(physics_dt=-1.0), "physics_dt must be positive"),
        (lambda: FullPlant(wind="storm"), "wind must be a Wind"),
        (lambda: Wind.preset("hurricane"), "unknown wind 'hurricane'; choose one of"),
        (lambda: SensorNoise.preset("loud"), "unknown noise 'loud'"),
        (lambda: SensorNoise(position=-1.0), "noise position must be non-negative"),
        (lambda: ModelMismatch(mass=float("nan")), "mismatch mass must be positive"),
        (lambda: ModelMismatch.parse("mass=1.1,colour=2"), "unknown mismatch 'colour'"),
    ],
)
def test_bad_input_is_a_one_line_error_before_any_work(hextilt, make, match):
    with pytest.raises(ParameterError, match=match) as info:
        plant = make()
        pinuam.simulate(hextilt, STILL, "pseudoinverse", plant=plant, t_max=0.01)
    assert "\n" not in str(info.value)


def test_unknown_plant_name():
    with pytest.raises(ParameterError, match="unknown plant 'ideal'; choose one of: paper, full"):
        pinuam.simulate(pinuam.UAM.planar(3), STILL, "pseudoinverse", plant="ideal")


def _weak_rotors() -> RotorSet:
    rs = for_robot("hextilt_flying_arm_5")
    return RotorSet(tuple(dataclasses.replace(r, thrust_max=1.0) for r in rs.rotors))


# ---------------------------------------------------------------------- runs that say so
def _cli(*args):
    return subprocess.run([sys.executable, "-m", "pinuam", *args], capture_output=True,
                          text=True, timeout=300)  # fmt: skip


def test_the_hextilt_circle_reports_its_joint_limit_crossing():
    p = _cli("simulate", "--robot", "hextilt_flying_arm_5", "--trajectory", "circle", "--json")
    assert p.returncode == 0, p.stderr
    lines = p.stderr.strip().splitlines()
    assert any("joint position limits crossed: joint 3 reached 2.9" in x for x in lines), lines
    assert json.loads(p.stdout)["stop_reason"] == "completed"


def test_a_2_m_move_of_a_052_m_arm_is_not_a_success():
    uam = pinuam.UAM.planar(4)
    r = pinuam.simulate(uam, Waypoints([[0.0, 0.0], [2.0, 0.0]], durations=(5.0,)), "nullspace")
    kinds = {v.kind for v in r.violations}
    assert {ViolationKind.JOINT_SPEED, ViolationKind.JOINT_TORQUE} <= kinds


@pytest.mark.parametrize("extra", [["--k0", "1e12"], ["--dt", "1"], ["--dof", "50"]])
def test_diverging_runs_exit_with_status_3(extra):
    args = ["simulate", "--trajectory", "circle", "--t-max", "2", *extra]
    if "--dof" not in extra:
        args += ["--dof", "4"]
    p = _cli(*args)
    assert p.returncode == 3, (p.returncode, p.stderr)
    assert "diverged" in p.stderr


def test_the_full_plant_from_the_cli(tmp_path):
    out = tmp_path / "f.npz"
    p = _cli("simulate", "--dof", "4", "--trajectory", "circle", "--plant", "full",
             "--t-max", "1", "--json", "--output", str(out))  # fmt: skip
    assert p.returncode == 0, p.stderr
    assert "rotor_thrust" in Result.load(out).extras
    p = _cli("simulate", "--dof", "4", "--wind", "gusty")
    assert p.returncode == 2 and "only apply to --plant full" in p.stderr


def test_saturated_servos_are_reported():
    """A torque or rate command beyond the servos' limits is a crossing, though clipped."""
    uam = pinuam.UAM.planar(4)
    weak = pinuam.simulate(uam, "circle", "nullspace", plant=FullPlant(effort_limit=0.02),
                           t_max=2.0)  # fmt: skip
    assert np.all(np.abs(weak.extras["joint_torque"]) <= 0.02 + 1e-12)
    assert ViolationKind.SERVO_SATURATION in {v.kind for v in weak.violations}
    slow = pinuam.simulate(uam, "circle", "nullspace", plant=FullPlant(velocity_limit=0.05),
                           t_max=2.0)  # fmt: skip
    assert ViolationKind.RATE_SATURATION in {v.kind for v in slow.violations}


def test_the_full_plant_keeps_a_robots_shorter_step(hextilt):
    r = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant="full", t_max=0.01)
    assert r.meta.dt == pytest.approx(5e-4)  # the hextilt's own step, not 2 ms
    assert r.meta.plant_spec["physics_dt_s"] == pytest.approx(5e-4)
    planar = pinuam.simulate(pinuam.UAM.planar(4), STILL, "pseudoinverse", plant="full",
                             t_max=0.01)  # fmt: skip
    assert planar.meta.dt == pytest.approx(2e-3)
    assert planar.meta.plant_spec["physics_dt_s"] == pytest.approx(1e-3)


def test_every_arm_wrench_row_is_consistent(hextilt_circle):
    """B_w_arm[k]: the state and applied wrench with which B_a_B[k] was computed."""
    from pinuam import dynamics

    r = hextilt_circle
    A = RotorSet.from_dict(r.meta.plant_spec["rotors"]).allocation_matrix()
    Q = np.column_stack([r.W_p_B, r.W_quat_B, r.q])
    V = np.column_stack([r.B_nu_B, r.qd])
    for k in (1, 2, len(r.t) // 2):
        w = A @ r.extras["rotor_thrust"][k - 1] + r.extras["B_f_ext"][k - 1]
        expected = dynamics.arm_wrench_on_base(hextilt_circle_uam(), Q[k - 1], V[k - 1],
                                               r.B_a_B[k], w)  # fmt: skip
        np.testing.assert_allclose(r.B_w_arm[k], expected, rtol=1e-10, atol=1e-12)
    # row 0: the hover at rest, with the hover thrusts (motors settled)
    assert np.max(np.abs(r.B_a_B[0])) < 1e-9


def hextilt_circle_uam():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def test_a_seeded_gust_history_does_not_depend_on_the_physics_step():
    from pinuam.sim.disturbances import WindProcess

    wind = Wind((0.5, 0.0, 0.0), gust_std=0.4, gust_tau=0.3, seed=5)
    coarse, fine = WindProcess(wind, 2e-3), WindProcess(wind, 5e-4)
    a = np.array([coarse.step() for _ in range(500)])  # 1 s
    b = np.array([fine.step() for _ in range(2000)])[::4]
    np.testing.assert_array_equal(a, b)
    assert np.std(a[:, 0]) > 0.05  # there are gusts
