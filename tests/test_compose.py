"""Composing a UAM from a multirotor base and an example-robot-data arm."""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

import pinuam
from pinuam.compose import ARMS, BASES, box_base_urdf, compose_urdf, mass_budget
from pinuam.errors import ModelError, ParameterError
from pinuam.robots import robots_dir

compose = pinuam.UAM.compose

#: 0.1 m below the base, the arm's z axis pointing down
DOWN = ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0))
DOWN_SE3 = pin.SE3(pin.rpy.rpyToMatrix(math.pi, 0.0, 0.0), np.array([0.0, 0.0, -0.1]))


def _urdf_mass(path) -> float:
    root = ET.parse(path).getroot()
    return sum(float(m.get("value")) for m in root.findall("link/inertial/mass"))


@pytest.fixture(scope="module")
def iris_so101() -> pinuam.UAM:
    return compose("iris", "so101", DOWN)


def test_compose_so101_under_iris(iris_so101):
    uam = iris_so101
    assert isinstance(uam, pinuam.UAM)
    assert uam.model.joints[1].shortname() == "JointModelFreeFlyer"
    assert uam.n_dof == 5  # the jaw joint "gripper" is locked
    assert uam.ee_frame == "arm_gripper_frame_link"
    assert uam.base_link == "iris__base_link"
    assert [uam.model.names[j] for j in uam.arm_joint_ids] == [
        "arm_shoulder_pan",
        "arm_shoulder_lift",
        "arm_elbow_flex",
        "arm_wrist_flex",
        "arm_wrist_roll",
    ]
    m_sum = _urdf_mass(robots_dir() / BASES["iris"]) + _urdf_mass(robots_dir() / ARMS["so101"].urdf)
    assert uam.m_total == pytest.approx(m_sum, rel=1e-14)
    assert uam.m_total == pytest.approx(sum(i.mass for i in uam.model.inertias), rel=1e-14)


def test_mount_places_the_arm_root(iris_so101):
    uam = iris_so101
    q = pin.neutral(uam.model)
    pin.framesForwardKinematics(uam.model, uam.data, q)
    oMroot = uam.data.oMf[uam.model.getFrameId("arm_base_link")]
    assert oMroot.isApprox(DOWN_SE3, 1e-12)
    assert compose("iris", "so101", DOWN_SE3).urdf_text == uam.urdf_text


def test_composed_uam_simulates(iris_so101):
    res = pinuam.simulate(
        iris_so101, "horizontal-line", "pseudoinverse", t_max=0.5, task_axes=(0, 1, 2)
    )
    assert res.stop_reason == "time_cap"


def test_spec_round_trip(iris_so101):
    rebuilt = pinuam.UAM.from_spec(iris_so101.spec().to_dict())
    assert rebuilt.urdf_text == iris_so101.urdf_text
    assert rebuilt.n_dof == iris_so101.n_dof
    assert rebuilt.m_total == iris_so101.m_total


@pytest.mark.parametrize(
    ("arm", "n_dof"),
    [("so100", 5), ("so_arm100", 5), ("panda", 7), ("ur5", 6), ("z1", 6), ("kinova", 6)],
)
def test_other_arms_compose(arm, n_dof):
    uam = compose("box", arm, DOWN)
    assert uam.n_dof == n_dof
    base = _urdf_mass_text(box_base_urdf())
    assert uam.m_total == pytest.approx(base + _urdf_mass(robots_dir() / ARMS[arm].urdf))


def _urdf_mass_text(text: str) -> float:
    root = ET.fromstring(text)
    return sum(float(m.get("value")) for m in root.findall("link/inertial/mass"))


def test_locked_joints_are_reported():
    base = box_base_urdf()
    arm = (robots_dir() / ARMS["panda"].urdf).read_text()
    merged = compose_urdf(base, arm, DOWN, "panda_hand_tcp")
    assert merged.locked == ("arm_panda_finger_joint1", "arm_panda_finger_joint2")
    assert merged.ee_frame == "arm_panda_hand_tcp"
    assert merged.arm_root == "arm_panda_link0" and merged.base_root == "uav_base"


def test_box_base_inertia():
    model = pin.buildModelFromXML(box_base_urdf(2.0, (0.3, 0.2, 0.1)))
    inertia = model.inertias[0] if model.njoints == 1 else model.inertias[1]
    assert inertia.mass == 2.0
    expected = np.diag([2.0 * (0.04 + 0.01), 2.0 * (0.09 + 0.01), 2.0 * (0.09 + 0.04)]) / 12
    np.testing.assert_allclose(inertia.inertia, expected, rtol=1e-15)


def _append_model_reference() -> pin.Model:
    """The same UAM through Pinocchio's appendModel, the jaw locked by buildReducedModel."""
    base = pin.buildModelFromUrdf(str(robots_dir() / BASES["iris"]), pin.JointModelFreeFlyer())
    arm = pin.buildModelFromUrdf(str(robots_dir() / ARMS["so101"].urdf))
    arm = pin.buildReducedModel(arm, [arm.getJointId("gripper")], pin.neutral(arm))
    frame = base.getFrameId("iris__base_link", pin.FrameType.BODY)
    return pin.appendModel(base, arm, frame, DOWN_SE3)


def test_append_model_cross_check(iris_so101):
    ref, uam = _append_model_reference(), iris_so101
    model = uam.model
    assert ref.nq == model.nq and ref.nv == model.nv
    assert [f"arm_{n}" for n in ref.names[2:]] == list(model.names[2:])
    for i in range(ref.njoints):
        assert ref.inertias[i].isApprox(model.inertias[i], 1e-12), ref.names[i]
    ref_data = ref.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
        q[7:] = rng.uniform(-np.pi, np.pi, size=model.nq - 7)
        M, M_ref = pin.crba(model, uam.data, q), pin.crba(ref, ref_data, q)
        np.testing.assert_allclose(np.triu(M)[:6, :6], np.triu(M_ref)[:6, :6], atol=1e-12)
        np.testing.assert_allclose(np.triu(M), np.triu(M_ref), atol=1e-12)
        pin.framesForwardKinematics(model, uam.data, q)
        pin.framesForwardKinematics(ref, ref_data, q)
        for fid, frame in enumerate(ref.frames):
            if frame.name == "universe":
                continue
            name = frame.name if model.existFrame(frame.name) else f"arm_{frame.name}"
            oMf = uam.data.oMf[model.getFrameId(name, frame.type)]
            assert oMf.isApprox(ref_data.oMf[fid], 1e-12), name


def test_mass_budget(iris_so101):
    weight = iris_so101.m_total * 9.81
    assert mass_budget(iris_so101, 2.0 * weight) == pytest.approx(2.0)
    with pytest.raises(ParameterError, match="thrust-to-weight 1.200 < 1.5"):
        mass_budget(iris_so101, 1.2 * weight)
    assert mass_budget(iris_so101, 1.2 * weight, min_ratio=1.1) == pytest.approx(1.2)
    with pytest.raises(ParameterError, match="max_total_thrust_N"):
        mass_budget(iris_so101, -1.0)


ARM_TWO_ROOTS = """<robot name="bad">
  <link name="a"/><link name="b"/><link name="c"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>"""


@pytest.mark.parametrize(
    ("arm_text", "match"),
    [
        (ARM_TWO_ROOTS, "one root link to mount, found 2: a, c"),
        ('<robot name="empty"/>', "no links, nothing to mount"),
        ("<robot", "not a URDF"),
        ("<sdf/>", "expected <robot>"),
    ],
)
def test_bad_arm_urdf(tmp_path, arm_text, match):
    path = tmp_path / "arm.urdf"
    path.write_text(arm_text)
    with pytest.raises(ModelError, match=match) as err:
        compose("box", path, DOWN, ee_frame="b")
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"arm": "nope"}, "unknown arm 'nope'"),
        ({"base": "nope"}, "unknown base 'nope'"),
        ({"arm": "/no/such/arm.urdf", "ee_frame": "x"}, "arm URDF not found"),
        ({"mount": "down"}, "mount must be"),
        ({"mount": ((0, 0), (0, 0, 0))}, "finite 3-vectors"),
        ({"mount": ((0, 0, math.nan), (0, 0, 0))}, "finite 3-vectors"),
        ({"mount": pin.SE3(2.0 * np.eye(3), np.zeros(3))}, "not a rigid transform"),
        ({"ee_frame": "hand"}, "no link or joint 'hand'"),
    ],
)
def test_bad_input(kwargs, match):
    args = {"base": "box", "arm": "so101", "mount": DOWN, **kwargs}
    with pytest.raises(ModelError, match=match) as err:
        compose(args.pop("base"), args.pop("arm"), args.pop("mount"), **args)
    assert "\n" not in str(err.value)


def test_arm_path_needs_ee_frame(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text((robots_dir() / ARMS["so101"].urdf).read_text())
    with pytest.raises(ModelError, match="give ee_frame"):
        compose("box", path, DOWN)
    uam = compose("box", path, DOWN, ee_frame="gripper_frame_link", name="mine")
    assert uam.name == "mine" and uam.n_dof == 5


def test_compose_checks_the_mass_budget():
    with pytest.raises(ParameterError, match="thrust-to-weight"):
        pinuam.UAM.compose("iris", "so101", DOWN, max_thrust_N=25.0)
    assert pinuam.UAM.compose("iris", "so101", DOWN, max_thrust_N=60.0).n_dof == 5
