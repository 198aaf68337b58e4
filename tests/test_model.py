"""UAM construction, example-robot-data robots, and bad-input errors."""

from __future__ import annotations

import numpy as np
import pytest

from pinuam import UAM, ModelError, ParameterError
from pinuam.cli import main
from pinuam.robots import ROBOTS, package_dirs, robot_urdf_path
from pinuam.urdf import write_planar_uam_urdf


def test_planar_model_knows_its_parts(uam4):
    assert uam4.n_dof == 4 and uam4.is_planar
    assert uam4.base_link == "uav" and uam4.ee_frame == "ee"
    assert [uam4.model.names[j] for j in uam4.arm_joint_ids] == [f"joint_{i}" for i in range(1, 5)]
    assert uam4.m_base == pytest.approx(4.2)
    assert uam4.m_man == pytest.approx(4 * 0.625)
    assert uam4.m_total == pytest.approx(6.7)
    np.testing.assert_allclose(uam4.model.gravity.linear, [0, 0, -9.81])


def test_from_urdf_equals_planar(tmp_path, uam3):
    path = write_planar_uam_urdf(tmp_path / "a.urdf", n_dof=3)
    u = UAM.from_urdf(path, ee_frame="ee", planar=True)
    q = u.configuration([0.1, -0.2, 0.3])
    import pinocchio as pin

    M1 = pin.crba(u.model, u.data, q)
    M2 = pin.crba(uam3.model, uam3.data, q)
    np.testing.assert_allclose(M1, M2)


def test_missing_urdf_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.urdf"):
        UAM.from_urdf(tmp_path / "nope.urdf", ee_frame="ee")


def test_unknown_ee_frame(tmp_path):
    path = write_planar_uam_urdf(tmp_path / "a.urdf", n_dof=3)
    with pytest.raises(ModelError, match="no frame named 'tool0'"):
        UAM.from_urdf(path, ee_frame="tool0")


def test_ee_on_the_base_is_not_an_arm(tmp_path):
    path = write_planar_uam_urdf(tmp_path / "a.urdf", n_dof=3)
    with pytest.raises(ModelError, match="not attached to the base"):
        UAM.from_urdf(path, ee_frame="uav")


def test_branch_off_the_arm_is_refused(tmp_path):
    path = write_planar_uam_urdf(tmp_path / "a.urdf", n_dof=3)
    with pytest.raises(ModelError, match="not on the chain"):
        UAM.from_urdf(path, ee_frame="link_2")


def test_bad_urdf_text(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'/><joint name='j' type='revolute'>")
    with pytest.raises(ModelError, match="cannot load URDF"):
        UAM.from_urdf(path, ee_frame="a")


def test_negative_mass_in_urdf(tmp_path):
    path = write_planar_uam_urdf(tmp_path / "a.urdf", n_dof=3)
    text = path.read_text().replace('<mass value="0.625"/>', '<mass value="-0.625"/>', 1)
    path.write_text(text)
    with pytest.raises(ModelError, match="mass"):
        UAM.from_urdf(path, ee_frame="ee")


def test_n_dof_below_two():
    with pytest.raises(ParameterError, match="n_dof"):
        UAM.planar(1)


def test_unknown_robot_name():
    with pytest.raises(ModelError, match="unknown robot 'spot'.*hextilt_flying_arm_5"):
        UAM.from_example_robot_data("spot")


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_example_robot_data_aerial_manipulators_load(name):
    u = UAM.from_example_robot_data(name)
    assert robot_urdf_path(name).is_file()
    assert 0.5 < u.m_base < 10.0, "a multirotor of a few kg"
    assert 0.05 < u.m_man < u.m_base
    assert u.m_total == pytest.approx(u.m_base + u.m_man)
    assert all(u.model.inertias[j].mass >= 0 for j in range(1, u.model.njoints))
    expected_dof = {"hextilt_flying_arm_5": 5, "borinot_flying_arm_2": 2}[name]
    assert u.n_dof == expected_dof
    # package:// meshes resolve through package_dirs
    geoms = u.visual_model.geometryObjects
    assert len(geoms) > 0
    assert any(g.meshPath.endswith(".dae") for g in geoms)
    for g in geoms:
        if g.meshPath:
            assert not g.meshPath.startswith("package://")
    assert package_dirs()


def test_spec_roundtrip_rebuilds_the_same_model(uam4):
    u = UAM.from_spec(uam4.spec())
    assert u.model.nq == uam4.model.nq and u.ee_frame == uam4.ee_frame
    h = UAM.from_spec(UAM.from_example_robot_data("borinot_flying_arm_2").spec())
    assert h.name == "borinot_flying_arm_2"


def test_info_cli_prints_the_partition(capsys):
    assert main(["info", "--dof", "4"]) == 0
    out = capsys.readouterr().out
    assert "H_b (6x6)" in out and "H_bm (6x4)" in out and "m_T = 6.7000 kg" in out


def test_info_cli_hextilt(capsys):
    assert main(["info", "--robot", "hextilt_flying_arm_5", "--json"]) == 0
    import json

    info = json.loads(capsys.readouterr().out)
    assert info["n_dof"] == 5 and len(info["H_bm"][0]) == 5


def test_cli_reports_bad_input_in_one_line(capsys):
    assert main(["info", "--robot", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pinuam info: error:") and "\n" not in err
