"""Figures 8/10/.../18: joint angles, UAV x, z and phi, arm torque and EE error over time.

Matplotlib on the Agg canvas (object API, no pyplot). One column per run; rows share a y
axis only when the runs' ranges are comparable, so no run is flattened by another's scale.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..result import Result
from .figures import finish, new_figure
from .runs import Results, run_caption, run_labels
from .style import controller_color, controller_label

__all__ = [
    "SHARE_Y_RATIO",
    "panel_title",
    "plot_timeseries",
    "run_captions",
    "share_y",
]


def panel_title(ax, label: str, extra: str | None = None, fontsize: float = 9) -> None:
    """Title a panel with the run's display name, in its controller's colour."""
    text = controller_label(label) if extra is None else f"{controller_label(label)}\n{extra}"
    ax.set_title(text, fontsize=fontsize, color=controller_color(label))


# ============================================================================ time series (Fig. 8)
#: The quantities of the time plots: y label, and (values (n, k), curve names or None).
_SERIES = (
    ("joint angles q [rad]", lambda r: (r.q, [f"q{i + 1}" for i in range(r.q.shape[1])])),
    ("UAV x − x₀ [m]", lambda r: (r.W_p_B[:, :1] - r.W_p_B[0, 0], None)),
    ("UAV z − z₀ [mm]", lambda r: (1e3 * (r.W_p_B[:, 2:3] - r.W_p_B[0, 2]), None)),
    ("UAV φ [mrad]", lambda r: (1e3 * r.phi[:, None], None)),
    ("arm torque on UAV [N·m]", lambda r: (r.torque[:, None], None)),
    ("EE error [mm]", lambda r: (1e3 * r.ee_error[:, None], None)),
)
#: Runs whose ranges of a quantity differ by more than this factor get their own y axes.
SHARE_Y_RATIO = 3.0


def share_y(ranges: Sequence[float], ratio: float = SHARE_Y_RATIO) -> bool:
    """Whether panels of these value ranges may share a y axis (no run flattened).

    Args:
        ranges: Peak-to-peak value of each run.
        ratio: Largest allowed ratio of the largest to the smallest range.
    """
    r = [max(float(x), 1e-12) for x in ranges]
    return max(r) <= ratio * min(r)


def run_captions(runs: Sequence[tuple[str, Result]]) -> tuple[str, list[str | None]]:
    """Figure caption naming every run's robot and trajectory, and per-panel extra lines.

    When all runs share robot and trajectory the caption names them once and the panels
    need no extra line; otherwise each panel gets its own ``robot · trajectory``.
    """
    caps = [run_caption(r) or label for label, r in runs]
    if len(set(caps)) <= 1:
        return caps[0], [None] * len(runs)
    text = "; ".join(
        f"{controller_label(label)}: {c}" for (label, _), c in zip(runs, caps, strict=True)
    )
    return text, list(caps)


def _series_axes(fig, n_runs: int, n_rows: int) -> np.ndarray:
    """Axes (quantity, run); a single run gets its quantities in 2 columns."""
    if n_runs > 1:
        return fig.subplots(n_rows, n_runs, squeeze=False, sharex="col")
    grid = fig.subplots((n_rows + 1) // 2, 2, squeeze=False, sharex=True)
    return grid.reshape(-1)[:n_rows, None]


def plot_timeseries(
    results: Results,
    *,
    path: str | os.PathLike | None = None,
    dpi: int = 150,
    title: str | None = None,
) -> Any:
    """Time plots: joint angles, UAV x, z, phi, arm torque on the UAV, EE error.

    One column per run (e.g. minimum joint velocities left, gradient projection right);
    a row shares its y axis across the runs unless their ranges differ by more than
    :data:`SHARE_Y_RATIO` (then each run keeps its own scale). A single run is laid out
    in two columns of quantities (about 1000 x 700 px at 150 dpi). Legends sit outside
    the axes. The UAV translations are displacements from the start; the torque is the
    arm's torque on the UAV about body y at the UAV CoG
    (:attr:`Result.torque <pinuam.result.Result.torque>`).

    Args:
        results: A result, a list or a dict ``label -> Result``.
        path: Save the figure there when given.
        dpi: Resolution of the saved file.
        title: Figure title.

    Returns:
        The matplotlib ``Figure``.
    """
    runs = run_labels(results)
    n = len(runs)
    fig = new_figure(6.7, 4.7) if n == 1 else new_figure(4.6 * n + 1.0, 1.45 * len(_SERIES) + 0.9)
    axes = _series_axes(fig, n, len(_SERIES))
    _, extra = run_captions(runs)
    for row, (ylabel, get) in enumerate(_SERIES):
        values = [get(r)[0] for _, r in runs]
        for col, ((_, r), y) in enumerate(zip(runs, values, strict=True)):
            ax = axes[row, col]
            names = get(r)[1]
            for i in range(y.shape[1]):
                ax.plot(r.t, y[:, i], lw=1.1, label=None if names is None else names[i])
            ax.grid(True, lw=0.4, alpha=0.5)
            if col == 0 or n == 1:
                ax.set_ylabel(ylabel, fontsize=8 if n == 1 else 9)
            if names is not None and col == n - 1:
                ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
        if n > 1 and share_y([np.ptp(y) for y in values]):
            for col in range(1, n):
                axes[row, col].sharey(axes[row, 0])
    for col, (label, r) in enumerate(runs):
        panel_title(axes[0, col], label, extra[col], fontsize=10)
        if r.stop_reason != "completed":
            stop = f"stopped: {r.stop_reason}"
            axes[0, col].annotate(
                stop, (0.01, 0.02), xycoords="axes fraction", fontsize=7, color="crimson"
            )
    for ax in axes[-1, :] if n > 1 else axes[-2:, 0]:
        ax.set_xlabel("t [s]")
    return finish(fig, title, path, dpi)
