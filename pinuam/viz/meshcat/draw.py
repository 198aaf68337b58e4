"""Drawing API: stroboscopic views, animations and single poses into any meshcat visualizer.

Like the paper's Figures 7/9/11/13/15/17, a *stroboscopic* scene shows the whole UAM
as translucent ghosts at ``n`` evenly spaced instants and solid at the final instant,
with the UAV CoG, the joints, the link CoGs and the EE positions marked (the paper
palette of :mod:`pinuam.viz.style`), the actual EE path (red line) and the desired path
(dashed black line). Several runs (e.g. both IK controllers) are laid side by side along
+x, labelled, and the camera looks at the xz plane (along +y).

What to draw is a :class:`StrobeStyle`, where to put it a
:class:`~pinuam.viz.meshcat.scene.Layout`; animations are
:mod:`pinuam.viz.meshcat.animation`'s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import meshcat
import numpy as np

from ...errors import ParameterError
from ...model import UAM
from .._common import configuration, ghost_indices
from ..runs import Results, run_labels, run_uams
from ..style import EE_DESIRED_COLOR, EE_PATH_COLOR, GHOST_RGBA
from .geometry import line_geometry
from .markers import add_markers, marker_radii
from .offline import offline_visualizer
from .scene import (
    ROOT,
    Layout,
    Run,
    SceneLayout,
    SceneObject,
    add_robot,
    frame_camera,
    layout_runs,
    scene_floor,
)

__all__ = [
    "StrobeStyle",
    "check_ghosts",
    "check_rgba",
    "draw_pose",
    "draw_run_static",
    "draw_strobe",
    "make_runs",
    "strobe_html",
]


def check_rgba(rgba: Sequence[float]) -> tuple[float, float, float, float]:
    """``rgba`` as 4 floats.

    Raises:
        ParameterError: not 4 numbers in [0, 1].
    """
    c = tuple(float(x) for x in rgba)
    if len(c) != 4 or not all(0.0 <= x <= 1.0 for x in c):
        raise ParameterError(f"ghost colour must be 4 numbers in [0, 1] (RGBA), got {rgba!r}")
    return (c[0], c[1], c[2], c[3])


def check_ghosts(n: int) -> int:
    """``n`` as an int.

    Raises:
        ValueError: not a non-negative integer.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"number of ghosts must be a non-negative integer, got {n!r}")
    return int(n)


@dataclass(frozen=True)
class StrobeStyle:
    """What a stroboscopic view draws of each run.

    Attributes:
        n_ghosts: Translucent ghosts of the whole UAM per run (>= 0).
        ghost_rgba: Ghost colour and opacity, RGBA in [0, 1].
        final: Draw the solid final pose.
        markers: Draw the paper's markers at every drawn instant.

    Raises:
        ParameterError: bad ``ghost_rgba``.
        ValueError: negative ``n_ghosts``.
    """

    n_ghosts: int = 8
    ghost_rgba: tuple[float, float, float, float] = GHOST_RGBA
    final: bool = True
    markers: bool = True

    def __post_init__(self) -> None:
        """Check and normalise the fields."""
        object.__setattr__(self, "n_ghosts", check_ghosts(self.n_ghosts))
        object.__setattr__(self, "ghost_rgba", check_rgba(self.ghost_rgba))


def make_runs(results: Results, uam: UAM | None) -> list[Run]:
    """The labelled runs with their (checked) UAMs, in the order given."""
    labelled = run_labels(results)
    uams = run_uams(labelled, uam)
    return [
        Run(label.replace("/", "-"), u, r) for (label, r), u in zip(labelled, uams, strict=True)
    ]


# ============================================================================ strobe
def draw_strobe(
    vis: meshcat.Visualizer,
    results: Results,
    uam: UAM | None = None,
    style: StrobeStyle | None = None,
    layout: Layout | None = None,
) -> SceneLayout:
    """Draw a stroboscopic view of one or more results into a meshcat visualizer.

    Each run shows ``style.n_ghosts`` translucent ghosts of the whole UAM at the evenly
    spaced instants of :func:`~pinuam.viz._common.ghost_indices`, the solid UAM at the final
    instant, markers at every drawn instant (UAV CoG large green, joints black, link CoGs
    green, EE red), the actual EE path (red line) and the desired path (black line).
    Runs are placed side by side along +x (in the order given) and labelled.

    Args:
        vis: A meshcat visualizer (:func:`offline_visualizer` or :attr:`LiveViewer.vis`).
        results: A :class:`~pinuam.result.Result`, a list of them, or a dict
            ``label -> Result`` (labels default to the controller names).
        uam: The UAM of the results; default rebuilt from each result
            (:func:`~pinuam.viz.runs.run_uam`).
        style: What to draw; default :class:`StrobeStyle()`.
        layout: Where to put the runs and whether to frame the camera; default
            :class:`Layout()`.

    Returns:
        Where the runs were placed.

    Raises:
        ModelError: a result does not fit the UAM, or its robot cannot be rebuilt.
    """
    style = style or StrobeStyle()
    layout = layout or Layout()
    runs = make_runs(results, uam)
    for run in runs:
        r = run.result
        assert r is not None
        idx = [int(i) for i in ghost_indices(r, style.n_ghosts)]
        if style.final:
            idx.append(len(r.t) - 1)
        run.rows = idx
        run.q = [configuration(r, k) for k in idx] or [configuration(r, len(r.t) - 1)]
    placed = layout_runs(runs, layout)
    obj = SceneObject("strobe")
    for run in runs:
        draw_run_static(obj, run, style.ghost_rgba, style.final, style.markers, layout.labels)
    vis[ROOT]["strobe"].set_object(obj)
    if layout.camera:
        frame_camera(vis, placed, floor=scene_floor(runs))
    return placed


def draw_run_static(
    obj: SceneObject,
    run: Run,
    ghost_rgba: Sequence[float],
    final: bool,
    markers: bool,
    labels: bool,
) -> None:
    """A run's ghosts (and final pose), their markers, the EE paths and its label."""
    group = obj.group(run.label)
    obj.root["children"].append(group)
    data = run.uam.model.createData()
    r = run.result
    assert r is not None
    radii = marker_radii(run.uam, configuration(r, 0))
    n = len(run.rows)
    for i, (k, q) in enumerate(zip(run.rows, run.q, strict=True)):
        is_final = final and i == n - 1
        name = "final" if is_final else f"ghost t={r.t[k]:.2f}s"
        add_robot(obj, group, run, q, name, None if is_final else ghost_rgba, data)
        if markers:
            add_markers(obj, group, run, q, radii, f"markers t={r.t[k]:.2f}s")
    _draw_paths(obj, group, run)
    if labels:
        size = run.label_size
        x = (run.lo[0] + run.hi[0]) / 2 + run.offset[0]
        obj.text(group, run.label, np.array([x, 0.0, run.hi[2] + 0.12 * size]), size)


def _draw_paths(obj: SceneObject, group: dict, run: Run) -> None:
    """The actual EE path solid red, the desired path dashed black over it: both visible."""
    r = run.result
    assert r is not None
    paths = (
        ("EE path", r.W_p_EE, EE_PATH_COLOR, False),
        ("EE desired path", r.W_p_EE_des, EE_DESIRED_COLOR, True),
    )
    for name, pts, color, dashed in paths:
        gid = obj.geometry(f"line:{run.label}:{name}", line_geometry(pts + run.offset))
        kind = "LineDashedMaterial" if dashed else "LineBasicMaterial"
        mid = obj.material(color, 1.0, kind=kind, overlay=True)
        if dashed:
            key = obj.material_key(color, 1.0, kind, True)
            obj.materials[key].update(dashSize=0.006, gapSize=0.004)
        order = 12 if dashed else 11
        obj.mesh(group, name, gid, mid, np.eye(4), kind="Line", render_order=order)


# ============================================================================ one pose
def draw_pose(
    vis: meshcat.Visualizer,
    uam: UAM,
    q: Sequence[float] | np.ndarray | None = None,
    *,
    rgba: Sequence[float] | None = None,
    markers: bool = True,
    name: str = "pose",
    camera: bool = True,
) -> SceneLayout:
    """Draw the UAM at one configuration (default: the neutral pose, arm hanging down).

    Args:
        vis: A meshcat visualizer.
        uam: The UAM.
        q: Full configuration (size ``nq``) or arm angles (size ``n_dof``) [rad].
        rgba: One colour for the whole robot; default the model's colours.
        markers: Draw the paper's markers.
        name: Node name under ``/meshcat/pinuam``.
        camera: Frame the camera on the robot.

    Returns:
        Where the pose was placed.

    Raises:
        ParameterError: ``q`` has the wrong size, or bad ``rgba``.
    """
    qv = np.zeros(uam.n_dof) if q is None else np.asarray(q, float).reshape(-1)
    if qv.size == uam.n_dof:
        qv = uam.configuration(qv)
    if qv.size != uam.model.nq:
        raise ParameterError(
            f"configuration must have {uam.model.nq} or {uam.n_dof} values, got {qv.size}"
        )
    color = None if rgba is None else check_rgba(rgba)
    run = Run(name, uam, None, q=[qv])
    placed = layout_runs([run], Layout(gap=0.0, labels=False))
    obj = SceneObject(name)
    add_robot(obj, obj.root, run, qv, name, color, uam.model.createData())
    if markers:
        add_markers(obj, obj.root, run, qv, marker_radii(uam, qv), "markers")
    vis[ROOT][name].set_object(obj)
    if camera:
        frame_camera(vis, placed, floor=scene_floor([run]))
    return placed


# ============================================================================ pages
def strobe_html(
    results: Results,
    uam: UAM | None = None,
    style: StrobeStyle | None = None,
    layout: Layout | None = None,
) -> str:
    """Self-contained HTML page of :func:`draw_strobe` (same arguments, no visualizer)."""
    vis = offline_visualizer()
    draw_strobe(vis, results, uam, style, layout)
    return vis.static_html()
