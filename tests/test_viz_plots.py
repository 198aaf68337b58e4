"""Matplotlib figures (Agg) and the ``pinuam plot`` / ``pinuam view`` command lines."""

from __future__ import annotations

import base64
import re

import numpy as np
import pytest
import umsgpack
from PIL import Image

import pinuam
from pinuam.cli import main
from pinuam.errors import ModelError, ParameterError
from pinuam.viz import plots


@pytest.fixture(scope="module")
def line_runs(uam3):
    """Both controllers, 5 s of the horizontal line (stage 1 and part of stage 2)."""
    return {
        c: pinuam.simulate(uam3, "horizontal-line", c, t_max=5.0)
        for c in ("pseudoinverse", "nullspace")
    }


def assert_png(path, min_size=(400, 300)) -> np.ndarray:
    """The PNG exists, has a sensible size and is not blank (returns its pixels)."""
    assert path.is_file() and path.stat().st_size > 10_000
    im = Image.open(path)
    assert im.format == "PNG" and im.size[0] >= min_size[0] and im.size[1] >= min_size[1]
    a = np.asarray(im.convert("RGB")).astype(int)
    assert a.std() > 10  # not a single colour
    return a


def page_commands(html: str) -> list[str]:
    """Types of the meshcat commands a static page replays."""
    blobs = re.findall(r'fetch\("data:application/octet-binary;base64,([^"]+)"\)', html)
    return [umsgpack.unpackb(base64.b64decode(b))["type"] for b in blobs]


def paper_colour_pixels(a: np.ndarray, rgb, tol=40) -> int:
    return int((np.abs(a - np.array(rgb)).sum(axis=2) < tol).sum())


def test_timeseries_has_one_column_per_controller_and_the_paper_rows(line_runs, tmp_path):
    fig = plots.plot_timeseries(line_runs, path=tmp_path / "ts.png", dpi=80)
    axes = np.array(fig.axes).reshape(6, 2)
    assert [ax.get_title() for ax in axes[0]] == [
        "minimum joint velocities (eq. 9)",
        "gradient projection (eq. 10-15)",
    ]
    labels = [ax.get_ylabel() for ax in axes[:, 0]]
    assert labels[0].startswith("joint angles") and labels[-1].startswith("EE error")
    assert any("torque" in s for s in labels) and any("φ" in s for s in labels)
    # the plotted torque is the result's
    r = line_runs["nullspace"]
    line = axes[4, 1].get_lines()[0]
    assert np.allclose(line.get_ydata(), r.torque)
    # 3 joint curves on the top row
    assert len(axes[0, 0].get_lines()) == 3
    assert_png(tmp_path / "ts.png")


def test_strobe_figure_draws_the_arm_in_paper_colours(line_runs, uam3, tmp_path):
    fig = plots.plot_strobe(line_runs, uam3, per_stage=4, path=tmp_path / "s.png", dpi=100)
    axes = np.array(fig.axes).reshape(-1, 2)
    assert axes.shape[0] == 2  # 5 s of the line: stages 1 and 2
    a = assert_png(tmp_path / "s.png")
    assert paper_colour_pixels(a, (0x10, 0xA0, 0x10)) > 100  # UAV CoG, large green
    assert paper_colour_pixels(a, (0x1F, 0x3F, 0xBF)) > 500  # links, blue
    assert paper_colour_pixels(a, (0xD6, 0x27, 0x28)) > 50  # EE, red
    # the last pose drawn in stage 1 is the arm at the end of stage 1
    ee_line = [
        ln
        for ln in axes[0, 1].get_lines()
        if ln.get_color() == plots.EE_COLOR and ln.get_marker() == "o"
    ]
    r = line_runs["nullspace"]
    k = int(np.searchsorted(r.t, 3.95 - 1e-9))
    assert np.allclose(
        [ee_line[-1].get_xdata()[0], ee_line[-1].get_ydata()[0]], r.W_p_EE[k, [0, 2]], atol=1e-9
    )
    with pytest.raises(ParameterError, match="per_stage"):
        plots.plot_strobe(line_runs, uam3, per_stage=0)
    with pytest.raises(ModelError):
        plots.plot_strobe(line_runs, pinuam.UAM.planar(4))


def test_trajectory_figure_shows_the_velocity_profile(tmp_path):
    fig = plots.plot_trajectory("tilted-line", path=tmp_path / "t.png", dpi=70)
    vx = fig.axes[0].get_lines()[0].get_ydata()
    assert max(vx) == pytest.approx(0.1 / (3.95 - 0.79), rel=1e-3)
    assert_png(tmp_path / "t.png")


def test_write_paper_figures_names_and_files(line_runs, tmp_path):
    results = {("horizontal-line", 3, c): r for c, r in line_runs.items()}
    out = tmp_path / "figs"
    paths = plots.write_paper_figures(out, results, dpi=60, trajectories=False)
    assert [p.name for p in paths] == [
        "fig07_strobe_horizontal-line_3dof.png",
        "fig08_timeseries_horizontal-line_3dof.png",
    ]
    for p in paths:
        assert_png(p, (300, 300))
    assert plots.figure_numbers("circle", 4) == (17, 18)
    assert plots.figure_numbers("tilted-line", 3) == (11, 12)
    with pytest.raises(FileNotFoundError):
        plots.write_paper_figures(tmp_path / "no" / "such", results)


# ---------------------------------------------------------------------------- CLI
def test_cli_plot_writes_the_figure(tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert (
        main(
            [
                "plot",
                "--dof",
                "3",
                "--trajectory",
                "circle",
                "--t-max",
                "2",
                "--out",
                str(out),
                "--dpi",
                "60",
            ]
        )
        == 0
    )
    assert_png(out, (300, 300))
    assert "wrote" in capsys.readouterr().err


def test_cli_view_writes_a_page_from_a_saved_run(tmp_path, line_runs, capsys):
    npz = line_runs["nullspace"].save(tmp_path / "run.npz")
    html = tmp_path / "out.html"
    assert main(["view", "--result", str(npz), "--strobe", "3", "--html", str(html)]) == 0
    text = html.read_text()
    assert "MeshCat.Viewer" in text and 0.85e6 < len(text) < 1.5e6
    assert "opens offline" in capsys.readouterr().err
    assert "set_animation" not in page_commands(text)
    anim = tmp_path / "anim.html"
    assert main(["view", "--result", str(npz), "--animate", "--html", str(anim)]) == 0
    assert "set_animation" in page_commands(anim.read_text())


@pytest.mark.parametrize(
    "argv, message",
    [
        (["view", "--result", "missing.npz", "--html", "x.html"], "result file not found"),
        (["view", "--controller", "lqr", "--html", "x.html"], "unknown controller 'lqr'"),
        (["view", "--strobe", "-2", "--html", "x.html"], "--strobe must be >= 0"),
        (["view", "--html", "no/such/dir/x.html"], "--html folder does not exist"),
        (["plot", "--result", "missing.npz"], "result file not found"),
        (["plot", "--dpi", "0"], "--dpi must be positive"),
    ],
)
def test_cli_bad_input_is_one_line_error(argv, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and len(err.splitlines()) == 1


def test_custom_params_result_rebuilds_its_own_arm(tmp_path):
    import pinuam
    from pinuam import PaperParams, Result
    from pinuam.viz._common import check_result_matches
    from pinuam.viz.runs import run_uam

    p = PaperParams(n_dof=3, l_link=0.2, a_link_cog=0.1)
    res = pinuam.simulate(pinuam.UAM.planar(3, p), "horizontal-line", "nullspace", t_max=0.2)
    back = Result.load(res.save(tmp_path / "r.npz"))
    uam = run_uam(back)
    assert uam.params == p
    check_result_matches(uam, back)


def _legend_fits(fig) -> bool:
    """Every figure legend lies inside the figure (none cut at its edges)."""
    fig.canvas.draw()
    box = fig.bbox
    return all(
        box.x0 - 1 <= (e := lg.get_window_extent()).x0 and e.x1 <= box.x1 + 1 and e.y0 >= box.y0 - 1
        for lg in fig.legends
    )


def test_the_2d_arm_draws_the_mount_from_the_uav_cog_to_joint_1():
    """The paper's arm hangs from a 0.2 m mount under the UAV CoG: a labelled rod, not a gap."""
    from matplotlib.figure import Figure

    from pinuam.posture import paper_posture
    from pinuam.viz.figures import draw_uam_xz
    from pinuam.viz.style import MOUNT_COLOR

    uam = pinuam.UAM.planar(4)
    ax = Figure().add_subplot()
    xz = draw_uam_xz(ax, uam, uam.configuration(paper_posture(uam)), legend=True)
    (mount,) = [ln for ln in ax.get_lines() if ln.get_label().startswith("mount")]
    assert mount.get_label() == "mount, UAV CoG to joint 1 (0.20 m)"
    assert mount.get_color() == MOUNT_COLOR and mount.get_linestyle() == "-"
    ends = np.column_stack([mount.get_xdata(), mount.get_ydata()])
    assert np.allclose(ends, [xz["uav_cog"], xz["joints"][0]], atol=1e-12)
    assert np.linalg.norm(ends[1] - ends[0]) == pytest.approx(0.2, abs=1e-9)


@pytest.mark.parametrize("both", [True, False])
def test_strobe_legend_names_every_marker_and_fits(line_runs, uam3, both):
    runs = line_runs if both else line_runs["nullspace"]
    fig = plots.plot_strobe(runs, uam3, per_stage=2)
    (legend,) = fig.legends
    texts = {t.get_text() for t in legend.get_texts()}
    assert {"joints", "link CoG", "UAV CoG", "EE", "UAV", "links"} <= texts
    assert "mount, UAV CoG to joint 1 (0.20 m)" in texts
    assert _legend_fits(fig)


def test_trajectory_legend_fits():
    fig = plots.plot_trajectory("horizontal-line")
    assert any(t.get_text().startswith("mount") for t in fig.legends[0].get_texts())
    assert _legend_fits(fig)
