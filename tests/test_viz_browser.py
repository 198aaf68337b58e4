"""The pages in a real browser: headless Chromium screenshots of static pages and the live server.

Each test asserts that the robot is drawn, not just the grid: it counts the pixels of the
ghost colour (translucent orange) or of the robot's blue links and rotors, against a page
with the same background and camera but no robot.
"""

from __future__ import annotations

import os
import shutil

import numpy as np
import pytest
from PIL import Image

import pinuam
from pinuam.viz import meshcat as mv

pytestmark = [
    pytest.mark.browser,
    pytest.mark.skipif(shutil.which("chromium") is None, reason="needs headless chromium"),
]


@pytest.fixture(scope="module")
def runs(uam4):
    return {
        c: pinuam.simulate(uam4, "circle", c, t_max=4.0) for c in ("pseudoinverse", "nullspace")
    }


def _pixels(png) -> np.ndarray:
    return np.asarray(Image.open(png).convert("RGB")).astype(int)


def ghost_pixels(png) -> int:
    """Pixels of the translucent orange ghost colour (warm: R >> B, G in between)."""
    a = _pixels(png)
    R, G, B = a[..., 0], a[..., 1], a[..., 2]
    return int(((R - B > 60) & (G > 0.35 * R) & (G < R - 20)).sum())


def robot_blue_pixels(png) -> int:
    """Pixels of the solid robot's blue links and rotor discs."""
    a = _pixels(png)
    R, G, B = a[..., 0], a[..., 1], a[..., 2]
    return int(((B - R > 90) & (B > 120) & (G < B - 60)).sum())


@pytest.fixture(scope="module")
def empty_png(tmp_path_factory):
    """Same background, grid and camera as the pinuam pages, no robot."""
    d = tmp_path_factory.mktemp("empty")
    vis = mv.offline_visualizer()
    layout = mv.SceneLayout(("x",), np.zeros((1, 3)), np.zeros(3), np.array([2.9, 1.3, 1.0]))
    mv.frame_camera(vis, layout, floor=-0.6)
    html = mv.write_html(vis.static_html(), d / "empty.html")
    return mv.screenshot(html, d / "empty.png")


def test_static_strobe_page_draws_the_ghosts(runs, uam4, tmp_path, empty_png):
    page = mv.strobe_html(runs, uam4, mv.StrobeStyle(n_ghosts=8))
    html = mv.write_html(page, tmp_path / "strobe.html")
    png = mv.screenshot(html, tmp_path / "strobe.png")
    assert png.stat().st_size > 5000
    assert Image.open(png).size == (800, 600)
    ghosts, empty = ghost_pixels(png), ghost_pixels(empty_png)
    assert empty < 200
    assert ghosts > 5000, f"{ghosts} ghost-coloured pixels (empty page: {empty})"
    # the final poses are solid: their blue links show
    assert robot_blue_pixels(png) > robot_blue_pixels(empty_png) + 100
    # and both runs are on screen: ghost pixels on the left and on the right half
    a = _pixels(png)
    R, G, B = a[..., 0], a[..., 1], a[..., 2]
    mask = (R - B > 60) & (G > 0.35 * R) & (G < R - 20)
    assert mask[:, :400].sum() > 1000 and mask[:, 400:].sum() > 1000


def test_static_animation_page_draws_the_moving_robot(runs, uam4, tmp_path, empty_png):
    page = mv.animation_html(runs, uam4, mv.AnimationStyle(fps=25))
    html = mv.write_html(page, tmp_path / "anim.html")
    png = mv.screenshot(html, tmp_path / "anim.png")
    blue, empty = robot_blue_pixels(png), robot_blue_pixels(empty_png)
    assert empty < 300
    assert blue > 2000, f"{blue} robot-blue pixels (empty page: {empty})"
    assert ghost_pixels(png) < 500  # no ghosts asked for
    # something else than background differs from the empty page over a sizeable area
    diff = np.abs(_pixels(png) - _pixels(empty_png)).sum(axis=2) > 60
    assert diff.mean() > 0.02


def test_live_server_serves_a_pose_to_a_browser_and_goes_away(uam4, tmp_path, empty_png):
    with mv.LiveViewer() as viewer:
        mv.draw_pose(viewer.vis, uam4, [0.3, -1.6, 2.6, -1.6])
        png = mv.screenshot(viewer.url, tmp_path / "live.png", budget_ms=3000)
        pid = viewer.pid
    log = viewer.server_log
    assert "opened:" in log  # the browser connected through the websocket
    blue = robot_blue_pixels(png)
    assert blue > 2000, f"{blue} robot-blue pixels"
    assert not viewer.running
    with pytest.raises(ProcessLookupError):
        os.kill(pid, 0)


def test_screenshot_rejects_a_missing_page(tmp_path):
    with pytest.raises(FileNotFoundError, match="HTML file not found"):
        mv.screenshot(tmp_path / "nope.html", tmp_path / "x.png")


def test_cli_view_png_renders_the_strobe(tmp_path, monkeypatch):
    from pinuam.cli import main

    monkeypatch.chdir(tmp_path)
    png = tmp_path / "strobe.png"
    assert main(["view", "--dof", "3", "--t-max", "3", "--strobe", "4", "--png", str(png)]) == 0
    assert not list(tmp_path.glob("*.html"))  # --png alone writes no page
    img = Image.open(png)
    w, h = img.size
    assert h == 700 + mv.LEGEND_HEIGHT_PX and 700 < w < 1800  # the drawing's aspect, a legend
    # ghosts on both halves, the solid robots' blue links, and no control panel
    a = _pixels(png)
    R, G, B = a[..., 0], a[..., 1], a[..., 2]
    mask = (R - B > 60) & (G > 0.35 * R) & (G < R - 20)
    assert mask[:, : w // 2].sum() > 1000 and mask[:, w // 2 :].sum() > 1000
    assert robot_blue_pixels(png) > 500
    assert (a[:25, -200:].sum(axis=2) < 60).mean() < 0.05  # no black "Open Controls" bar
    # the solid robots' mount (dark grey, UAV CoG to joint 1) in the drawing, above the legend
    # (below the labels, whose letters' edges have that grey too: about 5 pixels there
    # without the mount, some 900 with it)
    mount = np.abs(a - np.array([0x33, 0x33, 0x33])).sum(axis=2)[150:700] < 30
    assert mount[:, : w // 2].sum() > 150 and mount[:, w // 2 :].sum() > 150
    # the legend: a white strip under the drawing with dark text in it
    strip = a[700:]
    assert (strip.sum(axis=2) > 3 * 245).mean() > 0.7 and (strip.sum(axis=2) < 200).sum() > 200
