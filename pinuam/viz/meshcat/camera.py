"""The view of a scene: an orthographic camera looking at the runs, and where the grid goes.

Planar runs are seen from the side (the camera on -y looking along +y at the xz plane, x to
the right, z up), like the paper's figures; runs of 3D robots from the front right and a
little above, so their out-of-plane motion shows. Both cameras are orthographic: sizes read
the same everywhere in the picture.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import meshcat
import numpy as np

from ..style import BACKGROUND_BOTTOM, BACKGROUND_TOP, rgb
from .scene import ROOT, translation

__all__ = [
    "OBLIQUE",
    "SIDE",
    "View",
    "camera_rotation",
    "choose_view",
    "frame_camera",
]

#: Distance of the camera from the scene centre [m] (orthographic: only the depth range).
_CAMERA_DISTANCE = 20.0
#: Free margin around the drawing, as a fraction of its size.
_MARGIN = 0.06


@dataclass(frozen=True)
class View:
    """Direction the camera looks from.

    Attributes:
        azimuth: Rotation of the camera about W z from -y towards +x [deg].
        elevation: Angle of the camera above the xy plane [deg].
    """

    azimuth: float = 0.0
    elevation: float = 0.0

    @property
    def right(self) -> np.ndarray:
        """Unit vector of the picture's x axis in W."""
        a = math.radians(self.azimuth)
        return np.array([math.cos(a), math.sin(a), 0.0])

    @property
    def back(self) -> np.ndarray:
        """Unit vector from the scene towards the camera in W."""
        a, e = math.radians(self.azimuth), math.radians(self.elevation)
        return np.array([math.sin(a) * math.cos(e), -math.cos(a) * math.cos(e), math.sin(e)])

    @property
    def up(self) -> np.ndarray:
        """Unit vector of the picture's y axis in W."""
        return np.cross(self.back, self.right)

    @property
    def is_side(self) -> bool:
        """The camera looks along +y at the xz plane."""
        return abs(self.azimuth) < 1e-9 and abs(self.elevation) < 1e-9


#: Side view of planar runs: from -y, x right, z up.
SIDE = View(0.0, 0.0)
#: View of 3D robots: from the front right, 20 degrees above.
OBLIQUE = View(35.0, 20.0)


def camera_rotation(view: View) -> np.ndarray:
    """4x4 rotation whose x, y, z axes are the picture's right, up and towards the camera."""
    T = np.eye(4)
    T[:3, :3] = np.column_stack([view.right, view.up, view.back])
    return T


def choose_view(planar: Sequence[bool], view: View | str | None = None) -> View:
    """The camera direction for runs whose UAMs are ``planar`` or not.

    ``view`` itself, or by name (``"side"``, ``"oblique"``), or :data:`SIDE` when every run
    is planar and :data:`OBLIQUE` otherwise (``None`` / ``"auto"``).

    Raises:
        ValueError: an unknown name.
    """
    if isinstance(view, View):
        return view
    names = {"side": SIDE, "oblique": OBLIQUE}
    if view is None or view == "auto":
        return SIDE if all(planar) else OBLIQUE
    if view not in names:
        raise ValueError(f"unknown view {view!r}; choose auto, side or oblique")
    return names[view]


def frame_camera(
    vis: meshcat.Visualizer,
    layout,
    floor: float,
    *,
    aspect: float | None = 4.0 / 3.0,
    grid: bool = False,
) -> None:
    """Re-centre the scene and frame it with an orthographic camera; light background.

    Args:
        vis: The visualizer.
        layout: What was drawn (:class:`~pinuam.viz.meshcat.layout.SceneLayout`).
        floor: Height of the grid in W [m] (below the lowest point drawn).
        aspect: Width / height of the window the framing is for; the drawing fits in any
            wider window (``None``: the drawing's own aspect, for screenshots).
        grid: Show meshcat's grid, below the lowest point (default off: edge-on in the
            side view, and behind the robots from any other side).
    """
    view = getattr(layout, "view", SIDE)
    width, height = _size(layout)
    vis[ROOT].set_transform(translation(-np.asarray(layout.center, float)))
    w, h = (1 + 2 * _MARGIN) * width, (1 + 2 * _MARGIN) * height
    a = w / h if aspect is None else float(aspect)
    half_h = 0.5 * max(h, w / a)
    half_w = half_h * a
    far = 2 * _CAMERA_DISTANCE
    camera = meshcat.geometry.OrthographicCamera(-half_w, half_w, half_h, -half_h, 0.01, far)
    vis["/Cameras/default/rotated"].set_object(camera)
    # the camera sits in /Cameras/default/rotated: (x, y, z) there is W (x, -z, y)
    p = _CAMERA_DISTANCE * view.back
    vis["/Cameras/default/rotated/<object>"].set_property("position", [p[0], p[2], -p[1]])
    vis["/Grid"].set_property("visible", bool(grid))
    if grid:
        span = 1.2 * max(width, height)
        scale = next((s for s in (0.05, 0.1, 0.2, 0.5, 1.0) if 20.0 * s >= span), 1.0)
        T = np.diag([scale, scale, 1.0, 1.0])
        T[2, 3] = floor - float(layout.center[2])
        vis["/Grid"].set_transform(T)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(rgb(BACKGROUND_TOP)))
    vis["/Background"].set_property("bottom_color", list(rgb(BACKGROUND_BOTTOM)))


def _size(layout) -> tuple[float, float]:
    """Width and height [m] of the drawing in the picture plane (at least 5 cm)."""
    size = getattr(layout, "size", None)
    if size is None:
        size = (layout.extent[0], layout.extent[2])
    return float(max(size[0], 0.05)), float(max(size[1], 0.05))
