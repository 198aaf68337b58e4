"""Where the runs go: one panel per run, side by side along the picture's x axis.

Each run (e.g. each controller) is its own sub-tree of the scene, shifted by its
``offset`` so that the panels sit ``gap`` apart along the camera's right axis, with its
label above it; the framing (:class:`SceneLayout`) is measured in the picture plane of the
:class:`~pinuam.viz.meshcat.camera.View`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .._common import arm_points
from .camera import SIDE, View
from .scene import Run, joint_placements

__all__ = [
    "LABEL_HEIGHT",
    "Layout",
    "SceneLayout",
    "label_lines",
    "label_plane_size",
    "layout_runs",
    "scene_floor",
]

#: Height of the label letters as a fraction of the tallest panel.
LABEL_HEIGHT = 0.045


@dataclass(frozen=True)
class Layout:
    """How runs are arranged and framed.

    Attributes:
        spacing: Fixed distance between the runs along the picture's x axis [m]; ``None``
            packs them ``gap`` apart.
        gap: Free space between neighbouring panels [m].
        labels: Write each run's label (the paper's controller name) above it.
        camera: Frame the camera on the scene (and re-centre it, light background).
        view: ``"auto"`` (side view of planar runs, oblique view of 3D robots),
            ``"side"``, ``"oblique"`` or a :class:`~pinuam.viz.meshcat.camera.View`.
        aspect: Width / height of the window framed for (``None``: the drawing's own).
    """

    spacing: float | None = None
    gap: float = 0.15
    labels: bool = True
    camera: bool = True
    view: View | str = "auto"
    aspect: float | None = 4.0 / 3.0


@dataclass(frozen=True)
class SceneLayout:
    """Where the runs were put (all in W before the scene is re-centred) [m].

    Attributes:
        labels: Run labels, left to right.
        offsets: Translation added to each run (k, 3).
        center: Point moved to the origin of the scene (the camera's target) (3,).
        extent: Size of the bounding box of everything drawn (3,).
        size: Width and height of the drawing in the picture plane (labels included) (2,);
            ``None``: the x and z extents.
        view: The camera direction it was measured for.
    """

    labels: tuple
    offsets: np.ndarray
    center: np.ndarray
    extent: np.ndarray
    size: np.ndarray | None = None
    view: View = SIDE

    @property
    def aspect(self) -> float:
        """Width / height of the drawing in the picture plane."""
        w, h = (self.extent[0], self.extent[2]) if self.size is None else self.size
        return float(max(w, 0.05) / max(h, 0.05))


def _bounds(run: Run, extra: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Bounding box of the run's drawn parts at every drawn pose, and of ``extra`` points."""
    uam = run.uam
    data = uam.model.createData()
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for q in run.q:
        oMi = joint_placements(uam, q, data)
        for p in run.drawn_parts():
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


def _corners(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 8 corners of a box (8, 3)."""
    xs, ys, zs = zip(lo, hi, strict=True)
    return np.array([[x, y, z] for x in xs for y in ys for z in zs])


def label_plane_size(text: str, height: float) -> float:
    """Side [m] of meshcat's square text plane whose letters are ``height`` tall.

    meshcat draws the text centred on a 256 px canvas, at the font size given (48 px)
    shrunk until the text fits the width (sans-serif: about 0.55 em per character).
    """
    px = min(48.0, 256.0 / (0.55 * max(len(text), 1)))
    return float(height * 256.0 / px)


def label_lines(text: str) -> list[str]:
    """A label in lines: ``"gradient projection (eq. 10-15)"`` → name, then ``"(eq. 10-15)"``."""
    head, sep, tail = text.partition(" (")
    return [head, f"({tail}"] if sep and head else [text]


def layout_runs(runs: list[Run], layout: Layout, view: View = SIDE) -> SceneLayout:
    """Place the runs side by side along the picture's x axis, labels above them.

    Sets each run's ``lo``, ``hi``, ``offset``, ``label_pos`` and ``label_size``.
    """
    right, up = view.right, view.up
    for run in runs:
        extra = [] if run.result is None else [run.result.W_p_EE, run.result.W_p_EE_des]
        run.lo, run.hi = _bounds(run, extra)
    heights = [np.ptp(_corners(r.lo, r.hi) @ up) for r in runs]
    text_h = LABEL_HEIGHT * max(max(heights), 0.1)
    x = 0.0
    points = []
    for i, run in enumerate(runs):
        c = _corners(run.lo, run.hi)
        u_lo, u_hi = float((c @ right).min()), float((c @ right).max())
        if i == 0:
            shift = 0.0
        elif layout.spacing is not None:
            shift = i * float(layout.spacing)
        else:
            shift = x + layout.gap - u_lo
        run.offset = shift * right
        x = shift + u_hi
        c = c + run.offset
        points.append(c)
        if layout.labels:
            n_lines = len(label_lines(run.label_text or run.label))
            top = float((c @ up).max()) + (1.6 * n_lines - 0.2) * text_h
            mid = c.mean(axis=0)
            run.label_pos = mid + (top - float(mid @ up)) * up
            run.label_size = text_h
            run.label_width = u_hi - u_lo + layout.gap
            points.append((run.label_pos + 0.8 * text_h * up)[None, :])
    every = np.vstack(points)
    u, v = every @ right, every @ up
    depth = float(np.mean(every @ view.back))
    center = (u.min() + u.max()) / 2 * right + (v.min() + v.max()) / 2 * up + depth * view.back
    box = np.vstack([np.vstack([r.lo, r.hi]) + r.offset for r in runs])
    offsets = np.array([r.offset for r in runs])
    size = np.array([np.ptp(u), np.ptp(v)])
    return SceneLayout(
        tuple(r.label for r in runs), offsets, center, np.ptp(box, axis=0), size, view
    )


def scene_floor(runs: Sequence[Run]) -> float:
    """Height [m] of the grid under the runs (5 % of the drawing below the lowest point)."""
    lo = float(np.min([r.lo[2] + r.offset[2] for r in runs]))
    hi = float(np.max([r.hi[2] + r.offset[2] for r in runs]))
    return lo - 0.05 * max(hi - lo, 0.1)
