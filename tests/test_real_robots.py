"""The example-robot-data aerial manipulators: specs, postures, controllers, bad input."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam import UAM, ControllerError, ModelError, simulate
from pinuam.cli import main
from pinuam.kinematics import BodyKinematics
from pinuam.params import PaperParams
from pinuam.posture import MIN_INVERSE_CONDITION, balanced_posture
from pinuam.robots import ROBOTS, robot_spec, robot_urdf_path, spec_of
from pinuam.trajectories import Waypoints
from pinuam.urdf import write_planar_uam_urdf


@pytest.fixture(scope="module")
def hextilt():
    return UAM.from_example_robot_data("hextilt_flying_arm_5")


@pytest.fixture(scope="module")
def borinot():
    return UAM.from_example_robot_data("borinot_flying_arm_2")


def joint_axes_in_B(uam):
    """Axis of each arm joint in the body frame at q_arm = 0 (unit vectors, n x 3)."""
    data = uam.model.createData()
    pin.computeJointJacobians(uam.model, data, uam.configuration(np.zeros(uam.n_dof)))
    axes = []
    for j in uam.arm_joint_ids:
        J = pin.getJointJacobian(uam.model, data, j, pin.LOCAL_WORLD_ALIGNED)
        w = J[3:, uam.model.joints[j].idx_v]
        axes.append(w / np.linalg.norm(w))
    return np.array(axes)


def test_unknown_robot_is_a_clear_error(capsys):
    with pytest.raises(ModelError, match="unknown robot 'hexa'.*borinot_flying_arm_2"):
        UAM.from_example_robot_data("hexa")
    assert main(["simulate", "--robot", "hexa"]) == 2
    err = capsys.readouterr().err
    assert "unknown robot 'hexa'" in err and len(err.strip().splitlines()) == 1


def test_task_axes_follow_the_joint_axes(hextilt, borinot):
    # borinot: both joints turn about y_B -> a planar arm in xz, 2 joints for (x, z)
    ax = joint_axes_in_B(borinot)
    assert np.allclose(np.abs(ax[:, 1]), 1.0, atol=1e-5)
    assert robot_spec("borinot_flying_arm_2").task_axes == (0, 2)
    # hextilt: joints 1-3 about y_B, joint 4 about the forearm (x_B), joint 5 along it (z_B)
    ax = joint_axes_in_B(hextilt)
    assert np.allclose(np.abs(ax[:3, 1]), 1.0, atol=1e-5)
    assert abs(ax[3, 0]) == pytest.approx(1.0, abs=1e-5)
    assert abs(ax[4, 2]) == pytest.approx(1.0, abs=1e-5)
    assert robot_spec("hextilt_flying_arm_5").task_axes == (0, 1, 2)
    assert spec_of(hextilt).name == "hextilt_flying_arm_5" and spec_of(UAM.planar(3)) is None


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_balanced_posture_follows_the_paper(name):
    uam = UAM.from_example_robot_data(name)
    spec = robot_spec(name)
    q = balanced_posture(uam)
    f = BodyKinematics(uam).frame(q)
    p_ee, J_ee, p_G = f.B_r_EE, f.B_J_full[:3, 6:], f.B_p_G
    assert abs(p_G[0]) < 1e-10  # arm CoG under the UAV CoG (eq. 14)
    assert np.all(q > uam.q_lower + 0.3) and np.all(q < uam.q_upper - 0.3)  # limit margin
    sv = np.linalg.svd(J_ee[list(spec.task_axes)], compute_uv=False)
    assert sv[-1] / sv[0] > MIN_INVERSE_CONDITION  # non-singular for its task
    assert p_ee[2] < -0.25  # the EE well below the UAV body
    if name.startswith("hextilt"):
        assert p_G[1] == pytest.approx(0.0079, abs=2e-4)  # mounting offset, not removable
        assert abs(q[3]) < 1e-6 and abs(q[4]) < 1e-6  # the wrist straight
    else:
        assert p_G[1] == pytest.approx(-0.061, abs=1e-3)
        assert abs(p_ee[0]) < 1e-3  # EE under the UAV CoG


def test_the_y_balance_of_the_hextilt_is_out_of_reach():
    """Loaded as a plain URDF (no spec), the y condition is dropped for x alone."""
    path = robot_urdf_path("hextilt_flying_arm_5")
    uam = UAM.from_urdf(path, "flying_arm_5__gripper")
    assert spec_of(uam) is None
    with pytest.raises(ModelError, match="no initial posture|joint limits"):
        balanced_posture(uam, cog_axes=(0, 1))
    q = balanced_posture(uam)
    p_G = BodyKinematics(uam).frame(q).B_p_G
    assert abs(p_G[0]) < 1e-10 and abs(p_G[1]) > 1e-3
    assert np.all(q > uam.q_lower) and np.all(q < uam.q_upper)


def test_arms_not_redundant_for_the_task_are_refused(borinot, tmp_path, capsys):
    with pytest.raises(ControllerError, match="needs a redundant arm"):
        simulate(borinot, "horizontal-line", "nullspace", task_axes=(0, 2))
    with pytest.raises(ControllerError, match="cannot track a 3-D"):
        simulate(borinot, "horizontal-line", "pseudoinverse", task_axes=(0, 1, 2))
    assert main(["simulate", "--robot", "borinot_flying_arm_2", "--controller", "nullspace"]) == 2
    err = capsys.readouterr().err
    assert "not redundant for the 2-D task (xz)" in err and "generalized-jacobian" in err
    # any URDF: a generated 2-DOF arm loaded from a file
    path = write_planar_uam_urdf(tmp_path / "arm2.urdf", PaperParams(n_dof=2))
    arm2 = UAM.from_urdf(path, "ee", planar=True)
    with pytest.raises(ControllerError, match="needs a redundant arm"):
        simulate(arm2, "circle", "generalized-jacobian-nullspace", q0=[0.6, -1.2])


@pytest.mark.parametrize("controller", ["pseudoinverse", "generalized-jacobian"])
def test_borinot_tracks_in_its_plane(borinot, controller):
    r = simulate(borinot, "horizontal-line", controller, task_axes=(0, 2), t_max=2.0)
    assert r.stop_reason == "time_cap"
    err_xz = np.abs(r.W_p_EE - r.W_p_EE_des)[:, [0, 2]].max()
    assert err_xz < 1e-3


def test_hextilt_null_space_lowers_the_base_displacement_on_a_3d_line(hextilt):
    """A 3D line there and back: the CoG objective reduces the horizontal UAV motion the arm
    causes (measured against a hover from the same posture, which removes any drift)."""
    pts = np.array([[0, 0, 0], [0.06, 0.03, -0.02], [0, 0, 0]])
    line = Waypoints(pts, (2.0, 2.0), ta=0.5, name="line-3d")
    hover = Waypoints(np.zeros((2, 3)), (4.0,), ta=0.5, name="hover")
    dt = robot_spec("hextilt_flying_arm_5").dt
    h = simulate(hextilt, hover, "pseudoinverse", dt=dt)

    def arm_induced(r):
        d = r.W_p_B[:, :2] - h.W_p_B[: len(r.t), :2]
        return float(np.hypot(d[:, 0], d[:, 1]).max())

    pinv = simulate(hextilt, line, "pseudoinverse", dt=dt)
    null = simulate(hextilt, line, "nullspace", dt=dt)
    for r in (pinv, null):
        assert r.stop_reason == "completed" and r.metrics().as_dict()["max_ee_error_m"] < 1e-3
        assert np.ptp(r.W_p_EE[:, 1]) == pytest.approx(0.03, abs=1e-3)  # it moved along y
    assert arm_induced(null) < 0.6 * arm_induced(pinv)


@pytest.mark.parametrize(
    "controller",
    ["pseudoinverse", "nullspace", "generalized-jacobian", "generalized-jacobian-nullspace"],
)
def test_hextilt_runs_from_the_cli(controller, capsys):
    args = [
        "simulate",
        "--robot",
        "hextilt_flying_arm_5",
        "--trajectory",
        "horizontal-line",
        "--controller",
        controller,
        "--json",
        "--t-max",
        "0.5",
    ]
    assert main(args) == 0
    m = json.loads(capsys.readouterr().out)
    assert m["stop_reason"] == "time_cap" and m["max_ee_error_m"] < 1e-3


def test_robot_time_step_is_the_library_default():
    from pinuam.sim import default_dt

    hextilt = UAM.from_example_robot_data("hextilt_flying_arm_5")
    assert default_dt(hextilt) == 5e-4
    assert default_dt(UAM.planar(3)) == 2e-3
    r = pinuam.simulate(hextilt, "horizontal-line", "nullspace", t_max=0.01)
    assert r.meta.dt == 5e-4 and r.n_steps == 20


def test_planar_flag_on_a_3d_robot_keeps_its_roll_loop():
    # the borinot's arm CoG is 61 mm off the xz plane: the roll loop must stay on
    borinot = UAM.from_example_robot_data("borinot_flying_arm_2")
    r = pinuam.simulate(borinot, "horizontal-line", "pseudoinverse", planar=True)
    assert r.stop_reason == "completed"
    R = r.W_R_B
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    assert np.abs(roll).max() < 0.01


def test_planar_arm_from_a_urdf_file(tmp_path):
    from pinuam.urdf import write_planar_uam_urdf

    path = write_planar_uam_urdf(tmp_path / "u3.urdf", n_dof=3)
    uam = UAM.from_urdf(path, ee_frame="ee")  # loaded as a 3D robot
    r = pinuam.simulate(uam, "horizontal-line", "nullspace", planar=True, t_max=2.0)
    assert r.stop_reason == "time_cap"
    assert abs(r.B_p_G[0, 0]) < 1e-9  # balanced start found for the (x, z) task


def test_workspace_and_view_take_a_robot(tmp_path, capsys):
    assert (
        main(
            [
                "workspace",
                "--robot",
                "hextilt_flying_arm_5",
                "--rays",
                "4",
                "--workers",
                "1",
                "--t-cap",
                "0.5",
                "--no-progress",
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["rays"] == 4 and out["robot"] == "hextilt_flying_arm_5"
    assert sum(out["stop_counts"].values()) == 4
    html = tmp_path / "borinot.html"
    assert (
        main(
            [
                "view",
                "--robot",
                "borinot_flying_arm_2",
                "--controller",
                "pseudoinverse",
                "--trajectory",
                "horizontal-line",
                "--t-max",
                "0.5",
                "--strobe",
                "2",
                "--html",
                str(html),
            ]
        )
        == 0
    )
    assert html.stat().st_size > 500_000  # three.js inlined + the robot's meshes
