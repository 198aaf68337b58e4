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

import numpy as np

from ..errors import ParameterError
from ..model import UAM
from ..result import Result
from ._common import (
    CONTROLLER_LABELS,
    CONTROLLERS,
    Results,
    arm_points,
    check_result_matches,
    configuration,
    label_results,
    stage_bounds,
    uam_for_result,
)

#: Paper colours.
LINK_COLOR = "#1f3fbf"
UAV_COG_COLOR = "#10a010"
LINK_COG_COLOR = "#2ecc40"
EE_COLOR = "#d62728"
UAV_COLOR = "0.45"

#: The paper's trajectories and arms, in figure order (Figures 7-18).
PAPER_TRAJECTORIES = ("horizontal-line", "tilted-line", "circle")
PAPER_DOFS = (3, 4)


def _new_figure(width: float, height: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: str | os.PathLike, dpi: int = 150) -> Path:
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


def _finish(fig, title: str | None, path, dpi: int):
    """Title the figure, save it when ``path`` is given, and return it."""
    if title:
        fig.suptitle(title, fontsize=11)
    if path is not None:
        save_figure(fig, path, dpi)
    return fig


def to_png(fig, dpi: int = 100) -> bytes:
    """The figure as PNG bytes (e.g. for ``IPython.display.Image``)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _uams_for(runs: list[tuple[str, Result]], uam: UAM | None) -> list[UAM]:
    cache: dict[str, UAM] = {}
    out = []
    for _, r in runs:
        if uam is None:
            key = str(r.meta.get("robot", ""))
            if key not in cache:
                cache[key] = uam_for_result(r)
            u = cache[key]
        else:
            u = uam
        check_result_matches(u, r)
        out.append(u)
    return out


def _title(label: str) -> str:
    return CONTROLLER_LABELS.get(label, label)


# ============================================================================ the arm in xz
def draw_uam_xz(ax, uam: UAM, q_full: np.ndarray, *, alpha: float = 1.0, legend: bool = False,
                uav: bool = True, zorder: float = 3.0, ee_label: str = "EE") -> dict:
    """Draw one configuration in the W xz plane, the paper's way.

    UAV CoG large green marker, joints black circles, links blue lines, link CoGs green
    markers, EE red marker; the UAV is a grey bar along its body x axis (shows phi) and
    the mount from the UAV CoG to joint 1 a dashed grey line.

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
    xz = [0, 2]
    lab = (lambda s: s) if legend else (lambda s: None)
    if uav:
        quat = np.asarray(q_full[3:7], float)
        from ..result import quat_to_matrix

        R = quat_to_matrix(quat[None, :])[0]
        half = 0.5 * _uav_span(uam)
        ends = np.array([pts.uav_cog - half * R[:, 0], pts.uav_cog + half * R[:, 0]])
        ax.plot(ends[:, 0], ends[:, 2], "-", color=UAV_COLOR, lw=3.0, alpha=alpha,
                solid_capstyle="butt", zorder=zorder - 0.5, label=lab("UAV"))
    chain = pts.chain
    ax.plot([pts.uav_cog[0], chain[0, 0]], [pts.uav_cog[2], chain[0, 2]], "--", color="0.5",
            lw=1.0, alpha=alpha, zorder=zorder)
    ax.plot(chain[:, 0], chain[:, 2], "-", color=LINK_COLOR, lw=2.0, alpha=alpha,
            zorder=zorder, label=lab("links"))
    ax.plot(pts.joints[:, 0], pts.joints[:, 2], "o", mfc="white", mec="black", mew=1.3, ms=6,
            alpha=alpha, zorder=zorder + 0.1, label=lab("joints"))
    ax.plot(pts.link_cogs[:, 0], pts.link_cogs[:, 2], "o", color=LINK_COG_COLOR, mec="black",
            mew=0.4, ms=4, alpha=alpha, zorder=zorder + 0.2, label=lab("link CoG"))
    ax.plot(pts.uav_cog[0], pts.uav_cog[2], "o", color=UAV_COG_COLOR, mec="black", mew=0.6,
            ms=11, alpha=alpha, zorder=zorder + 0.2, label=lab("UAV CoG"))
    ax.plot(pts.ee[0], pts.ee[2], "o", color=EE_COLOR, mec="black", mew=0.5, ms=6,
            alpha=alpha, zorder=zorder + 0.3, label=lab(ee_label))
    return {"uav_cog": pts.uav_cog[xz], "joints": pts.joints[:, xz],
            "link_cogs": pts.link_cogs[:, xz], "ee": pts.ee[xz]}


def _uav_span(uam: UAM) -> float:
    """Width of the UAV bar [m]: the base body's box visual (x size) if any, else 0.3 m."""
    for go in uam.visual_model.geometryObjects:
        if go.parentJoint == UAM.BASE_JOINT_ID and type(go.geometry).__name__ == "Box":
            return float(2.0 * go.geometry.halfSide[0])
    return 0.3


# ============================================================================ strobe (Fig. 7)
def plot_strobe(
    results: Results,
    uam: UAM | None = None,
    *,
    per_stage: int = 5,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
    title: str | None = None,
):
    """2D stroboscopic figure: one row per trajectory stage, one column per run.

    Each panel draws the arm at ``per_stage`` evenly spaced instants of the stage (its
    start to its end, later poses more opaque), the desired EE path (thin red line) and
    the EE positions at those instants (red markers). All panels share axis limits and an
    equal aspect, so the controllers compare at a glance.

    Args:
        results: A :class:`~pinuam.result.Result`, a list of them or a dict
            ``label -> Result`` (labels default to the controller names).
        uam: The UAM of the results; default rebuilt from ``result.meta['robot']``.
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
    runs = label_results(results)
    uams = _uams_for(runs, uam)
    stages = [stage_bounds(r) for _, r in runs]
    n_rows = max(len(s) for s in stages)
    # rows drawn per panel, and the common limits (equal aspect, shared axes)
    panels: dict[tuple[int, int], np.ndarray] = {}
    xs: list[np.ndarray] = []
    zs: list[np.ndarray] = []
    for col, ((_, r), u, bounds) in enumerate(zip(runs, uams, stages, strict=True)):
        t = np.asarray(r.t)
        xs.append(r.W_p_EE_des[:, 0])
        zs.append(r.W_p_EE_des[:, 2])
        for row, (a, b) in enumerate(bounds):
            rows = np.unique(np.searchsorted(t, np.linspace(a, b, int(per_stage)) - 1e-9)
                             .clip(0, len(t) - 1))
            panels[(row, col)] = rows
            for k in rows:
                pts = arm_points(u, configuration(r, int(k)))
                allp = np.vstack([pts.uav_cog, pts.joints, pts.ee])
                xs.append(allp[:, 0])
                zs.append(allp[:, 2])
    x, z = np.concatenate(xs), np.concatenate(zs)
    pad = 0.08 * max(np.ptp(x), np.ptp(z), 0.05)
    xlim = (x.min() - pad - 0.04, x.max() + pad + 0.04)
    zlim = (z.min() - pad, z.max() + pad)
    panel_h = 3.0
    panel_w = float(np.clip(panel_h * (xlim[1] - xlim[0]) / (zlim[1] - zlim[0]), 1.6, 7.0))
    fig = _new_figure(len(runs) * (panel_w + 0.7) + 0.3, n_rows * (panel_h + 0.5) + 0.9)
    axes = fig.subplots(n_rows, len(runs), squeeze=False, sharex=True, sharey=True)
    for col, ((label, r), u, bounds) in enumerate(zip(runs, uams, stages, strict=True)):
        t = np.asarray(r.t)
        for row in range(n_rows):
            ax = axes[row, col]
            if row >= len(bounds):
                ax.set_axis_off()
                continue
            a, b = bounds[row]
            sel = (t >= a - 1e-9) & (t <= b + 1e-9)
            ax.plot(r.W_p_EE_des[sel, 0], r.W_p_EE_des[sel, 2], "-", color=EE_COLOR, lw=0.8,
                    alpha=0.8, zorder=1, label="desired EE path" if row == 0 else None)
            ax.plot(r.W_p_EE_des[:, 0], r.W_p_EE_des[:, 2], ":", color=EE_COLOR, lw=0.5,
                    alpha=0.4, zorder=0.5)
            rows = panels[(row, col)]
            for i, k in enumerate(rows):
                alpha = 0.3 + 0.7 * (i + 1) / len(rows)
                draw_uam_xz(ax, u, configuration(r, int(k)), alpha=alpha,
                            legend=(row == 0 and col == 0 and i == len(rows) - 1),
                            zorder=3 + i)
            stage = f"stage {row + 1}: {a:.2f}-{b:.2f} s"
            ax.set_title(f"{_title(label)}\n{stage}" if row == 0 else stage, fontsize=9)
            ax.set_aspect("equal", adjustable="box")
            ax.grid(True, lw=0.4, alpha=0.5)
            if row == n_rows - 1 or row == len(bounds) - 1:
                ax.set_xlabel("x [m] (W)")
            if col == 0:
                ax.set_ylabel("z [m] (W)")
    axes[0, 0].set_xlim(*xlim)
    axes[0, 0].set_ylim(*zlim)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(4, len(handles)),
                   fontsize=8, frameon=False)
    return _finish(fig, title, path, dpi)


# ============================================================================ time series (Fig. 8)
def plot_timeseries(
    results: Results,
    *,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
    title: str | None = None,
):
    """Time plots: joint angles, UAV x, z, phi, arm torque on the UAV, EE error.

    One column per run (e.g. minimum joint velocities left, gradient projection right),
    the y axes shared along each row so the runs compare directly. The UAV translations
    are displacements from the start; the torque is the arm's torque on the UAV about body
    y at the UAV CoG (:attr:`Result.torque <pinuam.result.Result.torque>`).

    Args:
        results: A result, a list or a dict ``label -> Result``.
        path: Save the figure there when given.
        dpi: Resolution of the saved file.
        title: Figure title.

    Returns:
        The matplotlib ``Figure``.
    """
    runs = label_results(results)
    rows = (
        ("joint angles q [rad]", lambda r: (r.q, [f"q{i + 1}" for i in range(r.q.shape[1])])),
        ("UAV x − x₀ [m]", lambda r: (r.W_p_B[:, :1] - r.W_p_B[0, 0], None)),
        ("UAV z − z₀ [mm]", lambda r: (1e3 * (r.W_p_B[:, 2:3] - r.W_p_B[0, 2]), None)),
        ("UAV φ [mrad]", lambda r: (1e3 * r.phi[:, None], None)),
        ("arm torque on UAV [N·m]", lambda r: (r.torque[:, None], None)),
        ("EE error [mm]", lambda r: (1e3 * r.ee_error[:, None], None)),
    )
    fig = _new_figure(5.2 * len(runs), 1.9 * len(rows) + 0.8)
    axes = fig.subplots(len(rows), len(runs), squeeze=False, sharex="col", sharey="row")
    for col, (label, r) in enumerate(runs):
        for row, (ylabel, get) in enumerate(rows):
            ax = axes[row, col]
            y, names = get(r)
            for i in range(y.shape[1]):
                ax.plot(r.t, y[:, i], lw=1.1, label=None if names is None else names[i])
            ax.grid(True, lw=0.4, alpha=0.5)
            if col == 0:
                ax.set_ylabel(ylabel, fontsize=9)
            if names is not None and col == len(runs) - 1:
                ax.legend(fontsize=7, loc="best", ncol=2)
        axes[0, col].set_title(_title(label), fontsize=10)
        axes[-1, col].set_xlabel("t [s]")
        stop = r.stop_reason
        if stop != "completed":
            axes[0, col].annotate(f"stopped: {stop}", (0.01, 0.02), xycoords="axes fraction",
                                  fontsize=7, color="crimson")
    return _finish(fig, title, path, dpi)


# ============================================================================ trajectories (Fig. 4)
def plot_trajectory(
    trajectory: str = "horizontal-line",
    dofs: Sequence[int] = PAPER_DOFS,
    *,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
):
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
    fig = _new_figure(4.4 * max(2, len(dofs)), 7.0)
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
        axq.plot(path_xyz[:, 0], path_xyz[:, 2], "-", color=EE_COLOR, lw=1.2,
                 label="desired path" if i == 0 else None)
        axq.set_aspect("equal", adjustable="datalim")
        axq.grid(True, lw=0.4, alpha=0.5)
        axq.set_title(f"{n} DOF initial configuration", fontsize=10)
        axq.set_xlabel("x [m] (W)")
        axq.set_ylabel("z [m] (W)")
        del pts
    handles, labels = fig.axes[1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(handles), fontsize=8,
               frameon=False)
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
    try:
        from ..paper import run_cases
    except ImportError:  # pragma: no cover - pinuam.paper is part of the package
        run_cases = None
    if run_cases is not None:
        return dict(run_cases())
    from ..sim import simulate

    out = {}
    for d in PAPER_DOFS:
        u = UAM.planar(d)
        for tr in PAPER_TRAJECTORIES:
            for c in CONTROLLERS:
                out[(tr, d, c)] = simulate(u, tr, c)
    return out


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
            written.append(save_figure(plot_trajectory(tr), out / f"fig{4 + i:02d}_trajectory_"
                                       f"{tr}.png", dpi))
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
            written.append(save_figure(fig, out / f"fig{n_strobe:02d}_strobe_{tr}_{d}dof.png",
                                       dpi))
            fig = plot_timeseries(runs, title=f"Figure {n_time} · joints, UAV motion, torque, "
                                  f"EE error · {caption}")
            written.append(save_figure(fig, out / f"fig{n_time:02d}_timeseries_{tr}_{d}dof.png",
                                       dpi))
    return written
