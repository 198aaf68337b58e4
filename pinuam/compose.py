"""Compose an aerial manipulator from parts: a multirotor base and a serial arm.

:func:`compose` merges two URDF trees at the XML level: the arm's root link is
attached to the base's root link by a fixed joint at ``mount`` (the arm root
placement in the base frame B), every arm name (links, joints, materials) gets a
prefix so that nothing clashes, and the merged text is parsed with a
``JointModelFreeFlyer`` root. The result is a :class:`~pinuam.model.UAM` that keeps
the merged URDF text, so worker processes rebuild it like any URDF model.

Parts:

* The arm is an example-robot-data name of :data:`ARMS` (``so101``, ``so100`` alias
  ``so_arm100``, ``panda``, ``ur3``/``ur5``/``ur10``, ``z1``, ``xarm7``, ``kinova``)
  or a URDF path.
* The base is a name of :data:`BASES` or a URDF path. example-robot-data 6 ships two
  standalone multirotors: ``iris`` (``iris_description/robots/iris_simple.urdf``:
  PX4's Iris quadrotor, 1.535 kg with its IMU and four rotor discs on fixed joints) and
  ``hector`` (``hector_description/robots/quadrotor_base.urdf``: the Hector quadrotor,
  one 1.477 kg body link, no rotor links).
  ``box`` is a generated body (:func:`box_base_urdf`: a 0.4 x 0.4 x 0.1 m box of
  1.5 kg, the inertia of a solid box). The hextilt and Borinot URDFs carry their arms
  and are not offered as bases.

Joints off the serial chain are locked: pinuam needs ONE chain from the base to the
end effector, so every movable joint that is not on the path from the arm root to
the EE frame (a gripper's finger or jaw joints, e.g. the SO-101's ``gripper`` and
the Panda's ``panda_finger_joint1/2``) becomes a fixed joint at zero, its link's
inertia lumped into its parent; so does every movable joint of the base (rotor
spin joints). This is what ``pin.buildReducedModel`` does with a zero reference
configuration, written into the URDF so that it survives the round trip. A
``continuous`` chain joint becomes ``revolute`` with +-1e16 rad limits (Pinocchio
parses a continuous joint as a 2-coordinate unit-circle joint, which a 1-DoF arm
chain cannot hold; pinuam reads limits beyond 1e10 as none).

Only ``<link>``, ``<joint>`` and ``<material>`` elements are kept (transmissions,
Gazebo and ros2_control blocks are dropped). Relative mesh paths of a URDF given as
a file are made absolute.
"""

from __future__ import annotations

import copy
import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple, TypeAlias

import numpy as np
import pinocchio as pin

from .errors import ModelError, ParameterError
from .params import GRAVITY
from .robots import package_dirs, robots_dir
from .validation import read_urdf_text, validate_urdf

if TYPE_CHECKING:
    from .model import UAM

__all__ = [
    "ARMS",
    "BASES",
    "MIN_THRUST_TO_WEIGHT",
    "ArmSpec",
    "ComposedURDF",
    "Mount",
    "box_base_urdf",
    "ComposedParts",
    "compose_parts",
    "compose_urdf",
    "mass_budget",
    "mount_se3",
]

#: Lowest thrust-to-weight ratio :func:`mass_budget` accepts: headroom for attitude
#: control and manoeuvres on top of hover (a common multirotor design rule).
MIN_THRUST_TO_WEIGHT = 1.5

#: A mount: a ``pin.SE3`` or an ``(xyz [m], rpy [rad])`` pair, the arm root in B.
Mount: TypeAlias = pin.SE3 | tuple[Sequence[float], Sequence[float]]

_MOVABLE = ("revolute", "continuous", "prismatic", "floating", "planar")
_UNLIMITED = "1e16"


@dataclass(frozen=True)
class ArmSpec:
    """An arm shipped by example-robot-data.

    Attributes:
        name: Registry name.
        urdf: URDF path relative to the ``example-robot-data/robots`` folder.
        ee_frame: Default end-effector link (un-prefixed, as in the arm's URDF).
        description: One line.
    """

    name: str
    urdf: str
    ee_frame: str
    description: str


#: The example-robot-data arms :func:`compose` knows by name.
ARMS: dict[str, ArmSpec] = {
    a.name: a
    for a in (
        ArmSpec("so101", "so_arm_description/urdf/so101.urdf", "gripper_frame_link", "SO-101"),
        ArmSpec("so100", "so_arm_description/urdf/so100.urdf", "gripper", "SO-100 (SO-ARM100)"),
        ArmSpec("so_arm100", "so_arm_description/urdf/so100.urdf", "gripper", "alias of so100"),
        ArmSpec("panda", "panda_description/urdf/panda.urdf", "panda_hand_tcp", "Franka Panda"),
        ArmSpec("ur3", "ur_description/urdf/ur3_robot.urdf", "tool0", "Universal Robots UR3"),
        ArmSpec("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", "Universal Robots UR5"),
        ArmSpec("ur10", "ur_description/urdf/ur10_robot.urdf", "tool0", "Universal Robots UR10"),
        ArmSpec("z1", "z1_description/urdf/z1.urdf", "gripperStator", "Unitree Z1"),
        ArmSpec("xarm7", "xarm_description/urdf/xarm7.urdf", "link_eef", "UFactory xArm 7"),
        ArmSpec("kinova", "kinova_description/robots/kinova.urdf", "j2s6s200_end_effector", "Jaco"),
    )
}

#: The multirotor bases :func:`compose` knows by name (``None``: generated).
BASES: dict[str, str | None] = {
    "iris": "iris_description/robots/iris_simple.urdf",
    "hector": "hector_description/robots/quadrotor_base.urdf",
    "box": None,
}


@dataclass(frozen=True)
class ComposedURDF:
    """The merged URDF of :func:`compose_urdf`.

    Attributes:
        text: URDF XML of base and arm.
        ee_frame: The (prefixed) end-effector link name in ``text``.
        base_root: Name of the base's root link (the free-flyer body).
        arm_root: The (prefixed) arm root link, the child of the mount joint.
        locked: Names (as in ``text``) of the joints turned into fixed joints.
        mass: Total mass of all links of both URDFs [kg].
    """

    text: str
    ee_frame: str
    base_root: str
    arm_root: str
    locked: tuple[str, ...]
    mass: float


def box_base_urdf(
    mass: float = 1.5, size: Sequence[float] = (0.4, 0.4, 0.1), name: str = "uav"
) -> str:
    """URDF of a multirotor body: one box link ``{name}_base`` of uniform density.

    The inertia is the solid box's, ``m (b^2 + c^2) / 12`` etc. about the box centre,
    which is the link origin (the base frame B, z up).

    Args:
        mass: Mass [kg] (> 0).
        size: Box edges along x, y, z [m] (> 0).
        name: Robot name and link-name prefix.

    Raises:
        ParameterError: a non-positive mass or edge.
    """
    a, b, c = (float(s) for s in size)
    if not (mass > 0 and math.isfinite(mass)) or not all(s > 0 for s in (a, b, c)):
        raise ParameterError(f"box base needs positive mass and size, got {mass}, {tuple(size)}")
    ixx, iyy, izz = (mass * (u * u + w * w) / 12.0 for u, w in ((b, c), (a, c), (a, b)))
    return (
        f'<?xml version="1.0"?>\n<robot name="{name}">\n'
        f'  <link name="{name}_base">\n    <inertial>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
        f'      <mass value="{mass!r}"/>\n'
        f'      <inertia ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/>\n'
        "    </inertial>\n"
        f'    <visual>\n      <geometry><box size="{a!r} {b!r} {c!r}"/></geometry>\n'
        "    </visual>\n  </link>\n</robot>\n"
    )


def mount_se3(mount: Mount) -> pin.SE3:
    """The mount as a ``pin.SE3``: a rigid transform, or ``(xyz [m], rpy [rad])``.

    Raises:
        ModelError: not a finite rigid transform nor a pair of finite 3-vectors.
    """
    if isinstance(mount, pin.SE3):
        R, p = np.asarray(mount.rotation), np.asarray(mount.translation)
        ok = np.all(np.isfinite(R)) and np.all(np.isfinite(p))
        if not ok or not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise ModelError(f"mount is not a rigid transform (rotation {R.tolist()})")
        return pin.SE3(mount)
    try:
        xyz, rpy = mount
        p = np.array(xyz, dtype=float).reshape(-1)
        e = np.array(rpy, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ModelError(f"mount must be a pin.SE3 or (xyz, rpy), got {mount!r}") from None
    if p.shape != (3,) or e.shape != (3,) or not np.all(np.isfinite(np.r_[p, e])):
        raise ModelError(f"mount must be (xyz, rpy) of finite 3-vectors, got {mount!r}")
    return pin.SE3(pin.rpy.rpyToMatrix(e), p)


def _parse(text: str, label: str) -> ET.Element:
    """The ``<robot>`` element of URDF text.

    Raises:
        ModelError: not XML or not a robot.
    """
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"{label}: not a URDF ({exc})") from None
    if robot.tag != "robot":
        raise ModelError(f"{label}: not a URDF (root element <{robot.tag}>, expected <robot>)")
    return robot


def _ref(el: ET.Element, tag: str, label: str) -> str:
    """The ``link`` attribute of ``el``'s child ``tag`` (``parent`` or ``child``)."""
    sub = el.find(tag)
    if sub is None or not sub.get("link"):
        raise ModelError(f"{label}: joint {el.get('name')!r} has no <{tag} link=...>")
    return str(sub.get("link"))


def _tree(robot: ET.Element, label: str) -> tuple[dict[str, str], str]:
    """The kinematic tree: ``{child link: joint name}`` and the one root link.

    Raises:
        ModelError: no links, a duplicate name, a dangling reference, a link with two
            parents, or not exactly one root.
    """
    links = [str(el.get("name")) for el in robot.findall("link")]
    if not links:
        raise ModelError(f"{label}: the URDF has no links, nothing to mount")
    if len(set(links)) != len(links):
        raise ModelError(f"{label}: duplicate link names")
    parent_joint: dict[str, str] = {}
    for j in robot.findall("joint"):
        parent, child = _ref(j, "parent", label), _ref(j, "child", label)
        for link in (parent, child):
            if link not in links:
                raise ModelError(f"{label}: joint {j.get('name')!r} names no link {link!r}")
        if child in parent_joint:
            raise ModelError(f"{label}: link {child!r} has two parent joints (not a tree)")
        parent_joint[child] = str(j.get("name"))
    roots = [link for link in links if link not in parent_joint]
    if len(roots) != 1:
        raise ModelError(
            f"{label}: the URDF must have one root link to mount, found {len(roots)}: "
            f"{', '.join(roots) or 'none (a cycle)'}"
        )
    return parent_joint, roots[0]


def _chain(robot: ET.Element, ee: str, label: str) -> tuple[str, set[str]]:
    """The EE link and the joint names from the root to it.

    Args:
        robot: The arm's ``<robot>``.
        ee: A link name, or a joint name (its child link).
        label: For messages.

    Raises:
        ModelError: ``ee`` names no link or joint.
    """
    parent_joint, _ = _tree(robot, label)
    joints = {str(j.get("name")): j for j in robot.findall("joint")}
    links = {str(el.get("name")) for el in robot.findall("link")}
    if ee not in links:
        if ee not in joints:
            raise ModelError(f"{label}: no link or joint {ee!r}; links: {', '.join(sorted(links))}")
        ee = _ref(joints[ee], "child", label)
    chain: set[str] = set()
    link = ee
    while link in parent_joint:
        chain.add(parent_joint[link])
        link = _ref(joints[parent_joint[link]], "parent", label)
    return ee, chain


def _lock_off_chain(robot: ET.Element, chain: set[str], label: str) -> list[ET.Element]:
    """Fix every movable joint not in ``chain``; make continuous chain joints revolute.

    Returns:
        The joints fixed.

    Raises:
        ModelError: a floating or planar joint on the chain.
    """
    locked = []
    for j in robot.findall("joint"):
        kind, jname = j.get("type"), str(j.get("name"))
        if jname not in chain:
            if kind in _MOVABLE:
                j.set("type", "fixed")
                for tag in ("mimic", "limit", "dynamics", "safety_controller", "calibration"):
                    for sub in j.findall(tag):
                        j.remove(sub)
                locked.append(j)
        elif kind in ("floating", "planar"):
            raise ModelError(f"{label}: joint {jname!r} ({kind}) cannot be an arm joint")
        elif kind == "continuous":
            j.set("type", "revolute")
            limit = j.find("limit")
            if limit is None:
                limit = ET.SubElement(j, "limit", effort="0", velocity="0")
            limit.set("lower", f"-{_UNLIMITED}")
            limit.set("upper", _UNLIMITED)
    return locked


def _prefix(robot: ET.Element, prefix: str) -> None:
    """Prefix every link, joint and material name of ``robot`` and their references.

    A joint named like a link gets a ``_joint`` suffix: Pinocchio would otherwise hold
    two frames of that name and refuse to look either up without a frame type.
    """
    links = {str(el.get("name")) for el in robot.findall("link")}
    joints = {str(el.get("name")) for el in robot.findall("joint")}
    rename = {}
    for j in sorted(joints & links):
        new = f"{j}_joint"
        while new in joints | links:
            new += "_"
        rename[j] = new
    for el in robot.iter():
        if el.tag == "joint" and el.get("name") is not None:
            el.set("name", prefix + rename.get(str(el.get("name")), str(el.get("name"))))
        elif el.tag in ("link", "material") and el.get("name") is not None:
            el.set("name", prefix + str(el.get("name")))
        elif el.tag in ("parent", "child") and el.get("link") is not None:
            el.set("link", prefix + str(el.get("link")))
        elif el.tag == "mimic" and el.get("joint") is not None:
            joint = str(el.get("joint"))
            el.set("joint", prefix + rename.get(joint, joint))


def _absolute_meshes(robot: ET.Element, folder: Path | None) -> None:
    """Make relative ``<mesh filename>`` paths absolute against ``folder``."""
    if folder is None:
        return
    for mesh in robot.iter("mesh"):
        name = mesh.get("filename") or ""
        if name and "://" not in name and not os.path.isabs(name):
            mesh.set("filename", str((folder / name).resolve()))


def _mass(robot: ET.Element) -> float:
    """Sum of the link masses of ``robot`` [kg]."""
    total = 0.0
    for el in robot.findall("link/inertial/mass"):
        total += float(el.get("value", "0"))
    return total


def _fmt(values: np.ndarray) -> str:
    """Space-separated shortest round-trip floats."""
    return " ".join(repr(float(x)) for x in values)


def compose_urdf(
    base_text: str,
    arm_text: str,
    mount: Mount,
    ee_frame: str,
    *,
    prefix: str = "arm_",
    name: str = "uam",
    base_dir: Path | None = None,
    arm_dir: Path | None = None,
) -> ComposedURDF:
    """Merge a base URDF and an arm URDF into one, the arm fixed at ``mount``.

    Args:
        base_text: URDF of the multirotor (one root link: the base body).
        arm_text: URDF of the arm (one root link: its mounting link).
        mount: Arm root placement in the base frame B (:func:`mount_se3`).
        ee_frame: End-effector link (or joint) name in the arm URDF, un-prefixed.
        prefix: Prepended to the arm's link, joint and material names.
        name: Robot name of the merged URDF.
        base_dir: Folder of the base URDF file (resolves relative mesh paths).
        arm_dir: Folder of the arm URDF file.

    Raises:
        ModelError: a URDF that breaks a rule of :func:`pinuam.validation.validate_urdf`
            (the arm's root may be ``world``), is not a tree with one root, an unknown
            EE, a name clash left after prefixing, or a bad mount.
    """
    M = mount_se3(mount)
    validate_urdf(base_text, "base")
    validate_urdf(arm_text, "arm", free_root=False)  # a fixed-base arm's world is mounted
    base, arm = _parse(base_text, "base"), _parse(arm_text, "arm")
    _, base_root = _tree(base, "base")
    _, arm_root = _tree(arm, "arm")
    ee, chain = _chain(arm, ee_frame, "arm")
    locked = _lock_off_chain(base, set(), "base") + _lock_off_chain(arm, chain, "arm")
    _prefix(base, "")
    _prefix(arm, prefix)
    _absolute_meshes(base, base_dir)
    _absolute_meshes(arm, arm_dir)
    out = ET.Element("robot", name=name)
    names: set[tuple[str, str]] = set()
    for part in (base, arm):
        for el in part:
            if el.tag not in ("link", "joint", "material"):
                continue
            key = (el.tag, str(el.get("name")))
            if key in names:
                if el.tag == "material":
                    continue  # a shared colour declared twice
                raise ModelError(f"{el.tag} name {key[1]!r} is in both URDFs; use another prefix")
            names.add(key)
            out.append(copy.deepcopy(el))
    joint = ET.SubElement(out, "joint", name=f"{prefix}mount", type="fixed")
    ET.SubElement(joint, "parent", link=base_root)
    ET.SubElement(joint, "child", link=prefix + arm_root)
    xyz, rpy = _fmt(M.translation), _fmt(pin.rpy.matrixToRpy(M.rotation))
    ET.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
    ET.indent(out)
    text = '<?xml version="1.0"?>\n' + ET.tostring(out, encoding="unicode") + "\n"
    return ComposedURDF(
        text=text,
        ee_frame=prefix + ee,
        base_root=base_root,
        arm_root=prefix + arm_root,
        locked=tuple(str(j.get("name")) for j in locked),
        mass=_mass(base) + _mass(arm),
    )


def _read(part: str | os.PathLike[str], kind: str) -> tuple[str, Path | None, str]:
    """URDF text, its folder (``None`` if generated) and a label of a base or arm.

    Raises:
        ModelError: an unknown name, a missing file or one that is not UTF-8 text.
    """
    registry: dict[str, str | None]
    registry = BASES if kind == "base" else {k: a.urdf for k, a in ARMS.items()}
    key = str(part)
    if key in registry:
        rel = registry[key]
        if rel is None:
            return box_base_urdf(), None, key
        path = robots_dir() / rel
        if not path.is_file():
            raise ModelError(f"{kind} {key!r}: {path} is missing from example-robot-data")
        return read_urdf_text(path), None, key  # package:// URIs resolve via package_dirs
    path = Path(part)
    if path.suffix.lower() in (".urdf", ".xml") or os.sep in key:
        if not path.is_file():
            raise ModelError(f"{kind} URDF not found: {path}")
        return read_urdf_text(path), path.parent, str(path)
    raise ModelError(f"unknown {kind} {key!r}; known: {', '.join(sorted(registry))} or a URDF path")


class ComposedParts(NamedTuple):
    """A base and an arm merged into one URDF, ready for :meth:`pinuam.UAM.compose`.

    Attributes:
        text: The merged URDF.
        ee_frame: The (prefixed) end-effector frame.
        name: Display name.
        package_dirs: Folders that resolve the parts' meshes.
        source: Provenance, ``compose:BASE+ARM``.
    """

    text: str
    ee_frame: str
    name: str
    package_dirs: list[str]
    source: str


def compose_parts(
    base: str | os.PathLike[str],
    arm: str | os.PathLike[str],
    mount: Mount,
    *,
    ee_frame: str | None = None,
    name: str | None = None,
    prefix: str = "arm_",
) -> ComposedParts:
    """Merge a multirotor ``base`` and an ``arm`` fixed under it at ``mount`` (one URDF).

    :meth:`pinuam.UAM.compose` builds the UAM from it; see there for the arguments.

    Raises:
        ModelError: an unknown part, a URDF without one root, a bad mount or EE frame.
    """
    base_text, base_dir, base_label = _read(base, "base")
    arm_text, arm_dir, arm_label = _read(arm, "arm")
    if ee_frame is None:
        if str(arm) not in ARMS:
            raise ModelError(f"arm {arm_label}: give ee_frame for an arm URDF path")
        ee_frame = ARMS[str(arm)].ee_frame
    label = name or f"{Path(base_label).stem}+{Path(arm_label).stem}"
    merged = compose_urdf(
        base_text, arm_text, mount, ee_frame, prefix=prefix, name=label,
        base_dir=base_dir, arm_dir=arm_dir,
    )  # fmt: skip
    dirs = [str(d) for d in (base_dir, arm_dir) if d is not None] + package_dirs()
    source = f"compose:{base_label}+{arm_label}"
    return ComposedParts(merged.text, merged.ee_frame, label, list(dict.fromkeys(dirs)), source)


def mass_budget(
    uam: UAM,
    max_total_thrust_N: float,
    gravity: float = GRAVITY,
    *,
    min_ratio: float = MIN_THRUST_TO_WEIGHT,
) -> float:
    """The thrust-to-weight ratio ``T_max / (m_total g)``, checked against ``min_ratio``.

    Args:
        uam: The aerial manipulator.
        max_total_thrust_N: Largest total vertical thrust of the rotors [N] (e.g.
            ``RotorSet.max_vertical_thrust()``).
        gravity: Gravitational acceleration [m/s²].
        min_ratio: Lowest acceptable ratio (default :data:`MIN_THRUST_TO_WEIGHT`).

    Raises:
        ParameterError: a non-positive or non-finite input, or the ratio is below
            ``min_ratio`` (the rotors cannot lift the UAM with that margin).
    """
    values = []
    for label, value in (("max_total_thrust_N", max_total_thrust_N), ("gravity", gravity)):
        try:
            x = float(value)
        except (TypeError, ValueError):
            x = math.nan
        if isinstance(value, bool) or not (math.isfinite(x) and x > 0):
            raise ParameterError(f"{label} must be a positive finite number, got {value!r}")
        values.append(x)
    thrust, g = values
    weight = uam.m_total * g
    ratio = thrust / weight
    if ratio < min_ratio:
        raise ParameterError(
            f"{uam.name}: thrust-to-weight {ratio:.3f} < {min_ratio} "
            f"({thrust:.2f} N for {uam.m_total:.3f} kg, weight {weight:.2f} N); "
            f"needs {min_ratio * weight:.2f} N"
        )
    return ratio
