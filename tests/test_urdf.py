"""The generated URDF: committed files are current, parameters read back exactly."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy

from pinuam import PaperParams, ParameterError
from pinuam.cli import main
from pinuam.urdf import (
    GENERATED_HEADER,
    _xml_comment,
    committed_urdf_name,
    planar_uam_robot,
    planar_uam_urdf,
)

REPO = __import__("pathlib").Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("n", [3, 4])
def test_committed_urdf_is_what_the_generator_writes(n):
    committed = (REPO / "urdf" / committed_urdf_name(n)).read_text()
    assert committed == planar_uam_urdf(n_dof=n), "run: pinuam urdf --dof N -o urdf/..."


@pytest.mark.parametrize("n", [3, 4])
def test_generated_angles_do_not_carry_the_cpus_last_digits(n, monkeypatch):
    # yourdfpy writes rpy from arctan2 to 17 digits, whose last ones depend on libm. A libm
    # that is 1 ulp off on every angle must write the same file: the generator rounds them
    text = planar_uam_urdf(n_dof=n)
    assert all(
        len(a.split(".")[1]) <= 12 for r in re.findall(r'rpy="([^"]*)"', text) for a in r.split()
    )
    exact = yourdfpy.urdf.tra.euler_from_matrix
    for direction in (np.inf, -np.inf):
        monkeypatch.setattr(
            yourdfpy.urdf.tra,
            "euler_from_matrix",
            lambda m, *a, d=direction, **k: tuple(np.nextafter(x, d) for x in exact(m, *a, **k)),
        )
        assert planar_uam_urdf(n_dof=n) == text


def test_cli_writes_the_same_file(tmp_path):
    out = tmp_path / "u.urdf"
    assert main(["urdf", "--dof", "3", "-o", str(out)]) == 0
    assert out.read_text() == planar_uam_urdf(n_dof=3)


@pytest.mark.parametrize("n", [2, 3, 4, 7])
def test_pinocchio_reads_back_the_parameters(n):
    p = PaperParams(n_dof=n)
    model = pin.buildModelFromXML(planar_uam_urdf(p), pin.JointModelFreeFlyer())
    assert model.nq == 7 + n and model.nv == 6 + n
    base = model.inertias[1]
    assert base.mass == pytest.approx(p.m_uav)
    np.testing.assert_allclose(base.lever, 0.0)
    np.testing.assert_allclose(np.diag(base.inertia), [p.I_uav_xx, p.I_uav_yy, p.I_uav_zz])
    for j in range(2, 2 + n):
        link = model.inertias[j]
        assert link.mass == pytest.approx(p.m_link)
        np.testing.assert_allclose(link.lever, [0, 0, -p.a_link_cog])
        np.testing.assert_allclose(np.diag(link.inertia), [p.I_link_xx, p.I_link_yy, p.I_link_zz])
        assert model.joints[j].shortname() == "JointModelRY"
    # joint 1 at (x0, 0, z0) in the UAV frame, the others l_link below
    np.testing.assert_allclose(model.jointPlacements[2].translation, [p.x0, 0, p.z0])
    for j in range(3, 2 + n):
        np.testing.assert_allclose(model.jointPlacements[j].translation, [0, 0, -p.l_link])
    ee = model.frames[model.getFrameId("ee")]
    np.testing.assert_allclose(ee.placement.translation, [0, 0, -p.l_link])


def test_overridden_parameters_reach_the_urdf():
    p = PaperParams(n_dof=3, m_link=1.1, l_link=0.2, a_link_cog=0.05, z0=-0.3)
    model = pin.buildModelFromXML(planar_uam_urdf(p), pin.JointModelFreeFlyer())
    assert model.inertias[2].mass == pytest.approx(1.1)
    np.testing.assert_allclose(model.jointPlacements[2].translation, [0, 0, -0.3])
    np.testing.assert_allclose(model.jointPlacements[3].translation, [0, 0, -0.2])


def test_every_inertial_has_a_tensor():
    # yourdfpy turns an Inertial without a tensor into zero inertia silently
    robot = planar_uam_robot(n_dof=3)
    for link in robot.links:
        if link.inertial is not None:
            assert link.inertial.inertia is not None
            assert np.all(np.linalg.eigvalsh(link.inertial.inertia) > 0)


def test_urdf_has_visual_geometry():
    robot = planar_uam_robot(n_dof=3)
    names = {v.name for link in robot.links for v in link.visuals}
    assert {"uav_body", "rotor_1", "link_1_tube", "link_1_motor", "ee_tip"} <= names
    assert sum(n.startswith("rotor_arm") for n in names) == 8
    # and yourdfpy reads the written XML back with the same links
    import io

    back = yourdfpy.URDF.load(io.BytesIO(planar_uam_urdf(n_dof=3).encode()), load_meshes=False)
    assert set(back.link_map) == {link.name for link in robot.links}


@pytest.mark.parametrize(
    "kwargs, word",
    [
        ({"n_dof": 1}, "n_dof"),
        ({"n_dof": 2.5}, "n_dof"),
        ({"m_link": -0.1}, "m_link"),
        ({"m_uav": 0.0}, "m_uav"),
        ({"l_link": 0.0}, "l_link"),
        ({"I_link_yy": -1e-4}, "I_link_yy"),
        ({"a_link_cog": 0.2}, "a_link_cog"),
        ({"I_uav_zz": 5.0}, "triangle"),
    ],
)
def test_bad_parameters_give_one_line_errors(kwargs, word):
    with pytest.raises(ParameterError) as exc:
        PaperParams(**kwargs)
    assert word in str(exc.value) and "\n" not in str(exc.value)


COMMITTED_URDFS = sorted((REPO / "urdf").glob("*.urdf"))


def test_there_are_committed_urdfs():
    assert [p.name for p in COMMITTED_URDFS] == [committed_urdf_name(n) for n in (3, 4)]


@pytest.mark.parametrize("path", COMMITTED_URDFS, ids=lambda p: p.name)
def test_committed_urdf_is_well_formed_xml(path):
    # the standard library's parser is strict about comments: no "--" inside one
    root = ET.parse(path).getroot()
    assert root.tag == "robot" and root.get("name") == path.stem


@pytest.mark.parametrize("n", [2, 3, 4, 5, 7])
def test_generated_urdf_is_well_formed_xml(n):
    text = planar_uam_urdf(n_dof=n)
    root = ET.fromstring(text.encode())  # bytes: the text carries an encoding declaration
    assert root.get("name") == f"uam_planar_{n}dof"
    assert len(root.findall("joint")) == n + 1
    assert text.splitlines()[1] == f"<!-- {GENERATED_HEADER} -->"


def test_header_comment_is_legal_xml():
    assert "--" not in GENERATED_HEADER and not GENERATED_HEADER.endswith("-")
    with pytest.raises(ValueError, match="--"):
        _xml_comment("pinuam urdf --dof N")
    with pytest.raises(ValueError):
        _xml_comment("ends with a dash -")
