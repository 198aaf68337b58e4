"""Animations on the real time base: each body of the UAM is a meshcat object with a clip.

Frame ``k`` of a clip is the result row nearest to ``t_0 + k / fps`` and the clip plays at
``fps`` frames per second, so one second on screen is one simulated second.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import meshcat
import meshcat.animation as mca
import numpy as np
import pinocchio as pin

from ...errors import require_positive
from ...model import UAM
from .._common import configuration, ghost_indices
from ..runs import Results
from ..style import GHOST_RGBA
from .camera import choose_view, frame_camera
from .draw import (
    StrobeStyle,
    check_ghosts,
    check_rgba,
    draw_run_static,
    drawn_legend,
    make_runs,
    set_parts,
)
from .geometry import Part
from .layout import Layout, SceneLayout, layout_runs, scene_floor
from .legend import set_legend
from .markers import add_marker, marker_radii
from .offline import offline_visualizer
from .scene import ROOT, Run, SceneObject, joint_placements, translation

__all__ = [
    "AnimationStyle",
    "animation_html",
    "draw_animation",
]


@dataclass(frozen=True)
class AnimationStyle:
    """What an animation draws and how it plays.

    Attributes:
        fps: Key frames per simulated second (> 0); at most one per result row
            (``1 / dt``): a higher value is lowered to it.
        n_ghosts: Translucent ghosts drawn behind the moving robot (0 = none).
        ghost_rgba: Ghost colour and opacity, RGBA in [0, 1].
        markers: Moving markers (UAV CoG, joints, link CoGs, EE).
        play: Start playing when the page loads.
        repetitions: Times the clip plays.

    Raises:
        ParameterError: ``fps`` not positive, bad ``ghost_rgba``.
        ValueError: negative ``n_ghosts``.
    """

    fps: float = 30.0
    n_ghosts: int = 0
    ghost_rgba: tuple[float, float, float, float] = GHOST_RGBA
    markers: bool = True
    play: bool = True
    repetitions: int = 1

    def __post_init__(self) -> None:
        """Check and normalise the fields."""
        object.__setattr__(self, "fps", require_positive("fps", self.fps, "1/s"))
        object.__setattr__(self, "n_ghosts", check_ghosts(self.n_ghosts))
        object.__setattr__(self, "ghost_rgba", check_rgba(self.ghost_rgba))


def _frame_rows(t: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows nearest to ``t_0 + k / fps`` (the last row appended) and their key-frame numbers."""
    n_frames = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
    times = t[0] + np.arange(n_frames) / fps
    rows = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
    prev = np.clip(rows - 1, 0, len(t) - 1)
    rows = np.where(np.abs(t[prev] - times) < np.abs(t[rows] - times), prev, rows)
    if rows[-1] != len(t) - 1 and t[-1] - times[-1] > 1e-9:
        rows = np.append(rows, len(t) - 1)
        times = np.append(times, t[-1])
    return rows, (times - t[0]) * fps


def draw_animation(
    vis: meshcat.Visualizer,
    results: Results,
    uam: UAM | None = None,
    style: AnimationStyle | None = None,
    layout: Layout | None = None,
) -> SceneLayout:
    """Animate one or more results on their real time base (a meshcat ``Animation``).

    Frame ``k`` of the clip is the result row nearest to ``t_0 + k / fps``, and the clip
    runs at ``fps`` frames per second, so one second of animation is one simulated second.
    The EE paths are drawn as lines; optional ghosts as in :func:`draw_strobe`.

    Args:
        vis: A meshcat visualizer.
        results: A result, a list, or a dict ``label -> Result``.
        uam: The UAM of the results; default rebuilt from each result.
        style: What to draw and how it plays; default :class:`AnimationStyle()`.
        layout: Where to put the runs; default :class:`Layout()`.

    Returns:
        Where the runs were placed.

    Raises:
        ModelError: a result does not fit the UAM, or its robot cannot be rebuilt.
    """
    style = style or AnimationStyle()
    layout = layout or Layout()
    runs = make_runs(results, uam)
    # more key frames than rows would only repeat rows: cap at the finest time step
    times = [run.result.t for run in runs if run.result is not None]
    steps = [float(np.min(np.diff(t))) for t in times if len(t) > 1]
    fps = min(style.fps, 1.0 / min(steps)) if steps else style.fps
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for run in runs:
        r = run.result
        assert r is not None
        rows, keys = _frame_rows(np.asarray(r.t, float), fps)
        frames[run.label] = (rows, keys)
        run.rows = [int(i) for i in ghost_indices(r, style.n_ghosts)]
        sample = [*rows[:: max(1, len(rows) // 60)], len(r.t) - 1]
        run.q = [configuration(r, int(k)) for k in sorted(set(sample) | set(run.rows))]
        set_parts(run, "bar")
    view = choose_view([run.uam.is_planar for run in runs], layout.view)
    placed = layout_runs(runs, layout, view)
    static = SceneObject("paths")
    ghosts = StrobeStyle(len(run.rows), style.ghost_rgba, False, style.markers, thrust=False)
    for run in runs:
        assert run.result is not None
        run.q = [configuration(run.result, k) for k in run.rows]
        draw_run_static(static, run, ghosts, layout.labels, view)
    vis[ROOT]["static"].set_object(static)
    set_legend(vis, drawn_legend(runs, ghosts, style.n_ghosts > 0))
    anim = mca.Animation(default_framerate=fps)
    for run in runs:
        _animate_run(vis, anim, run, frames[run.label], fps, style.markers)
    vis.set_animation(anim, play=style.play, repetitions=int(style.repetitions))
    if layout.camera:
        frame_camera(vis, placed, scene_floor(runs), aspect=layout.aspect)
    return placed


def _body_object(
    uam: UAM, parts: list[Part], joint: int, radii: dict | None, name: str
) -> SceneObject | None:
    """The parts (and markers) rigidly attached to ``joint``, in the joint frame."""
    obj = SceneObject(name)
    n = 0
    for k, part in enumerate(parts):
        if part.joint != joint:
            continue
        gid = obj.geometry(f"{k}", part.geometry)
        mid = obj.material(part.rgba[:3], part.rgba[3])
        obj.mesh(obj.root, part.name, gid, mid, part.local)
        n += 1
    if radii is None:
        return obj if n else None
    model = uam.model
    pts: list[tuple[str, np.ndarray]] = []
    if joint == UAM.BASE_JOINT_ID:
        pts.append(("uav_cog", np.asarray(model.inertias[joint].lever)))
    if joint in uam.arm_joint_ids:
        pts.append(("joint", np.zeros(3)))
        pts.append(("link_cog", np.asarray(model.inertias[joint].lever)))
    ee = model.frames[uam.ee_frame_id]
    if ee.parentJoint == joint:
        pts.append(("ee", np.asarray(ee.placement.translation)))
    for kind, p in pts:
        add_marker(obj, obj.root, kind, radii[kind], translation(p))
        n += 1
    return obj if n else None


def _track(
    placements: list[list[np.ndarray]], j: int, keys: np.ndarray, fps: float
) -> mca.AnimationClip:
    """The position and quaternion clip of joint ``j`` over the frames."""
    pos, quat = [], []
    for pl in placements:
        T = pl[j]
        pos.append([float(x) for x in T[:3, 3]])
        quat.append([float(x) for x in pin.Quaternion(T[:3, :3]).coeffs()])  # x, y, z, w
    frames = [float(k) for k in keys]
    clip = mca.AnimationClip(fps=fps)
    clip.tracks["position"] = mca.AnimationTrack("position", "vector3", list(frames), pos)
    clip.tracks["quaternion"] = mca.AnimationTrack("quaternion", "quaternion", frames, quat)
    return clip


def _animate_run(
    vis: meshcat.Visualizer,
    anim: mca.Animation,
    run: Run,
    frames: tuple[np.ndarray, np.ndarray],
    fps: float,
    markers: bool,
) -> None:
    """One meshcat object per body of the run's UAM, with its clip in ``anim``."""
    uam, r = run.uam, run.result
    assert r is not None
    rows, keys = frames
    radii = marker_radii(uam, configuration(r, 0)) if markers else None
    node = vis[ROOT]["anim"][run.label]
    node.set_transform(translation(run.offset))
    data = uam.model.createData()
    placements = [joint_placements(uam, configuration(r, int(k)), data) for k in rows]
    for j in range(uam.model.njoints):
        obj = _body_object(uam, run.drawn_parts(), j, radii, uam.model.names[j])
        if obj is None:
            continue
        body = node[uam.model.names[j]]
        body.set_object(obj)
        body.set_transform(placements[0][j])
        if j != 0:  # the universe does not move
            anim.clips[body.path] = _track(placements, j, keys, fps)


def animation_html(
    results: Results,
    uam: UAM | None = None,
    style: AnimationStyle | None = None,
    layout: Layout | None = None,
) -> str:
    """Self-contained HTML page of :func:`draw_animation` (same arguments, no visualizer)."""
    vis = offline_visualizer()
    draw_animation(vis, results, uam, style, layout)
    return vis.static_html()
