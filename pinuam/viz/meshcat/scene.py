"""Scene building: one three.js object tree per ``set_object``, run layout and camera.

All ghosts and runs of a view share one copy of each geometry and material in a single
:class:`SceneObject`, so a page carries each mesh once however many ghosts it shows.
Runs are laid side by side along +x and the camera looks along +y at the xz plane.
"""

from __future__ import annotations

import math
import uuid as _uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import meshcat
import numpy as np
import pinocchio as pin

from ...model import UAM
from ...result import Result
from .._common import arm_points
from ..style import BACKGROUND_BOTTOM, BACKGROUND_TOP, rgb, rgb_int
from .geometry import robot_parts, rot_x

__all__ = [
    "ROOT",
    "Layout",
    "Run",
    "SceneLayout",
    "SceneObject",
    "add_robot",
    "frame_camera",
    "joint_placements",
    "layout_runs",
    "scene_floor",
    "translation",
]

#: Path of everything pinuam draws, under meshcat's root ``/meshcat``.
ROOT = "pinuam"

_VIEW_ASPECT = 4.0 / 3.0  # width / height the default camera framing is computed for
_HALF_FOV = math.radians(75.0 / 2.0)  # meshcat's default camera: 75 degree vertical fov


def _matrix(T: np.ndarray) -> list:
    """three.js matrices are column-major."""
    return [float(x) for x in np.asarray(T, float).T.reshape(-1)]


def translation(p: Sequence[float] | np.ndarray) -> np.ndarray:
    """Homogeneous 4x4 translation by ``p`` [m]."""
    T = np.eye(4)
    T[:3, 3] = np.asarray(p, float)
    return T


class SceneObject(meshcat.geometry.Object):
    """A three.js object tree for one ``set_object``, geometries and materials shared by uuid.

    Attributes:
        geometries: three.js geometries by key (drawing code's own keys).
        materials: three.js materials by key.
        root: The top group of the tree.
    """

    def __init__(self, name: str = "scene") -> None:
        """An empty tree whose top group is called ``name``."""
        meshcat.geometry.SceneElement.__init__(self)
        self.geometries: dict[str, dict] = {}
        self.materials: dict[str, dict] = {}
        self.textures: list[dict] = []
        self.root = self.group(name)

    @staticmethod
    def group(name: str, T: np.ndarray | None = None) -> dict:
        """A new group node (not attached), optionally placed by 4x4 ``T``."""
        node: dict = {"type": "Group", "name": name, "children": []}
        if T is not None:
            node["matrix"] = _matrix(T)
        return node

    def geometry(self, key: str, spec: dict) -> str:
        """The uuid of the geometry stored under ``key`` (``spec`` stored on first use)."""
        if key not in self.geometries:
            self.geometries[key] = {"uuid": str(_uuid.uuid4()), **spec}
        return self.geometries[key]["uuid"]

    @staticmethod
    def material_key(color: str | Sequence[float], opacity: float, kind: str, overlay: bool) -> str:
        """The key :meth:`material` stores a material under."""
        return f"{kind}:{rgb_int(color)}:{opacity:.3f}:{overlay}"

    def material(
        self,
        color: str | Sequence[float],
        opacity: float = 1.0,
        *,
        kind: str = "MeshLambertMaterial",
        overlay: bool = False,
    ) -> str:
        """The uuid of a shared material; ``overlay`` = drawn over everything (markers).

        Args:
            color: ``"#rrggbb"`` or RGB floats in [0, 1].
            opacity: Opacity in [0, 1].
            kind: three.js material type.
            overlay: Disable the depth test.
        """
        key = self.material_key(color, opacity, kind, overlay)
        if key not in self.materials:
            mat = {
                "uuid": str(_uuid.uuid4()),
                "type": kind,
                "color": rgb_int(color),
                "opacity": float(opacity),
                "transparent": bool(opacity < 1.0 or overlay),
                "side": 2,
                "depthWrite": bool(opacity >= 1.0),
            }
            if overlay:
                mat["depthTest"] = False
            self.materials[key] = mat
        return self.materials[key]["uuid"]

    @staticmethod
    def mesh(
        parent: dict,
        name: str,
        geometry: str,
        material: str,
        T: np.ndarray,
        kind: str = "Mesh",
        render_order: int | None = None,
    ) -> dict:
        """Append a ``kind`` node (``Mesh``, ``Line``) placed by 4x4 ``T`` to ``parent``."""
        node: dict[str, Any] = {
            "type": kind,
            "name": name,
            "geometry": geometry,
            "material": material,
            "matrix": _matrix(T),
        }
        if render_order is not None:
            node["renderOrder"] = render_order
        parent["children"].append(node)
        return node

    def text(self, parent: dict, text: str, position: np.ndarray, size: float) -> None:
        """A square label of side ``size`` [m] at ``position``, facing -y (the camera)."""
        tex: dict[str, Any] = {
            "uuid": str(_uuid.uuid4()),
            "type": "_text",
            "text": text,
            "font_size": 48,
            "font_face": "sans-serif",
        }
        self.textures.append(tex)
        mat: dict[str, Any] = {
            "uuid": str(_uuid.uuid4()),
            "type": "MeshBasicMaterial",
            "color": 0xFFFFFF,
            "map": tex["uuid"],
            "transparent": True,
            "side": 2,
            "depthWrite": False,
        }
        self.materials[mat["uuid"]] = mat
        plane = {"type": "PlaneGeometry", "width": size, "height": size}
        gid = self.geometry(f"plane:{size:.4f}", plane)
        T = rot_x(math.pi / 2)
        T[:3, 3] = position
        self.mesh(parent, f"label {text}", gid, mat["uuid"], T)

    def lower(self) -> dict:
        """The three.js JSON of the tree (what meshcat sends)."""
        out = {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": list(self.geometries.values()),
            "materials": list(self.materials.values()),
            "object": self.root,
        }
        if self.textures:
            out["textures"] = self.textures
        return out


# ============================================================================ layout
@dataclass(frozen=True)
class Layout:
    """How runs are arranged and framed.

    Attributes:
        spacing: Fixed distance between the runs along x [m]; ``None`` packs them ``gap``
            apart.
        gap: Free space between neighbouring runs [m].
        labels: Write each run's label above it.
        camera: Frame the camera on the scene (and re-centre it, light background).
    """

    spacing: float | None = None
    gap: float = 0.15
    labels: bool = True
    camera: bool = True


@dataclass
class Run:
    """One run being drawn: its UAM, result, drawn rows and place in the scene.

    Attributes:
        label: Run label (meshcat node name).
        uam: Its UAM.
        result: Its result (``None`` for a single pose).
        rows: Result rows drawn (ghosts, final).
        q: Full configurations drawn (bounds of the run).
        offset: Translation added to the run (along +x) (3,).
        label_size: Side of the label [m].
        lo: Lower corner of the run's bounding box before the offset (3,).
        hi: Upper corner (3,).
    """

    label: str
    uam: UAM
    result: Result | None
    rows: list[int] = field(default_factory=list)
    q: list[np.ndarray] = field(default_factory=list)
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    label_size: float = 0.5
    lo: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hi: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class SceneLayout:
    """Where the runs were put (all in W before the scene is re-centred) [m].

    Attributes:
        labels: Run labels, left to right.
        offsets: Translation added to each run (along +x) (k, 3).
        center: Point moved to the origin of the scene (the camera's target) (3,).
        extent: Size of the bounding box of everything drawn (3,).
    """

    labels: tuple
    offsets: np.ndarray
    center: np.ndarray
    extent: np.ndarray


def joint_placements(uam: UAM, q: np.ndarray, data: pin.Data) -> list[np.ndarray]:
    """4x4 placement in W of every joint of the model at configuration ``q``."""
    pin.forwardKinematics(uam.model, data, q)
    return [data.oMi[j].homogeneous for j in range(uam.model.njoints)]


def _bounds(
    uam: UAM, qs: Sequence[np.ndarray], extra: Sequence[np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    data = uam.model.createData()
    parts = robot_parts(uam)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for q in qs:
        oMi = joint_placements(uam, q, data)
        for p in parts:
            c = oMi[p.joint][:3, :3] @ p.center + oMi[p.joint][:3, 3]
            lo, hi = np.minimum(lo, c - p.radius), np.maximum(hi, c + p.radius)
        pts = arm_points(uam, q, data)
        allp = np.vstack([pts.uav_cog, pts.joints, pts.ee])
        lo, hi = np.minimum(lo, allp.min(0)), np.maximum(hi, allp.max(0))
    for e in extra:
        if len(e):
            lo, hi = np.minimum(lo, e.min(0)), np.maximum(hi, e.max(0))
    if not np.all(np.isfinite(lo)):
        lo, hi = -0.5 * np.ones(3), 0.5 * np.ones(3)
    return lo, hi


def layout_runs(runs: list[Run], layout: Layout) -> SceneLayout:
    """Place runs side by side along +x (room for a label above each) and return the framing.

    Sets each run's ``lo``, ``hi``, ``label_size`` and ``offset``.
    """
    x = 0.0
    for i, run in enumerate(runs):
        extra = [] if run.result is None else [run.result.W_p_EE, run.result.W_p_EE_des]
        run.lo, run.hi = _bounds(run.uam, run.q, extra)
        run.label_size = float(np.clip(0.7 * (run.hi[0] - run.lo[0]), 0.3, 2.0))
        if i == 0:
            run.offset = np.zeros(3)
        elif layout.spacing is not None:
            run.offset = np.array([i * float(layout.spacing), 0.0, 0.0])
        else:
            run.offset = np.array([x + layout.gap - run.lo[0], 0.0, 0.0])
        x = run.offset[0] + run.hi[0]
    lo = np.min([r.lo + r.offset for r in runs], axis=0)
    label_room = [0.0, 0.0, 0.25 * layout.labels]
    hi = np.max([r.hi + r.offset + np.multiply(label_room, r.label_size) for r in runs], axis=0)
    offsets = np.array([r.offset for r in runs])
    return SceneLayout(tuple(r.label for r in runs), offsets, (lo + hi) / 2, hi - lo)


def frame_camera(vis: meshcat.Visualizer, layout: SceneLayout, floor: float) -> None:
    """Re-centre the scene, put the grid under it, look along +y at it, light background.

    Args:
        vis: The visualizer.
        layout: What was drawn (its centre and extent).
        floor: Height of the grid in W [m].
    """
    vis[ROOT].set_transform(pin.SE3(np.eye(3), -layout.center).homogeneous)
    W, D, H = (float(max(v, 0.05)) for v in layout.extent)
    d = 1.03 * max(H / 2 / math.tan(_HALF_FOV), W / 2 / (math.tan(_HALF_FOV) * _VIEW_ASPECT))
    d += D / 8  # fits the plane y = 0 (the arm); near rotor discs may reach the edges
    # the camera sits in /Cameras/default/rotated (x, y, z) = world (x, -z, y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.12 * d, d])
    # meshcat's grid is 20 m wide with 0.5 m cells: shrink it to the scene (0.1 m cells
    # under a paper UAM) so it reads as a scale, and put it under the robots as a floor
    span = 1.2 * max(W, D)
    scale = next((s for s in (0.1, 0.2, 0.5, 1.0) if 20.0 * s >= span), 1.0)
    grid = np.diag([scale, scale, 1.0, 1.0])
    grid[2, 3] = floor - layout.center[2]
    vis["/Grid"].set_transform(grid)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(rgb(BACKGROUND_TOP)))
    vis["/Background"].set_property("bottom_color", list(rgb(BACKGROUND_BOTTOM)))


def scene_floor(runs: Sequence[Run]) -> float:
    """Height [m] of the grid under the runs (5 cm below the lowest)."""
    return float(np.min([r.lo[2] for r in runs])) - 0.05


# ============================================================================ robots
def add_robot(
    obj: SceneObject,
    parent: dict,
    run: Run,
    q: np.ndarray,
    name: str,
    rgba: Sequence[float] | None,
    data: pin.Data,
) -> None:
    """A group ``name``: the run's whole UAM at ``q``; ``rgba=None`` = the model's colours."""
    uam = run.uam
    oMi = joint_placements(uam, q, data)
    group = obj.group(name)
    parent["children"].append(group)
    shift = translation(run.offset)
    for k, part in enumerate(robot_parts(uam)):
        gid = obj.geometry(f"{id(uam)}:{k}", part.geometry)
        color = part.rgba if rgba is None else rgba
        mid = obj.material(color[:3], float(color[3]) if len(color) > 3 else 1.0)
        obj.mesh(group, part.name, gid, mid, shift @ oMi[part.joint] @ part.local)
