"""Meshcat scenes without a browser: what the pages contain, sizes, the live server's life cycle."""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pinocchio as pin
import pytest
import umsgpack

import pinuam
from pinuam.errors import ModelError, ParameterError
from pinuam.result import Result
from pinuam.viz import meshcat as mv
from pinuam.viz._common import ghost_indices
from pinuam.viz.meshcat import AnimationStyle, Layout, StrobeStyle
from pinuam.viz.runs import run_stages
from pinuam.viz.style import rgb_int


@pytest.fixture(scope="module")
def circle_runs(uam4):
    """Both controllers on the circle, 3 s of it (enough motion, quick)."""
    return {
        c: pinuam.simulate(uam4, "circle", c, t_max=3.0) for c in ("pseudoinverse", "nullspace")
    }


def synthetic_result(uam, q_start, q_end, n=51, duration=2.0, controller="pseudoinverse"):
    """A Result moving the arm linearly from q_start to q_end with the UAV at the origin."""
    t = np.linspace(0.0, duration, n)
    q = np.linspace(q_start, q_end, n)
    data = uam.model.createData()
    ee = []
    for k in range(n):
        pin.framesForwardKinematics(uam.model, data, uam.configuration(q[k]))
        ee.append(data.oMf[uam.ee_frame_id].translation.copy())
    ee = np.array(ee)
    z6, z3 = np.zeros((n, 6)), np.zeros((n, 3))
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n, 1))
    return Result(
        t=t,
        W_p_B=z3.copy(),
        W_quat_B=quat,
        B_nu_B=z6,
        B_a_B=z6.copy(),
        q=q,
        qd=np.gradient(q, t, axis=0),
        W_p_EE=ee,
        W_p_EE_des=ee.copy(),
        U=np.zeros((n, 4)),
        B_w_arm=z6.copy(),
        B_p_G=z3.copy(),
        stop_reason="completed",
        meta=run_meta({"robot": uam.name, "controller": controller, "dt": float(t[1] - t[0])}),
    )


def run_meta(d: dict):
    """``d`` as the results' meta: the typed ``RunMeta`` when pinuam has it, else the dict."""
    try:
        from pinuam.result import RunMeta
    except ImportError:
        return d
    return RunMeta.from_dict(d)


def with_custom_robot(r: Result, name: str = "my-arm") -> Result:
    """``r`` as if run with a robot that cannot be rebuilt from its name."""
    if isinstance(r.meta, dict):
        return Result(**{**r.__dict__, "meta": {**r.meta, "robot": name, "params": None}})
    d = {**r.meta.to_dict(), "model": None, "robot": name, "params": None}
    return Result(**{**r.__dict__, "meta": run_meta(d)})


def scene_commands(vis) -> dict[str, list[dict]]:
    """Decoded commands recorded by an offline visualizer, by meshcat path."""
    out: dict[str, list[dict]] = {}

    def visit(node, path):
        for blob in [node.object, *node.properties, node.transform, node.animation]:
            if blob is not None:
                out.setdefault(path, []).append(umsgpack.unpackb(blob))
        for name, child in node.items():
            visit(child, f"{path}/{name}")

    visit(vis.window.tree, "")
    return out


def children(node: dict) -> list[dict]:
    return node.get("children", [])


def walk_objects(node: dict):
    yield node
    for c in children(node):
        yield from walk_objects(c)


# ---------------------------------------------------------------------------- helpers
def test_ghost_indices_are_evenly_spaced_and_exclude_the_final_row(circle_runs):
    r = circle_runs["nullspace"]
    idx = ghost_indices(r, 6)
    assert len(idx) == 6 and idx[0] == 0 and idx[-1] < len(r.t) - 1
    steps = np.diff(r.t[idx])
    assert np.allclose(steps, r.t[-1] / 6, atol=r.dt)
    assert ghost_indices(r, 0).size == 0
    with pytest.raises(ValueError, match="non-negative"):
        ghost_indices(r, -1)


def test_stage_bounds_follow_table_2(uam3):
    r = pinuam.simulate(uam3, "horizontal-line", "nullspace", t_max=5.0)
    bounds = run_stages(r)
    assert bounds[0] == pytest.approx((0.0, 3.95))
    assert bounds[1][0] == pytest.approx(3.95) and bounds[1][1] == pytest.approx(5.0)


# ---------------------------------------------------------------------------- strobe
def test_strobe_scene_has_ghosts_final_pose_markers_and_paths(circle_runs, uam4):
    vis = mv.offline_visualizer()
    layout = mv.draw_strobe(vis, circle_runs, uam4, StrobeStyle(n_ghosts=5))
    cmds = scene_commands(vis)
    [obj_cmd] = cmds["/meshcat/pinuam/strobe"]
    scene = obj_cmd["object"]
    runs = children(scene["object"])
    assert [r["name"] for r in runs] == ["pseudoinverse", "nullspace"]
    # the UAV is drawn as one thin bar (planar UAM): the arm's parts, the bar and the mount
    arm_parts = [g for g in uam4.visual_model.geometryObjects if g.parentJoint != 1]
    n_parts = len(arm_parts) + 2
    materials = {m["uuid"]: m for m in scene["materials"]}
    for run in runs:
        names = [c["name"] for c in children(run)]
        ghosts = [c for c in children(run) if c["name"].startswith("ghost")]
        assert len(ghosts) == 5 and "final" in names
        assert "EE path" in names and "EE desired path" in names
        assert sum(n.startswith("markers") for n in names) == 6
        final = next(c for c in children(run) if c["name"] == "final")
        assert len(children(final)) == n_parts == len(children(ghosts[0]))
        assert any(c["name"] == "uav_bar_0" for c in children(final))
        assert any(c["name"] == "mount" for c in children(final))
        # ghosts are translucent in the ghost colour, fading in (the last at the ghost
        # opacity); the final pose is the model's colours
        opacities = []
        for g in ghosts:
            ops = {materials[p["material"]]["opacity"] for p in children(g)}
            assert len(ops) == 1
            opacities.append(ops.pop())
            for part in children(g):
                m = materials[part["material"]]
                assert m["transparent"] and m["color"] == rgb_int(mv.GHOST_RGBA)
        assert np.all(np.diff(opacities) > 0)
        assert opacities[-1] == pytest.approx(mv.GHOST_RGBA[3])
        assert opacities[0] == pytest.approx(mv.GHOST_RGBA[3] / 3)
        assert any(materials[p["material"]]["opacity"] == 1.0 for p in children(final))
    # geometry is shared by all ghosts: one entry per visual part, 4 marker sizes, 2 lines
    # and 2 label planes (2 lines of text) per run
    assert len(scene["geometries"]) <= n_parts + 4 + 2 * 2 + 2 * 2
    texts = [t["text"] for t in scene["textures"]]
    assert texts == ["minimum joint velocities", "(eq. 9)", "gradient projection", "(eq. 10-15)"]
    # side by side along x, centred for the camera
    assert layout.offsets[0][0] == 0.0 and layout.offsets[1][0] > 0.4  # UAV bars 0.36 m
    assert np.allclose(layout.offsets[:, 1:], 0.0)
    root = cmds["/meshcat/pinuam"][0]
    assert root["type"] == "set_transform"
    # an orthographic camera on -y (rotated frame: +z), looking at the xz plane
    [cam] = cmds["/Cameras/default/rotated"]
    assert cam["object"]["object"]["type"] == "OrthographicCamera"
    pos = cmds["/Cameras/default/rotated/<object>"][0]
    assert pos["property"] == "position" and pos["value"][2] > 0.5
    assert abs(pos["value"][0]) < 1e-6 and abs(pos["value"][1]) < 1e-6
    # the panels fit the camera, and the grid is off
    o = cam["object"]["object"]
    assert o["top"] - o["bottom"] >= layout.size[1] and o["right"] - o["left"] >= layout.size[0]
    grid = [c for c in cmds["/Grid"] if c.get("property") == "visible"]
    assert grid and grid[-1]["value"] is False


def test_ghost_markers_sit_on_the_simulated_joints(uam4):
    q0 = np.array([0.3, -1.6, 2.6, -1.6])
    r = synthetic_result(uam4, q0, q0 + 0.4)
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, r, uam4, StrobeStyle(n_ghosts=2), Layout(labels=False, camera=False))
    scene = scene_commands(vis)["/meshcat/pinuam/strobe"][0]["object"]["object"]
    markers = [c for c in children(children(scene)[0]) if c["name"].startswith("markers")]
    ee_marks = [next(m for m in children(g) if m["name"] == "ee_0") for g in markers]
    ee_pos = np.array([m["matrix"][12:15] for m in ee_marks])
    rows = list(ghost_indices(r, 2)) + [len(r.t) - 1]
    assert np.allclose(ee_pos, r.W_p_EE[rows], atol=1e-6)


def test_strobe_page_is_self_contained(circle_runs, uam4, tmp_path):
    html = mv.strobe_html(circle_runs, uam4, StrobeStyle(n_ghosts=8))
    assert "MeshCat.Viewer" in html and "http://" not in html.split("<script>")[0]
    # three.js is inlined, and no command loads anything but data: URLs
    assert html.count("<script src") == 0
    assert re.findall(r'fetch\("([a-z]+):', html) and set(
        re.findall(r'fetch\("([a-z]+):', html)
    ) == {"data"}
    path = mv.write_html(html, tmp_path / "strobe.html")
    size = path.stat().st_size
    assert 0.85e6 < size < 1.6e6  # meshcat's JS (0.85 MB) + a small scene
    assert oct(path.stat().st_mode & 0o777) != oct(0o600)


def test_mesh_robot_ghosts_use_our_material_and_embed_each_mesh_once():
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    q0 = np.array([0.0, 0.6, -0.9, 0.5, 0.0])
    r = synthetic_result(uam, q0, q0 + 0.3)
    small = mv.strobe_html(r, uam, StrobeStyle(n_ghosts=1))
    large = mv.strobe_html(r, uam, StrobeStyle(n_ghosts=9))
    # 8 more ghosts cost a few kB, not 8 more copies of the ~3 MB of .dae meshes
    assert len(large) - len(small) < 60_000
    assert len(large) < 3.5e6
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, r, uam, StrobeStyle(n_ghosts=3))
    scene = scene_commands(vis)["/meshcat/pinuam/strobe"][0]["object"]
    assert not any(g["type"].startswith("_meshfile") for g in scene["geometries"])
    meshes = [
        g for g in scene["geometries"] if g["type"] == "BufferGeometry" and "index" in g["data"]
    ]
    # every mesh but the airframe's (drawn as a thin cross: the arm is the subject)
    arm = [g for g in uam.visual_model.geometryObjects if g.parentJoint != 1]
    assert len(meshes) == len(arm)
    full = mv.offline_visualizer()
    mv.draw_strobe(full, r, uam, StrobeStyle(n_ghosts=3, uav="full"))
    scene_full = scene_commands(full)["/meshcat/pinuam/strobe"][0]["object"]
    n_full = sum(g["type"] == "BufferGeometry" and "index" in g["data"]
                 for g in scene_full["geometries"])  # fmt: skip
    assert n_full == len(uam.visual_model.geometryObjects)
    materials = {m["uuid"]: m for m in scene["materials"]}
    run = children(scene["object"])[0]
    ghost = next(c for c in children(run) if c["name"].startswith("ghost"))
    assert all(materials[p["material"]]["opacity"] < 1 for p in children(ghost))


def test_strobe_rejects_bad_input(circle_runs, uam3):
    vis = mv.offline_visualizer()
    with pytest.raises(ParameterError, match="RGBA"):
        mv.draw_strobe(vis, circle_runs, style=StrobeStyle(ghost_rgba=(1, 0, 0)))
    with pytest.raises(ModelError, match="4 joint angles per row but planar-3dof"):
        mv.draw_strobe(vis, circle_runs, uam3)
    with pytest.raises(ValueError, match="no result"):
        mv.draw_strobe(vis, [])
    r = circle_runs["nullspace"]
    custom = with_custom_robot(r)
    # a typed meta without a model no longer knows the robot's name
    name = "'my-arm'" if isinstance(custom.meta, dict) else ""
    with pytest.raises(ModelError, match=f"cannot rebuild robot {name}"):
        mv.draw_strobe(vis, custom)


# ---------------------------------------------------------------------------- animation
def test_animation_runs_on_the_real_time_base(circle_runs, uam4):
    vis = mv.offline_visualizer()
    mv.draw_animation(vis, circle_runs, uam4, AnimationStyle(fps=20))
    cmds = scene_commands(vis)
    [anim] = [c for c in cmds[""] if c["type"] == "set_animation"]
    clips = anim["animations"]
    # the base and the 4 links of each run move
    assert len(clips) == 2 * 5
    r = circle_runs["nullspace"]
    for a in clips:
        clip = a["clip"]
        assert clip["fps"] == 20
        times = [k["time"] for k in clip["tracks"][0]["keys"]]
        assert times[0] == 0 and np.allclose(np.diff(times), 1.0, atol=1e-6)
        assert times[-1] / clip["fps"] == pytest.approx(r.t[-1] - r.t[0], abs=1 / 20)
    base = next(a for a in clips if a["path"].endswith("nullspace/root_joint"))
    pos = next(t for t in base["clip"]["tracks"] if t["name"] == ".position")
    k = 40  # 2 s at 20 fps
    row = int(np.argmin(np.abs(r.t - 2.0)))
    assert np.allclose(pos["keys"][k]["value"], r.W_p_B[row], atol=1e-6)
    with pytest.raises(ParameterError, match="fps"):
        mv.draw_animation(vis, circle_runs, uam4, AnimationStyle(fps=0))


def test_draw_pose_accepts_arm_angles_or_full_configuration(uam4):
    vis = mv.offline_visualizer()
    mv.draw_pose(vis, uam4, [0.3, -1.6, 2.6, -1.6])
    mv.draw_pose(vis, uam4, uam4.configuration(np.zeros(4)), name="neutral")
    assert {"/meshcat/pinuam/pose", "/meshcat/pinuam/neutral"} <= set(scene_commands(vis))
    with pytest.raises(ParameterError, match="configuration must have"):
        mv.draw_pose(vis, uam4, [0.1, 0.2])


# ---------------------------------------------------------------------------- live server
def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    # a zombie would still answer; it is reaped by close() (Popen.wait)
    return True


def test_live_viewer_terminates_its_server(uam4):
    with mv.LiveViewer() as viewer:
        assert viewer.url.startswith("http://127.0.0.1:")
        assert viewer.running and _alive(viewer.pid)
        mv.draw_pose(viewer.vis, uam4)
        pid = viewer.pid
    assert not viewer.running
    assert not _alive(pid)
    viewer.close()  # idempotent


def _server_pid(stderr_text: str) -> int:
    m = re.search(r"server pid (\d+)", stderr_text)
    assert m, stderr_text
    return int(m.group(1))


def test_cli_open_with_timeout_leaves_no_server(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pinuam.cli",
            "view",
            "--dof",
            "3",
            "--t-max",
            "1",
            "--controller",
            "nullspace",
            "--open",
            "--timeout",
            "1",
        ],
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip().startswith("http://127.0.0.1:")
    pid = _server_pid(proc.stderr)
    assert not _alive(pid)
    assert "meshcat server stopped" in proc.stderr
    assert list(tmp_path.iterdir()) == []  # --open alone writes no page


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_cli_open_stops_the_server_on_ctrl_c_and_sigterm(sig, tmp_path):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pinuam.cli",
            "view",
            "--dof",
            "3",
            "--t-max",
            "0.5",
            "--controller",
            "pseudoinverse",
            "--open",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
    )
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:")
        time.sleep(0.3)
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err
    assert not _alive(_server_pid(err))


# ---------------------------------------------------------------------------- views, thrust
def test_full_plant_runs_get_thrust_arrows_proportional_to_the_thrust(uam3):
    r = pinuam.simulate(uam3, "horizontal-line", "nullspace", plant="full", t_max=1.0)
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, r, uam3, StrobeStyle(n_ghosts=2), Layout(camera=False))
    scene = scene_commands(vis)["/meshcat/pinuam/strobe"][0]["object"]
    groups = [c for c in children(children(scene["object"])[0]) if c["name"].startswith("thrust")]
    assert len(groups) == 3  # 2 ghosts and the final pose
    shafts = [c for c in children(groups[-1]) if not c["name"].endswith("head")]
    assert len(shafts) == r.extras["rotor_thrust"].shape[1]
    # the shaft's y column (its length, three.js cylinders are along y) grows with thrust
    lengths = [np.linalg.norm(np.array(s["matrix"][4:7])) for s in shafts]
    f = r.extras["rotor_thrust"][-1]
    assert min(lengths) > 0
    # ordered as the thrusts, ties (a symmetric layout's equal thrusts) allowed either way
    tol = 1e-9 * max(f)
    for i in range(len(f)):
        for j in range(len(f)):
            if f[i] > f[j] + tol:
                assert lengths[i] > lengths[j]
    # the paper plant has no rotor thrusts: no arrows
    plain = mv.offline_visualizer()
    mv.draw_strobe(plain, pinuam.simulate(uam3, "horizontal-line", "nullspace", t_max=0.5), uam3)
    assert "thrust" not in str(scene_commands(plain)["/meshcat/pinuam/strobe"][0])


def test_3d_robots_get_an_oblique_camera_that_frames_the_arm():
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    q0 = np.array([0.0, 0.6, -0.9, 0.5, 0.0])
    r = synthetic_result(uam, q0, q0 + 0.3)
    vis = mv.offline_visualizer()
    layout = mv.draw_strobe(vis, r, uam)
    assert layout.view == mv.OBLIQUE
    cmds = scene_commands(vis)
    pos = cmds["/Cameras/default/rotated/<object>"][0]["value"]
    assert pos[0] > 0 and pos[1] > 0 and pos[2] > 0  # front right (+x, -y in W), above
    o = cmds["/Cameras/default/rotated"][0]["object"]["object"]
    assert o["type"] == "OrthographicCamera"
    # the drawing (arm, the UAV as a small cross, labels) is under 1 m across
    assert o["top"] - o["bottom"] < 1.0 and layout.size[0] < 1.0
    with pytest.raises(ParameterError, match="uav must be one of"):
        StrobeStyle(uav="discs")


# ---------------------------------------------------------------------------- mount, legend
def test_the_mount_joins_the_uav_cog_to_joint_1(uam4):
    """The paper's arm hangs 0.2 m under the UAV CoG; the URDF has no visual for the bracket."""
    from pinuam.viz.meshcat.geometry import mount_parts

    (part,) = mount_parts(uam4, (0.5, 0.3, 0.3, 1.0), reach=0.5)
    assert part.joint == pinuam.UAM.BASE_JOINT_ID and part.geometry["type"] == "CylinderGeometry"
    # the unit cylinder (height 1 along y, centred) spans the CoG to joint 1 in B
    bottom = part.local @ np.array([0.0, -0.5, 0.0, 1.0])
    top = part.local @ np.array([0.0, 0.5, 0.0, 1.0])
    cog = uam4.model.inertias[1].lever
    j1 = uam4.model.jointPlacements[uam4.arm_joint_ids[0]].translation
    assert np.allclose(bottom[:3], cog, atol=1e-12) and np.allclose(top[:3], j1, atol=1e-12)
    assert np.linalg.norm(j1 - cog) == pytest.approx(0.2, abs=1e-9)


def test_strobe_page_has_a_legend_of_what_it_draws(circle_runs, uam4):
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, circle_runs, uam4, StrobeStyle(n_ghosts=2))
    page = vis.static_html()
    legend = re.search(r'<div id="pinuam-legend">(.*?)</div>', page, re.S)
    assert legend is not None
    labels = re.findall(r"&nbsp;([^<]+)</span>", legend.group(1))
    assert labels[:3] == ["UAV", "mount (UAV CoG to joint 1)", "links"]
    assert {"UAV CoG", "joints", "link CoG", "EE", "earlier poses", "EE path"} <= set(labels)
    assert "desired EE path" in labels and "rotor thrust" not in labels  # the paper plant
    # no ghosts, no UAV: neither is in the legend (nor the mount)
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, circle_runs, uam4, StrobeStyle(n_ghosts=0, uav="none"))
    labels = re.findall(r"&nbsp;([^<]+)</span>", vis.static_html())
    assert (
        "earlier poses" not in labels
        and "UAV" not in labels
        and not any(s.startswith("mount") for s in labels)
    )


def test_a_live_visualizer_gets_no_legend():
    class NotOffline:
        window = object()

    assert mv.set_legend(NotOffline(), mv.legend_entries()) is False
