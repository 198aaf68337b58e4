"""Generator of the planar UAM URDF (Table 1) built with yourdfpy's object model.

Frames (all right-handed):

* ``uav``: the base link, origin at the UAV CoG, z up along the thrust, x to the
  right, y along the arm joint axes. Mass ``m_uav``; inertia diagonal.
* ``joint_i`` (revolute about +y): joint 1 at ``(x0, 0, z0)`` in ``uav``; joint
  ``i+1`` at ``(0, 0, -l_link)`` in ``link_i``. At ``q = 0`` the arm hangs straight
  down (-z). A positive ``q_i`` turns link ``i`` about +y, i.e. its tip toward -x.
* ``link_i``: frame at joint i; CoG at ``(0, 0, -a_link_cog)``.
* ``ee``: a massless link fixed at the tip of ``link_n``, ``(0, 0, -l_link)``.

The UAM is meant to be loaded with a ``JointModelFreeFlyer`` root (see
:class:`pinuam.model.UAM`); the URDF itself has no floating joint.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yourdfpy
from lxml import etree

from .fileio import write_text_atomic
from .params import PaperParams

#: Folder of the committed URDFs, relative to the repository root.
URDF_DIR_NAME = "urdf"

_UAV_BODY = (0.36, 0.36, 0.08)  # box [m]
_ROTOR_ARM_LENGTH = 0.5  # [m] from the centre
_ROTOR_RADIUS = 0.17  # [m]
_LINK_RADIUS = 0.015  # [m]
_MOTOR_RADIUS = 0.03  # [m]


def _origin(xyz=(0.0, 0.0, 0.0), rpy=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Homogeneous 4x4 transform from a translation [m] and roll-pitch-yaw [rad]."""
    cr, sr = np.cos(rpy[0]), np.sin(rpy[0])
    cp, sp = np.cos(rpy[1]), np.sin(rpy[1])
    cy, sy = np.cos(rpy[2]), np.sin(rpy[2])
    R = np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = xyz
    # rounding removes 1e-17 noise so that the written file is stable across platforms
    return np.round(T, 12) + 0.0


def _material(name: str, rgba) -> yourdfpy.Material:
    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.asarray(rgba, float)))


def _inertial(mass: float, com, ixx: float, iyy: float, izz: float) -> yourdfpy.Inertial:
    # yourdfpy turns an Inertial without a tensor into zero inertia: always give it.
    return yourdfpy.Inertial(
        origin=_origin(com), mass=float(mass), inertia=np.diag([ixx, iyy, izz]).astype(float)
    )


def _uav_visuals() -> list[yourdfpy.Visual]:
    body = yourdfpy.Material(name="uav_grey")
    visuals = [
        yourdfpy.Visual(
            name="uav_body",
            origin=_origin(),
            geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=np.array(_UAV_BODY))),
            material=body,
        )
    ]
    for k in range(8):  # octocopter (DJI S1000): 8 rotor arms and rotor discs
        yaw = np.pi / 8 + k * np.pi / 4
        c, s = np.cos(yaw), np.sin(yaw)
        visuals.append(
            yourdfpy.Visual(
                name=f"rotor_arm_{k + 1}",
                origin=_origin(
                    (0.5 * _ROTOR_ARM_LENGTH * c, 0.5 * _ROTOR_ARM_LENGTH * s, 0.0),
                    (0.0, np.pi / 2, yaw),
                ),
                geometry=yourdfpy.Geometry(
                    cylinder=yourdfpy.Cylinder(radius=0.012, length=_ROTOR_ARM_LENGTH)
                ),
                material=body,
            )
        )
        visuals.append(
            yourdfpy.Visual(
                name=f"rotor_{k + 1}",
                origin=_origin((_ROTOR_ARM_LENGTH * c, _ROTOR_ARM_LENGTH * s, 0.03)),
                geometry=yourdfpy.Geometry(
                    cylinder=yourdfpy.Cylinder(radius=_ROTOR_RADIUS, length=0.005)
                ),
                material=yourdfpy.Material(name="rotor_blue"),
            )
        )
    return visuals


def _link_visuals(i: int, p: PaperParams) -> list[yourdfpy.Visual]:
    return [
        yourdfpy.Visual(
            name=f"link_{i}_tube",
            origin=_origin((0.0, 0.0, -0.5 * p.l_link)),
            geometry=yourdfpy.Geometry(
                cylinder=yourdfpy.Cylinder(radius=_LINK_RADIUS, length=p.l_link)
            ),
            material=yourdfpy.Material(name="link_blue"),
        ),
        yourdfpy.Visual(
            name=f"link_{i}_motor",
            origin=_origin(),
            geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=_MOTOR_RADIUS)),
            material=yourdfpy.Material(name="motor_black"),
        ),
    ]


def planar_uam_robot(params: PaperParams | None = None, n_dof: int | None = None) -> yourdfpy.Robot:
    """Build the planar UAM of Table 1 as a yourdfpy :class:`~yourdfpy.Robot`.

    Args:
        params: Model parameters; defaults to :class:`PaperParams` (Table 1).
        n_dof: Overrides ``params.n_dof`` when given.

    Returns:
        The robot description: links ``uav, link_1..link_n, ee``, joints
        ``joint_1..joint_n`` (revolute, axis +y) and ``ee_joint`` (fixed).
    """
    p = params or PaperParams()
    if n_dof is not None:
        p = p.with_(n_dof=n_dof)
    materials = [
        _material("uav_grey", (0.55, 0.57, 0.6, 1.0)),
        _material("rotor_blue", (0.35, 0.55, 0.85, 0.6)),
        _material("link_blue", (0.15, 0.35, 0.85, 1.0)),
        _material("motor_black", (0.08, 0.08, 0.08, 1.0)),
        _material("ee_red", (0.9, 0.1, 0.1, 1.0)),
    ]
    links = [
        yourdfpy.Link(
            name="uav",
            inertial=_inertial(p.m_uav, (0, 0, 0), p.I_uav_xx, p.I_uav_yy, p.I_uav_zz),
            visuals=_uav_visuals(),
        )
    ]
    joints = []
    limit = yourdfpy.Limit(
        effort=100.0, velocity=p.joint_velocity_limit, lower=-p.joint_limit, upper=p.joint_limit
    )
    for i in range(1, p.n_dof + 1):
        links.append(
            yourdfpy.Link(
                name=f"link_{i}",
                inertial=_inertial(
                    p.m_link, (0, 0, -p.a_link_cog), p.I_link_xx, p.I_link_yy, p.I_link_zz
                ),
                visuals=_link_visuals(i, p),
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=f"joint_{i}",
                type="revolute",
                parent="uav" if i == 1 else f"link_{i - 1}",
                child=f"link_{i}",
                origin=_origin((p.x0, 0.0, p.z0) if i == 1 else (0.0, 0.0, -p.l_link)),
                axis=np.array([0.0, 1.0, 0.0]),
                limit=limit,
            )
        )
    links.append(
        yourdfpy.Link(
            name="ee",
            visuals=[
                yourdfpy.Visual(
                    name="ee_tip",
                    origin=_origin(),
                    geometry=yourdfpy.Geometry(sphere=yourdfpy.Sphere(radius=0.02)),
                    material=yourdfpy.Material(name="ee_red"),
                )
            ],
        )
    )
    joints.append(
        yourdfpy.Joint(
            name="ee_joint",
            type="fixed",
            parent=f"link_{p.n_dof}",
            child="ee",
            origin=_origin((0.0, 0.0, -p.l_link)),
        )
    )
    return yourdfpy.Robot(
        name=f"uam_planar_{p.n_dof}dof", links=links, joints=joints, materials=materials
    )


def planar_uam_urdf(params: PaperParams | None = None, n_dof: int | None = None) -> str:
    """The planar UAM URDF as an XML string (see :func:`planar_uam_robot`)."""
    robot = planar_uam_robot(params, n_dof)
    urdf = yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)
    # yourdfpy 0.0.60's write_xml_string drops its keyword arguments: serialise the tree here
    text = etree.tostring(
        urdf.write_xml(), pretty_print=True, xml_declaration=True, encoding="UTF-8"
    ).decode()
    header = "<!-- generated by pinuam.urdf (pinuam urdf --dof N); do not edit by hand -->\n"
    first, rest = text.split("\n", 1)
    return first + "\n" + header + rest


def committed_urdf_name(n_dof: int) -> str:
    """File name of the committed URDF for ``n_dof`` joints, e.g. ``uam_planar_3dof.urdf``."""
    return f"uam_planar_{n_dof}dof.urdf"


def write_planar_uam_urdf(
    path: str | Path, params: PaperParams | None = None, n_dof: int | None = None
) -> Path:
    """Write the planar UAM URDF to ``path`` atomically and return the path."""
    return write_text_atomic(path, planar_uam_urdf(params, n_dof))
