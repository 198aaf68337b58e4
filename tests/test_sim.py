"""The Section 3.2 loop: physics signs, equilibrium, stops, determinism, persistence, CLI."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import pinuam
from pinuam import ControllerError, HoverGains, ParameterError, PIDGains, Result, StopCriteria
from pinuam.cli import main
from pinuam.result import METRIC_KEYS
from pinuam.trajectories import Waypoints

STILL = Waypoints(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]), (2.0,), ta=0.5)


def test_hover_is_an_equilibrium(uam4):
    r = pinuam.simulate(uam4, STILL, "nullspace")
    assert r.stop_reason == "completed" and r.n_steps == 1000
    assert np.abs(r.W_p_B).max() < 1e-12
    assert np.abs(r.qd).max() < 1e-12
    assert np.abs(r.torque).max() < 1e-9


def test_arm_cog_to_plus_x_tilts_and_moves_the_uav_to_plus_x(uam3):
    """Convention check (eq. 1 vs eq. 19): CoG at +x -> phi > 0, thrust toward +x, UAV to +x."""
    q0 = np.array([-0.25, 0.3, 0.2])  # q < 0 swings the arm to +x (joints about +y)
    from pinuam.dynamics import arm_cog

    x_G = arm_cog(uam3, uam3.configuration(q0))[0][0]
    assert x_G > 0.01
    r = pinuam.simulate(uam3, STILL, "pseudoinverse", q0=q0, t_max=0.5, trim=False)
    assert r.phi[50] > 0, "the +x side goes down: rotation about +y is positive"
    assert r.W_p_B[-1, 0] > 0, "the tilted thrust pushes the UAV to +x"
    # the arm's weight at +x torques the UAV about +y (eq. 12); less than the static value
    # m_man g x_G because the arm swings down with the tilting UAV
    static = uam3.m_man * 9.81 * x_G
    assert 0.3 * static < r.torque[0] < static


def test_trim_holds_an_offset_cog_in_hover(uam3):
    q0 = np.array([-0.25, 0.3, 0.2])  # arm CoG 4 cm to +x: the static torque needs a trim
    r = pinuam.simulate(uam3, STILL, "pseudoinverse", q0=q0)
    assert np.abs(r.W_p_B).max() < 1e-12 and np.abs(r.phi).max() < 1e-12
    static = uam3.m_man * 9.81 * r.B_p_G[0, 0]  # eq. 12: the arm's gravity torque
    np.testing.assert_allclose(r.U[:, 2], -static)  # the rotors hold it
    np.testing.assert_allclose(r.torque, static)  # and the arm keeps exerting it
    # the paper's arms start with x_G,man = 0: no trim at all
    assert np.abs(pinuam.simulate(uam3, STILL, "nullspace", t_max=0.1).U[0, 1:]).max() < 1e-9


def test_same_inputs_give_bit_identical_results(uam4):
    a = pinuam.simulate(uam4, "circle", "nullspace", t_max=2.0)
    b = pinuam.simulate(uam4, "circle", "nullspace", t_max=2.0)
    for key, arr in a.arrays().items():
        assert np.array_equal(arr, b.arrays()[key]), key


def test_analytic_and_finite_difference_gradients_agree(uam4):
    a = pinuam.simulate(uam4, "horizontal-line", "nullspace").metrics().as_dict()
    b = (
        pinuam.simulate(uam4, "horizontal-line", "nullspace", gradient="finite-difference")
        .metrics()
        .as_dict()
    )
    for key in METRIC_KEYS[:6]:
        assert b[key] == pytest.approx(a[key], rel=1e-3), key


def test_k0_zero_is_the_pseudoinverse(uam3):
    a = pinuam.simulate(uam3, "tilted-line", "nullspace", k0=0.0, t_max=3.0)
    b = pinuam.simulate(uam3, "tilted-line", "pseudoinverse", t_max=3.0)
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)


def test_nullspace_keeps_the_task(uam4):
    r = pinuam.simulate(uam4, "circle", "nullspace")
    assert r.metrics().as_dict()["max_ee_error_m"] < 1e-3
    assert abs(r.B_p_G[:, 0]).max() < 0.01  # the arm CoG stays near the UAV's vertical


def test_open_ended_trajectory_needs_t_max(uam3):
    from pinuam.trajectories import Ray

    with pytest.raises(ParameterError, match="t_max"):
        pinuam.simulate(uam3, Ray(0.0))
    r = pinuam.simulate(uam3, Ray(0.0), t_max=1.0)
    assert r.stop_reason == "time_cap" and r.t[-1] == pytest.approx(1.0)


@pytest.mark.parametrize(
    "kwargs, exc, word",
    [
        ({"trajectory": "zigzag"}, ValueError, "unknown trajectory"),
        ({"controller": "psi"}, ControllerError, "unknown controller"),
        ({"dt": 0.0}, ParameterError, "dt"),
        ({"dt": -1e-3}, ParameterError, "dt"),
        ({"k0": -1.0}, ParameterError, "k0"),
        ({"k0": 1e300}, ParameterError, "k0.*MAX_MAGNITUDE"),
        ({"ee_gain": 1e300}, ParameterError, "ee_gain.*MAX_MAGNITUDE"),
        ({"objective": "cog"}, ControllerError, "objective must be an Objective"),
        ({"gains": 37.0}, ParameterError, "gains must be a HoverGains"),
        ({"planar": "no"}, ParameterError, "planar must be True, False or None"),
        ({"trim": 0}, ParameterError, "trim must be True, False or None"),
        ({"q0": [0.1, 0.2]}, ParameterError, "q0"),
        ({"q0": [1e300, 0.0, 0.0]}, ParameterError, "MAX_JOINT_ANGLE"),
        ({"q0": [90.0, -45.0, 0.0]}, ParameterError, "degrees"),
        ({"q0": [np.nan, 0.0, 0.0]}, ParameterError, "finite"),
        ({"q0": [np.inf, 0.0, 0.0]}, ParameterError, "finite"),
        ({"q0": ["a", 0.0, 0.0]}, ParameterError, "q0"),
        ({"eq17": "wrong"}, ParameterError, "eq17"),
        ({"task_axes": (0, 0)}, ParameterError, "task_axes"),
    ],
)
def test_bad_input_is_refused_in_one_line(uam3, kwargs, exc, word):
    with pytest.raises(exc, match=word) as info:
        pinuam.simulate(uam3, **kwargs)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("q0", [["a", 0.0, 0.0], [1e300, 0.0, 0.0], [np.nan, 0, 0], [0.1]])
def test_simulate_batch_checks_q0_like_simulate(uam3, q0):
    with pytest.raises(ParameterError, match="q0") as info:
        pinuam.simulate_batch(uam3, ["circle"], q0=q0)
    assert "\n" not in str(info.value)


def test_nullspace_needs_redundancy():
    u = pinuam.UAM.planar(2)
    with pytest.raises(ControllerError, match="redundant"):
        pinuam.simulate(u, "horizontal-line", "nullspace")
    assert pinuam.simulate(u, "horizontal-line", "pseudoinverse", t_max=1).stop_reason == "time_cap"


def test_divergence_stops_with_a_reason_and_keeps_the_data(uam4):
    no_attitude = HoverGains(phi=PIDGains(0.0, 0.0, 0.0))
    r = pinuam.simulate(uam4, "horizontal-line", "pseudoinverse", gains=no_attitude)
    assert r.stop_reason == "diverged"
    assert 10 < r.n_steps < 7500
    assert np.all(np.isfinite(r.W_p_B)) and len(r.q) == len(r.t) == len(r.W_p_EE)
    assert r.tilt[-1] > 1.0 - 1e-3  # stopped at the divergence limit


def test_singularity_stops_with_a_reason(uam3):
    # the stretched arm hanging straight down: the z row of J is zero: refused up front
    with pytest.raises(ControllerError, match="task Jacobian rank 1 < 2"):
        pinuam.simulate(uam3, "horizontal-line", "pseudoinverse", q0=[0.0, 0.0, 0.0])
    # a controller meeting a singularity during the run stops with "singular"
    from pinuam.control import Pseudoinverse
    from pinuam.errors import SingularTask

    class Stretching(Pseudoinverse):
        def joint_velocity(self, kin, B_v_task):
            if kin.k > 3:
                raise SingularTask("stretched")
            return super().joint_velocity(kin, B_v_task)

    r = pinuam.simulate(uam3, "horizontal-line", Stretching())
    assert r.stop_reason == "singular" and len(r.t) == len(r.qd) == 4
    # straight down past the reach: the joint-speed threshold stops it first
    far = Waypoints(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, -0.5]]), (6.0,), ta=0.5)
    r2 = pinuam.simulate(uam3, far, "pseudoinverse", stop=StopCriteria(max_joint_speed=2.0))
    assert r2.stop_reason == "joint_speed" and np.abs(r2.qd[-1]).max() > 2.0
    assert np.abs(r2.qd[:-1]).max() <= 2.0


def test_stop_criteria_thresholds(uam3):
    r = pinuam.simulate(
        uam3, "horizontal-line", "pseudoinverse", stop=StopCriteria(max_uav_translation=0.02)
    )
    assert r.stop_reason == "uav_translation"
    assert abs(r.translation[-1]) > 0.02 >= abs(r.translation[:-1]).max()
    r = pinuam.simulate(
        uam3, "horizontal-line", "pseudoinverse", stop=StopCriteria(max_ee_error=5e-5)
    )
    assert r.stop_reason == "ee_error" and r.ee_error[-1] > 5e-5
    with pytest.raises(ParameterError):
        StopCriteria(max_ee_error=0)


def test_save_and_load_roundtrip(tmp_path, uam3):
    r = pinuam.simulate(uam3, "circle", "nullspace", t_max=1.0)
    path = r.save(tmp_path / "run.npz")
    z = np.load(path)
    n = len(r.t)
    for key, shape in {
        "t": (n,),
        "base": (n, 3),
        "q": (n, 3),
        "qd": (n, 3),
        "ee": (n, 2),
        "ee_des": (n, 2),
        "torque": (n,),
    }.items():
        assert z[key].shape == shape, key
    meta = json.loads(str(z["meta"]))
    for key in ("n_dof", "controller", "trajectory", "dt", "k0", "pinuam_version"):
        assert key in meta
    assert meta["n_dof"] == 3 and meta["controller"] == "nullspace" and meta["k0"] == 2e3
    back = Result.load(path)
    assert back.metrics().as_dict()["max_torque_Nm"] == r.metrics().as_dict()["max_torque_Nm"]
    assert back.stop_reason == r.stop_reason
    assert [p.name for p in tmp_path.iterdir()] == ["run.npz"]  # no temporary left behind
    from pinuam.fileio import output_mode

    assert path.stat().st_mode & 0o777 == output_mode(tmp_path / "new")  # not mkstemp's 0600
    with pytest.raises(FileNotFoundError):
        r.save(tmp_path / "missing" / "run.npz")
    with pytest.raises(FileNotFoundError):
        Result.load(tmp_path / "nope.npz")


def test_base_series_match_the_state(uam4):
    r = pinuam.simulate(uam4, "tilted-line", "pseudoinverse", t_max=2.0)
    np.testing.assert_allclose(r.base[:, 0], r.W_p_B[:, 0])
    np.testing.assert_allclose(r.base[:, 2], r.phi)
    np.testing.assert_allclose(np.abs(r.phi), r.tilt, atol=1e-15)
    # the EE records the real forward kinematics of each row
    import pinocchio as pin

    k = len(r.t) // 2
    q = np.concatenate([r.W_p_B[k], r.W_quat_B[k], r.q[k]])
    pin.framesForwardKinematics(uam4.model, uam4.data, q)
    np.testing.assert_allclose(r.W_p_EE[k], uam4.data.oMf[uam4.ee_frame_id].translation)


def test_simulate_cli_json(capsys, tmp_path):
    out = tmp_path / "run.npz"
    assert (
        main(
            [
                "simulate",
                "--dof",
                "4",
                "--trajectory",
                "circle",
                "--controller",
                "nullspace",
                "--json",
                "--output",
                str(out),
                "--t-max",
                "1",
            ]
        )
        == 0
    )
    m = json.loads(capsys.readouterr().out)
    assert list(m) == list(METRIC_KEYS)
    assert m["stop_reason"] == "time_cap" and math.isfinite(m["wall_time_s"])
    assert out.is_file()
    assert main(["simulate", "--trajectory", "nope"]) == 2
    assert "unknown trajectory" in capsys.readouterr().err


def test_float_eq17_equals_the_jacobian_form(uam4):
    # ee_gain > 0 takes the numpy path R^T (v_des) - J_base nu_b; ee_gain = 0 the float path
    a = pinuam.simulate(uam4, "circle", "nullspace", t_max=3.0)
    b = pinuam.simulate(uam4, "circle", "nullspace", t_max=3.0, ee_gain=1e-300)
    np.testing.assert_allclose(a.q, b.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.W_p_B, b.W_p_B, rtol=0, atol=1e-12)


def test_ee_gain_feedback_reduces_the_error(uam4):
    a = pinuam.simulate(uam4, "circle", "pseudoinverse").metrics().as_dict()["max_ee_error_m"]
    b = (
        pinuam.simulate(uam4, "circle", "pseudoinverse", ee_gain=5.0)
        .metrics()
        .as_dict()["max_ee_error_m"]
    )
    assert b < 0.5 * a


def test_stop_criteria_tilt_bounds(uam3):
    assert StopCriteria(max_tilt=math.inf).max_tilt == pytest.approx(math.pi)
    with pytest.raises(ParameterError, match="at most pi"):
        StopCriteria(max_tilt=2 * math.pi)
    r = pinuam.simulate(uam3, STILL, "nullspace", t_max=0.1, stop=StopCriteria(max_tilt=math.inf))
    assert r.stop_reason == "time_cap"


def test_dt_longer_than_the_run_is_refused(uam3):
    with pytest.raises(ParameterError, match="longer than"):
        pinuam.simulate(uam3, "circle", "nullspace", dt=100.0)


@pytest.mark.parametrize("content", [b"", b"PK\x03\x04truncated", b"not numpy at all"])
def test_corrupt_result_files_give_one_line_errors(tmp_path, content):
    bad = tmp_path / "bad.npz"
    bad.write_bytes(content)
    with pytest.raises(ValueError, match="is not a pinuam result file") as info:
        Result.load(bad)
    assert "\n" not in str(info.value)


def test_cli_output_paths_are_checked_before_the_work(tmp_path, capsys):
    folder = tmp_path / "run.npz"
    folder.mkdir()
    assert main(["simulate", "--t-max", "0.1", "--output", str(folder)]) == 2
    assert "is a folder" in capsys.readouterr().err
    a_file = tmp_path / "figs"
    a_file.write_text("x")
    assert main(["paper", "--quiet", "--figures", str(a_file)]) == 2  # before the 12 runs
    assert "is a file" in capsys.readouterr().err
    assert (
        main(
            [
                "workspace",
                "--dof",
                "3",
                "--rays",
                "4",
                "--no-progress",
                "--output",
                str(tmp_path / "missing" / "ws.csv"),
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "folder does not exist" in err and err.count("\n") == 1


def test_cli_json_is_strict(capsys):
    assert (
        main(
            [
                "workspace",
                "--dof",
                "3",
                "--rays",
                "2",
                "--workers",
                "1",
                "--no-progress",
                "--t-cap",
                "0.5",
                "--max-ee-error",
                "off",
                "--json",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "Infinity" not in text and "NaN" not in text
    json.loads(text)  # strict parsers accept it


def test_user_hover_controller_with_preset_integrators(uam3):
    from pinuam.control import HoverController

    uav = HoverController(uam3.m_total, 9.81)
    uav.int_z = -0.01  # a wound-up altitude integrator: extra thrust at t = 0
    r = pinuam.simulate(uam3, STILL, "nullspace", t_max=0.5, uav=uav)
    assert r.U[0, 0] == pytest.approx(uam3.m_total * 9.81)  # row 0: the hover state
    assert r.U[1, 0] > uam3.m_total * 9.81  # the preset integrator acts from step 1
    assert r.W_p_B[-1, 2] > 0  # and lifts the UAV
    assert uav.int_z != -0.01  # updated in place
    with pytest.raises(ControllerError, match="UAVController"):
        pinuam.simulate(uam3, STILL, "nullspace", t_max=0.1, uav="pid")


@pytest.mark.parametrize(
    "uam, word",
    [
        (None, "got NoneType; build one with UAM.planar"),
        ("planar-4dof", r"UAM\.planar\(4\)"),
        ("hextilt_flying_arm_5", r"UAM\.from_example_robot_data\('hextilt_flying_arm_5'\)"),
        (42, "got int"),
    ],
)
def test_simulate_needs_a_model_not_a_name(uam, word):
    """A name is refused with the call that builds its model (the caller keeps the model)."""
    for run in (
        lambda: pinuam.simulate(uam),
        lambda: pinuam.simulate_batch(uam, ["circle"]),
    ):
        with pytest.raises(pinuam.ModelError, match=word) as info:
            run()
        assert "\n" not in str(info.value)


def test_a_q0_within_one_turn_is_taken(uam3):
    q0 = [2 * math.pi, -2 * math.pi, 0.5]
    r = pinuam.simulate(uam3, "circle", "pseudoinverse", q0=q0, t_max=0.01)
    assert r.meta.q0 == pytest.approx(tuple(q0))


def test_cli_refuses_an_absurd_q0_in_one_line(capsys):
    assert main(["simulate", "--q0=1e300,0,0,0", "--t-max", "0.1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "MAX_JOINT_ANGLE" in err


@pytest.mark.parametrize(
    "argv, word",
    [
        (["--objective", "cog:1e300"], "objective weight.*MAX_MAGNITUDE"),
        (["--k0", "1e300"], "k0.*MAX_MAGNITUDE"),
        (["--waypoints", "0.1,0;0,0", "--durations", "3,3", "--ta", "1e300"], "ta.*MAX_MAG"),
    ],
)
def test_cli_refuses_absurd_parameters_in_one_line(capsys, argv, word):
    """Each ran (and "diverged"), or overflowed deep in the loop, before the bound."""
    import re

    assert main(["simulate", "--t-max", "0.1", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and re.search(word, err), err


def test_joint_limits_past_one_turn_widen_the_q0_bound(uam3):
    wide = pinuam.UAM.planar(params=pinuam.PaperParams(n_dof=3, joint_limit=3 * math.pi))
    q0 = [7.0, -1.0, 0.5]  # past one turn, within the joint's 3 pi
    r = pinuam.simulate(wide, "circle", "pseudoinverse", q0=q0, t_max=0.01)
    assert r.meta.q0 == pytest.approx(tuple(q0))
    with pytest.raises(ParameterError, match=r"q0\[0\] = 7 rad"):
        pinuam.simulate(uam3, "circle", "pseudoinverse", q0=q0, t_max=0.01)  # limits 2 pi
