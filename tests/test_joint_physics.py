"""The full plant's joint stops and friction (pinuam.actuation.joint_stops), in both engines."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.actuation.joint_stops import PassiveJoints, stop_bound
from pinuam.errors import ParameterError
from pinuam.sim import fast
from pinuam.sim.full_plant import FullPlant
from pinuam.trajectories import Waypoints

STILL = Waypoints([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]], durations=(2.0,), ta=0.5)


@pytest.fixture(scope="module")
def hextilt():
    return pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")


def _drive_into_stop(uam, joint, rate, t_push=0.6, t_back=1.0, **kw):
    """The plant alone: hover thrust held, joint ``joint`` commanded at ``rate`` past its
    upper limit for ``t_push`` s, then back for ``t_back`` s. Returns (plant, q, qd)."""
    plant = FullPlant(**kw)
    dt = 2e-3
    n_steps = int(round((t_push + t_back) / dt))
    q0 = uam.configuration(np.zeros(uam.n_dof))
    q0[7 + joint] = uam.q_upper[joint] - 0.05
    plant.reset(uam, q0, dt, n_steps)
    q, v = q0.copy(), np.zeros(uam.model.nv)
    B_f = np.array([0.0, 0.0, uam.m_total * uam.gravity, 0.0, 0.0, 0.0])
    plant.initial_acceleration(q, v, B_f)
    Q, V = [q[7:].copy()], [v[6:].copy()]
    for k in range(1, n_steps + 1):
        cmd = np.zeros(uam.n_dof)
        cmd[joint] = rate if k * dt <= t_push else -rate
        q, _ = plant.step(k, q, v, cmd, B_f)
        Q.append(q[7:].copy())
        V.append(v[6:].copy())
    plant.records(n_steps)
    return plant, np.array(Q), np.array(V)


@pytest.mark.parametrize("joint", [0, 2])  # the heaviest joint and a wrist joint
def test_a_joint_driven_into_its_stop_stays_within_the_penetration_bound(hextilt, joint):
    plant, Q, V = _drive_into_stop(hextilt, joint, 1.0)
    pj, upper = plant.passive, hextilt.q_upper[joint]
    pen = Q[:, joint] - upper
    assert pen.max() > 0  # the servo's reference went 0.55 rad past the limit
    entry = int(np.argmax(pen > 0))
    qd_in = max(abs(V[entry - 1, joint]), abs(V[entry, joint]))
    tau_max = float(plant.servos.effort_limit[joint])
    bound = stop_bound(qd_in, tau_max, pj.k_stop[joint], pj.d_stop[joint], pj.m_max[joint])
    assert pen.max() <= bound, (pen.max(), bound)
    # the static push of a saturated servo is held at tau_max / k: the stop is stiff
    assert pen.max() > 0.5 * tau_max / pj.k_stop[joint]
    # the stop only pushes back (down, at the upper stop), and only past the limit
    tau_s = plant.rows.joint_stop_torque[:, joint]
    assert tau_s.max() <= 1e-12 and tau_s.min() < -0.5 * tau_max
    inside = Q[:, joint] < upper - 1e-9
    assert np.all(tau_s[inside] == 0.0)
    # once the command reverses, the joint leaves the stop (its reference is 0.55 rad
    # past the limit at the turn, 0.45 rad inside at the end)
    assert Q[-1, joint] < upper - 0.1


def test_the_stop_is_critically_damped_at_the_physics_step(hextilt):
    plant = FullPlant()
    plant.reset(hextilt, hextilt.configuration(np.zeros(hextilt.n_dof)), 5e-4, 10)
    pj = plant.passive
    H = pin.crba(hextilt.model, hextilt.model.createData(), hextilt.configuration(np.zeros(5)))
    H = np.triu(H) + np.triu(H, 1).T
    m = 1.0 / np.diag(np.linalg.inv(H))[6:]  # the smallest inertia each joint presents
    np.testing.assert_allclose(pj.m_max, np.diag(H)[6:])
    assert pj.omega_s == pytest.approx(1.0 / (2 * 5e-4))
    np.testing.assert_allclose(pj.k_stop, m * pj.omega_s**2)
    np.testing.assert_allclose(pj.d_stop, 2 * m * pj.omega_s)  # damping ratio 1
    spec = plant.describe()["joints"]
    assert spec["stops"]["k_Nm_per_rad"] == pytest.approx(list(pj.k_stop))


def test_the_stop_torques_only_push_and_their_derivatives():
    pj = PassiveJoints(np.array([-1.0]), np.array([1.0]), np.array([100.0]), np.array([2.0]),
                       np.array([0.0]), np.array([0.0]))  # fmt: skip
    for q, qd, expect in ((1.01, 0.0, -1.0), (1.01, -1.0, 0.0), (1.01, 1.0, -3.0),
                          (-1.02, 0.0, 2.0), (-1.02, 1.5, 0.0), (0.5, 5.0, 0.0)):  # fmt: skip
        _, tau_s, _, c_s, k_s = pj.torques(np.array([q]), np.array([qd]))
        assert tau_s[0] == pytest.approx(expect)
        assert (c_s[0], k_s[0]) == ((2.0, 100.0) if expect else (0.0, 0.0))
    # an unlimited joint (Pinocchio's +-1.8e308) has no stop, and no overflow either
    free = PassiveJoints(np.array([-1.79e308]), np.array([1.79e308]), np.array([100.0]),
                         np.array([2.0]), np.array([0.0]), np.array([0.0]))  # fmt: skip
    with np.errstate(all="raise"):
        assert free.torques(np.array([3.0]), np.array([1.0]))[1][0] == 0.0


def test_urdf_damping_and_friction_reach_the_plant(hextilt):
    # the hextilt URDF: <dynamics damping="0.1" friction="0.1"/> on every arm joint
    np.testing.assert_allclose(hextilt.model.damping[6:], 0.1)
    np.testing.assert_allclose(hextilt.model.friction[6:], 0.1)
    plant = FullPlant()
    plant.reset(hextilt, hextilt.configuration(np.zeros(hextilt.n_dof)), 5e-4, 10)
    spec = plant.describe()["joints"]["friction"]
    assert spec["enabled"] and spec["damping_Nms_per_rad"] == [0.1] * 5
    off = FullPlant(joint_friction=False)
    off.reset(hextilt, hextilt.configuration(np.zeros(hextilt.n_dof)), 5e-4, 10)
    assert not off.describe()["joints"]["friction"]["enabled"]


def test_friction_is_in_the_recorded_joint_torque_and_is_what_acted(hextilt):
    traj = Waypoints([[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]], durations=(1.0,), ta=0.3)
    r = pinuam.simulate(hextilt, traj, "pseudoinverse", plant="full", engine="python")
    e = r.extras
    np.testing.assert_allclose(
        e["joint_torque"],
        e["joint_servo_torque"] + e["joint_stop_torque"] + e["joint_friction_torque"],
        atol=1e-15,
    )
    # tau_f = -d qd - f tanh(qd / v_s), less its implicit share h C a (joint_stops docstring)
    pj, h = PassiveJoints, r.meta.plant_spec["physics_dt_s"]
    qd, a = r.qd, e["a"][:, 6:]
    th = np.tanh(qd / 0.01)
    c = 0.1 + 0.1 * (1 - th * th) / 0.01
    np.testing.assert_allclose(e["joint_friction_torque"], -0.1 * qd - 0.1 * th - h * c * a,
                               atol=1e-12)  # fmt: skip
    assert np.abs(e["joint_friction_torque"]).max() > 0.01
    assert r.meta.plant_spec["joints"]["friction"]["v_s"] == 0.01 and pj is not None
    off = pinuam.simulate(hextilt, traj, "pseudoinverse", plant="full", joint_friction=False,
                          engine="python")  # fmt: skip
    assert np.all(off.extras["joint_friction_torque"] == 0.0)
    # without friction the servos track exactly; with it their friction feed-forward
    # (the URDF's, at the reference rate) keeps them on track (tests/test_servo_friction.py
    # has the lag of about f / (kp m) without it)
    assert off.ee_error.max() < 1e-4 and r.ee_error.max() < 1e-4


def test_the_paper_plant_has_no_joint_friction(hextilt):
    with pytest.raises(ParameterError, match="only apply to plant='full'"):
        pinuam.simulate(hextilt, STILL, "pseudoinverse", joint_friction=False)
    for kw in ({"joint_stops": False}, {"servo_friction_ff": False}):
        with pytest.raises(ParameterError, match=f"{next(iter(kw))} only apply"):
            pinuam.simulate(hextilt, STILL, "pseudoinverse", **kw)


def test_simulate_passes_its_full_plant_keywords_on(hextilt):
    """simulate(plant="full", joint_stops=..., servo_friction_ff=...) is FullPlant(...)."""
    r = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant="full", t_max=0.05,
                        joint_stops=False, servo_friction_ff=False)  # fmt: skip
    spec = r.meta.plant_spec
    assert spec["servo_friction_ff"]["enabled"] is False
    assert np.all(r.extras["joint_stop_torque"] == 0.0)
    on = pinuam.simulate(hextilt, STILL, "pseudoinverse", plant="full", t_max=0.05)
    assert on.meta.plant_spec["servo_friction_ff"]["enabled"] is True
    assert spec["joints"] != on.meta.plant_spec["joints"]  # the stops are recorded as off


def test_rk4_is_refused_where_the_friction_is_too_stiff_for_it(hextilt):
    with pytest.raises(ParameterError, match="'rk4' is unstable") as info:
        pinuam.simulate(hextilt, STILL, "pseudoinverse", plant="full", integrator="rk4")
    assert "\n" not in str(info.value)
    with pytest.raises(ParameterError, match="integrator must be one of euler, rk4"):
        FullPlant(integrator="verlet")


@pytest.mark.skipif(not fast.available(), reason="compiled loop not built")
def test_the_hextilt_null_space_run_keeps_its_joints_at_their_stops_in_both_engines(hextilt):
    """``pinuam simulate --robot hextilt_flying_arm_5 --controller nullspace --plant full``."""
    runs = {e: pinuam.simulate(hextilt, "horizontal-line", "nullspace", plant="full", engine=e)
            for e in ("python", "compiled")}  # fmt: skip
    for r in runs.values():
        pj = r.meta.plant_spec["joints"]["stops"]
        k = np.array(pj["k_Nm_per_rad"])
        tau_max = np.array(r.meta.plant_spec["effort_limit_Nm"])
        qd_max = np.abs(r.qd).max(axis=0)
        d, m_max = np.array(pj["d_Nms_per_rad"]), np.array(pj["m_max_kgm2"])
        bound = m_max * qd_max / d + tau_max / k  # (1), joint_stops
        assert np.all(r.q >= hextilt.q_lower - bound)
        assert np.all(r.q <= hextilt.q_upper + bound)
        assert np.abs(r.extras["joint_stop_torque"]).max() > 0  # the stops were reached
    py, c = runs["python"], runs["compiled"]
    # chaotic: the rows agree until shortly before the first servo saturation (10.97 s):
    # with the servos' friction feed-forward the engines' last-bit differences grow
    # tenfold every 40 ms from 1e-12 at 10.76 s as the arm is driven into it, so the
    # rows are compared up to 0.4 s before it
    sat = np.abs(py.extras["joint_torque_cmd"]) > np.array(py.meta.plant_spec["effort_limit_Nm"])
    first = int(np.argmax(sat.any(axis=1))) if sat.any() else len(py.t)
    first -= int(round(0.4 / (py.t[1] - py.t[0])))
    assert first > 100
    for key in ("joint_torque", "joint_friction_torque", "a"):
        np.testing.assert_allclose(c.extras[key][:first], py.extras[key][:first],
                                   rtol=1e-8, atol=1e-9, err_msg=key)  # fmt: skip
    np.testing.assert_allclose(c.q[:first], py.q[:first], rtol=1e-9, atol=1e-11)


def test_the_options_from_the_cli_and_an_experiment_file(tmp_path):
    import subprocess
    import sys

    from pinuam.experiment import parse_experiment

    out = tmp_path / "f.npz"
    p = subprocess.run(
        [sys.executable, "-m", "pinuam", "simulate", "--dof", "4", "--plant", "full",
         "--t-max", "0.2", "--no-joint-friction", "--integrator", "rk4", "--output", str(out)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert p.returncode == 0, p.stderr
    spec = pinuam.Result.load(out).meta.plant_spec
    assert spec["integrator"] == "rk4" and not spec["joints"]["friction"]["enabled"]
    p = subprocess.run([sys.executable, "-m", "pinuam", "simulate", "--dof", "4",
                        "--no-joint-friction"], capture_output=True, text=True)  # fmt: skip
    assert p.returncode == 2 and "only apply to --plant full" in p.stderr
    exp = parse_experiment(
        {
            "robot": "planar-4dof",
            "plant": {
                "kind": "full",
                "joint_friction": False,
                "joint_stops": False,
                "integrator": "rk4",
            },
        }
    )
    plant = exp.plant.build(0)
    assert (plant.joint_friction, plant.joint_stops, plant.integrator) == (False, False, "rk4")
    with pytest.raises(ParameterError, match="plant.integrator must be one of euler, rk4"):
        parse_experiment({"robot": "planar-4dof", "plant": {"kind": "full", "integrator": "ab2"}})
    with pytest.raises(ParameterError, match="plant.joint_friction must be true or false"):
        parse_experiment({"robot": "planar-4dof", "plant": {"kind": "full", "joint_friction": 1}})


@pytest.mark.skipif(not fast.available(), reason="compiled loop not built")
def test_the_engines_agree_on_a_run_pressed_into_its_stops(hextilt):
    """The hextilt circle (pseudoinverse): joints 2 and 3 reach their stops at 2.9 s, the
    servos saturate only at 3.4 s; the two engines' stop torques agree to 1e-10."""
    runs = [pinuam.simulate(hextilt, "circle", "pseudoinverse", plant="full", t_max=4.0,
                            engine=e) for e in ("python", "compiled")]  # fmt: skip
    py, c = runs
    tau_s = py.extras["joint_stop_torque"]
    assert np.abs(tau_s[:, 1]).max() > 0.5 and np.abs(tau_s[:, 2]).max() > 0.1
    for key in ("joint_stop_torque", "joint_friction_torque", "joint_torque"):
        np.testing.assert_allclose(c.extras[key], py.extras[key], rtol=0, atol=1e-10)
    np.testing.assert_allclose(c.q, py.q, rtol=0, atol=1e-12)


def test_the_hextilt_null_space_run_stays_within_its_stops(hextilt):
    """Issue 19's case: the CoG gradient presses joints 2-3 into their stops; the achieved q
    never leaves [lower, upper] by more than bound (1) of pinuam.actuation.joint_stops, with
    the run's fastest joint rate as the entry speed and the servo's effort limit as the push."""
    r = pinuam.simulate(hextilt, "horizontal-line", "nullspace", plant="full")
    spec = r.meta.plant_spec
    stops = spec["joints"]["stops"]
    lower, upper = np.array(stops["lower"]), np.array(stops["upper"])
    pen = np.maximum(np.maximum(r.q - upper, 0.0), np.maximum(lower - r.q, 0.0)).max(axis=0)
    assert pen.max() > 0  # it does reach its stops
    qd_in = np.abs(r.qd).max(axis=0)
    for j in range(hextilt.n_dof):
        bound = stop_bound(qd_in[j], spec["effort_limit_Nm"][j], stops["k_Nm_per_rad"][j],
                           stops["d_Nms_per_rad"][j], stops["m_max_kgm2"][j])  # fmt: skip
        assert pen[j] <= bound, (j, pen[j], bound)
    assert ("joint_position" in {v.kind for v in r.violations}) and r.ok == (
        str(r.stop_reason) == "completed"
    )
