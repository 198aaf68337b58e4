"""Paper-style figures with matplotlib (Agg canvas, object API: no pyplot, no global backend).

* :func:`plot_timeseries` — Figures 8/10/12/14/16/18: joint angles, UAV x, z and phi,
  the arm torque on the UAV and the EE error, one column per controller.
* :func:`plot_strobe` — Figures 7/9/11/13/15/17: the arm in the W xz plane at instants
  of each trajectory stage (UAV CoG large green marker, joints black circles, links blue
  lines, link CoGs green markers, EE positions red markers), one column per controller.
* :func:`plot_trajectory` — Figures 4-6: the desired EE velocity profile and the initial
  configurations of the 3 and 4 DOF UAMs with the desired path.
* :func:`write_paper_figures` — every figure above for the paper's 12 cases.

All positions are in the inertial frame W (x right, z up) [m]; angles [rad].
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ParameterError
from ..model import UAM
from ..result import Result
from ._common import arm_points, configuration
from .figures import draw_uam_xz, finish, new_figure, save_figure
from .figures import to_png as to_png  # re-exported
from .runs import Results, run_labels, run_stages, run_uams
from .style import CONTROLLERS, EE_COLOR, EE_DESIRED_COLOR
from .style import LINK_COG_COLOR as LINK_COG_COLOR  # re-exported: the paper palette
from .style import LINK_COLOR as LINK_COLOR
from .style import UAV_COG_COLOR as UAV_COG_COLOR
from .style import UAV_COLOR as UAV_COLOR
from .timeseries_plot import SHARE_Y_RATIO, panel_title, plot_timeseries, run_captions, share_y

__all__ = [
    "PAPER_DOFS",
    "PAPER_TRAJECTORIES",
    "SHARE_Y_RATIO",
    "figure_numbers",
    "plot_strobe",
    "plot_timeseries",
    "plot_trajectory",
    "run_captions",
    "share_y",
    "write_paper_figures",
]

#: The paper's trajectories and arms, in figure order (Figures 7-18).
PAPER_TRAJECTORIES = ("horizontal-line", "tilted-line", "circle")
PAPER_DOFS = (3, 4)


# ============================================================================ strobe (Fig. 7)
def _stage_rows(t: np.ndarray, a: float, b: float, per_stage: int) -> np.ndarray:
    """Rows of ``per_stage`` evenly spaced instants from ``a`` to ``b`` [s]."""
    rows = np.searchsorted(t, np.linspace(a, b, int(per_stage)) - 1e-9).clip(0, len(t) - 1)
    return np.unique(rows)


def _strobe_limits(runs, uams, panels) -> tuple[tuple[float, float], tuple[float, float]]:
    """Common x and z limits [m] of the strobe panels: desired paths and every drawn pose."""
    xs: list[np.ndarray] = [r.W_p_EE_des[:, 0] for _, r in runs]
    zs: list[np.ndarray] = [r.W_p_EE_des[:, 2] for _, r in runs]
    for (_, col), rows in panels.items():
        r, u = runs[col][1], uams[col]
        for k in rows:
            pts = arm_points(u, configuration(r, int(k)))
            allp = np.vstack([pts.uav_cog, pts.joints, pts.ee])
            xs.append(allp[:, 0])
            zs.append(allp[:, 2])
    x, z = np.concatenate(xs), np.concatenate(zs)
    pad = 0.08 * max(np.ptp(x), np.ptp(z), 0.05)
    return (x.min() - pad - 0.04, x.max() + pad + 0.04), (z.min() - pad, z.max() + pad)


def _strobe_panel(ax, r: Result, u: UAM, bounds, row: int, rows, legend: bool) -> None:
    """One panel: the stage's desired path, the whole path dotted, the poses at ``rows``."""
    a, b = bounds[row]
    t = np.asarray(r.t)
    sel = (t >= a - 1e-9) & (t <= b + 1e-9)
    des = r.W_p_EE_des
    # the whole desired path dashed, the stage's part of it under it as a light red band
    band = {"color": EE_COLOR, "lw": 3.0, "alpha": 0.25, "solid_capstyle": "round"}
    stage_label = "desired EE path, this stage" if legend else None
    ax.plot(des[sel, 0], des[sel, 2], "-", zorder=1, label=stage_label, **band)
    dashed = {"ls": (0, (4, 2)), "color": EE_DESIRED_COLOR, "lw": 0.9, "alpha": 0.85}
    ax.plot(des[:, 0], des[:, 2], zorder=20, label="desired EE path" if legend else None, **dashed)
    for i, k in enumerate(rows):
        # earlier poses light, the last of the stage solid
        alpha = 0.12 + 0.88 * ((i + 1) / len(rows)) ** 2
        draw_uam_xz(
            ax,
            u,
            configuration(r, int(k)),
            alpha=alpha,
            legend=legend and i == len(rows) - 1,
            zorder=3 + i,
        )
    ax.set_aspect("equal", adjustable="box")
    ax.grid(True, lw=0.4, alpha=0.5)


def _strobe_axes(runs, uams, stages, panels, xlim, zlim) -> Any:
    """The figure of :func:`plot_strobe`, every panel drawn."""
    n_rows = max(len(s) for s in stages)
    panel_h = 3.0
    panel_w = float(np.clip(panel_h * (xlim[1] - xlim[0]) / (zlim[1] - zlim[0]), 1.6, 7.0))
    fig = new_figure(len(runs) * (panel_w + 0.7) + 0.3, n_rows * (panel_h + 0.5) + 0.9)
    axes = fig.subplots(n_rows, len(runs), squeeze=False, sharex=True, sharey=True)
    for col, ((label, r), u, bounds) in enumerate(zip(runs, uams, stages, strict=True)):
        for row in range(n_rows):
            ax = axes[row, col]
            if row >= len(bounds):
                ax.set_axis_off()
                continue
            legend = row == 0 and col == 0
            _strobe_panel(ax, r, u, bounds, row, panels[(row, col)], legend)
            a, b = bounds[row]
            stage = f"stage {row + 1}: {a:.2f}-{b:.2f} s"
            if row == 0:
                panel_title(ax, label, stage)
            else:
                ax.set_title(stage, fontsize=9)
            if row == n_rows - 1 or row == len(bounds) - 1:
                ax.set_xlabel("x [m] (W)")
            if col == 0:
                ax.set_ylabel("z [m] (W)")
    axes[0, 0].set_xlim(*xlim)
    axes[0, 0].set_ylim(*zlim)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(
            handles,
            labels,
            loc="outside lower center",
            ncol=max(1, min(4, len(handles), int(fig.get_figwidth() / 2.0))),  # ~2 in a label
            fontsize=8,
            frameon=False,
        )
    return fig


def plot_strobe(
    results: Results,
    uam: UAM | None = None,
    *,
    per_stage: int = 4,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
    title: str | None = None,
) -> Any:
    """2D stroboscopic figure: one row per trajectory stage, one column per run.

    Each panel draws the arm at ``per_stage`` evenly spaced instants of the stage (its
    start to its end; earlier poses light, the last solid), the whole desired EE path
    (dashed black line) over the stage's part of it (light red band) and the EE positions
    at those instants (red markers). All panels share axis limits and an
    equal aspect, so the controllers compare at a glance.

    Args:
        results: A :class:`~pinuam.result.Result`, a list of them or a dict
            ``label -> Result`` (labels default to the controller names).
        uam: The UAM of the results; default rebuilt from each result
            (:func:`~pinuam.viz.runs.run_uam`).
        per_stage: Poses drawn per stage (>= 1).
        path: Save the figure there (PNG/SVG/PDF by suffix) when given.
        dpi: Resolution of the saved file.
        title: Figure title.

    Returns:
        The matplotlib ``Figure``.

    Raises:
        ParameterError: ``per_stage`` < 1.
        ModelError: a result does not fit the UAM or cannot be rebuilt.
        FileNotFoundError: the output folder does not exist.
    """
    if int(per_stage) != per_stage or per_stage < 1:
        raise ParameterError(f"per_stage must be a positive integer, got {per_stage!r}")
    runs = run_labels(results)
    uams = run_uams(runs, uam)
    stages = [run_stages(r) for _, r in runs]
    panels = {
        (row, col): _stage_rows(np.asarray(r.t), a, b, per_stage)
        for col, ((_, r), bounds) in enumerate(zip(runs, stages, strict=True))
        for row, (a, b) in enumerate(bounds)
    }
    xlim, zlim = _strobe_limits(runs, uams, panels)
    fig = _strobe_axes(runs, uams, stages, panels, xlim, zlim)
    return finish(fig, title, path, dpi)


# ============================================================================ trajectories (Fig. 4)
def plot_trajectory(
    trajectory: str = "horizontal-line",
    dofs: Sequence[int] = PAPER_DOFS,
    *,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
) -> Any:
    """Figures 4-6: desired EE velocity (top), initial configurations and desired path.

    Args:
        trajectory: A trajectory name or :class:`~pinuam.trajectories.Trajectory`.
        dofs: Arms drawn below (generated planar UAMs, Table 1).
        path: Save the figure there when given.
        dpi: Resolution of the saved file.
    """
    from ..posture import paper_posture
    from ..trajectories import get_trajectory

    traj = get_trajectory(trajectory)
    if not np.isfinite(traj.duration):
        raise ParameterError(f"trajectory {traj.name!r} is open-ended; give a finite one")
    t = np.linspace(0.0, traj.duration, 1500)
    disp, vel = traj.sample(t)
    fig = new_figure(4.4 * max(2, len(dofs)), 7.0)
    gs = fig.add_gridspec(2, len(dofs), height_ratios=[1, 1.6])
    ax = fig.add_subplot(gs[0, :])
    ax.plot(t, vel[:, 0], label="v_x")
    ax.plot(t, vel[:, 2], label="v_z")
    ax.plot(t, np.linalg.norm(vel, axis=1), "--", color="0.3", lw=0.9, label="|v|")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("desired EE velocity [m/s]")
    ax.set_title(f"{traj.name}: desired EE velocity (W)", fontsize=10)
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(fontsize=8)
    for i, n in enumerate(dofs):
        u = UAM.planar(int(n))
        q = u.configuration(paper_posture(u))
        axq = fig.add_subplot(gs[1, i])
        pts = draw_uam_xz(axq, u, q, legend=(i == 0))
        path_xyz = arm_points(u, q).ee + disp
        axq.plot(
            path_xyz[:, 0],
            path_xyz[:, 2],
            "-",
            color=EE_COLOR,
            lw=1.2,
            label="desired path" if i == 0 else None,
        )
        axq.set_aspect("equal", adjustable="datalim")
        axq.grid(True, lw=0.4, alpha=0.5)
        axq.set_title(f"{n} DOF initial configuration", fontsize=10)
        axq.set_xlabel("x [m] (W)")
        axq.set_ylabel("z [m] (W)")
        del pts
    handles, labels = fig.axes[1].get_legend_handles_labels()
    ncol = max(1, min(len(handles), int(fig.get_figwidth() / 1.9)))  # ~1.9 in a label
    fig.legend(handles, labels, loc="outside lower center", ncol=ncol, fontsize=8, frameon=False)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig


# ============================================================================ all the paper's
def figure_numbers(trajectory: str, dof: int) -> tuple[int, int]:
    """Paper numbers (strobe, time series) of a case: horizontal-line 3 DOF → (7, 8) ..."""
    i = PAPER_TRAJECTORIES.index(trajectory)
    j = PAPER_DOFS.index(int(dof))
    first = 7 + 4 * i + 2 * j
    return first, first + 1


def _run_paper_cases() -> dict[tuple[str, int, str], Result]:
    from ..paper import run_cases

    return dict(run_cases())


def write_paper_figures(
    out_dir: str | os.PathLike,
    results: Mapping[tuple[str, int, str], Result] | None = None,
    *,
    dpi: int = 120,
    trajectories: bool = True,
) -> list[Path]:
    """Write every figure of the paper we reproduce into ``out_dir`` and return the paths.

    Figures 7-18, for each trajectory x DOF: ``figNN_strobe_<trajectory>_<n>dof.png``
    (Figures 7, 9, ...) and ``figNN_timeseries_<trajectory>_<n>dof.png`` (8, 10, ...),
    both controllers side by side (left minimum joint velocities, right gradient
    projection). With ``trajectories``, also Figures 4-6
    (``figNN_trajectory_<trajectory>.png``). Figure 19 (workspace) is
    :mod:`pinuam.viz.workspace_plot`'s.

    Args:
        out_dir: Output folder (created if missing; its parent must exist).
        results: ``{(trajectory, dof, controller): Result}``; default: run the 12 cases.
            With a partial dict, only the (trajectory, dof) pairs present are drawn (with
            the controllers present).
        dpi: Resolution of the PNGs.
        trajectories: Also write Figures 4-6 (no simulation needed).

    Raises:
        FileNotFoundError: the parent of ``out_dir`` does not exist.
    """
    from ..fileio import check_output_folder

    out = check_output_folder(out_dir)
    out.mkdir(exist_ok=True)
    if results is None:
        results = _run_paper_cases()
    written: list[Path] = []
    if trajectories:
        for i, tr in enumerate(PAPER_TRAJECTORIES):
            written.append(
                save_figure(plot_trajectory(tr), out / f"fig{4 + i:02d}_trajectory_{tr}.png", dpi)
            )
    models: dict[int, UAM] = {}
    for tr in PAPER_TRAJECTORIES:
        for d in PAPER_DOFS:
            runs = {c: results[(tr, d, c)] for c in CONTROLLERS if (tr, d, c) in results}
            if not runs:
                continue
            u = models.setdefault(d, UAM.planar(d))
            n_strobe, n_time = figure_numbers(tr, d)
            caption = f"{tr}, {d} DOF"
            fig = plot_strobe(runs, u, title=f"Figure {n_strobe} · stroboscopic view · {caption}")
            written.append(save_figure(fig, out / f"fig{n_strobe:02d}_strobe_{tr}_{d}dof.png", dpi))
            fig = plot_timeseries(
                runs, title=f"Figure {n_time} · joints, UAV motion, torque, EE error · {caption}"
            )
            written.append(
                save_figure(fig, out / f"fig{n_time:02d}_timeseries_{tr}_{d}dof.png", dpi)
            )
    return written
