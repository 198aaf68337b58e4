"""Scene building: one three.js object tree per ``set_object``, run layout and camera.

All ghosts and runs of a view share one copy of each geometry and material in a single
:class:`SceneObject`, so a page carries each mesh once however many ghosts it shows.
Where the runs go is :mod:`~pinuam.viz.meshcat.layout`'s, the camera
:mod:`~pinuam.viz.meshcat.camera`'s.
"""

from __future__ import annotations

import uuid as _uuid
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import meshcat
import numpy as np
import pinocchio as pin

from ...model import UAM
from ...result import Result
from ..style import rgb_int
from .geometry import Part, robot_parts

__all__ = [
    "ROOT",
    "Run",
    "SceneObject",
    "add_robot",
    "joint_placements",
    "translation",
]

#: Path of everything pinuam draws, under meshcat's root ``/meshcat``.
ROOT = "pinuam"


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

    def text(
        self, parent: dict, text: str, position: np.ndarray, size: float, R: np.ndarray
    ) -> None:
        """A square label of side ``size`` [m] at ``position``, turned by 4x4 ``R``.

        The plane faces +z before ``R``; :func:`~pinuam.viz.meshcat.camera.camera_rotation`
        turns it to the camera.
        """
        tex: dict[str, Any] = {
            "uuid": str(_uuid.uuid4()),
            "type": "_text",
            "text": text,
            "font_size": 48,  # shrunk by meshcat until the text fits its 256 px canvas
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
        T = np.array(R, float)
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


# ============================================================================ runs
@dataclass
class Run:
    """One panel being drawn: its UAM, result, drawn rows and place in the scene.

    Attributes:
        label: Run label (meshcat node name).
        uam: Its UAM.
        result: Its result (``None`` for a single pose).
        rows: Result rows drawn (ghosts, final).
        q: Full configurations drawn (bounds of the run).
        offset: Translation added to the run (3,).
        label_text: Text written above the run (default ``label``).
        label_size: Height of the label's letters [m].
        label_width: Width the label may take (the panel's) [m].
        label_pos: Centre of the label's first line in W, offset included (3,).
        lo: Lower corner of the run's bounding box before the offset (3,).
        hi: Upper corner (3,).
        parts: Visual parts drawn (default: the UAM's, :func:`robot_parts`).
    """

    label: str
    uam: UAM
    result: Result | None
    rows: list[int] = field(default_factory=list)
    q: list[np.ndarray] = field(default_factory=list)
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    label_text: str = ""
    label_size: float = 0.05
    label_width: float = 1.0
    label_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    lo: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hi: np.ndarray = field(default_factory=lambda: np.zeros(3))
    parts: list[Part] | None = None

    def drawn_parts(self) -> list[Part]:
        """The visual parts drawn of the run's UAM."""
        return robot_parts(self.uam) if self.parts is None else self.parts


def joint_placements(uam: UAM, q: np.ndarray, data: pin.Data) -> list[np.ndarray]:
    """4x4 placement in W of every joint of the model at configuration ``q``."""
    pin.forwardKinematics(uam.model, data, q)
    return [data.oMi[j].homogeneous for j in range(uam.model.njoints)]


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
    for part in run.drawn_parts():
        gid = obj.geometry(f"{id(uam)}:{part.name}", part.geometry)
        color = part.rgba if rgba is None else rgba
        mid = obj.material(color[:3], float(color[3]) if len(color) > 3 else 1.0)
        obj.mesh(group, part.name, gid, mid, shift @ oMi[part.joint] @ part.local)
