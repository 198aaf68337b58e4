"""The paper's point markers (UAV CoG, joints, link CoGs, EE) in a meshcat scene."""

from __future__ import annotations

import numpy as np

from ...model import UAM
from .._common import arm_points
from ..style import MARKERS
from .scene import Run, SceneObject, translation

__all__ = ["GHOST_MARKER_SCALE", "add_marker", "add_markers", "arm_reach", "marker_radii"]

#: Markers of the ghosts are this much smaller than those of the final pose.
GHOST_MARKER_SCALE = 0.7
#: Marker radii are the palette's relative radii times this fraction of the link length.
_MARKER_SCALE = 0.8


def arm_reach(uam: UAM, q0: np.ndarray) -> float:
    """Length [m] of the arm's chain (joint 1 → ... → EE) at ``q0`` (at least 5 cm)."""
    pts = arm_points(uam, q0)
    return max(float(np.sum(np.linalg.norm(np.diff(pts.chain, axis=0), axis=1))), 0.05)


def marker_radii(uam: UAM, q0: np.ndarray) -> dict[str, float]:
    """Marker radius [m] of each kind of point, scaled to the arm's links.

    The length scale is the mean length of the links longer than 10 % of the arm's reach
    (short joint offsets of real arms would shrink it), times 0.8, so that the spheres
    mark the points without hiding the links between them.
    """
    pts = arm_points(uam, q0)
    seg = np.linalg.norm(np.diff(pts.chain, axis=0), axis=1)
    long = seg[seg > 0.1 * max(float(seg.sum()), 1e-9)]
    L = float(np.mean(long)) if long.size else 0.1
    L = _MARKER_SCALE * min(max(L, 0.03), 1.0)
    return {kind: m.relative_radius * L for kind, m in MARKERS.items()}


def add_marker(
    obj: SceneObject,
    parent: dict,
    kind: str,
    radius: float,
    T: np.ndarray,
    name: str = "",
    opacity: float = 1.0,
) -> None:
    """Append one marker sphere of ``kind`` (a :data:`~pinuam.viz.style.MARKERS` key).

    Args:
        obj: The scene object.
        parent: The node it goes in.
        kind: ``"uav_cog"``, ``"joint"``, ``"link_cog"`` or ``"ee"``.
        radius: Sphere radius [m].
        T: 4x4 placement in ``parent`` (a scale in it scales the sphere).
        name: Node name; default ``kind``.
        opacity: Opacity in [0, 1].
    """
    sphere = {"type": "SphereGeometry", "radius": radius, "widthSegments": 12, "heightSegments": 8}
    gid = obj.geometry(f"marker:{radius:.5f}", sphere)
    mid = obj.material(MARKERS[kind].color, opacity, kind="MeshBasicMaterial", overlay=True)
    obj.mesh(parent, name or kind, gid, mid, T, render_order=10)


def add_markers(
    obj: SceneObject,
    parent: dict,
    run: Run,
    q: np.ndarray,
    radii: dict[str, float],
    name: str,
    *,
    opacity: float = 1.0,
    scale: float = 1.0,
) -> None:
    """A group ``name`` of the paper's markers (UAV CoG, joints, link CoGs, EE) at ``q``.

    Args:
        obj: The scene object.
        parent: The node it goes in.
        run: The run (its UAM and offset).
        q: Full configuration.
        radii: Radius of each kind (:func:`marker_radii`).
        name: Group name.
        opacity: Opacity of the spheres.
        scale: Size relative to ``radii`` (the geometries are shared).
    """
    pts = arm_points(run.uam, q)
    group = obj.group(name)
    parent["children"].append(group)
    points: dict[str, list[np.ndarray]] = {
        "uav_cog": [pts.uav_cog],
        "joint": list(pts.joints),
        "link_cog": list(pts.link_cogs),
        "ee": [pts.ee],
    }
    S = np.diag([scale, scale, scale, 1.0])
    for kind, where in points.items():
        for i, p in enumerate(where):
            T = translation(np.asarray(p) + run.offset) @ S
            add_marker(obj, group, kind, radii[kind], T, f"{kind}_{i}", opacity)
