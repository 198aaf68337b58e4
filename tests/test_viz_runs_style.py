"""The viewers' run accessors (``pinuam.viz.runs``) and their one palette (``pinuam.viz.style``)."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import umsgpack

import pinuam
from pinuam.errors import ControllerError, ModelError
from pinuam.viz import meshcat as mv
from pinuam.viz import plots, runs, style

VIZ = Path(runs.__file__).resolve().parent


@pytest.fixture(scope="module")
def line_run(uam3):
    return pinuam.simulate(uam3, "horizontal-line", "nullspace", t_max=5.0)


def with_meta(result, meta):
    return dataclasses.replace(result, meta=meta)


def typed_meta(result, **fields):
    """A stand-in for the typed ``RunMeta`` (attributes instead of keys)."""
    base = dict(
        model=None,
        controller=runs.run_controller(result),
        trajectory=runs.run_trajectory(result),
        trajectory_spec=runs.run_trajectory_spec(result),
        robot=runs.run_robot(result),
        stages=(),
        dt=result.dt,
    )
    return SimpleNamespace(**{**base, **fields})


# ---------------------------------------------------------------------------- runs
def test_accessors_read_what_the_run_was(line_run, uam3):
    assert runs.run_controller(line_run) == "nullspace"
    assert runs.run_trajectory(line_run) == "horizontal-line"
    assert runs.run_robot(line_run) == uam3.name
    assert runs.run_trajectory_spec(line_run)["stages_s"]
    u = runs.run_uam(line_run)
    assert u.name == uam3.name and u.n_dof == 3
    stages = runs.run_stages(line_run)
    assert stages[0] == pytest.approx((0.0, 3.95))
    assert stages[-1][1] == pytest.approx(5.0)


def test_accessors_read_a_typed_meta(line_run, uam3):
    built = []

    class Spec:
        def build(self):
            built.append(True)
            return uam3

    meta = typed_meta(line_run, model=Spec(), controller="pseudoinverse", robot="my-arm",
                      stages=((0.0, 1.0), (1.0, 9.0)))  # fmt: skip
    r = with_meta(line_run, meta)
    assert runs.run_controller(r) == "pseudoinverse"
    assert runs.run_robot(r) == "my-arm"
    assert runs.run_uam(r) is uam3 and built
    # recorded stages win over the description, clipped to the simulated time
    assert runs.run_stages(r) == [(0.0, 1.0), (1.0, pytest.approx(5.0))]
    assert runs.run_labels([r, r]) == [("pseudoinverse", r), ("pseudoinverse-2", r)]


def test_missing_meta_falls_back_to_defaults(line_run):
    r = with_meta(line_run, {})
    assert runs.run_controller(r) == "" and runs.run_controller(r, "run") == "run"
    assert runs.run_trajectory(r, "run") == "run" and runs.run_robot(r, "uam") == "uam"
    assert runs.run_stages(r) == [(0.0, pytest.approx(5.0))]
    assert runs.run_labels(r) == [("run", r)]
    with pytest.raises(ModelError, match="cannot rebuild robot ''"):
        runs.run_uam(r)


def test_run_labels_and_uams(line_run, uam3):
    labelled = runs.run_labels({"a": line_run, "b": line_run})
    assert [label for label, _ in labelled] == ["a", "b"]
    first, second = runs.run_uams(labelled)
    assert first is second  # rebuilt once per robot
    assert runs.run_uams(labelled, uam3) == [uam3, uam3]
    with pytest.raises(ModelError, match="3 joint angles per row"):
        runs.run_uams(labelled, pinuam.UAM.planar(4))
    with pytest.raises(ValueError, match="no result"):
        runs.run_labels([])
    with pytest.raises(ValueError, match="pinuam Result"):
        runs.run_labels([1])


def test_controller_choice():
    assert runs.controller_choice("both") == style.CONTROLLERS
    assert runs.controller_choice(" NullSpace ") == ("nullspace",)
    with pytest.raises(ControllerError, match="unknown controller 'lqr'"):
        runs.controller_choice("lqr")


def _reads_meta(path: Path) -> list[int]:
    tree = ast.parse(path.read_text())
    return [n.lineno for n in ast.walk(tree) if isinstance(n, ast.Attribute) and n.attr == "meta"]


def test_only_runs_reads_result_meta():
    files = [*VIZ.rglob("*.py"), VIZ.parent / "commands" / "view.py",
             VIZ.parent / "commands" / "plot.py"]  # fmt: skip
    offenders = {str(p): _reads_meta(p) for p in files if p.name != "runs.py"}
    assert {p: lines for p, lines in offenders.items() if lines} == {}
    assert _reads_meta(VIZ / "runs.py")


def test_viz_functions_are_short_and_modules_small():
    for path in VIZ.rglob("*.py"):
        text = path.read_text()
        assert len(text.splitlines()) <= 400, path
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                assert node.end_lineno - node.lineno + 1 <= 80, f"{path}:{node.name}"


# ---------------------------------------------------------------------------- style
def test_palette_conversions():
    assert style.rgb("#ff8000") == pytest.approx((1.0, 128 / 255, 0.0))
    assert style.rgb_int("#1f3fbf") == 0x1F3FBF
    assert style.rgb_int(style.GHOST_RGBA) == style.rgb_int(style.GHOST_RGBA[:3])
    assert style.rgb_int((2.0, -1.0, 0.5)) == 0xFF0080
    with pytest.raises(ValueError):
        style.rgb("#fff")
    assert style.controller_label("nullspace") == "gradient projection (eq. 10-15)"
    assert style.controller_label("pseudoinverse") == "minimum joint velocities (eq. 9)"
    assert style.controller_label("mine") == "mine"
    assert style.controller_color("nullspace") != style.controller_color("pseudoinverse")
    assert style.controller_color("mine") == style.OTHER_CONTROLLER_COLOR


def test_a_palette_colour_is_the_same_in_matplotlib_and_meshcat(line_run, uam3):
    # matplotlib: the markers of the 2D strobe and the controller's title colour
    fig = plots.plot_strobe({"nullspace": line_run}, uam3, per_stage=2)
    ax = fig.axes[0]
    marker_colors = {ln.get_color() for ln in ax.get_lines() if ln.get_marker() == "o"}
    assert {style.EE_COLOR, style.UAV_COG_COLOR, style.LINK_COG_COLOR} <= marker_colors
    assert ax.title.get_color() == style.controller_color("nullspace")
    assert ax.get_title().startswith(style.controller_label("nullspace"))
    # meshcat: the same colours on the markers' materials
    vis = mv.offline_visualizer()
    mv.draw_strobe(vis, line_run, uam3, mv.StrobeStyle(n_ghosts=1), mv.Layout(camera=False))
    blob = vis.window.tree["meshcat"]["pinuam"]["strobe"].object
    scene = umsgpack.unpackb(blob)["object"]
    materials = {m["uuid"]: m["color"] for m in scene["materials"]}
    nodes, stack = {}, [scene["object"]]
    while stack:
        node = stack.pop()
        nodes.setdefault(node["name"], node)
        stack.extend(node.get("children", []))
    for name, color in (("ee_0", style.EE_COLOR), ("uav_cog_0", style.UAV_COG_COLOR),
                        ("link_cog_0", style.LINK_COG_COLOR), ("joint_0", style.JOINT_COLOR),
                        ("EE path", style.EE_PATH_COLOR)):  # fmt: skip
        assert materials[nodes[name]["material"]] == style.rgb_int(color), name


def test_marker_sizes_follow_the_palette(uam4):
    from pinuam.viz.meshcat.markers import marker_radii

    radii = marker_radii(uam4, uam4.configuration(np.array([0.3, -1.6, 2.6, -1.6])))
    assert set(radii) == set(style.MARKERS)
    ratio = {k: radii[k] / style.MARKERS[k].relative_radius for k in radii}
    assert np.ptp(list(ratio.values())) < 1e-12  # one length scale for every marker


def test_the_old_module_still_imports():
    from pinuam.viz import meshcat_view

    assert meshcat_view.draw_strobe is mv.draw_strobe
    assert set(meshcat_view.__all__) == set(mv.__all__)
