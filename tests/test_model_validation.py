"""Model validation at load (:mod:`pinuam.validation`): each rule, on every way a model is made."""

from __future__ import annotations

import math
import re

import numpy as np
import pinocchio as pin
import pytest

from pinuam import UAM, ModelError
from pinuam.cli import main
from pinuam.compose import ARMS, compose_urdf
from pinuam.model import ModelKind, ModelSpec
from pinuam.robots import ROBOTS, robots_dir
from pinuam.urdf import planar_uam_urdf
from pinuam.validation import TRIANGLE_RTOL, validate_urdf

DOWN = ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0))


def _planar(n: int = 4) -> str:
    return planar_uam_urdf(n_dof=n)


def _load(tmp_path, text: str | bytes, ee: str = "ee") -> UAM:
    path = tmp_path / "m.urdf"
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text)
    return UAM.from_urdf(path, ee)


def _inertia(text: str, link: str, **values: float) -> str:
    """``text`` with the inertia components of ``link`` replaced."""
    head, rest = text.split(f'<link name="{link}">', 1)
    body, tail = rest.split("</link>", 1)
    for key, value in values.items():
        body = re.sub(rf'{key}="[^"]*"', f'{key}="{float(value)!r}"', body)
    return f'{head}<link name="{link}">{body}</link>{tail}'


# ---------------------------------------------------------------------- the cases
@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "abc", "", "1e400", "1_0"])
def test_unreadable_mass_is_refused_not_dropped(tmp_path, bad):
    """urdfdom drops such an <inertial>: the arm weighed 1.875 kg instead of 2.5, exit 0."""
    text = _planar().replace('<mass value="0.625"/>', f'<mass value="{bad}"/>', 1)
    with pytest.raises(ModelError, match=r"link 'link_1' mass = .* is not (finite|a number)"):
        _load(tmp_path, text)


def test_cli_info_refuses_the_nan_mass_with_exit_2(tmp_path, capsys):
    path = tmp_path / "nan.urdf"
    path.write_text(_planar().replace('<mass value="0.625"/>', '<mass value="nan"/>', 1))
    assert main(["info", "--urdf", str(path), "--ee", "ee"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "link 'link_1' mass = 'nan' is not finite" in err


def test_a_binary_file_is_a_model_error_not_unicode_decode_error(tmp_path):
    with pytest.raises(ModelError, match=r"not UTF-8 text \(byte 0xff at offset 0\)"):
        _load(tmp_path, b"\xff\xfe\x00binary")


def test_a_fixed_base_arm_is_not_a_uam(tmp_path):
    text = _planar().replace('"uav"', '"world"')
    with pytest.raises(ModelError, match="root link 'world' is the ground of a fixed-base arm"):
        _load(tmp_path, text)


def test_urdfdoms_own_errors_fail_the_load(tmp_path):
    """A visual urdfdom cannot read (pinuam does not check visuals) fails with its message."""
    text = _planar().replace('radius="0.02"', 'radius="0.0x2"', 1)
    with pytest.raises(ModelError, match=r"radius \[0.0x2\] is not a valid float"):
        _load(tmp_path, text)


# ---------------------------------------------------------------------- the rules
def test_non_positive_definite_inertia_is_refused(tmp_path):
    text = _inertia(_planar(), "link_2", ixy=0.01)  # |ixy| > sqrt(ixx iyy)
    with pytest.raises(ModelError, match="link 'link_2' inertia is not positive-definite"):
        _load(tmp_path, text)


def test_triangle_inequality_is_checked_on_principal_moments(tmp_path):
    # a plate at equality (izz = ixx + iyy) is a rigid body; 1 % beyond is not
    at = _inertia(_planar(), "link_1", ixx=0.001, iyy=0.002, izz=0.003)
    assert _load(tmp_path, at).n_dof == 4
    beyond = _inertia(_planar(), "link_1", ixx=0.001, iyy=0.002, izz=0.00303)
    with pytest.raises(ModelError, match="link 'link_1' inertia breaks the triangle inequality"):
        _load(tmp_path, beyond)
    # rotated off the axes (ixy != 0): still the principal moments that count
    c, s = math.cos(0.4), math.sin(0.4)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    inertia = R @ np.diag([0.001, 0.002, 0.0031]) @ R.T
    rotated = _inertia(
        _planar(), "link_1", ixx=inertia[0, 0], iyy=inertia[1, 1], ixy=inertia[0, 1], izz=0.0031
    )
    with pytest.raises(ModelError, match="triangle inequality"):
        _load(tmp_path, rotated)
    assert 0 < TRIANGLE_RTOL < 1e-3


def test_massless_links_written_explicitly_are_accepted(tmp_path):
    """mass 0 with a zero tensor is a frame link (real robots write it); with a tensor it is not."""
    zero = '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>'
    text = _planar().replace('<link name="ee">', f'<link name="ee">{zero}</inertial>')
    assert _load(tmp_path, text).m_total == pytest.approx(UAM.planar(4).m_total)
    with pytest.raises(ModelError, match="link 'link_1' has mass 0 but inertia"):
        _load(tmp_path, _planar().replace('<mass value="0.625"/>', '<mass value="0"/>', 1))


def test_bad_origins_and_axes_are_refused(tmp_path):
    text = _planar()
    cases = [
        (text.replace('xyz="0.0 0.0 -0.13"', 'xyz="0.0 nan -0.13"', 1), "origin xyz = 'nan'"),
        (text.replace('<origin xyz="0.0 0.0 -0.13"', '<origin xyz="0.0 -0.13"', 1), "3 numbers"),
        (text.replace('<axis xyz="0.0 1.0 0.0"/>', '<axis xyz="0 0 0"/>', 1), "axis"),
    ]
    for bad, match in cases:
        with pytest.raises(ModelError, match=match):
            _load(tmp_path, bad)


def test_joint_limits_need_lower_below_upper(tmp_path):
    swapped = re.sub(r'lower="(.*?)" upper="(.*?)"', r'lower="\2" upper="\1"', _planar(), count=1)
    with pytest.raises(ModelError, match=r"joint 'joint_1' limits lower = 6.28\d* >= upper"):
        _load(tmp_path, swapped)
    none = re.sub(r' lower="[^"]*" upper="[^"]*"', "", _planar(), count=1)
    with pytest.raises(ModelError, match="a missing bound reads as 0"):
        _load(tmp_path, none)


def test_a_base_without_rotational_inertia_is_refused(tmp_path):
    """A point-mass base is valid URDF but cannot be a free flyer's body."""
    text = _inertia(_planar(), "uav", ixx=0.0, iyy=0.0, izz=0.0)
    with pytest.raises(ModelError, match="base body's inertia is not positive-definite"):
        _load(tmp_path, text)


# ---------------------------------------------------------------------- every way a model is made
def test_a_model_spec_with_a_bad_urdf_is_refused():
    text = _planar().replace('<mass value="0.625"/>', '<mass value="nan"/>', 1)
    spec = ModelSpec(kind=ModelKind.URDF, name="bad", ee_frame="ee", urdf_text=text)
    with pytest.raises(ModelError, match="link 'link_1' mass"):
        spec.build()


def test_compose_validates_its_parts_and_keeps_fixed_base_arms(tmp_path):
    arm = (robots_dir() / ARMS["ur5"].urdf).read_text()
    assert '<link name="world"' in arm
    assert UAM.compose("box", "ur5", DOWN).n_dof == 6  # the arm's world is its mount
    bad = arm.replace('<mass value="3.7"/>', '<mass value="abc"/>', 1)
    assert bad != arm
    with pytest.raises(ModelError, match="cannot load URDF arm: link 'shoulder_link' mass"):
        compose_urdf(planar_uam_urdf(n_dof=2), bad, DOWN, "tool0")
    path = tmp_path / "arm.urdf"
    path.write_bytes(b"\x89PNG\r\n")
    with pytest.raises(ModelError, match="not UTF-8"):
        UAM.compose("box", path, DOWN, ee_frame="x")


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_example_robot_data_robots_pass_validation(name):
    path = robots_dir() / ROBOTS[name].urdf
    validate_urdf(path.read_text(), name)
    assert UAM.from_example_robot_data(name).m_total > 0


@pytest.mark.parametrize("arm", sorted(ARMS))
def test_every_composable_arm_passes_validation(arm):
    validate_urdf((robots_dir() / ARMS[arm].urdf).read_text(), arm, free_root=False)


def test_the_constructor_refuses_a_non_finite_pinocchio_inertia():
    """A model built outside pinuam (no URDF check) is still checked body by body."""
    text = _planar(2)
    model = pin.buildModelFromXML(text, pin.JointModelFreeFlyer())
    model.inertias[2] = pin.Inertia(0.625, np.array([0.0, 0.0, np.nan]), np.eye(3) * 1e-3)
    with pytest.raises(ModelError, match="body of joint 'joint_1' has a non-finite inertia"):
        UAM(model, text, "ee")
