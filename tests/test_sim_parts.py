"""The parts of the loop: eq. 17's two paths, options, refused conflicts, typed records,
the arm-wrench series and the controller / plant seams."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pinuam
from pinuam import dynamics
from pinuam.control import IKController, NullSpace, Pseudoinverse
from pinuam.enums import Eq17Variant, StopReason, normalize_name, parse_enum
from pinuam.errors import ControllerError, ParameterError, SingularTask, StopSimulation
from pinuam.model import ModelKind, ModelSpec
from pinuam.result import METRIC_KEYS, Metrics, Result, RunMeta, quat_to_matrix
from pinuam.sim import PaperPlant, SimOptions, StopCriteria
from pinuam.sim.step import eq17_plain, make_eq17
from pinuam.trajectories import Ray, Waypoints, get_trajectory

floats = st.floats(-2.0, 2.0)


# ---------------------------------------------------------------------- eq. 17
@given(
    w=st.lists(floats, min_size=3, max_size=3),
    v=st.lists(floats, min_size=10, max_size=10),
    quat=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(
        lambda x: sum(c * c for c in x) > 0.1
    ),
    q=st.lists(st.floats(-2, 2), min_size=4, max_size=4),
)
@settings(max_examples=40, deadline=None)
def test_eq17_is_the_velocity_relative_to_the_base_in_B(uam4, w, v, quat, q):
    """Eq. 17: B_v_e = R^T W_v_des - (B_v_b + B_omega_b x B_r_EE), and its variants."""
    quat = np.array(quat) / np.linalg.norm(quat)
    R = quat_to_matrix(quat[None])[0]
    kin = pinuam.control.step_kinematics(uam4, np.array(q), task_axes=(0, 2), W_R_B=R)
    v, w = np.array(v), np.array(w)
    base = v[:3] + np.cross(v[3:6], kin.B_r_EE)  # the EE velocity the base's twist gives, in B
    cases = {
        Eq17Variant.FULL: R.T @ w - base,
        Eq17Variant.NO_OMEGA: R.T @ w - v[:3],
        Eq17Variant.NO_ROTATION: w - R @ base,
        Eq17Variant.NO_BASE: R.T @ w,
    }
    for variant, expected in cases.items():
        got = eq17_plain(variant, R, kin.B_J_full, v, w)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-12, err_msg=str(variant))


def test_make_eq17_adds_the_ee_position_feedback(uam4):
    """W_v_des(k) + ee_gain (W_p_des(k-1) - W_p_EE) enters eq. 17 in place of W_v_des(k)."""
    kin = pinuam.control.step_kinematics(uam4, np.array([0.3, -0.2, 0.1, 0.4]), task_axes=(0, 2))
    V = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, -0.2]])
    P = np.array([[0.5, 0.1, -0.3], [0.0, 0.0, 0.0]])
    W_p_EE = kin.q[:3] + kin.W_R_B @ kin.B_r_EE
    for gain in (0.0, 2.0):
        got = make_eq17(Eq17Variant.FULL, gain, V, P)(1, kin, [], [])
        W_v = V[1] + gain * (P[0] - W_p_EE)
        expected = eq17_plain(Eq17Variant.FULL, kin.W_R_B, kin.B_J_full, kin.v, W_v)
        np.testing.assert_allclose(got, expected, rtol=1e-12, atol=1e-15)


# ---------------------------------------------------------------------- options
def test_options_parse_strings_into_enums_and_stay_frozen():
    o = SimOptions(eq17="no-omega", task_axes=[2, 0], dt=1e-3)
    assert o.eq17 is Eq17Variant.NO_OMEGA and o.eq17 == "no-omega" and str(o.eq17) == "no-omega"
    assert o.task_axes == (2, 0) and o.dt == 1e-3
    with pytest.raises(AttributeError):
        o.dt = 2e-3  # type: ignore[misc]
    assert o.with_(dt=5e-4).dt == 5e-4
    with pytest.raises(TypeError):
        SimOptions(1e-3)  # type: ignore[misc]  # keyword-only


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"eq17": "sideways"}, "unknown eq17 variant 'sideways'; choose one of: full, no-rotation"),
        ({"dt": 0}, "dt must be positive"),
        ({"t_max": -1}, "t_max must be positive"),
        ({"ee_gain": -1}, "ee_gain must be non-negative"),
        ({"task_axes": (0, 0)}, "task_axes must be distinct"),
        ({"stop": "tight"}, "stop must be a StopCriteria"),
    ],
)
def test_bad_options_are_one_line_errors(kw, match):
    with pytest.raises(ParameterError, match=match) as info:
        SimOptions(**kw)
    assert "\n" not in str(info.value)


def test_enums_and_names():
    assert normalize_name(" Null_Space ") == "null-space"
    assert parse_enum(StopReason, "time_cap", "stop reason") is StopReason.TIME_CAP
    assert json.dumps({"r": StopReason.COMPLETED}) == '{"r": "completed"}'
    assert f"{StopReason.DIVERGED}" == "diverged"


# ---------------------------------------------------------------------- refused conflicts
STILL = Waypoints([[0.0, 0.0], [0.0, 0.0]], durations=(0.2,), ta=0.05)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"controller": NullSpace(k0=5), "k0": 1234}, "k0 given beside the nullspace"),
        (
            {"controller": NullSpace(k0=5), "gradient": "finite-difference"},
            "gradient given beside",
        ),
        ({"controller": "pseudoinverse", "k0": 10.0}, "no null-space term, so k0"),
        ({"controller": "pseudoinverse", "gradient": "analytic"}, "no null-space term"),
        ({"gains": pinuam.HoverGains(), "uav": "own"}, "gains given beside a UAV controller"),
        ({"trim": False, "uav": "own"}, "trim given beside a UAV controller"),
        ({"options": SimOptions(), "dt": 1e-3}, "dt given beside options="),
        ({"gradient": "sideways"}, "unknown gradient 'sideways'"),
    ],
)
def test_options_that_do_not_apply_are_refused(uam3, kw, match):
    if kw.get("uav") == "own":
        kw["uav"] = pinuam.control.HoverController(uam3.m_total, uam3.gravity)
    with pytest.raises((ControllerError, ParameterError), match=match):
        pinuam.simulate(uam3, STILL, **kw)


def test_planar_model_with_conflicting_dof_is_refused():
    with pytest.raises(ParameterError, match="n_dof = 5 conflicts with params.n_dof = 3"):
        pinuam.UAM.planar(5, pinuam.PaperParams(n_dof=3))
    assert pinuam.UAM.planar(params=pinuam.PaperParams(n_dof=3)).n_dof == 3
    assert pinuam.UAM.planar(3, pinuam.PaperParams(n_dof=3)).n_dof == 3


@pytest.mark.parametrize(
    "argv, match",
    [
        (["simulate", "--robot", "borinot_flying_arm_2", "--dof", "3"], "--dof is for the"),
        (["simulate", "--controller", "pseudoinverse", "--k0", "5"], "no null-space term"),
        (["simulate", "--ee", "tool0"], "--ee goes with --robot or --urdf"),
        (["simulate", "--q-margin", "0.1"], "--q-margin needs --limits"),
    ],
)
def test_cli_refuses_options_that_do_not_apply(capsys, argv, match):
    from pinuam.cli import main

    assert main([*argv, "--t-max", "0.01"]) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1


# ---------------------------------------------------------------------- typed records
def test_run_meta_round_trips_through_the_result_file(tmp_path, uam3):
    r = pinuam.simulate(uam3, "circle", "nullspace", t_max=0.2)
    assert isinstance(r.meta, RunMeta) and isinstance(r.meta.model, ModelSpec)
    assert r.meta.stages == ((0.0, 0.2),) and r.meta.eq17 == "full" and r.meta.plant == "paper"
    back = Result.load(r.save(tmp_path / "c.npz"))
    assert back.meta == r.meta
    assert back.meta.model.build().n_dof == 3
    assert back.stop_reason is StopReason.TIME_CAP
    assert json.loads(json.dumps(r.meta.to_dict()))["model"]["kind"] == "generated"


def test_an_old_result_file_without_a_model_spec_still_loads():
    old = {
        "robot": "planar-4dof",
        "controller": "nullspace",
        "trajectory": "circle",
        "dt": 0.002,
        "k0": 2000.0,
        "q0": [0.1, 0.2, 0.3, 0.4],
        "task_axes": [0, 2],
    }
    meta = RunMeta.from_dict(old)
    assert meta.model is not None and meta.model.kind is ModelKind.GENERATED
    assert meta.model.params.n_dof == 4 and meta.n_dof == 4 and meta.robot == "planar-4dof"


@pytest.mark.parametrize("build", ["generated", "erd", "urdf"])
def test_model_specs_rebuild_the_same_model(tmp_path, build):
    if build == "generated":
        uam = pinuam.UAM.planar(params=pinuam.PaperParams(n_dof=5, l_link=0.15))
    elif build == "erd":
        uam = pinuam.UAM.from_example_robot_data("borinot_flying_arm_2")
    else:
        path = tmp_path / "arm.urdf"
        path.write_text(pinuam.UAM.planar(3).urdf_text)
        uam = pinuam.UAM.from_urdf(path, "ee", planar=True)
    spec = ModelSpec.from_dict(json.loads(json.dumps(uam.spec().to_dict())))
    assert spec == uam.spec() and spec.key() == uam.spec().key()
    other = spec.build()
    assert other.n_dof == uam.n_dof and other.is_planar == uam.is_planar
    assert other.m_total == pytest.approx(uam.m_total, abs=1e-12)
    assert "n_dof=" in repr(other)


def test_metrics_are_a_frozen_record_with_units_in_the_names(uam3):
    m = pinuam.simulate(uam3, STILL, "pseudoinverse").metrics()
    assert isinstance(m, Metrics) and tuple(m.as_dict()) == METRIC_KEYS
    assert m.max_translation_m == max(m.max_translation_right_m, m.max_translation_left_m)
    with pytest.raises(AttributeError):
        m.max_torque_Nm = 0.0  # type: ignore[misc]


def test_result_repr_is_short(uam3):
    r = pinuam.simulate(uam3, STILL, "pseudoinverse")
    assert len(repr(r)) < 200 and "planar-3dof" in repr(r) and "completed" in repr(r)


def test_trajectory_stages():
    assert get_trajectory("horizontal-line").stages() == [
        (0.0, 3.95),
        (3.95, 11.05),
        pytest.approx((11.05, 15.0)),
    ]
    assert get_trajectory("circle").stages() == [(0.0, 7.5), (7.5, 15.0)]
    assert Ray(0.3).stages() == [(0.0, math.inf)]


# ---------------------------------------------------------------------- dynamics of the records
def test_arm_wrench_rows_use_one_consistent_state(uam4):
    """Row k's wrench = dynamics.arm_wrench_on_base at the state k-1 (where eq. 16 ran)
    with the acceleration and control of step k; row 0 at the initial state."""
    r = pinuam.simulate(uam4, "circle", "pseudoinverse", t_max=0.3)
    Q = np.column_stack([r.W_p_B, r.W_quat_B, r.q])
    V = np.column_stack([r.B_nu_B, r.qd])
    F = np.column_stack([np.zeros((len(r.t), 2)), r.U])
    assert np.max(np.abs(r.B_nu_B)) > 1e-4  # the base moves: the test has teeth
    for k in range(len(r.t)):
        s = max(k - 1, 0)
        w = dynamics.arm_wrench_on_base(uam4, Q[s], V[s], r.B_a_B[k], F[k])
        np.testing.assert_allclose(r.B_w_arm[k], w, rtol=1e-10, atol=1e-12)


# ---------------------------------------------------------------------- seams
class CountingPseudoinverse(Pseudoinverse):
    """Counts resets and stops with a typed stop after ``stop_at`` steps."""

    def __init__(self, stop_at: int) -> None:
        super().__init__()
        self.resets, self.stop_at = 0, stop_at

    def reset(self, kin):
        super().reset(kin)
        assert kin.k == 0
        self.resets += 1

    def joint_velocity(self, kin, B_v_task):
        if kin.k > self.stop_at:
            raise SingularTask("pretend singularity")
        return super().joint_velocity(kin, B_v_task)


def test_controllers_are_reset_once_per_run_and_stop_with_typed_stops(uam3):
    c = CountingPseudoinverse(stop_at=10)
    r = pinuam.simulate(uam3, "circle", c, t_max=0.2)
    assert c.resets == 1 and r.stop_reason == "singular" and r.n_steps == 10
    pinuam.simulate(uam3, "circle", c, t_max=0.2)
    assert c.resets == 2
    assert issubclass(SingularTask, StopSimulation) and isinstance(c, IKController)


class RecordingPlant(PaperPlant):
    """The paper plant, counting its steps and recording an extra per-row array."""

    def reset(self, uam, q0, dt, n_steps):
        super().reset(uam, q0, dt, n_steps)
        self.steps = 0
        self.qd_rows = np.zeros((n_steps + 1, uam.n_dof))

    def step(self, k, q, v, qd_cmd, B_f_ctrl):
        self.steps += 1
        self.qd_rows[k] = qd_cmd
        return super().step(k, q, v, qd_cmd, B_f_ctrl)

    def records(self, last):
        return {"qd_cmd": self.qd_rows[: last + 1]}


def test_a_plant_of_ones_own_plugs_in_without_touching_the_loop(tmp_path, uam3):
    plant = RecordingPlant()
    r = pinuam.simulate(uam3, "circle", "nullspace", t_max=0.1, plant=plant)
    ref = pinuam.simulate(uam3, "circle", "nullspace", t_max=0.1)
    assert plant.steps == r.n_steps == 50
    np.testing.assert_array_equal(r.q, ref.q)
    np.testing.assert_array_equal(r.extras["qd_cmd"], r.qd)
    back = Result.load(r.save(tmp_path / "p.npz"))
    np.testing.assert_array_equal(back.extras["qd_cmd"], r.qd)


def test_stop_criteria_record_round_trip():
    s = StopCriteria.workspace()
    assert s.to_dict() == {
        "max_joint_speed": 2.0,
        "max_uav_translation": 0.02,
        "max_ee_error": 0.005,
        "max_tilt": 1.0,
    }


def test_a_time_cap_is_never_overshot(uam3):
    r = pinuam.simulate(uam3, "circle", "pseudoinverse", t_max=0.007)
    assert r.t[-1] == pytest.approx(0.006) and r.stop_reason == "time_cap"


@pytest.mark.parametrize(
    "argv, match",
    [
        (["plot", "--k0", "5", "--out", "{tmp}/p.png"], "--k0 do not apply with --result"),
        (["view", "--dt", "5", "--html", "{tmp}/v.html"], "--dt do not apply with --result"),
        (["simulate", "--seed", "7"], "--seed seeds --wind gusts and --noise"),
        (["simulate", "--task-axes", "y"], "cannot move its EE along all of y"),
    ],
)
def test_cli_refuses_flags_that_would_be_ignored(tmp_path, capsys, uam3, argv, match):
    from pinuam.cli import main

    saved = pinuam.simulate(uam3, STILL, "pseudoinverse").save(tmp_path / "r.npz")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if argv[0] in ("plot", "view"):
        argv += ["--result", str(saved)]
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert match in err and len(err.splitlines()) == 1
