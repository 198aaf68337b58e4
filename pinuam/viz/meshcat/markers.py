"""The paper's point markers (UAV CoG, joints, link CoGs, EE) in a meshcat scene."""

from __future__ import annotations

import numpy as np

from ...model import UAM
from .._common import arm_points
from ..style import MARKERS
from .scene import Run, SceneObject, translation

__all__ = ["add_marker", "add_markers", "marker_radii"]


def marker_radii(uam: UAM, q0: np.ndarray) -> dict[str, float]:
    """Marker radius [m] of each kind of point, scaled by the mean link length of the arm."""
    pts = arm_points(uam, q0)
    seg = np.linalg.norm(np.diff(pts.chain, axis=0), axis=1)
    L = float(np.mean(seg[seg > 1e-6])) if np.any(seg > 1e-6) else 0.1
    L = min(max(L, 0.03), 1.0)
    return {kind: m.relative_radius * L for kind, m in MARKERS.items()}


def add_marker(
    obj: SceneObject, parent: dict, kind: str, radius: float, T: np.ndarray, name: str = ""
) -> None:
    """Append one marker sphere of ``kind`` (a :data:`~pinuam.viz.style.MARKERS` key).

    Args:
        obj: The scene object.
        parent: The node it goes in.
        kind: ``"uav_cog"``, ``"joint"``, ``"link_cog"`` or ``"ee"``.
        radius: Sphere radius [m].
        T: 4x4 placement in ``parent``.
        name: Node name; default ``kind``.
    """
    sphere = {"type": "SphereGeometry", "radius": radius, "widthSegments": 12, "heightSegments": 8}
    gid = obj.geometry(f"marker:{radius:.5f}", sphere)
    mid = obj.material(MARKERS[kind].color, 1.0, kind="MeshBasicMaterial", overlay=True)
    obj.mesh(parent, name or kind, gid, mid, T, render_order=10)


def add_markers(
    obj: SceneObject,
    parent: dict,
    run: Run,
    q: np.ndarray,
    radii: dict[str, float],
    name: str,
) -> None:
    """A group ``name`` of the paper's markers (UAV CoG, joints, link CoGs, EE) at ``q``."""
    pts = arm_points(run.uam, q)
    group = obj.group(name)
    parent["children"].append(group)
    points: dict[str, list[np.ndarray]] = {
        "uav_cog": [pts.uav_cog],
        "joint": list(pts.joints),
        "link_cog": list(pts.link_cogs),
        "ee": [pts.ee],
    }
    for kind, where in points.items():
        for i, p in enumerate(where):
            T = translation(np.asarray(p) + run.offset)
            add_marker(obj, group, kind, radii[kind], T, f"{kind}_{i}")
