"""A drawn scene as a PNG: the self-contained page rendered by headless Chromium."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import meshcat

from ..browser import screenshot
from .layout import SceneLayout
from .legend import LEGEND_HEIGHT_PX
from .offline import HIDE_CONTROLS, write_html

__all__ = ["png_size", "write_png"]


def png_size(layout: SceneLayout, height: int = 700, max_width: int = 1800) -> tuple[int, int]:
    """Window size [px] fitting the drawing: ``height`` tall, as wide as its aspect asks.

    A drawing wider than ``max_width`` at that height gets a lower window instead.
    """
    width = int(round(height * layout.aspect))
    if width > max_width:
        width, height = max_width, int(round(max_width / layout.aspect))
    return max(width, 200), max(height, 150)


def write_png(
    vis: meshcat.Visualizer,
    layout: SceneLayout,
    png: str | os.PathLike,
    *,
    height: int = 700,
    timeout: float = 90.0,
) -> Path:
    """Render an offline visualizer's scene to ``png`` with headless Chromium.

    Draw with ``Layout(aspect=None)`` so the camera frames the drawing exactly; the
    window is :func:`png_size` of it and meshcat's control panel is hidden.

    Args:
        vis: An :func:`~pinuam.viz.meshcat.offline.offline_visualizer` with the scene.
        layout: What the drawing function returned.
        png: Output file.
        height: Height of the picture [px].
        timeout: Wall-clock limit of the browser [s].

    Raises:
        FileNotFoundError: no Chromium, or the output folder does not exist.
        RuntimeError: Chromium wrote no picture.
    """
    png = Path(png)
    folder = png.parent if str(png.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"output folder does not exist: {folder}")
    page = vis.static_html().replace("</head>", HIDE_CONTROLS + "</head>", 1)
    with tempfile.TemporaryDirectory(prefix="pinuam-png-") as tmp:
        html = write_html(page, Path(tmp) / "scene.html")
        width, h = png_size(layout, height)
        if getattr(vis.window, "overlay", ""):  # the legend strip under the 3D pane
            h += LEGEND_HEIGHT_PX
        return screenshot(html, png, size=(width, h), timeout=timeout)
