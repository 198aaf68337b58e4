"""Physical-limit checks of runs (pinuam.violations)."""

from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam import UAM
from pinuam.actuation import Allocator, RotorSet
from pinuam.actuation.rotors import for_robot, paper_default
from pinuam.errors import ParameterError
from pinuam.trajectories import Trajectory, Waypoints
from pinuam.violations import (
    LimitSet,
    Violation,
    ViolationKind,
    check_run,
    control_wrenches,
    joint_torques,
    rotor_thrusts_for,
    step_generalized_forces,
    summary_lines,
    trajectory_start_warning,
)

K = ViolationKind


@pytest.fixture(scope="module")
def planar():
    return UAM.planar(4)


@pytest.fixture(scope="module")
def hextilt():
    return UAM.from_example_robot_data("hextilt_flying_arm_5")


@pytest.fixture(scope="module")
def paper_run(planar):
    return pinuam.simulate(planar, "horizontal-line", "nullspace")


@pytest.fixture(scope="module")
def long_reach_run(planar):
    """A 0.52 m arm asked to move its EE 2 m in 5 s (the issue's case)."""
    return pinuam.simulate(planar, Waypoints([[0, 0], [2.0, 0]], durations=(5,)), "nullspace")


@pytest.fixture(scope="module")
def hextilt_circle(hextilt):
    """The hextilt's circle: joint 3 swings to 2.90 rad by t = 7 s (8 s simulated)."""
    return pinuam.simulate(hextilt, "circle", "nullspace", t_max=8.0)


def of_kind(violations, kind):
    return [v for v in violations if v.kind is kind]


# ---------------------------------------------------------------------------- limits
def test_limitset_from_uam_planar(planar):
    lim = LimitSet.from_uam(planar)
    assert np.allclose(lim.q_lower, -2 * np.pi) and np.allclose(lim.q_upper, 2 * np.pi)
    assert np.allclose(lim.qd_max, 10.0)
    assert np.allclose(lim.tau_max, planar.model.effortLimit[planar.arm_v_index])
    assert lim.rotor_thrust_min is None and lim.rotor_thrust_max is None
    rs = paper_default()
    lim = LimitSet.from_uam(planar, rs)
    assert np.array_equal(lim.rotor_thrust_max, rs.thrust_max)


def test_limitset_from_uam_hextilt(hextilt):
    lim = LimitSet.from_uam(hextilt)
    assert np.allclose(np.abs(lim.q_upper), 1.6707963, atol=1e-6)
    assert np.allclose(lim.tau_max, [1.0, 1.0, 0.3, 0.3, 0.3])


def test_limitset_effort_without_limit_is_inf(planar):
    model = planar.model.copy()
    model.effortLimit[planar.arm_v_index] = [0.0, np.inf, 1e12, 5.0]
    fake = dataclasses.make_dataclass("FakeUAM", ["model", "arm_v_index", "q_lower", "q_upper"])
    uam = fake(model, planar.arm_v_index, planar.q_lower, planar.q_upper)
    uam.qd_limit = planar.qd_limit
    lim = LimitSet.from_uam(uam)
    assert lim.tau_max.tolist() == [np.inf, np.inf, np.inf, 5.0]


def test_limitset_validates():
    with pytest.raises(ParameterError):
        LimitSet([0, 0], [1], [1, 1], [1, 1])
    with pytest.raises(ParameterError):
        LimitSet([0], [1], [1], [1], rotor_thrust_min=[0.0])


# ---------------------------------------------------------------------------- (1)-(3) runs
def test_hextilt_circle_crosses_joint3_position_limit(hextilt, hextilt_circle):
    v = check_run(hextilt_circle, hextilt)
    pos = of_kind(v, K.JOINT_POSITION)
    assert [x.index for x in pos] == [3]
    (j3,) = pos
    assert j3.worst_value == pytest.approx(2.90, abs=0.01)
    assert j3.limit == pytest.approx(1.6708, abs=1e-4)
    assert j3.other_limit == pytest.approx(-1.6708, abs=1e-4)
    assert j3.unit == "rad"
    q3 = hextilt_circle.q[:, 2]
    first = int(np.argmax(q3 > hextilt.q_upper[2]))
    assert j3.first_time_s == pytest.approx(hextilt_circle.t[first])
    assert "joint 3 position reached 2.90 rad" in j3.describe()
    assert "(limit ±1.67 rad)" in j3.describe()


def test_long_reach_gives_speed_and_torque_violations(planar, long_reach_run):
    v = check_run(long_reach_run, planar)
    speed = of_kind(v, K.JOINT_SPEED)
    assert speed and of_kind(v, K.JOINT_TORQUE)
    worst = max(speed, key=lambda x: abs(x.worst_value))
    assert abs(worst.worst_value) == pytest.approx(np.abs(long_reach_run.qd).max())
    assert abs(worst.worst_value) == pytest.approx(159, rel=0.01)
    assert abs(worst.limit) == 10.0 and np.sign(worst.limit) == np.sign(worst.worst_value)
    tau = joint_torques(planar, long_reach_run)
    for x in of_kind(v, K.JOINT_TORQUE):
        col = tau[:, x.index - 1]
        assert abs(x.worst_value) == pytest.approx(np.abs(col).max())
        assert abs(x.worst_value) > abs(x.limit) == 100.0
        assert x.first_time_s == pytest.approx(long_reach_run.t[np.argmax(np.abs(col) > 100.0)])


def test_paper_case_has_no_violations(planar, paper_run):
    assert check_run(paper_run, planar) == ()
    assert check_run(paper_run, planar, rotors=paper_default()) == ()
    assert summary_lines(()) == []


def test_check_run_is_fast(planar, paper_run):
    check_run(paper_run, planar)  # warm up
    t0 = time.perf_counter()
    check_run(paper_run, planar)
    assert len(paper_run.t) == 7501
    assert time.perf_counter() - t0 < 0.1


# ---------------------------------------------------------------------------- (4)-(5) torques
@pytest.mark.parametrize("which", ["planar", "hextilt"])
def test_rnea_base_rows_are_the_control_wrench(which, request):
    uam = request.getfixturevalue(which)
    if which == "hextilt":
        res = pinuam.simulate(uam, "circle", "nullspace", t_max=0.2)  # 400 steps, tilting
        assert res.tilt.max() > 1e-5 and np.abs(res.B_nu_B[:, 3:]).max() > 1e-4
    else:
        res = pinuam.simulate(uam, "tilted-line", "nullspace", t_max=2.0)
    F = step_generalized_forces(uam, res)
    W = control_wrenches(res)
    assert np.abs(F[:, :6] - W).max() <= 1e-9 * np.abs(W).max()
    assert np.array_equal(F[:, 6:], joint_torques(uam, res))
    # the state subtlety matters: row k's own base state does not satisfy eq. 16
    naive = res.B_a_B.copy()
    model, data = uam.model, uam.model.createData()
    k = len(res.t) - 1
    q = np.concatenate([res.W_p_B[k], res.W_quat_B[k], res.q[k]])
    v = np.concatenate([res.B_nu_B[k], res.qd[k]])
    a = np.concatenate([naive[k], (res.qd[k] - res.qd[k - 1]) / res.dt])
    assert np.abs(pin.rnea(model, data, q, v, a)[:6] - W[k]).max() > 1e-9 * np.abs(W).max()


def static_copy(res, q_arm, quat):
    """A run held still at one posture and base attitude (zero velocity and acceleration)."""
    N, n = res.q.shape
    return dataclasses.replace(
        res,
        q=np.tile(q_arm, (N, 1)),
        qd=np.zeros((N, n)),
        W_quat_B=np.tile(quat, (N, 1)),
        B_nu_B=np.zeros((N, 6)),
        B_a_B=np.zeros((N, 6)),
    )


@pytest.mark.parametrize("which", ["planar", "hextilt"])
def test_static_torque_is_generalized_gravity(which, request):
    uam = request.getfixturevalue(which)
    res = pinuam.simulate(uam, "circle", "nullspace", t_max=0.01)
    rng = np.random.default_rng(3)
    q_arm = rng.uniform(-1.0, 1.0, uam.n_dof)
    quat = pin.Quaternion(pin.rpy.rpyToMatrix(0.1, -0.2, 0.3)).coeffs()
    tau = joint_torques(uam, static_copy(res, q_arm, quat))
    q = np.concatenate([[0.0, 0.0, 1.0], quat, q_arm])
    g = pin.computeGeneralizedGravity(uam.model, uam.model.createData(), q)[6:]
    assert np.abs(g).max() > 1e-3
    assert np.allclose(tau, g, rtol=0, atol=1e-12 * max(1.0, np.abs(g).max()))


def test_recorded_joint_torque_is_used(planar, paper_run):
    tau = np.zeros_like(paper_run.q)
    tau[5, 1] = 150.0
    tau[9, 1] = -180.0
    res = dataclasses.replace(paper_run, extras={"joint_torque": tau})
    (v,) = check_run(res, planar)
    assert (v.kind, v.index, v.worst_value, v.limit) == (K.JOINT_TORQUE, 2, -180.0, -100.0)
    assert v.first_time_s == pytest.approx(paper_run.t[5])


# ---------------------------------------------------------------------------- (6) rotors
def scaled(rotors: RotorSet, thrust_max: float) -> RotorSet:
    return RotorSet(tuple(dataclasses.replace(r, thrust_max=thrust_max) for r in rotors.rotors))


def test_rotor_thrusts_are_the_unsaturated_allocation(paper_run):
    rs = paper_default()
    T = rotor_thrusts_for(paper_run, rs)
    alloc = Allocator(rs)
    for k in (0, 1000, 5000):
        a = alloc.allocate(paper_run.U[k])
        assert not a.saturated
        assert np.allclose(T[k], a.thrust, rtol=0, atol=1e-9)
    small = Allocator(scaled(rs, 1.0)).allocate(paper_run.U[0])
    assert small.saturated  # the allocator clips; rotor_thrusts_for does not
    assert np.allclose(rotor_thrusts_for(paper_run, scaled(rs, 1.0)), T)


def test_needed_rotor_thrust_is_detected(planar, paper_run):
    """The paper plant has no rotors: what they would need is judged, and said so."""
    rs = scaled(paper_default(), 1.0)
    v = check_run(paper_run, planar, rotors=rs)
    sat = of_kind(v, K.ROTOR_THRUST)
    assert [x.index for x in sat] == [1, 2, 3, 4] and len(v) == 4
    T = rotor_thrusts_for(paper_run, rs)
    for x in sat:
        assert x.first_time_s == 0.0 and x.limit == 1.0 and x.unit == "N"
        assert x.worst_value == pytest.approx(T[:, x.index - 1].max())
        assert x.source == "rotor_thrust_needed" and x.achieved is None
    assert "(limit [0, 1.00] N)" in sat[0].describe()
    assert "rotor 1 thrust would need" in sat[0].describe()


def test_recorded_rotor_command_is_used(planar, paper_run):
    rs = paper_default()
    cmd = np.full((len(paper_run.t), 4), 16.0)
    cmd[100, 2] = -0.5
    res = dataclasses.replace(paper_run, extras={"rotor_thrust_cmd": cmd})
    (v,) = check_run(res, planar, rotors=rs)
    assert (v.kind, v.index, v.worst_value, v.limit) == (K.ROTOR_SATURATION, 3, -0.5, 0.0)
    assert v.source == "rotor_thrust_cmd" and v.duration_s == pytest.approx(paper_run.dt)
    assert v.achieved is None  # no rotor_thrust recorded: nothing quoted as given
    assert "gave" not in v.describe()
    with pytest.raises(ParameterError, match="rotors="):
        check_run(paper_run, planar, LimitSet.from_uam(planar, rs))


def test_hextilt_rotors(hextilt, hextilt_circle):
    v = check_run(hextilt_circle, hextilt, rotors=for_robot("hextilt_flying_arm_5"))
    assert not of_kind(v, K.ROTOR_SATURATION) and not of_kind(v, K.ROTOR_THRUST)


# ---------------------------------------------------------------------------- tolerance, divergence
def test_value_at_limit_is_not_a_violation(planar, paper_run):
    lim = LimitSet.from_uam(planar)
    hi = paper_run.q.max(axis=0)
    at = dataclasses.replace(lim, q_upper=hi)
    assert check_run(paper_run, planar, at) == ()
    below = dataclasses.replace(lim, q_upper=hi - 1e-6)
    assert [x.index for x in check_run(paper_run, planar, below)] == [1, 2, 3, 4]


def test_divergence(planar, paper_run):
    res = dataclasses.replace(paper_run, stop_reason=pinuam.StopReason.DIVERGED)
    (v,) = check_run(res, planar)
    assert v.kind is K.DIVERGED and v.index is None
    assert v.first_time_s == paper_run.t[-1]
    q = paper_run.q.copy()
    q[200:, 0] = np.nan
    (v,) = check_run(dataclasses.replace(paper_run, q=q), planar)
    assert v.kind is K.DIVERGED and v.first_time_s == pytest.approx(paper_run.t[200])
    assert v.describe().startswith("the run diverged at t = 0.400 s")


# ---------------------------------------------------------------------------- (7)-(8) records
def test_violation_dict_round_trip(planar, long_reach_run):
    vs = check_run(long_reach_run, planar, rotors=paper_default())
    vs += (Violation(K.DIVERGED, None, 1.5, 0.3, math.nan, "rad"),)
    text = json.dumps([v.to_dict() for v in vs], allow_nan=False)
    back = tuple(Violation.from_dict(d) for d in json.loads(text))
    assert back[:-1] == vs[:-1]
    assert back[-1].kind is K.DIVERGED and math.isnan(back[-1].limit)
    assert back[0].to_dict() == vs[0].to_dict()
    with pytest.raises(ParameterError):
        Violation.from_dict({"kind": "nope"})


def test_summary_lines_one_per_kind(planar, long_reach_run):
    vs = check_run(long_reach_run, planar, rotors=paper_default())
    kinds = {v.kind for v in vs}
    assert kinds == {K.JOINT_SPEED, K.JOINT_TORQUE, K.ROTOR_THRUST}
    lines = summary_lines(vs)
    assert len(lines) == len(kinds)
    assert all(line.startswith("warning: ") and "\n" not in line for line in lines)
    speed = lines[0]
    assert speed.startswith("warning: joint speed limits crossed: joint 2 reached 159 rad/s")
    assert speed.endswith(f"(limit ±10.0 rad/s); {len(of_kind(vs, K.JOINT_SPEED))} joints in all")
    assert "N·m" in lines[1] and lines[2].startswith("warning: rotor thrust")


def test_summary_line_format():
    v = Violation(K.JOINT_POSITION, 3, 4.1234, 2.9043, 1.6708, "rad", -1.6708)
    assert v.describe() == "joint 3 position reached 2.90 rad at t = 4.12 s (limit ±1.67 rad)"
    w = Violation(K.JOINT_POSITION, 1, 1.0, -1.7, -1.6708, "rad", 1.6708)
    assert summary_lines([v, w]) == [
        "warning: joint position limits crossed: joint 3 reached 2.90 rad at t = 4.12 s "
        "(limit ±1.67 rad); 2 joints in all"
    ]


# ---------------------------------------------------------------------------- trajectory start
class FigureEight(Trajectory):
    """Starts moving: v(0) = (a w, 0, a w)."""

    name = "figure-eight"
    duration = 10.0

    def sample(self, t):
        t = np.asarray(t, float)
        a, w = 0.1, 2 * np.pi / self.duration
        p = np.column_stack([a * np.sin(w * t), 0 * t, 0.5 * a * np.sin(2 * w * t)])
        v = np.column_stack([a * w * np.cos(w * t), 0 * t, a * w * np.cos(2 * w * t)])
        return p, v


def test_trajectory_start_warning():
    assert trajectory_start_warning("circle", 0.002) is None
    assert trajectory_start_warning("horizontal-line", 0.002) is None
    msg = trajectory_start_warning(FigureEight(), 0.002)
    assert msg is not None and "\n" not in msg
    speed = 0.1 * 2 * np.pi / 10.0 * np.sqrt(2)
    assert "'figure-eight'" in msg and f"{speed:.3g} m/s" in msg
    with pytest.raises(ParameterError):
        trajectory_start_warning("circle", 0.0)
