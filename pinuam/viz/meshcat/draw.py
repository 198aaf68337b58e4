"""Drawing API: stroboscopic views, animations and single poses into any meshcat visualizer.

Like the paper's Figures 7/9/11/13/15/17, a *stroboscopic* scene shows the whole UAM
as translucent ghosts at ``n`` evenly spaced instants and solid at the final instant,
with the UAV CoG, the joints, the link CoGs and the EE positions marked (the paper
palette of :mod:`pinuam.viz.style`), the actual EE path (red line) and the desired path
(dashed black line). Each run (e.g. each IK controller) is one panel, a sub-tree of the
scene with its own offset, side by side under the paper's controller names; an
orthographic camera looks at planar runs from the side (the xz plane) and at 3D robots
from the front right. The UAV is drawn as a thin bar so that the arm is the subject.

What to draw is a :class:`StrobeStyle`, where to put it a
:class:`~pinuam.viz.meshcat.layout.Layout`; animations are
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
from ..style import (
    EE_DESIRED_COLOR,
    EE_PATH_COLOR,
    GHOST_RGBA,
    MOUNT_COLOR,
    UAV_COLOR,
    controller_label,
    rgb,
)
from .camera import View, camera_rotation, choose_view, frame_camera
from .geometry import line_geometry, mount_parts, robot_parts, uav_bar_parts
from .layout import (
    Layout,
    SceneLayout,
    label_lines,
    label_plane_size,
    layout_runs,
    scene_floor,
)
from .legend import legend_entries, set_legend
from .markers import GHOST_MARKER_SCALE, add_markers, arm_reach, marker_radii
from .offline import offline_visualizer
from .scene import ROOT, Run, SceneObject, add_robot
from .thrust import add_thrust_arrows

__all__ = [
    "UAV_MODES",
    "StrobeStyle",
    "check_ghosts",
    "check_rgba",
    "draw_pose",
    "draw_run_static",
    "draw_strobe",
    "drawn_legend",
    "make_runs",
    "set_parts",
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


UAV_MODES = ("bar", "full", "none")


@dataclass(frozen=True)
class StrobeStyle:
    """What a stroboscopic view draws of each run.

    Attributes:
        n_ghosts: Translucent ghosts of the whole UAM per run (>= 0).
        ghost_rgba: Ghost colour and opacity (of the last ghost when ``fade``), RGBA in [0, 1].
        final: Draw the solid final pose.
        markers: Draw the paper's markers at every drawn instant (smaller on the ghosts).
        fade: Ghosts fade in time: opacity rising linearly from a third of
            ``ghost_rgba``'s to all of it.
        uav: ``"bar"`` (a thin bar, or a cross for 3D robots: the arm is the subject),
            ``"full"`` (the model's airframe and rotor discs) or ``"none"``.
        thrust: Draw the rotor thrusts as arrows when the run recorded them (full plant).

    Raises:
        ParameterError: bad ``ghost_rgba`` or ``uav``.
        ValueError: negative ``n_ghosts``.
    """

    n_ghosts: int = 8
    ghost_rgba: tuple[float, float, float, float] = GHOST_RGBA
    final: bool = True
    markers: bool = True
    fade: bool = True
    uav: str = "bar"
    thrust: bool = True

    def __post_init__(self) -> None:
        """Check and normalise the fields."""
        object.__setattr__(self, "n_ghosts", check_ghosts(self.n_ghosts))
        object.__setattr__(self, "ghost_rgba", check_rgba(self.ghost_rgba))
        if self.uav not in UAV_MODES:
            raise ParameterError(f"uav must be one of {', '.join(UAV_MODES)}, got {self.uav!r}")

    def ghost_opacity(self, i: int, n: int) -> float:
        """Opacity of ghost ``i`` of ``n`` (0 = earliest)."""
        a = self.ghost_rgba[3]
        return a if not self.fade or n <= 1 else a * (1 + 2 * i / (n - 1)) / 3


def make_runs(results: Results, uam: UAM | None) -> list[Run]:
    """The labelled runs with their (checked) UAMs, in the order given."""
    labelled = run_labels(results)
    uams = run_uams(labelled, uam)
    return [
        Run(label.replace("/", "-"), u, r, label_text=controller_label(label))
        for (label, r), u in zip(labelled, uams, strict=True)
    ]


def set_parts(run: Run, uav: str) -> None:
    """Choose the run's drawn parts: the UAV as a bar, in full, or left out.

    With the UAV drawn, the mount from its CoG to joint 1 is drawn too (:func:`mount_parts`).
    """
    q0 = run.q[0] if run.q else run.uam.configuration(np.zeros(run.uam.n_dof))
    reach = arm_reach(run.uam, q0)
    mount = mount_parts(run.uam, tuple(rgb(MOUNT_COLOR)) + (1.0,), reach)
    if uav == "full":
        run.parts = robot_parts(run.uam) + mount
        return
    arm = [p for p in robot_parts(run.uam) if p.joint != UAM.BASE_JOINT_ID]
    bar = uav_bar_parts(run.uam, tuple(rgb(UAV_COLOR)) + (1.0,), reach)
    run.parts = arm + (bar + mount if uav == "bar" else [])


# ============================================================================ strobe
def draw_strobe(
    vis: meshcat.Visualizer,
    results: Results,
    uam: UAM | None = None,
    style: StrobeStyle | None = None,
    layout: Layout | None = None,
) -> SceneLayout:
    """Draw a stroboscopic view of one or more results into a meshcat visualizer.

    Each run is one panel: ``style.n_ghosts`` translucent ghosts of the UAM at the evenly
    spaced instants of :func:`~pinuam.viz._common.ghost_indices` (fading in: later ghosts
    more opaque), the solid UAM at the final instant, markers at every drawn instant (UAV
    CoG large green, joints black, link CoGs green, EE red; smaller on the ghosts), the
    actual EE path (red line), the desired path (dashed black line) and, for full-plant
    runs, the rotor thrusts as arrows. Panels sit side by side (in the order given) under
    the paper's controller names; the camera is orthographic, from the side for planar
    runs and oblique for 3D robots (:class:`Layout`).

    Args:
        vis: A meshcat visualizer (:func:`offline_visualizer` or :attr:`LiveViewer.vis`).
        results: A :class:`~pinuam.result.Result`, a list of them, or a dict
            ``label -> Result`` (labels default to the controller names).
        uam: The UAM of the results; default rebuilt from each result
            (:func:`~pinuam.viz.runs.run_uam`).
        style: What to draw; default :class:`StrobeStyle()`.
        layout: Where to put the runs and how to frame them; default :class:`Layout()`.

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
        set_parts(run, style.uav)
    view = choose_view([run.uam.is_planar for run in runs], layout.view)
    placed = layout_runs(runs, layout, view)
    obj = SceneObject("strobe")
    for run in runs:
        draw_run_static(obj, run, style, layout.labels, view)
    vis[ROOT]["strobe"].set_object(obj)
    set_legend(vis, drawn_legend(runs, style, style.n_ghosts > 0))
    if layout.camera:
        frame_camera(vis, placed, scene_floor(runs), aspect=layout.aspect)
    return placed


def drawn_legend(runs: Sequence[Run], style: StrobeStyle, ghosts: bool) -> list:
    """The legend entries (:func:`~pinuam.viz.meshcat.legend.legend_entries`) of a drawing."""
    uav = style.uav != "none"
    mount = uav and any(p.name == "mount" for run in runs for p in run.drawn_parts())
    thrust = style.thrust and any(
        run.result is not None and "rotor_thrust" in run.result.extras for run in runs
    )
    return legend_entries(uav=uav, mount=mount, ghosts=ghosts, markers=style.markers, thrust=thrust)


def draw_run_static(
    obj: SceneObject, run: Run, style: StrobeStyle, labels: bool, view: View
) -> None:
    """A run's ghosts (and final pose), their markers and thrusts, the EE paths, its label."""
    group = obj.group(run.label)
    obj.root["children"].append(group)
    data = run.uam.model.createData()
    r = run.result
    assert r is not None
    radii = marker_radii(run.uam, configuration(r, 0))
    reach = arm_reach(run.uam, configuration(r, 0))
    n = len(run.rows)
    n_ghosts = n - 1 if style.final else n
    for i, (k, q) in enumerate(zip(run.rows, run.q, strict=True)):
        is_final = style.final and i == n - 1
        opacity = 1.0 if is_final else style.ghost_opacity(i, n_ghosts)
        name = "final" if is_final else f"ghost t={r.t[k]:.2f}s"
        rgba = None if is_final else (*style.ghost_rgba[:3], opacity)
        add_robot(obj, group, run, q, name, rgba, data)
        if style.markers:
            scale = 1.0 if is_final else GHOST_MARKER_SCALE
            m_opacity = 1.0 if is_final else min(1.0, 0.35 + 1.5 * opacity)
            markers = f"markers t={r.t[k]:.2f}s"
            add_markers(obj, group, run, q, radii, markers, opacity=m_opacity, scale=scale)
        if style.thrust:
            add_thrust_arrows(obj, group, run, k, reach, 1.0 if is_final else min(1.0, 2 * opacity))
    _draw_paths(obj, group, run, reach)
    if labels:
        _draw_label(obj, group, run, view)


def _draw_label(obj: SceneObject, group: dict, run: Run, view: View) -> None:
    """The run's label above it, facing the camera, one plane per line."""
    h = run.label_size
    for j, line in enumerate(label_lines(run.label_text or run.label)):
        size = min(label_plane_size(line, h), run.label_width)
        obj.text(group, line, run.label_pos - 1.6 * j * h * view.up, size, camera_rotation(view))


def _draw_paths(obj: SceneObject, group: dict, run: Run, reach: float) -> None:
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
            obj.materials[key].update(dashSize=0.025 * reach, gapSize=0.015 * reach)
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
    view = choose_view([uam.is_planar])
    placed = layout_runs([run], Layout(gap=0.0, labels=False), view)
    obj = SceneObject(name)
    add_robot(obj, obj.root, run, qv, name, color, uam.model.createData())
    if markers:
        add_markers(obj, obj.root, run, qv, marker_radii(uam, qv), "markers")
    vis[ROOT][name].set_object(obj)
    if camera:
        frame_camera(vis, placed, scene_floor([run]))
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
