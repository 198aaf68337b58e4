"""The legend of the offline meshcat pages: what each colour and marker of a drawing is.

meshcat draws no legend, so the self-contained pages (:mod:`pinuam.viz.meshcat.offline`)
get one as an HTML strip under the 3D pane, in the colours of :mod:`pinuam.viz.style`:
the UAV, the mount, the links, the paper's markers, the ghosts, the EE paths and, for
full-plant runs, the rotor thrusts. A drawing function sets it on an offline
visualizer with :func:`set_legend`; a live server's page has none.
"""

from __future__ import annotations

import html
from collections.abc import Sequence

import meshcat

from ..style import (
    EE_DESIRED_COLOR,
    EE_PATH_COLOR,
    GHOST_RGBA,
    LINK_COLOR,
    MARKERS,
    MOUNT_COLOR,
    THRUST_COLOR,
    UAV_COLOR,
    rgb,
)
from .offline import OfflineWindow

__all__ = ["LEGEND_HEIGHT_PX", "legend_entries", "legend_html", "set_legend"]

#: Height of the legend strip under the 3D pane [px]: two lines of entries.
LEGEND_HEIGHT_PX = 44


def _css(color: str | Sequence[float], alpha: float = 1.0) -> str:
    r, g, b = (int(round(255 * x)) for x in rgb(color))
    return f"rgba({r}, {g}, {b}, {alpha:g})"


def legend_entries(
    *, uav: bool = True, mount: bool = True, ghosts: bool = True, markers: bool = True,
    paths: bool = True, thrust: bool = False,
) -> list[tuple[str, str, str]]:  # fmt: skip
    """``(kind, css colour, label)`` of each thing drawn; kind ``bar``/``dot``/``line``/``dash``."""
    out: list[tuple[str, str, str]] = []
    if uav:
        out.append(("bar", _css(UAV_COLOR), "UAV"))
    if mount:
        out.append(("bar", _css(MOUNT_COLOR), "mount (UAV CoG to joint 1)"))
    out.append(("bar", _css(LINK_COLOR), "links"))
    if markers:
        out += [("dot", _css(m.color), m.label) for m in MARKERS.values()]
    if ghosts:
        out.append(("bar", _css(GHOST_RGBA[:3], max(GHOST_RGBA[3], 0.5)), "earlier poses"))
    if paths:
        out.append(("line", _css(EE_PATH_COLOR), "EE path"))
        out.append(("dash", _css(EE_DESIRED_COLOR), "desired EE path"))
    if thrust:
        out.append(("bar", _css(THRUST_COLOR), "rotor thrust"))
    return out


def legend_html(entries: Sequence[tuple[str, str, str]]) -> str:
    """The legend strip (HTML and its CSS) of ``entries`` (:func:`legend_entries`)."""
    swatch = {
        "bar": "display:inline-block;width:18px;height:6px;background:{c}",
        "dot": "display:inline-block;width:10px;height:10px;border-radius:50%;"
        "background:{c};border:1px solid #000",
        "line": "display:inline-block;width:18px;height:0;border-top:2px solid {c}",
        "dash": "display:inline-block;width:18px;height:0;border-top:2px dashed {c}",
    }
    items = "".join(
        f'<span class="pinuam-legend-item"><span style="{swatch[kind].format(c=color)}">'
        f"</span>&nbsp;{html.escape(label)}</span>"
        for kind, color, label in entries
    )
    h = LEGEND_HEIGHT_PX
    return (
        f"<style>#meshcat-pane {{height: calc(100vh - {h}px) !important;}} "
        f"#pinuam-legend {{position: fixed; left: 0; right: 0; bottom: 0; height: {h}px; "
        "display: flex; flex-wrap: wrap; justify-content: center; align-items: center; "
        "align-content: center; gap: 2px 12px; font: 11px sans-serif; color: #222; "
        "background: #fff; "
        "overflow: hidden;} .pinuam-legend-item {white-space: nowrap;}</style>"
        f'<div id="pinuam-legend">{items}</div>'
    )


def set_legend(vis: meshcat.Visualizer, entries: Sequence[tuple[str, str, str]]) -> bool:
    """Give an offline visualizer's page the legend of ``entries``; False for a live one."""
    window = getattr(vis, "window", None)
    if not isinstance(window, OfflineWindow):
        return False
    window.overlay = legend_html(entries)
    return True
