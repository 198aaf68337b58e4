"""The UAM's visual geometry as three.js JSON (primitives and compact binary meshes).

Primitives become three.js primitives; meshes (example-robot-data ``.dae``) become
indexed ``BufferGeometry`` from the triangles Pinocchio loaded, so pinuam gives them its
own material (translucent ghosts of meshed robots).
"""

from __future__ import annotations

import contextlib
import math
import warnings
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np
import umsgpack

from ...model import UAM

__all__ = [
    "MAX_LINE_POINTS",
    "Part",
    "arrow_matrix",
    "capsule_mesh",
    "convert_geometry",
    "line_geometry",
    "mesh_json",
    "mount_parts",
    "pack_array",
    "robot_parts",
    "rot_x",
    "uav_bar_parts",
]

#: Polylines are thinned to at most this many points.
MAX_LINE_POINTS = 800


@dataclass
class Part:
    """One visual geometry object of the UAM, ready for three.js.

    Attributes:
        name: Name of the geometry object.
        joint: Id of its parent joint.
        local: 4x4 joint frame → three.js object frame (placement @ intrinsic).
        geometry: three.js geometry JSON (without uuid).
        rgba: The model's colour.
        center: Bounding-sphere centre in the joint frame [m] (3,).
        radius: Bounding-sphere radius [m].
    """

    name: str
    joint: int
    local: np.ndarray
    geometry: dict
    rgba: tuple
    center: np.ndarray
    radius: float


_PARTS_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def rot_x(angle: float) -> np.ndarray:
    """Homogeneous 4x4 rotation of ``angle`` [rad] about x."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def pack_array(array: np.ndarray) -> dict:
    """A typed array for three.js BufferGeometry (msgpack ext types of meshcat's decoder).

    Args:
        array: A float32, uint16 or uint32 array, 1D or (n, item size).
    """
    a = np.ascontiguousarray(array)
    codes = {
        np.dtype(np.float32): ("Float32Array", 0x17),
        np.dtype(np.uint16): ("Uint16Array", 0x14),
        np.dtype(np.uint32): ("Uint32Array", 0x16),
    }
    typename, code = codes[a.dtype]
    return {
        "itemSize": 1 if a.ndim == 1 else int(a.shape[1]),
        "type": typename,
        "array": umsgpack.Ext(code, a.tobytes()),
        "normalized": False,
    }


def mesh_json(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Indexed BufferGeometry with per-vertex normals (area-weighted face normals).

    Args:
        vertices: Vertex positions (n, 3) [m].
        faces: Vertex indices of the triangles (m, 3).
    """
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, f[:, k], fn)
    norm = np.linalg.norm(vn, axis=1, keepdims=True)
    vn = np.divide(vn, norm, out=np.zeros_like(vn), where=norm > 0)
    index_dtype = np.uint16 if len(v) < 65536 else np.uint32
    return {
        "type": "BufferGeometry",
        "data": {
            "attributes": {
                "position": pack_array(v.astype(np.float32)),
                "normal": pack_array(vn.astype(np.float32)),
            },
            "index": pack_array(f.reshape(-1).astype(index_dtype)),
        },
    }


def capsule_mesh(
    radius: float, half_length: float, n_around: int = 24, n_cap: int = 6
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of a capsule along z (hemispheres of ``radius`` at ±half_length)."""
    rings = []
    for i in range(n_cap + 1):  # top cap, pole to equator
        a = 0.5 * math.pi * (1 - i / n_cap)
        rings.append((radius * math.cos(a), half_length + radius * math.sin(a)))
    for i in range(n_cap + 1):  # bottom cap, equator to pole
        a = -0.5 * math.pi * i / n_cap
        rings.append((radius * math.cos(a), -half_length + radius * math.sin(a)))
    phi = np.linspace(0.0, 2 * math.pi, n_around, endpoint=False)
    verts = np.array([[rr * math.cos(p), rr * math.sin(p), z] for rr, z in rings for p in phi])
    faces = []
    for i in range(len(rings) - 1):
        for j in range(n_around):
            a, b = i * n_around + j, i * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [[a, c, b], [b, c, d]]
    return verts, np.array(faces)


def _sphere(radius: float) -> dict:
    return {"type": "SphereGeometry", "radius": radius, "widthSegments": 24, "heightSegments": 16}


def convert_geometry(shape: Any) -> tuple[dict, np.ndarray, np.ndarray, float] | None:
    """three.js JSON, intrinsic 4x4, local bounding centre and radius of an hpp-fcl/coal shape.

    Meshes (``BVHModel*``) come from the vertices and triangles Pinocchio loaded (already
    scaled by the URDF's ``scale``).

    Args:
        shape: The ``geometry`` of a Pinocchio ``GeometryObject``.

    Returns:
        ``None`` for a shape type pinuam cannot draw.
    """
    kind = type(shape).__name__
    eye = np.eye(4)
    if kind == "Box":
        size = 2.0 * np.asarray(shape.halfSide, float)
        box = {"type": "BoxGeometry", "width": size[0], "height": size[1], "depth": size[2]}
        return box, eye, np.zeros(3), float(np.linalg.norm(size) / 2)
    if kind == "Sphere":
        return _sphere(float(shape.radius)), eye, np.zeros(3), float(shape.radius)
    if kind in ("Cylinder", "Cone"):
        r, hl = float(shape.radius), float(shape.halfLength)
        top = 0.0 if kind == "Cone" else r
        cyl = {
            "type": "CylinderGeometry",
            "radiusTop": top,
            "radiusBottom": r,
            "height": 2 * hl,
            "radialSegments": 32,
        }
        # three.js cylinders are along +y; hpp-fcl's along +z
        return cyl, rot_x(math.pi / 2), np.zeros(3), float(math.hypot(r, hl))
    if kind == "Capsule":  # meshcat's three.js has no CapsuleGeometry: triangulate it
        r, hl = float(shape.radius), float(shape.halfLength)
        v, f = capsule_mesh(r, hl)
        return mesh_json(v, f), eye, np.zeros(3), hl + r
    if kind == "Ellipsoid":
        radii = np.asarray(shape.radii, float)
        return _sphere(1.0), np.diag([*radii, 1.0]), np.zeros(3), float(radii.max())
    if kind.startswith("BVHModel") and shape.num_tris > 0:
        v = np.asarray(shape.vertices(), float)  # scaled by pinocchio when loading
        tris = (shape.tri_indices(i) for i in range(shape.num_tris))
        f = np.array([[t[0], t[1], t[2]] for t in tris])
        lo, hi = v.min(axis=0), v.max(axis=0)
        return mesh_json(v, f), eye, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
    return None


def robot_parts(uam: UAM) -> list[Part]:
    """The UAM's visual geometry as three.js parts (cached per UAM object).

    Geometry of a type pinuam cannot draw is left out with a warning.
    """
    try:
        return _PARTS_CACHE[uam]
    except (KeyError, TypeError):
        pass
    parts = []
    for go in uam.visual_model.geometryObjects:
        conv = convert_geometry(go.geometry)
        if conv is None:
            warnings.warn(
                f"{uam.name}: visual {go.name!r} ({type(go.geometry).__name__}) is not "
                "drawn: unsupported geometry type",
                stacklevel=2,
            )
            continue
        geom, intrinsic, c, r = conv
        placement = go.placement.homogeneous
        center = placement[:3, :3] @ c + placement[:3, 3]
        rgba = tuple(float(x) for x in go.meshColor)
        local = placement @ intrinsic
        parts.append(Part(go.name, int(go.parentJoint), local, geom, rgba, center, r))
    with contextlib.suppress(TypeError):
        _PARTS_CACHE[uam] = parts
    return parts


def _box(size: np.ndarray) -> dict:
    return {"type": "BoxGeometry", "width": size[0], "height": size[1], "depth": size[2]}


def uav_bar_parts(uam: UAM, rgba: tuple, reach: float) -> list[Part]:
    """The UAV drawn small: a thin bar along body x (a cross with body y for 3D robots).

    The bar is as wide as the base body's box (planar UAMs: the airframe without its rotor
    discs) or, for meshed robots, the base meshes' span capped at 0.9 arm reach, so the
    arm stays the subject of the picture. It is ``4 %`` of the reach thick.

    Args:
        uam: The UAM.
        rgba: Its colour.
        reach: Length of the arm (joint 1 to the EE) [m].
    """
    base = [p for p in robot_parts(uam) if p.joint == UAM.BASE_JOINT_ID]
    boxes = [p for p in base if p.geometry.get("type") == "BoxGeometry"]
    if boxes:
        span = float(boxes[0].geometry["width"])
    elif base:
        span = min(2.0 * max(np.linalg.norm(p.center[:2]) + p.radius for p in base), 0.9 * reach)
    else:
        return []
    t = max(0.04 * reach, 0.004)
    sizes = [np.array([span, t, t])]
    if not uam.is_planar:
        sizes.append(np.array([t, span, t]))
    return [
        Part(f"uav_bar_{i}", UAM.BASE_JOINT_ID, np.eye(4), _box(s), rgba, np.zeros(3), span / 2)
        for i, s in enumerate(sizes)
    ]


def arrow_matrix(origin: np.ndarray, axis: np.ndarray, length: float, radius: float) -> np.ndarray:
    """4x4 placement of a unit three.js cylinder (height 1 along +y, radius 1, centred).

    It becomes a shaft of ``length`` and ``radius`` from ``origin`` along unit ``axis``.
    """
    y = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(y[0]) < 0.9 else np.array([0.0, 0.0, 1.0])
    x = np.cross(y, helper)
    x /= np.linalg.norm(x)
    z = np.cross(x, y)
    T = np.eye(4)
    T[:3, :3] = np.column_stack([x * radius, y * length, z * radius])
    T[:3, 3] = np.asarray(origin, float) + 0.5 * length * y
    return T


def mount_parts(uam: UAM, rgba: tuple, reach: float) -> list[Part]:
    """The mount: a rod from the UAV CoG to joint 1, fixed to the base (no URDF draws it).

    The paper's arm hangs from a bracket 0.2 m under the UAV CoG (Table 1's ``x0, z0``);
    the generated URDF has no visual for it, so without this the arm floats under the
    UAV. Nothing when joint 1 is not a child of the base joint or sits at the CoG.

    Args:
        uam: The UAM.
        rgba: Its colour.
        reach: Length of the arm (joint 1 to the EE) [m]: the rod is 1.5 % of it in radius.
    """
    model = uam.model
    j1 = uam.arm_joint_ids[0] if len(uam.arm_joint_ids) else None
    if j1 is None or model.parents[j1] != UAM.BASE_JOINT_ID:
        return []
    B_p_cog = np.asarray(model.inertias[UAM.BASE_JOINT_ID].lever, float)
    B_p_j1 = np.asarray(model.jointPlacements[j1].translation, float)
    length = float(np.linalg.norm(B_p_j1 - B_p_cog))
    if length < 1e-6:
        return []
    radius = max(0.015 * reach, 0.002)
    local = arrow_matrix(B_p_cog, B_p_j1 - B_p_cog, length, radius)
    cylinder = {"type": "CylinderGeometry", "radiusTop": 1.0, "radiusBottom": 1.0,
                "height": 1.0, "radialSegments": 16}  # fmt: skip
    center = 0.5 * (B_p_cog + B_p_j1)
    return [Part("mount", UAM.BASE_JOINT_ID, local, cylinder, rgba, center, 0.5 * length)]


def line_geometry(points: np.ndarray) -> dict:
    """A polyline, with the ``lineDistance`` attribute that dashed materials need.

    Args:
        points: The vertices (n, 3) [m]; more than :data:`MAX_LINE_POINTS` are thinned.
    """
    pts = np.asarray(points, float)
    if len(pts) > MAX_LINE_POINTS:
        pts = pts[np.unique(np.linspace(0, len(pts) - 1, MAX_LINE_POINTS).astype(int))]
    dist = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    attributes = {
        "position": pack_array(pts.astype(np.float32)),
        "lineDistance": pack_array(dist.astype(np.float32)),
    }
    return {"type": "BufferGeometry", "data": {"attributes": attributes}}
