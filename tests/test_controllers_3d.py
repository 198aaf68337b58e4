"""The 3D path (6-DoF base, roll/pitch/yaw PID, 3-D task, CoG on x and y) and its CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pinuam import UAM, ParameterError, simulate
from pinuam.cli import main
from pinuam.commands.simulate import parse_task_axes
from pinuam.errors import ControllerError
from pinuam.trajectories import Waypoints, horizontal_line

METRICS = (
    "max_rotation_rad",
    "max_translation_right_m",
    "max_translation_left_m",
    "max_torque_Nm",
    "max_ee_error_m",
    "max_joint_speed_radps",
)


@pytest.mark.parametrize(
    "n, trajectory, controller",
    [
        (4, "circle", "nullspace"),
        (3, "tilted-line", "pseudoinverse"),
        (3, "horizontal-line", "generalized-jacobian-nullspace"),
    ],
)
def test_planar_uam_through_the_3d_path_gives_the_planar_numbers(n, trajectory, controller):
    uam = UAM.planar(n)
    planar = simulate(uam, trajectory, controller)
    spatial = simulate(uam, trajectory, controller, planar=False, task_axes=(0, 2))
    assert spatial.meta.planar is False and planar.meta.planar is True
    assert spatial.stop_reason == planar.stop_reason == "completed"
    a, b = planar.metrics().as_dict(), spatial.metrics().as_dict()
    for key in METRICS:
        assert b[key] == pytest.approx(a[key], rel=1e-6, abs=1e-12), key
    # the states agree to round-off: roll and yaw loops see zero, y_G is zero
    np.testing.assert_allclose(spatial.W_p_B, planar.W_p_B, atol=1e-10)
    np.testing.assert_allclose(spatial.q, planar.q, atol=1e-9)
    assert np.abs(spatial.W_p_B[:, 1]).max() < 1e-12
    assert np.abs(spatial.U[:, [1, 3]]).max() < 1e-9  # no roll or yaw torque needed


def test_3d_waypoints_in_the_xz_plane_equal_the_named_trajectory(uam4):
    named = simulate(uam4, "horizontal-line", "pseudoinverse", planar=False, task_axes=(0, 2))
    line = horizontal_line()
    pts = Waypoints(np.asarray(line.points), line.durations, line.ta, name="custom")
    custom = simulate(uam4, pts, "pseudoinverse", planar=False, task_axes=(0, 2))
    np.testing.assert_array_equal(custom.W_p_B, named.W_p_B)


def test_out_of_plane_waypoints_on_a_planar_arm_are_not_tracked(uam4):
    # a planar arm has no joint along y: a y displacement in the task stays an error
    pts = Waypoints(np.array([[0, 0, 0], [0.0, 0.02, 0.0]]), (3.0,), ta=0.5)
    r = simulate(uam4, pts, "pseudoinverse", planar=False, task_axes=(0, 2))
    err_y = np.abs(r.W_p_EE[:, 1] - r.W_p_EE_des[:, 1]).max()
    assert err_y == pytest.approx(0.02, abs=1e-4)
    # asking for y: the y row of its Jacobian is zero: refused before the run
    with pytest.raises(ControllerError, match=r"cannot move its EE along all of xyz.*rank 2 < 3"):
        simulate(uam4, pts, "pseudoinverse", planar=False, task_axes=(0, 1, 2), t_max=0.1)


@pytest.mark.parametrize(
    "text, axes",
    [
        ("xz", (0, 2)),
        ("x,z", (0, 2)),
        ("xyz", (0, 1, 2)),
        ("0,2", (0, 2)),
        ("zx", (0, 2)),
        ("X Y Z", (0, 1, 2)),
    ],
)
def test_task_axes_parser(text, axes):
    assert parse_task_axes(text) == axes


@pytest.mark.parametrize("text", ["xw", "xx", "", "3"])
def test_task_axes_parser_rejects_bad_axes(text):
    with pytest.raises(ParameterError):
        parse_task_axes(text)


def test_cli_3d_flag_matches_the_planar_run(capsys):
    args = ["simulate", "--dof", "3", "--trajectory", "circle", "--t-max", "2", "--json"]
    assert main(args) == 0
    planar = json.loads(capsys.readouterr().out)
    assert main(args + ["--3d", "--task-axes", "xz"]) == 0
    spatial = json.loads(capsys.readouterr().out)
    for key in METRICS:
        assert spatial[key] == pytest.approx(planar[key], rel=1e-6, abs=1e-12)


def test_cli_rejects_conflicting_path_flags(capsys):
    with pytest.raises(SystemExit):
        main(["simulate", "--planar", "--3d"])
    assert "not allowed" in capsys.readouterr().err
