"""Meshcat views of simulation results: stroboscopic scenes, animations, static HTML.

Like the paper's Figures 7/9/11/13/15/17, a *stroboscopic* scene shows the UAM as ghosts
fading in at ``n`` evenly spaced instants and solid at the final instant, with the paper's
markers, the actual EE path and the desired path (and the rotor thrusts of full-plant runs);
each run (e.g. each IK controller) is a panel of its own, side by side, under the paper's
controller name. An orthographic camera looks at planar runs from the side and at 3D robots
from the front right; the UAV is a thin bar so that the arm is the subject.

The modules, by concern:

* :mod:`~pinuam.viz.meshcat.draw` — the drawing API: :func:`draw_strobe`,
  :func:`draw_animation`, :func:`draw_pose` (styled by :class:`StrobeStyle` /
  :class:`AnimationStyle`, placed by :class:`Layout`) and the pages :func:`strobe_html`,
  :func:`animation_html`;
* :mod:`~pinuam.viz.meshcat.offline` — :func:`offline_visualizer` records the commands with
  no server; ``static_html()`` gives a self-contained page that works with no network;
* :mod:`~pinuam.viz.meshcat.live` — :class:`LiveViewer` starts meshcat's server on loopback
  and terminates it on :meth:`LiveViewer.close` (meshcat 0.3.2's ``close()`` is broken);
* :mod:`~pinuam.viz.meshcat.scene` — the shared three.js object tree;
* :mod:`~pinuam.viz.meshcat.layout` — one panel per run, side by side (:class:`Layout`);
* :mod:`~pinuam.viz.meshcat.camera` — the orthographic camera (:class:`View`);
* :mod:`~pinuam.viz.meshcat.thrust` — rotor thrust arrows;
* :mod:`~pinuam.viz.meshcat.png` — :func:`write_png`, the scene through headless Chromium;
* :mod:`~pinuam.viz.meshcat.legend` — the legend strip of the offline pages;
* :mod:`~pinuam.viz.meshcat.geometry` — the UAM's visual geometry as three.js JSON, and
  the mount from the UAV CoG to joint 1 (:func:`mount_parts`: the URDFs draw none).

Colours come from :mod:`pinuam.viz.style`; a run's robot and labels from
:mod:`pinuam.viz.runs`. Pages are checked in headless Chromium by :mod:`pinuam.viz.browser`.
Never call meshcat's ``get_image()``: without a connected browser it blocks forever.
"""

from __future__ import annotations

from ..browser import find_chromium, screenshot
from ..style import GHOST_RGBA
from .animation import AnimationStyle, animation_html, draw_animation
from .camera import OBLIQUE, SIDE, View, frame_camera
from .draw import (
    StrobeStyle,
    draw_pose,
    draw_strobe,
    strobe_html,
)
from .geometry import mount_parts, robot_parts
from .layout import Layout, SceneLayout
from .legend import LEGEND_HEIGHT_PX, legend_entries, legend_html, set_legend
from .live import LiveViewer
from .offline import OfflineWindow, html_page, iframe_html, offline_visualizer, write_html
from .png import png_size, write_png
from .scene import ROOT

__all__ = [
    "GHOST_RGBA",
    "LEGEND_HEIGHT_PX",
    "OBLIQUE",
    "ROOT",
    "SIDE",
    "AnimationStyle",
    "Layout",
    "LiveViewer",
    "OfflineWindow",
    "SceneLayout",
    "StrobeStyle",
    "View",
    "animation_html",
    "draw_animation",
    "draw_pose",
    "draw_strobe",
    "find_chromium",
    "frame_camera",
    "html_page",
    "iframe_html",
    "legend_entries",
    "legend_html",
    "mount_parts",
    "offline_visualizer",
    "png_size",
    "robot_parts",
    "screenshot",
    "set_legend",
    "strobe_html",
    "write_html",
    "write_png",
]
