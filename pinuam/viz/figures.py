"""Matplotlib building blocks: Agg figures, saving, and the arm drawn in the W xz plane.

Matplotlib is used through its object API on the Agg canvas (no pyplot, no global backend
switch), so the figures render headless; it is imported only when a figure is made.
Colours and markers are the paper palette of :mod:`pinuam.viz.style`.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

import numpy as np

from ..model import UAM
from ._common import arm_points
from .style import LINK_COLOR, MARKERS, MOUNT_COLOR, UAV_COLOR

__all__ = [
    "draw_uam_xz",
    "finish",
    "new_figure",
    "save_figure",
    "to_png",
    "uav_span",
]


def new_figure(width: float, height: float) -> Any:
    """A constrained-layout ``Figure`` of ``width`` x ``height`` inches on an Agg canvas."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig: Any, path: str | os.PathLike, dpi: int = 150) -> Path:
    """Save a figure atomically (format from the suffix, PNG by default) and return the path.

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    from ..fileio import atomic_output

    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    with atomic_output(path, suffix=f".tmp.{fmt}") as tmp:
        fig.savefig(tmp, dpi=dpi, format=fmt)
    return path


def finish(fig: Any, title: str | None, path: str | os.PathLike | None, dpi: int) -> Any:
    """Title the figure, save it when ``path`` is given, and return it."""
    if title:
        fig.suptitle(title, fontsize=11)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig


def to_png(fig: Any, dpi: int = 100) -> bytes:
    """The figure as PNG bytes (e.g. for ``IPython.display.Image``)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def uav_span(uam: UAM) -> float:
    """Width of the UAV bar [m]: the base body's box visual (x size) if any, else 0.3 m."""
    for go in uam.visual_model.geometryObjects:
        if go.parentJoint == UAM.BASE_JOINT_ID and type(go.geometry).__name__ == "Box":
            return float(2.0 * go.geometry.halfSide[0])
    return 0.3


def _plot_marker(
    ax: Any, kind: str, xz: np.ndarray, alpha: float, zorder: float, label: Any
) -> None:
    """The markers of one kind of point (``xz``: (2,) or (n, 2))."""
    m = MARKERS[kind]
    face = {"mfc": "white"} if kind == "joint" else {"color": m.color}
    xz = np.atleast_2d(xz)
    ax.plot(
        xz[:, 0],
        xz[:, 1],
        "o",
        **face,
        mec="black",
        mew=m.edge_width,
        ms=m.size,
        alpha=alpha,
        zorder=zorder,
        label=label,
    )


def _plot_uav(
    ax: Any,
    uam: UAM,
    q_full: np.ndarray,
    cog: np.ndarray,
    alpha: float,
    zorder: float,
    label: str | None,
) -> None:
    """The UAV as a grey bar along its body x axis through its CoG."""
    from ..result import quat_to_matrix

    R = quat_to_matrix(np.asarray(q_full[3:7], float)[None, :])[0]
    half = 0.5 * uav_span(uam)
    ends = np.array([cog - half * R[:, 0], cog + half * R[:, 0]])
    ax.plot(
        ends[:, 0],
        ends[:, 2],
        "-",
        color=UAV_COLOR,
        lw=3.0,
        alpha=alpha,
        solid_capstyle="butt",
        zorder=zorder - 0.5,
        label=label,
    )


def draw_uam_xz(
    ax: Any,
    uam: UAM,
    q_full: np.ndarray,
    *,
    alpha: float = 1.0,
    legend: bool = False,
    uav: bool = True,
    zorder: float = 3.0,
    ee_label: str = "EE",
) -> dict:
    """Draw one configuration in the W xz plane, the paper's way.

    UAV CoG large green marker, joints black circles, links blue lines, link CoGs green
    markers, EE red marker; the UAV is a grey bar along its body x axis (shows phi) and
    the mount, the rigid bracket from the UAV CoG to joint 1 (0.2 m straight down in
    the paper, ``(x0, z0)`` of Table 1), a grey rod labelled with its length.

    Args:
        ax: A matplotlib ``Axes``.
        uam: The UAM.
        q_full: Full Pinocchio configuration (size ``nq``).
        alpha: Opacity of the drawing.
        legend: Label the artists for a legend.
        uav: Draw the UAV bar.
        zorder: Base z-order.
        ee_label: Legend label of the EE marker.

    Returns:
        The drawn points (x, z) [m]: ``uav_cog`` (2,), ``joints`` (n, 2), ``link_cogs``
        (n, 2), ``ee`` (2,).
    """
    pts = arm_points(uam, q_full)
    xz = {
        "uav_cog": pts.uav_cog[[0, 2]],
        "joints": pts.joints[:, [0, 2]],
        "link_cogs": pts.link_cogs[:, [0, 2]],
        "ee": pts.ee[[0, 2]],
    }
    mount_m = float(np.linalg.norm(pts.joints[0] - pts.uav_cog))
    labels = {"ee": ee_label, "UAV": "UAV", "links": "links",
              "mount": f"mount, UAV CoG to joint 1 ({mount_m:.2f} m)"}  # fmt: skip
    labels.update({k: m.label for k, m in MARKERS.items() if k != "ee"})
    lab = {k: (v if legend else None) for k, v in labels.items()}
    if uav:
        _plot_uav(ax, uam, q_full, pts.uav_cog, alpha, zorder, lab["UAV"])
    chain = pts.chain[:, [0, 2]]
    mount = np.vstack([xz["uav_cog"], chain[0]])
    ax.plot(
        mount[:, 0],
        mount[:, 1],
        "-",
        color=MOUNT_COLOR,
        lw=2.5,
        alpha=alpha,
        solid_capstyle="butt",
        zorder=zorder - 0.3,
        label=lab["mount"],
    )
    ax.plot(
        chain[:, 0],
        chain[:, 1],
        "-",
        color=LINK_COLOR,
        lw=2.0,
        alpha=alpha,
        zorder=zorder,
        label=lab["links"],
    )
    _plot_marker(ax, "joint", xz["joints"], alpha, zorder + 0.1, lab["joint"])
    _plot_marker(ax, "link_cog", xz["link_cogs"], alpha, zorder + 0.2, lab["link_cog"])
    _plot_marker(ax, "uav_cog", xz["uav_cog"], alpha, zorder + 0.2, lab["uav_cog"])
    _plot_marker(ax, "ee", xz["ee"], alpha, zorder + 0.3, lab["ee"])
    return xz
