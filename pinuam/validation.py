"""Validation of a URDF's physics before Pinocchio parses it.

urdfdom (Pinocchio's URDF parser) drops an ``<inertial>`` it cannot read (a NaN,
``inf`` or unparsable mass, inertia or CoM origin) with a message on fd 2 and
carries on with a massless link; it accepts any inertia tensor and swapped joint
limits. :func:`validate_urdf` reads the XML itself with the standard library, so
every value is seen as written, and raises a one-line
:class:`~pinuam.errors.ModelError` naming the link or joint and the value.

The rules (every way pinuam makes a model checks them: :class:`pinuam.model.UAM`'s
constructors and :func:`pinuam.compose.compose_urdf`, for each part):

* Numbers are decimal literals (``1``, ``-0.5``, ``2.5e-3``) and finite: no ``nan``,
  ``inf``, empty or garbage text, no spaces around a single number (urdfdom refuses
  them). Vectors (``xyz``, ``rpy``, ``axis``) hold three.
* An ``<inertial>`` has a ``<mass>`` and an ``<inertia>`` with all six components.
  Its mass ``m`` is ``> 0``, or exactly ``0`` with an all-zero tensor: a massless
  frame link, which real robots (example-robot-data's hextilt, Borinot, Panda, UR,
  Kinova) write explicitly instead of leaving the ``<inertial>`` out; Pinocchio
  builds the same model from both.
* The rotational inertia ``I`` (about the CoM) of a link with mass is symmetric
  (by construction: URDF gives six components) and either exactly zero (a point
  mass, e.g. the SO-101's 1e-9 kg ``gripper_frame_link``) or positive-definite with
  principal moments that satisfy the triangle inequality
  ``I_k <= I_i + I_j`` (a rigid body's moments are ``I_k = ∫ (r_i² + r_j²) dm``,
  so ``I_i + I_j - I_k = 2 ∫ r_k² dm >= 0``), up to :data:`TRIANGLE_RTOL` of the
  trace (a thin rod or a flat plate reaches equality; its printed digits may not).
* Joint origins and axes are finite, a moving joint's axis is not zero, a
  revolute or prismatic joint has ``lower < upper`` (urdfdom reads a missing bound
  as 0), its velocity and effort limits are ``>= 0``.
* The root link is a free body: a root named ``world`` is the ground of a
  fixed-base arm, not a UAV.

What these rules leave to urdfdom (names, the tree, visuals, collisions) it checks
when Pinocchio parses the text; pinuam then fails the load on any ``Error:`` it
reports, even when it returns a model. :class:`pinuam.model.UAM` adds the checks
of the built model (a base body with mass and a positive-definite inertia, one
serial arm).
"""

from __future__ import annotations

import math
import os
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .errors import ModelError

__all__ = ["TRIANGLE_RTOL", "check_robot", "parse_urdf", "read_urdf_text", "validate_urdf"]

#: Relative tolerance of the triangle inequality of the principal moments, as a
#: fraction of the trace ``I_1 + I_2 + I_3``.
TRIANGLE_RTOL = 1e-6

_NUMBER = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?")
_NONFINITE = re.compile(r"[+-]?(nan|inf|infinity)", re.IGNORECASE)
_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")
_LIMITED = ("revolute", "prismatic")
_AXIAL = ("revolute", "continuous", "prismatic")
_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed", "floating", "planar")


def read_urdf_text(path: str | os.PathLike[str]) -> str:
    """The text of the URDF file ``path``, decoded as UTF-8.

    Raises:
        FileNotFoundError: ``path`` is not a file.
        ModelError: the file is not UTF-8 text (a binary file, another encoding).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"URDF not found: {path}")
    data = path.read_bytes()
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(
            f"cannot load URDF {path}: not UTF-8 text (byte 0x{data[exc.start]:02x} at "
            f"offset {exc.start})"
        ) from None


def validate_urdf(text: str, label: str, *, free_root: bool = True) -> None:
    """Check the physics of URDF ``text`` (see the module docstring for the rules).

    Args:
        text: The URDF XML.
        label: Names the model in messages (a path, a robot name).
        free_root: Also require the root link to be a free body (not ``world``);
            ``False`` for an arm that :mod:`pinuam.compose` mounts on a base.

    Raises:
        ModelError: the first rule broken, naming the link or joint and the value.
    """
    check_robot(parse_urdf(text, label), label, free_root=free_root)


def check_robot(robot: ET.Element, label: str, *, free_root: bool = True) -> None:
    """:func:`validate_urdf` on the ``<robot>`` element of :func:`parse_urdf`.

    Raises:
        ModelError: the first rule broken, naming the link or joint and the value.
    """
    try:
        for link in robot.findall("link"):
            _check_link(link)
        for joint in robot.findall("joint"):
            _check_joint(joint)
        if free_root:
            _check_root(robot)
    except ModelError as exc:
        raise ModelError(f"cannot load URDF {label}: {exc}") from None


def parse_urdf(text: str, label: str) -> ET.Element:
    """The ``<robot>`` element of URDF ``text``, parsed by the standard library.

    Raises:
        ModelError: not well-formed XML, or its root element is not ``<robot>``.
    """
    try:
        robot = ET.fromstring(text)
    except ET.ParseError as exc:
        raise ModelError(f"cannot load URDF {label}: not a URDF, bad XML ({exc})") from None
    if robot.tag != "robot":
        raise ModelError(
            f"cannot load URDF {label}: not a URDF (root element <{robot.tag}>, expected <robot>)"
        )
    return robot


def _show(value: str) -> str:
    """``value`` quoted for a one-line message, cut to 40 characters."""
    return repr(value if len(value) <= 40 else value[:37] + "...")


def _number(text: str | None, what: str, default: float | None = None) -> float:
    """The finite number written as ``text``; ``default`` when absent (if given).

    Raises:
        ModelError: absent without a default, not a decimal literal, or not finite.
    """
    if text is None:
        if default is None:
            raise ModelError(f"{what} is missing")
        return default
    if _NONFINITE.fullmatch(text):
        raise ModelError(f"{what} = {_show(text)} is not finite")
    if not _NUMBER.fullmatch(text):
        raise ModelError(f"{what} = {_show(text)} is not a number")
    value = float(text)
    if not math.isfinite(value):
        raise ModelError(f"{what} = {_show(text)} is not finite")
    return value


def _vector(text: str | None, what: str) -> np.ndarray:
    """The finite 3-vector written as ``text`` (zero when absent).

    Raises:
        ModelError: not three finite numbers.
    """
    if text is None:
        return np.zeros(3)
    parts = text.split()
    if len(parts) != 3:
        raise ModelError(f"{what} = {_show(text)} must hold 3 numbers, found {len(parts)}")
    return np.array([_number(p, what) for p in parts])


def _check_origin(el: ET.Element, owner: str) -> None:
    """Check the ``<origin xyz rpy>`` of ``el`` (if any) for three finite numbers each."""
    for origin in el.findall("origin"):
        _vector(origin.get("xyz"), f"{owner} origin xyz")
        _vector(origin.get("rpy"), f"{owner} origin rpy")


def _check_link(link: ET.Element) -> None:
    """Check the ``<inertial>`` of one link: origin, mass and inertia tensor.

    Raises:
        ModelError: a missing or bad value, a negative mass, a tensor that is not
            positive-definite or breaks the triangle inequality.
    """
    name = f"link {link.get('name')!r}"
    inertial = link.find("inertial")
    if inertial is None:
        return  # a massless link, as Pinocchio builds it
    _check_origin(inertial, f"{name} inertial")
    mass_el, tensor_el = inertial.find("mass"), inertial.find("inertia")
    if mass_el is None or tensor_el is None:
        missing = "<mass>" if mass_el is None else "<inertia>"
        raise ModelError(f"{name}: its <inertial> has no {missing}")
    mass = _number(mass_el.get("value"), f"{name} mass")
    values = [_number(tensor_el.get(k), f"{name} inertia {k}") for k in _INERTIA_KEYS]
    xx, xy, xz, yy, yz, zz = values
    inertia = np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])
    if mass < 0:
        raise ModelError(f"{name} mass = {mass!r} kg is negative; a mass is >= 0")
    if not any(values):
        return  # massless frame (mass 0) or point mass
    if mass == 0:
        raise ModelError(f"{name} has mass 0 but inertia {values}; a massless link has none")
    _check_tensor(inertia, name)


def _check_tensor(inertia: np.ndarray, name: str) -> None:
    """Check a rotational inertia for positive-definiteness and the triangle inequality.

    Raises:
        ModelError: a principal moment ``<= 0``, or one larger than the sum of the others.
    """
    moments = np.linalg.eigvalsh(inertia)
    shown = ", ".join(f"{m:.6g}" for m in moments)
    if not moments[0] > 0:
        raise ModelError(
            f"{name} inertia is not positive-definite (principal moments {shown} kg m^2)"
        )
    if moments[2] > moments[0] + moments[1] + TRIANGLE_RTOL * float(moments.sum()):
        raise ModelError(
            f"{name} inertia breaks the triangle inequality: principal moments {shown} kg m^2, "
            "the largest must be <= the sum of the other two"
        )


def _check_joint(joint: ET.Element) -> None:
    """Check one joint's origin, axis and limits.

    Raises:
        ModelError: a non-finite origin or axis, a zero axis, a bad limit.
    """
    name = f"joint {joint.get('name')!r}"
    kind = joint.get("type")
    if kind not in _JOINT_TYPES:
        raise ModelError(f"{name} type = {kind!r}; allowed: {', '.join(_JOINT_TYPES)}")
    _check_origin(joint, name)
    for axis in joint.findall("axis"):
        xyz = _vector(axis.get("xyz"), f"{name} axis")
        if kind in _AXIAL and not np.any(xyz):
            raise ModelError(f"{name} axis = {axis.get('xyz')!r} is zero")
    for dyn in joint.findall("dynamics"):
        for key in ("damping", "friction"):
            _number(dyn.get(key), f"{name} {key}", 0.0)
    limit = joint.find("limit")
    if limit is not None:
        _check_limit(limit, name, kind in _LIMITED)


def _check_limit(limit: ET.Element, name: str, bounded: bool) -> None:
    """Check a ``<limit>``: finite numbers, ``lower < upper`` for a bounded joint.

    Raises:
        ModelError: a bad number, a negative velocity or effort, ``lower >= upper``.
    """
    for key in ("velocity", "effort"):
        value = _number(limit.get(key), f"{name} limit {key}", 0.0)
        if value < 0:
            raise ModelError(f"{name} limit {key} = {value!r} is negative; it must be >= 0")
    lower = _number(limit.get("lower"), f"{name} limit lower", 0.0)
    upper = _number(limit.get("upper"), f"{name} limit upper", 0.0)
    if bounded and not lower < upper:
        raise ModelError(
            f"{name} limits lower = {lower!r} >= upper = {upper!r}; a movable joint needs "
            "lower < upper (a missing bound reads as 0)"
        )


def _check_root(robot: ET.Element) -> None:
    """Refuse a root link that is the ground (``world``): a fixed-base arm is not a UAM.

    Raises:
        ModelError: the root link is named ``world``.
    """
    children = {c.get("link") for c in robot.findall("joint/child")}
    roots = [str(el.get("name")) for el in robot.findall("link") if el.get("name") not in children]
    for root in roots:
        if root.lower() == "world":
            raise ModelError(
                f"root link {root!r} is the ground of a fixed-base arm; a UAM's root link is "
                "the UAV body (a free flyer)"
            )
