"""Figure 19: workspace stop points coloured by stop reason over the initial configuration.

Matplotlib is used through its object API on the Agg canvas (no pyplot, no
global backend switch), so the figures render headless. Everything is drawn
in the inertial xz plane W [m] (x right, z up).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from .style import REASON_COLOURS, REASON_LABELS

__all__ = [
    "REASON_COLOURS",
    "REASON_LABELS",
    "draw_uam_xz",
    "draw_workspace",
    "plot_workspace",
    "plot_workspaces",
]


def draw_uam_xz(ax, uam, q_full: np.ndarray, *, legend: bool = True, zorder: float = 3) -> dict:
    """Draw a UAM configuration in the W xz plane (Figure 19's initial configuration).

    The drawing of :func:`pinuam.viz.figures.draw_uam_xz` (the paper's markers: UAV CoG
    large green, joints black circles, links blue, link CoGs green, EE red), without
    the UAV bar, with legend labels by default.

    Returns:
        The drawn points ``(x, z)`` in W [m]: ``uav_cog`` (2,), ``joints`` (n, 2),
        ``link_cogs`` (n, 2), ``ee`` (2,).
    """
    from .figures import draw_uam_xz as _draw

    return _draw(
        ax,
        uam,
        np.asarray(q_full, dtype=float).reshape(-1),
        legend=legend,
        uav=False,
        zorder=zorder,
        ee_label="EE start",
    )


def _scan_uam(scan, uam=None):
    if uam is not None:
        return uam
    from ..executors import cached_uam

    return cached_uam(scan.spec)


def draw_workspace(
    ax, scan, *, uam=None, polygon: bool = True, title: str | None = None, legend: bool = True
) -> np.ndarray:
    """Draw one :class:`~pinuam.workspace.WorkspaceScan` on ``ax`` (Figure 19, one panel).

    Args:
        ax: A Matplotlib ``Axes``.
        scan: The scan.
        uam: Its UAM (default: rebuilt from ``scan.spec``).
        polygon: Also shade the reachable region (stop points by ray angle).
        title: Panel title (default: robot name, controller, rays, area).
        legend: Draw a legend (below the axes) with the count of each stop reason.

    Returns:
        The data bounds ``[[x_min, z_min], [x_max, z_max]]`` in W [m] (stop points
        and the drawn configuration).
    """
    uam = _scan_uam(scan, uam)
    pts = scan.stop_points
    groups = [r.reason_group for r in scan.rays]
    if polygon and len(pts) >= 3:
        poly = scan.polygon()
        closed = np.vstack([poly, poly[:1]])
        ax.fill(closed[:, 0], closed[:, 1], color="0.93", zorder=0)
        ax.plot(closed[:, 0], closed[:, 1], "-", color="0.75", lw=0.6, zorder=1)
    counts = scan.stop_counts()
    for reason in counts:
        sel = np.array([g == reason for g in groups], dtype=bool)
        if not sel.any():
            continue
        ax.scatter(
            pts[sel, 0],
            pts[sel, 2],
            s=8,
            color=REASON_COLOURS.get(reason, "#bcbd22"),
            label=f"{REASON_LABELS.get(reason, reason)} ({int(sel.sum())})",
            zorder=2,
            linewidths=0,
        )
    q_full = uam.configuration(np.array(scan.settings.q0))
    drawn = draw_uam_xz(ax, uam, q_full, legend=legend)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.set_xlabel("x [m] (W)")
    ax.set_ylabel("z [m] (W)")
    ax.set_title(
        title
        if title is not None
        else f"{uam.name} · {scan.settings.controller} · {len(scan.rays)} rays · "
        f"area {scan.area_m2 * 1e4:.0f} cm²",
        fontsize=10,
    )
    if legend:
        ax.legend(
            loc="upper center",
            bbox_to_anchor=(0.5, -0.09),
            ncol=3,
            fontsize=7,
            frameon=False,
            markerscale=1.2,
        )
    every = np.vstack(
        [
            pts[:, [0, 2]],
            drawn["joints"],
            drawn["link_cogs"],
            drawn["uav_cog"][None],
            drawn["ee"][None],
        ]
    )
    return np.array([every.min(axis=0), every.max(axis=0)])


def plot_workspace(
    scan,
    path: str | os.PathLike | None = None,
    *,
    uam=None,
    polygon: bool = True,
    title: str | None = None,
    dpi: int = 150,
):
    """Figure 19 for one scan; saved to ``path`` (PNG, SVG, PDF by suffix) when given.

    Returns:
        The Matplotlib ``Figure`` (Agg canvas).

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    return plot_workspaces(
        [scan],
        path,
        uams=None if uam is None else [uam],
        polygon=polygon,
        titles=None if title is None else [title],
        dpi=dpi,
    )


def plot_workspaces(
    scans: Sequence,
    path: str | os.PathLike | None = None,
    *,
    uams: Sequence | None = None,
    polygon: bool = True,
    titles: Sequence[str] | None = None,
    dpi: int = 150,
    height: float = 6.0,
):
    """Figure 19 side by side (e.g. 3 DOF left, 4 DOF right), equal scales, shared limits.

    Args:
        scans: The scans, one panel each.
        path: Output file (format by suffix), or ``None``.
        uams: Their UAMs (default: rebuilt from each ``scan.spec``).
        polygon: Shade the reachable regions.
        titles: Panel titles.
        dpi: Resolution of raster output.
        height: Height of the plotting area [in]; panel widths follow the data aspect.

    Returns:
        The Matplotlib ``Figure`` (Agg canvas).

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    scans = list(scans)
    if path is not None:
        path = Path(path)
        folder = path.parent if str(path.parent) else Path(".")
        if not folder.is_dir():
            raise FileNotFoundError(f"output folder does not exist: {folder}")
    fig = Figure(layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(scans), squeeze=False)[0]
    bounds = [
        draw_workspace(
            ax,
            scan,
            uam=None if uams is None else uams[i],
            polygon=polygon,
            title=None if titles is None else titles[i],
        )
        for i, (ax, scan) in enumerate(zip(axes, scans, strict=True))
    ]
    lo = np.min([b[0] for b in bounds], axis=0)
    hi = np.max([b[1] for b in bounds], axis=0)
    pad = 0.06 * float(np.max(hi - lo)) + 0.01
    lo, hi = lo - pad, hi + pad
    for ax in axes:
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal", adjustable="box")
    width = float(np.clip(height * (hi[0] - lo[0]) / (hi[1] - lo[1]), 3.2, 9.0))
    fig.set_size_inches(len(scans) * (width + 0.9) + 0.2, height + 1.9)
    if path is not None:
        _save_atomic(fig, path, dpi)
    return fig


def _save_atomic(fig, path: Path, dpi: int) -> None:
    from .figures import save_figure

    save_figure(fig, path, dpi)
