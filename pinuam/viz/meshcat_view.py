"""Meshcat views of simulation results: stroboscopic scenes, animations, static HTML.

Like the paper's Figures 7/9/11/13/15/17, a *stroboscopic* scene shows the whole UAM
as translucent ghosts at ``n`` evenly spaced instants and solid at the final instant,
with the UAV CoG, the joints, the link CoGs and the EE positions marked (paper
colours: green, black, green, red), the actual EE path (red line) and the desired
path (black line). Several runs (e.g. both IK controllers) are laid side by side
along +x, labelled, and the camera looks at the xz plane (along +y).

The scene is built from the UAM's visual geometry (:attr:`pinuam.model.UAM.visual_model`):
primitives become three.js primitives; meshes (example-robot-data ``.dae``) become
compact binary triangle meshes with *our* material, so ghosts of meshed robots are
translucent too (Pinocchio's own visualizer would send the ``.dae`` with its embedded
materials). All ghosts and runs share one copy of each geometry in a single meshcat
object, so a page carries each mesh once however many ghosts it shows.

Two ways to show a scene:

* offline: :func:`offline_visualizer` records the meshcat commands without any server
  and :func:`strobe_html` / :func:`animation_html` return a self-contained page
  (meshcat's ``main.min.js``, which bundles three.js, is inlined) that works with no
  network, exactly like meshcat's own ``Visualizer.static_html()``;
* live: :class:`LiveViewer` starts meshcat's server on loopback (a subprocess) and
  terminates it on :meth:`LiveViewer.close` (meshcat 0.3.2's ``close()`` is broken).

Pages are checked in headless Chromium by :mod:`pinuam.viz.browser`.

Never call meshcat's ``get_image()``: without a connected browser it blocks forever.
"""

from __future__ import annotations

import base64
import collections
import contextlib
import io
import math
import os
import subprocess
import threading
import uuid as _uuid
import warnings
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import meshcat
import meshcat.animation as mca
import numpy as np
import pinocchio as pin
import umsgpack
from meshcat.servers.tree import SceneTree, find_node, walk

from ..errors import ParameterError
from ..model import UAM
from ..result import Result
from ._common import (
    Results,
    arm_points,
    check_result_matches,
    configuration,
    ghost_indices,
    label_results,
    uam_for_result,
)
from .browser import find_chromium, screenshot  # noqa: F401 (re-exported)

#: Colour and opacity of the ghosts (RGBA in [0, 1]): a translucent orange.
GHOST_RGBA = (1.0, 0.45, 0.0, 0.3)
#: Marker colours of the paper's figures (RGB in [0, 1]).
UAV_COG_RGB = (0.0, 0.65, 0.0)
JOINT_RGB = (0.0, 0.0, 0.0)
LINK_COG_RGB = (0.1, 0.8, 0.1)
EE_RGB = (0.85, 0.0, 0.0)
#: Lines: actual EE path (red) and desired EE path (black).
EE_PATH_RGB = (0.85, 0.0, 0.0)
EE_DESIRED_RGB = (0.05, 0.05, 0.05)
#: Light background of the pages (top and bottom of meshcat's gradient).
BACKGROUND_TOP = (1.0, 1.0, 1.0)
BACKGROUND_BOTTOM = (0.82, 0.85, 0.9)

#: Path of everything pinuam draws, under meshcat's root ``/meshcat``.
ROOT = "pinuam"

_MAX_LINE_POINTS = 800
_VIEW_ASPECT = 4.0 / 3.0  # width / height the default camera framing is computed for
_HALF_FOV = math.radians(75.0 / 2.0)  # meshcat's default camera: 75 degree vertical fov


# ============================================================================ offline window
class OfflineWindow:
    """A stand-in for meshcat's ``ViewerWindow`` that records commands instead of sending.

    It keeps the scene tree with the same semantics as meshcat's server (a later
    ``set_object`` on a path replaces the earlier one) and :meth:`get_scene` renders
    the same self-contained HTML as the server's ``get_scene`` reply, so
    ``meshcat.Visualizer(window=OfflineWindow()).static_html()`` works with no server,
    no port and no subprocess.
    """

    def __init__(self) -> None:
        self.tree = SceneTree()
        self.web_url = None
        self.server_proc = None

    def send(self, command) -> None:
        """Record one meshcat command (``SetObject``, ``SetTransform``, ...)."""
        data = command.lower()
        cmd = data["type"]
        path = [p for p in data["path"].split("/") if p]
        # single-precision floats: the page is for display (halves the matrices' size)
        packed = umsgpack.packb(data, force_float_precision="single")
        if cmd == "delete":
            if path:
                parent = find_node(self.tree, path[:-1])
                parent.pop(path[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, path)
        if cmd == "set_transform":
            node.transform = packed
        elif cmd == "set_object":
            node.object = packed
            node.properties = []
        elif cmd == "set_property":
            node.properties.append(packed)
        elif cmd == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"meshcat command {cmd!r} is not supported offline")

    def get_scene(self) -> str:
        """The scene as one self-contained HTML page (three.js inlined, works offline)."""
        blobs = []
        for node in walk(self.tree):
            if node.object is not None:
                blobs.append(node.object)
            blobs.extend(node.properties)
            if node.transform is not None:
                blobs.append(node.transform)
            if node.animation is not None:
                blobs.append(node.animation)
        return html_page(blobs)

    def close(self) -> None:
        """Nothing to release."""


def html_page(command_blobs: Sequence[bytes]) -> str:
    """A self-contained meshcat page that replays msgpack-encoded meshcat commands.

    The layout is that of meshcat's ``static_html()``; the commands are replayed in order
    (each is a ``data:`` URL, so the page needs no network).
    """
    js_path = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
    js = js_path.read_text(encoding="utf-8")
    commands = "\n".join(
        'fetch("data:application/octet-binary;base64,{}")'
        ".then(res => res.arrayBuffer())"
        ".then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));".format(
            base64.b64encode(b).decode("ascii")
        )
        for b in command_blobs
    )
    return (
        "<!DOCTYPE html>\n<html>\n<head><meta charset=utf-8><title>pinuam · MeshCat</title>"
        "</head>\n<body>\n<div id=\"meshcat-pane\"></div>\n<script>\n"
        + js
        + "\n</script>\n<script>\n"
        "var viewer = new MeshCat.Viewer(document.getElementById(\"meshcat-pane\"));\n"
        + commands
        + "\n</script>\n<style>body {margin: 0;} #meshcat-pane {width: 100vw; height: 100vh;"
        " overflow: hidden;}</style>\n<script id=\"embedded-json\"></script>\n</body>\n</html>\n"
    )


def offline_visualizer() -> meshcat.Visualizer:
    """A ``meshcat.Visualizer`` that records the scene (no server) for ``static_html()``."""
    return meshcat.Visualizer(window=OfflineWindow())


# ============================================================================ live server
class LiveViewer:
    """Meshcat's server on loopback (a subprocess) with a visualizer connected to it.

    Use as a context manager, or call :meth:`close`: it terminates the server process
    (``SIGTERM``, then ``SIGKILL`` after ``timeout`` s) and waits for it, so no server
    outlives the viewer (meshcat 0.3.2's ``Visualizer.close()`` raises instead).

    Attributes:
        vis: The ``meshcat.Visualizer``.
        url: The page to open in a browser, ``http://127.0.0.1:<port>/static/``.
        pid: Process id of the server subprocess.
    """

    def __init__(self) -> None:
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            self.vis = meshcat.Visualizer()
        self._proc: subprocess.Popen | None = self.vis.window.server_proc
        self.url: str = self.vis.url()
        self.pid: int = self._proc.pid
        # drain the server's pipes: a full pipe (a log line per page load) would block it
        self._log: collections.deque[str] = collections.deque(maxlen=500)
        self._drains = [
            threading.Thread(target=self._drain, args=(stream,), daemon=True)
            for stream in (self._proc.stdout, self._proc.stderr) if stream is not None
        ]
        for t in self._drains:
            t.start()

    def _drain(self, stream) -> None:
        with contextlib.suppress(Exception):
            for line in iter(stream.readline, b""):
                self._log.append(line.decode("utf-8", "replace"))

    @property
    def running(self) -> bool:
        """True while the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    @property
    def server_log(self) -> str:
        """The server's last output lines (websocket ``opened:``/``closed:``, HTTP warnings)."""
        return "".join(self._log)

    def close(self, timeout: float = 5.0) -> None:
        """Terminate the server subprocess and wait for it (idempotent)."""
        proc, self._proc = self._proc, None
        if proc is None:
            return
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for t in self._drains:  # the pipes reach EOF once the server is gone
            t.join(timeout=2.0)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                with contextlib.suppress(Exception):
                    stream.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:  # last resort; close() is the contract
        with contextlib.suppress(Exception):
            self.close(timeout=1.0)


# ============================================================================ geometry
@dataclass
class _Part:
    """One visual geometry object of the UAM, ready for three.js."""

    name: str
    joint: int  # parent joint id
    local: np.ndarray  # 4x4: joint frame -> three.js object frame (placement @ intrinsic)
    geometry: dict  # three.js geometry JSON (without uuid)
    rgba: tuple  # the model's colour
    center: np.ndarray  # bounding-sphere centre in the joint frame [m]
    radius: float  # bounding-sphere radius [m]


_PARTS_CACHE: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _rot_x(angle: float) -> np.ndarray:
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def _pack(array: np.ndarray) -> dict:
    """A typed array for three.js BufferGeometry (msgpack ext types of meshcat's decoder)."""
    a = np.ascontiguousarray(array)
    codes = {np.dtype(np.float32): ("Float32Array", 0x17),
             np.dtype(np.uint16): ("Uint16Array", 0x14),
             np.dtype(np.uint32): ("Uint32Array", 0x16)}
    typename, code = codes[a.dtype]
    return {
        "itemSize": 1 if a.ndim == 1 else int(a.shape[1]),
        "type": typename,
        "array": umsgpack.Ext(code, a.tobytes()),
        "normalized": False,
    }


def _mesh_json(vertices: np.ndarray, faces: np.ndarray) -> dict:
    """Indexed BufferGeometry with per-vertex normals (area-weighted face normals)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
    vn = np.zeros_like(v)
    for k in range(3):
        np.add.at(vn, f[:, k], fn)
    norm = np.linalg.norm(vn, axis=1, keepdims=True)
    vn = np.divide(vn, norm, out=np.zeros_like(vn), where=norm > 0)
    index_dtype = np.uint16 if len(v) < 65536 else np.uint32
    return {
        "type": "BufferGeometry",
        "data": {
            "attributes": {
                "position": _pack(v.astype(np.float32)),
                "normal": _pack(vn.astype(np.float32)),
            },
            "index": _pack(f.reshape(-1).astype(index_dtype)),
        },
    }


def _capsule_mesh(radius: float, half_length: float, n_around: int = 24, n_cap: int = 6):
    """Vertices and triangles of a capsule along z (hemispheres of ``radius`` at +-half_length)."""
    rings = []
    for i in range(n_cap + 1):  # top cap, pole to equator
        a = 0.5 * math.pi * (1 - i / n_cap)
        rings.append((radius * math.cos(a), half_length + radius * math.sin(a)))
    for i in range(n_cap + 1):  # bottom cap, equator to pole
        a = -0.5 * math.pi * i / n_cap
        rings.append((radius * math.cos(a), -half_length + radius * math.sin(a)))
    phi = np.linspace(0.0, 2 * math.pi, n_around, endpoint=False)
    verts = np.array([[rr * math.cos(p), rr * math.sin(p), z] for rr, z in rings for p in phi])
    faces = []
    for i in range(len(rings) - 1):
        for j in range(n_around):
            a, b = i * n_around + j, i * n_around + (j + 1) % n_around
            c, d = a + n_around, b + n_around
            faces += [[a, c, b], [b, c, d]]
    return verts, np.array(faces)


def _convert_geometry(shape):
    """three.js JSON, intrinsic 4x4, local bounding centre and radius of an hpp-fcl/coal shape.

    Meshes (``BVHModel*``) come from the vertices and triangles Pinocchio loaded (already
    scaled by the URDF's ``scale``). Returns ``None`` for a shape type pinuam cannot draw.
    """
    kind = type(shape).__name__
    eye = np.eye(4)
    if kind == "Box":
        size = 2.0 * np.asarray(shape.halfSide, float)
        return ({"type": "BoxGeometry", "width": size[0], "height": size[1], "depth": size[2]},
                eye, np.zeros(3), float(np.linalg.norm(size) / 2))
    if kind == "Sphere":
        r = float(shape.radius)
        return ({"type": "SphereGeometry", "radius": r, "widthSegments": 24, "heightSegments": 16},
                eye, np.zeros(3), r)
    if kind in ("Cylinder", "Cone"):
        r, hl = float(shape.radius), float(shape.halfLength)
        top = 0.0 if kind == "Cone" else r
        # three.js cylinders are along +y; hpp-fcl's along +z
        return ({"type": "CylinderGeometry", "radiusTop": top, "radiusBottom": r,
                 "height": 2 * hl, "radialSegments": 32}, _rot_x(math.pi / 2), np.zeros(3),
                float(math.hypot(r, hl)))
    if kind == "Capsule":  # meshcat's three.js has no CapsuleGeometry: triangulate it
        r, hl = float(shape.radius), float(shape.halfLength)
        v, f = _capsule_mesh(r, hl)
        return _mesh_json(v, f), eye, np.zeros(3), hl + r
    if kind == "Ellipsoid":
        radii = np.asarray(shape.radii, float)
        return ({"type": "SphereGeometry", "radius": 1.0, "widthSegments": 24,
                 "heightSegments": 16}, np.diag([*radii, 1.0]), np.zeros(3), float(radii.max()))
    if kind.startswith("BVHModel") and shape.num_tris > 0:
        v = np.asarray(shape.vertices(), float)  # scaled by pinocchio when loading
        f = np.array([[t[0], t[1], t[2]] for t in (shape.tri_indices(i)
                                                   for i in range(shape.num_tris))])
        lo, hi = v.min(axis=0), v.max(axis=0)
        return _mesh_json(v, f), eye, (lo + hi) / 2, float(np.linalg.norm(hi - lo) / 2)
    return None


def robot_parts(uam: UAM) -> list[_Part]:
    """The UAM's visual geometry as three.js parts (cached per UAM object)."""
    try:
        return _PARTS_CACHE[uam]
    except (KeyError, TypeError):
        pass
    parts = []
    for go in uam.visual_model.geometryObjects:
        conv = _convert_geometry(go.geometry)
        if conv is None:
            warnings.warn(f"{uam.name}: visual {go.name!r} ({type(go.geometry).__name__}) is not "
                          "drawn: unsupported geometry type", stacklevel=2)
            continue
        geom, intrinsic, c, r = conv
        placement = go.placement.homogeneous
        center = placement[:3, :3] @ c + placement[:3, 3]
        rgba = tuple(float(x) for x in go.meshColor)
        parts.append(_Part(go.name, int(go.parentJoint), placement @ intrinsic, geom, rgba,
                           center, r))
    with contextlib.suppress(TypeError):
        _PARTS_CACHE[uam] = parts
    return parts


# ============================================================================ JSON scene object
def _hex(rgb) -> int:
    r, g, b = (int(round(255 * min(max(float(x), 0.0), 1.0))) for x in rgb[:3])
    return (r << 16) | (g << 8) | b


def _matrix(T: np.ndarray) -> list:
    """three.js matrices are column-major."""
    return [float(x) for x in np.asarray(T, float).T.reshape(-1)]


class _SceneObject(meshcat.geometry.Object):
    """A three.js object tree for one ``set_object``, geometries and materials shared by uuid."""

    def __init__(self, name: str = "scene") -> None:
        meshcat.geometry.SceneElement.__init__(self)
        self.geometries: dict[str, dict] = {}
        self.materials: dict[str, dict] = {}
        self.textures: list[dict] = []
        self.root = self.group(name)

    @staticmethod
    def group(name: str, T: np.ndarray | None = None) -> dict:
        node = {"type": "Group", "name": name, "children": []}
        if T is not None:
            node["matrix"] = _matrix(T)
        return node

    def geometry(self, key: str, spec: dict) -> str:
        if key not in self.geometries:
            self.geometries[key] = {"uuid": str(_uuid.uuid4()), **spec}
        return self.geometries[key]["uuid"]

    def material(self, rgb, opacity: float = 1.0, *, kind: str = "MeshLambertMaterial",
                 overlay: bool = False) -> str:
        """A material, ``overlay`` = drawn over everything (markers)."""
        key = f"{kind}:{_hex(rgb)}:{opacity:.3f}:{overlay}"
        if key not in self.materials:
            mat = {"uuid": str(_uuid.uuid4()), "type": kind, "color": _hex(rgb),
                   "opacity": float(opacity), "transparent": bool(opacity < 1.0 or overlay),
                   "side": 2, "depthWrite": bool(opacity >= 1.0)}
            if overlay:
                mat["depthTest"] = False
            self.materials[key] = mat
        return self.materials[key]["uuid"]

    @staticmethod
    def mesh(parent: dict, name: str, geometry: str, material: str, T: np.ndarray,
             kind: str = "Mesh", render_order: int | None = None) -> dict:
        node = {"type": kind, "name": name, "geometry": geometry, "material": material,
                "matrix": _matrix(T)}
        if render_order is not None:
            node["renderOrder"] = render_order
        parent["children"].append(node)
        return node

    def text(self, parent: dict, text: str, position: np.ndarray, size: float) -> None:
        """A square label facing -y (toward the default pinuam camera)."""
        tex = {"uuid": str(_uuid.uuid4()), "type": "_text", "text": text, "font_size": 48,
               "font_face": "sans-serif"}
        self.textures.append(tex)
        mat = {"uuid": str(_uuid.uuid4()), "type": "MeshBasicMaterial", "color": 0xFFFFFF,
               "map": tex["uuid"], "transparent": True, "side": 2, "depthWrite": False}
        self.materials[mat["uuid"]] = mat
        gid = self.geometry(f"plane:{size:.4f}", {"type": "PlaneGeometry", "width": size,
                                                  "height": size})
        T = _rot_x(math.pi / 2)
        T[:3, 3] = position
        self.mesh(parent, f"label {text}", gid, mat["uuid"], T)

    def lower(self) -> dict:
        out = {
            "metadata": {"version": 4.5, "type": "Object"},
            "geometries": list(self.geometries.values()),
            "materials": list(self.materials.values()),
            "object": self.root,
        }
        if self.textures:
            out["textures"] = self.textures
        return out


def _line_geometry(points: np.ndarray) -> dict:
    """A polyline, with the ``lineDistance`` attribute that dashed materials need."""
    pts = np.asarray(points, float)
    if len(pts) > _MAX_LINE_POINTS:
        pts = pts[np.unique(np.linspace(0, len(pts) - 1, _MAX_LINE_POINTS).astype(int))]
    dist = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return {"type": "BufferGeometry",
            "data": {"attributes": {"position": _pack(pts.astype(np.float32)),
                                    "lineDistance": _pack(dist.astype(np.float32))}}}


# ============================================================================ layout
@dataclass
class _Run:
    label: str
    uam: UAM
    result: Result | None
    rows: list[int] = field(default_factory=list)  # rows drawn (ghosts, final)
    q: list[np.ndarray] = field(default_factory=list)  # full configurations
    offset: np.ndarray = field(default_factory=lambda: np.zeros(3))
    label_size: float = 0.5
    lo: np.ndarray = field(default_factory=lambda: np.zeros(3))
    hi: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class SceneLayout:
    """Where the runs were put (all in W before the scene is re-centred) [m].

    Attributes:
        labels: Run labels, left to right.
        offsets: Translation added to each run (along +x) (k, 3).
        center: Point moved to the origin of the scene (the camera's target) (3,).
        extent: Size of the bounding box of everything drawn (3,).
    """

    labels: tuple
    offsets: np.ndarray
    center: np.ndarray
    extent: np.ndarray


def _joint_placements(uam: UAM, q: np.ndarray, data: pin.Data) -> list[np.ndarray]:
    pin.forwardKinematics(uam.model, data, q)
    return [data.oMi[j].homogeneous for j in range(uam.model.njoints)]


def _bounds(uam: UAM, qs: Sequence[np.ndarray], extra: Sequence[np.ndarray]) -> tuple:
    data = uam.model.createData()
    parts = robot_parts(uam)
    lo, hi = np.full(3, np.inf), np.full(3, -np.inf)
    for q in qs:
        oMi = _joint_placements(uam, q, data)
        for p in parts:
            c = oMi[p.joint][:3, :3] @ p.center + oMi[p.joint][:3, 3]
            lo, hi = np.minimum(lo, c - p.radius), np.maximum(hi, c + p.radius)
        pts = arm_points(uam, q, data)
        allp = np.vstack([pts.uav_cog, pts.joints, pts.ee])
        lo, hi = np.minimum(lo, allp.min(0)), np.maximum(hi, allp.max(0))
    for e in extra:
        if len(e):
            lo, hi = np.minimum(lo, e.min(0)), np.maximum(hi, e.max(0))
    if not np.all(np.isfinite(lo)):
        lo, hi = -0.5 * np.ones(3), 0.5 * np.ones(3)
    return lo, hi


def _layout_runs(runs: list[_Run], spacing: float | None, gap: float,
                 labels: bool = False) -> SceneLayout:
    """Place runs side by side along +x (room for a label above each) and return the framing."""
    x = 0.0
    for i, run in enumerate(runs):
        extra = []
        if run.result is not None:
            extra = [run.result.W_p_EE, run.result.W_p_EE_des]
        run.lo, run.hi = _bounds(run.uam, run.q, extra)
        run.label_size = float(np.clip(0.7 * (run.hi[0] - run.lo[0]), 0.3, 2.0))
        if i == 0:
            run.offset = np.zeros(3)
        elif spacing is not None:
            run.offset = np.array([i * float(spacing), 0.0, 0.0])
        else:
            run.offset = np.array([x + gap - run.lo[0], 0.0, 0.0])
        x = run.offset[0] + run.hi[0]
    lo = np.min([r.lo + r.offset for r in runs], axis=0)
    hi = np.max([r.hi + r.offset + [0.0, 0.0, 0.25 * r.label_size * labels] for r in runs],
                axis=0)
    return SceneLayout(tuple(r.label for r in runs), np.array([r.offset for r in runs]),
                       (lo + hi) / 2, hi - lo)


def _frame_camera(vis: meshcat.Visualizer, layout: SceneLayout, floor: float) -> None:
    """Re-centre the scene, put the grid under it, look along +y at it, light background."""
    vis[ROOT].set_transform(pin.SE3(np.eye(3), -layout.center).homogeneous)
    W, D, H = (float(max(v, 0.05)) for v in layout.extent)
    d = 1.03 * max(H / 2 / math.tan(_HALF_FOV), W / 2 / (math.tan(_HALF_FOV) * _VIEW_ASPECT))
    d += D / 8  # fits the plane y = 0 (the arm); near rotor discs may reach the edges
    # the camera sits in /Cameras/default/rotated (x, y, z) = world (x, -z, y)
    vis["/Cameras/default/rotated/<object>"].set_property("position", [0.0, 0.12 * d, d])
    # meshcat's grid is 20 m wide with 0.5 m cells: shrink it to the scene (0.1 m cells
    # under a paper UAM) so it reads as a scale, and put it under the robots as a floor
    span = 1.2 * max(W, D)
    scale = next((s for s in (0.1, 0.2, 0.5, 1.0) if 20.0 * s >= span), 1.0)
    grid = np.diag([scale, scale, 1.0, 1.0])
    grid[2, 3] = floor - layout.center[2]
    vis["/Grid"].set_transform(grid)
    vis["/Axes"].set_property("visible", False)
    vis["/Background"].set_property("top_color", list(BACKGROUND_TOP))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM))


# ============================================================================ drawing
def _marker_radii(uam: UAM, q0: np.ndarray) -> dict:
    """Marker radii [m] scaled by the mean link length of the arm."""
    pts = arm_points(uam, q0)
    seg = np.linalg.norm(np.diff(pts.chain, axis=0), axis=1)
    L = float(np.mean(seg[seg > 1e-6])) if np.any(seg > 1e-6) else 0.1
    L = min(max(L, 0.03), 1.0)
    return {"uav": 0.2 * L, "joint": 0.085 * L, "cog": 0.07 * L, "ee": 0.08 * L}


def _add_markers(obj: _SceneObject, parent: dict, uam: UAM, q: np.ndarray, radii: dict,
                 offset: np.ndarray, name: str) -> None:
    pts = arm_points(uam, q)
    group = obj.group(name)
    parent["children"].append(group)
    specs = (
        ("uav_cog", [pts.uav_cog], radii["uav"], UAV_COG_RGB),
        ("joint", pts.joints, radii["joint"], JOINT_RGB),
        ("link_cog", pts.link_cogs, radii["cog"], LINK_COG_RGB),
        ("ee", [pts.ee], radii["ee"], EE_RGB),
    )
    for kind, points, r, rgb in specs:
        gid = obj.geometry(f"marker:{r:.5f}", {"type": "SphereGeometry", "radius": r,
                                                "widthSegments": 12, "heightSegments": 8})
        mid = obj.material(rgb, 1.0, kind="MeshBasicMaterial", overlay=True)
        for i, p in enumerate(points):
            T = np.eye(4)
            T[:3, 3] = np.asarray(p) + offset
            obj.mesh(group, f"{kind}_{i}", gid, mid, T, render_order=10)


def _add_robot(obj: _SceneObject, parent: dict, uam: UAM, q: np.ndarray, name: str,
               rgba: tuple | None, offset: np.ndarray, data: pin.Data) -> None:
    """The whole UAM at ``q``; ``rgba=None`` = the model's colours (solid)."""
    oMi = _joint_placements(uam, q, data)
    group = obj.group(name)
    parent["children"].append(group)
    shift = np.eye(4)
    shift[:3, 3] = offset
    for k, part in enumerate(robot_parts(uam)):
        gid = obj.geometry(f"{id(uam)}:{k}", part.geometry)
        color = part.rgba if rgba is None else rgba
        mid = obj.material(color[:3], float(color[3]) if len(color) > 3 else 1.0)
        obj.mesh(group, part.name, gid, mid, shift @ oMi[part.joint] @ part.local)


def _make_runs(results: Results, uam: UAM | None) -> list[_Run]:
    runs = []
    cache: dict[str, UAM] = {}
    for label, r in label_results(results):
        if uam is not None:
            u = uam
        else:
            key = str(r.meta.get("robot", ""))
            if key not in cache:
                cache[key] = uam_for_result(r)
            u = cache[key]
        check_result_matches(u, r)
        runs.append(_Run(label.replace("/", "-"), u, r))
    return runs


def _check_rgba(rgba) -> tuple:
    c = tuple(float(x) for x in rgba)
    if len(c) != 4 or not all(0.0 <= x <= 1.0 for x in c):
        raise ParameterError(f"ghost colour must be 4 numbers in [0, 1] (RGBA), got {rgba!r}")
    return c


def draw_strobe(
    vis: meshcat.Visualizer,
    results: Results,
    uam: UAM | None = None,
    *,
    n_ghosts: int = 8,
    ghost_rgba=GHOST_RGBA,
    final: bool = True,
    markers: bool = True,
    labels: bool = True,
    spacing: float | None = None,
    gap: float = 0.15,
    camera: bool = True,
) -> SceneLayout:
    """Draw a stroboscopic view of one or more results into a meshcat visualizer.

    Each run shows ``n_ghosts`` translucent ghosts of the whole UAM at the evenly spaced
    instants of :func:`~pinuam.viz._common.ghost_indices`, the solid UAM at the final
    instant, markers at every drawn instant (UAV CoG large green, joints black, link CoGs
    green, EE red), the actual EE path (red line) and the desired path (black line).
    Runs are placed side by side along +x (in the order given) and labelled.

    Args:
        vis: A meshcat visualizer (:func:`offline_visualizer` or :attr:`LiveViewer.vis`).
        results: A :class:`~pinuam.result.Result`, a list of them, or a dict
            ``label -> Result`` (labels default to the controller names).
        uam: The UAM of the results; default rebuilt from ``result.meta['robot']``.
        n_ghosts: Number of ghosts per run (>= 0).
        ghost_rgba: Ghost colour and opacity, RGBA in [0, 1].
        final: Draw the solid final pose.
        markers: Draw the paper's markers.
        labels: Write each run's label above it.
        spacing: Fixed distance between the runs along x [m]; default packs them
            ``gap`` apart.
        gap: Free space between neighbouring runs [m].
        camera: Frame the camera on the scene (and re-centre it, light background).

    Returns:
        Where the runs were placed.

    Raises:
        ParameterError: bad ``ghost_rgba``; ValueError: negative ``n_ghosts``.
        ModelError: a result does not fit the UAM, or its robot cannot be rebuilt.
    """
    rgba = _check_rgba(ghost_rgba)
    runs = _make_runs(results, uam)
    for run in runs:
        r = run.result
        idx = [int(i) for i in ghost_indices(r, n_ghosts)]
        if final:
            idx.append(len(r.t) - 1)
        run.rows = idx
        run.q = [configuration(r, k) for k in idx] or [configuration(r, len(r.t) - 1)]
    layout = _layout_runs(runs, spacing, gap, labels)
    obj = _SceneObject("strobe")
    for run in runs:
        _draw_run_static(obj, run, rgba, final, markers, labels)
    vis[ROOT]["strobe"].set_object(obj)
    if camera:
        _frame_camera(vis, layout, floor=float(np.min([r.lo[2] for r in runs])) - 0.05)
    return layout


def _draw_run_static(obj: _SceneObject, run: _Run, rgba: tuple, final: bool, markers: bool,
                     labels: bool) -> None:
    group = obj.group(run.label)
    obj.root["children"].append(group)
    data = run.uam.model.createData()
    r = run.result
    radii = _marker_radii(run.uam, configuration(r, 0))
    n = len(run.rows)
    for i, (k, q) in enumerate(zip(run.rows, run.q, strict=True)):
        is_final = final and i == n - 1
        name = "final" if is_final else f"ghost t={r.t[k]:.2f}s"
        _add_robot(obj, group, run.uam, q, name, None if is_final else rgba, run.offset, data)
        if markers:
            _add_markers(obj, group, run.uam, q, radii, run.offset, f"markers t={r.t[k]:.2f}s")
    # the actual path solid red, the desired path dashed black over it: both stay visible
    for name, pts, rgb, dashed in (("EE path", r.W_p_EE, EE_PATH_RGB, False),
                                   ("EE desired path", r.W_p_EE_des, EE_DESIRED_RGB, True)):
        gid = obj.geometry(f"line:{run.label}:{name}", _line_geometry(pts + run.offset))
        kind = "LineDashedMaterial" if dashed else "LineBasicMaterial"
        mid = obj.material(rgb, 1.0, kind=kind, overlay=True)
        if dashed:
            obj.materials[f"{kind}:{_hex(rgb)}:1.000:True"].update(dashSize=0.006, gapSize=0.004)
        obj.mesh(group, name, gid, mid, np.eye(4), kind="Line",
                 render_order=12 if dashed else 11)
    if labels:
        size = run.label_size
        pos = np.array([(run.lo[0] + run.hi[0]) / 2 + run.offset[0], 0.0, run.hi[2] + 0.12 * size])
        obj.text(group, run.label, pos, size)


def draw_animation(
    vis: meshcat.Visualizer,
    results: Results,
    uam: UAM | None = None,
    *,
    fps: float = 30.0,
    n_ghosts: int = 0,
    ghost_rgba=GHOST_RGBA,
    markers: bool = True,
    labels: bool = True,
    spacing: float | None = None,
    gap: float = 0.15,
    camera: bool = True,
    play: bool = True,
    repetitions: int = 1,
) -> SceneLayout:
    """Animate one or more results on their real time base (a meshcat ``Animation``).

    Frame ``k`` of the clip is the result row nearest to ``t_0 + k / fps``, and the clip
    runs at ``fps`` frames per second, so one second of animation is one simulated second.
    The EE paths are drawn as lines; optional ghosts as in :func:`draw_strobe`.

    Args:
        vis: A meshcat visualizer.
        results: A result, a list, or a dict ``label -> Result``.
        uam: The UAM of the results; default rebuilt from ``result.meta['robot']``.
        fps: Key frames per simulated second (> 0); at most one per result row
            (``1 / dt``): a higher value is lowered to it.
        n_ghosts: Translucent ghosts drawn behind the moving robot (0 = none).
        ghost_rgba: Ghost colour and opacity.
        markers: Moving markers (UAV CoG, joints, link CoGs, EE).
        labels: Label each run.
        spacing: Fixed distance between the runs along x [m].
        gap: Free space between neighbouring runs [m].
        camera: Frame the camera on the scene.
        play: Start playing when the page loads.
        repetitions: Times the clip plays.

    Returns:
        Where the runs were placed.

    Raises:
        ParameterError: ``fps`` not positive, bad ``ghost_rgba``.
    """
    from ..errors import require_positive

    fps = require_positive("fps", fps, "1/s")
    rgba = _check_rgba(ghost_rgba)
    runs = _make_runs(results, uam)
    # more key frames than rows would only repeat rows: cap at the finest time step
    steps = [float(np.min(np.diff(run.result.t))) for run in runs if len(run.result.t) > 1]
    if steps:
        fps = min(fps, 1.0 / min(steps))
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for run in runs:
        r = run.result
        t = np.asarray(r.t, float)
        n_frames = int(math.floor((t[-1] - t[0]) * fps + 1e-9)) + 1
        times = t[0] + np.arange(n_frames) / fps
        # the row nearest to each frame time
        rows = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
        prev = np.clip(rows - 1, 0, len(t) - 1)
        rows = np.where(np.abs(t[prev] - times) < np.abs(t[rows] - times), prev, rows)
        if rows[-1] != len(t) - 1 and t[-1] - times[-1] > 1e-9:
            rows = np.append(rows, len(t) - 1)
            times = np.append(times, t[-1])
        frames[run.label] = (rows, (times - t[0]) * fps)
        ghost_rows = [int(i) for i in ghost_indices(r, n_ghosts)]
        sample = list(rows[:: max(1, len(rows) // 60)]) + [len(t) - 1]
        run.rows = ghost_rows
        run.q = [configuration(r, k) for k in sorted(set(sample) | set(ghost_rows))]
    layout = _layout_runs(runs, spacing, gap, labels)

    static = _SceneObject("paths")
    for run in runs:
        run.q = [configuration(run.result, k) for k in run.rows]
        _draw_run_static(static, run, rgba, False, markers, labels)
    vis[ROOT]["static"].set_object(static)

    anim = mca.Animation(default_framerate=fps)
    for run in runs:
        rows, keys = frames[run.label]
        _animate_run(vis, anim, run, rows, keys, fps, markers)
    vis.set_animation(anim, play=play, repetitions=int(repetitions))
    if camera:
        _frame_camera(vis, layout, floor=float(np.min([r.lo[2] for r in runs])) - 0.05)
    return layout


def _body_object(uam: UAM, joint: int, radii: dict | None, name: str) -> _SceneObject | None:
    """The parts (and markers) rigidly attached to ``joint``, in the joint frame."""
    obj = _SceneObject(name)
    n = 0
    for k, part in enumerate(robot_parts(uam)):
        if part.joint != joint:
            continue
        gid = obj.geometry(f"{k}", part.geometry)
        mid = obj.material(part.rgba[:3], part.rgba[3])
        obj.mesh(obj.root, part.name, gid, mid, part.local)
        n += 1
    if radii is not None:
        model = uam.model
        pts: list[tuple[str, np.ndarray, float, tuple]] = []
        if joint == UAM.BASE_JOINT_ID:
            pts.append(("uav_cog", np.asarray(model.inertias[joint].lever), radii["uav"],
                        UAV_COG_RGB))
        if joint in uam.arm_joint_ids:
            pts.append(("joint", np.zeros(3), radii["joint"], JOINT_RGB))
            pts.append(("link_cog", np.asarray(model.inertias[joint].lever), radii["cog"],
                        LINK_COG_RGB))
        ee = model.frames[uam.ee_frame_id]
        if ee.parentJoint == joint:
            pts.append(("ee", np.asarray(ee.placement.translation), radii["ee"], EE_RGB))
        for kind, p, r, rgb in pts:
            gid = obj.geometry(f"marker:{r:.5f}", {"type": "SphereGeometry", "radius": r,
                                                    "widthSegments": 12, "heightSegments": 8})
            mid = obj.material(rgb, 1.0, kind="MeshBasicMaterial", overlay=True)
            T = np.eye(4)
            T[:3, 3] = p
            obj.mesh(obj.root, kind, gid, mid, T, render_order=10)
            n += 1
    return obj if n else None


def _animate_run(vis, anim: mca.Animation, run: _Run, rows: np.ndarray, keys: np.ndarray,
                 fps: float, markers: bool) -> None:
    uam, r = run.uam, run.result
    radii = _marker_radii(uam, configuration(r, 0)) if markers else None
    node = vis[ROOT]["anim"][run.label]
    node.set_transform(pin.SE3(np.eye(3), run.offset).homogeneous)
    data = uam.model.createData()
    placements = [_joint_placements(uam, configuration(r, int(k)), data) for k in rows]
    for j in range(uam.model.njoints):
        obj = _body_object(uam, j, radii, uam.model.names[j])
        if obj is None:
            continue
        body = node[uam.model.names[j]]
        body.set_object(obj)
        body.set_transform(placements[0][j])
        if j == 0:
            continue  # the universe does not move
        pos, quat = [], []
        for pl in placements:
            T = pl[j]
            pos.append([float(x) for x in T[:3, 3]])
            x, y, z, w = pin.Quaternion(T[:3, :3]).coeffs()
            quat.append([float(x), float(y), float(z), float(w)])
        frames = [float(k) for k in keys]
        clip = mca.AnimationClip(fps=fps)
        clip.tracks["position"] = mca.AnimationTrack("position", "vector3", list(frames), pos)
        clip.tracks["quaternion"] = mca.AnimationTrack("quaternion", "quaternion",
                                                       list(frames), quat)
        anim.clips[body.path] = clip


def draw_pose(
    vis: meshcat.Visualizer,
    uam: UAM,
    q: np.ndarray | None = None,
    *,
    rgba=None,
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
    """
    if q is None:
        q = uam.configuration(np.zeros(uam.n_dof))
    q = np.asarray(q, float).reshape(-1)
    if q.size == uam.n_dof:
        q = uam.configuration(q)
    if q.size != uam.model.nq:
        raise ParameterError(f"configuration must have {uam.model.nq} or {uam.n_dof} values, "
                             f"got {q.size}")
    color = None if rgba is None else _check_rgba(rgba)
    run = _Run(name, uam, None, q=[q])
    layout = _layout_runs([run], None, 0.0)
    obj = _SceneObject(name)
    _add_robot(obj, obj.root, uam, q, name, color, np.zeros(3), uam.model.createData())
    if markers:
        _add_markers(obj, obj.root, uam, q, _marker_radii(uam, q), np.zeros(3), "markers")
    vis[ROOT][name].set_object(obj)
    if camera:
        _frame_camera(vis, layout, floor=float(run.lo[2]) - 0.05)
    return layout


# ============================================================================ pages
def strobe_html(results: Results, uam: UAM | None = None, **kwargs) -> str:
    """Self-contained HTML page of :func:`draw_strobe` (keyword arguments passed on)."""
    vis = offline_visualizer()
    draw_strobe(vis, results, uam, **kwargs)
    return vis.static_html()


def animation_html(results: Results, uam: UAM | None = None, **kwargs) -> str:
    """Self-contained HTML page of :func:`draw_animation` (keyword arguments passed on)."""
    vis = offline_visualizer()
    draw_animation(vis, results, uam, **kwargs)
    return vis.static_html()


def write_html(html: str, path: str | os.PathLike) -> Path:
    """Write a page atomically and return its path.

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    from ..fileio import atomic_output

    path = Path(path)
    with atomic_output(path, suffix=".tmp.html") as tmp:
        tmp.write_text(html, encoding="utf-8")
    return path


def iframe_html(html: str, height: int = 450) -> str:
    """An ``<iframe srcdoc=...>`` embedding a page (for Jupyter's ``IPython.display.HTML``)."""
    escaped = html.replace("&", "&amp;").replace('"', "&quot;")
    return (f'<div style="height: {int(height)}px; width: 100%; resize: both; overflow: hidden">'
            f'<iframe srcdoc="{escaped}" style="width: 100%; height: 100%; border: none">'
            "</iframe></div>")
