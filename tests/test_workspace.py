"""Workspace scan (Section 5): stop reasons, summary, polygon area, CSV, Figure 19, CLI."""

from __future__ import annotations

import csv
import json
import math
import os

import numpy as np
import pytest

import pinuam
from pinuam import workspace
from pinuam.cli import main
from pinuam.errors import ControllerError, ParameterError
from pinuam.workspace import REQUIRED_REASONS, polygon_area, scan


def one_ray(uam, angle, **kw):
    s = scan(uam, angles=[angle], workers=1, **kw)
    assert len(s.rays) == 1
    return s.rays[0]


# ---------------------------------------------------------------------- stop reasons
def test_ray_down_stops_on_joint_speed_at_the_stretched_arm(uam3):
    r = one_ray(uam3, -math.pi / 2)
    assert r.stop_reason == "joint_speed"
    assert r.max_joint_speed_radps > 2.0
    p = uam3.params
    # the EE stops where the arm is stretched straight down below joint 1
    assert r.stop_point[2] == pytest.approx(p.z0 - p.reach, abs=0.01)
    assert abs(r.stop_point[0]) < 0.01
    assert r.direction == pytest.approx((0.0, 0.0, -1.0), abs=1e-12)


def test_horizontal_ray_stops_on_uav_translation(uam3):
    r = one_ray(uam3, math.pi)
    assert r.stop_reason == "uav_translation"
    assert 0.02 < r.uav_translation_m < 0.021
    assert r.max_joint_speed_radps < 2.0
    assert r.max_ee_error_m < 0.005
    # the EE went left along the ray
    assert r.stop_point[0] < -0.05
    assert r.distance_m == pytest.approx(-r.stop_point[0], rel=0.05)


def test_low_ee_threshold_stops_on_ee_error(uam3):
    r = one_ray(uam3, 0.3, max_ee_error=5e-5)
    assert r.stop_reason == "ee_error"
    assert r.max_ee_error_m > 5e-5
    assert r.uav_translation_m < 0.02 and r.max_joint_speed_radps < 2.0


def test_short_time_cap_stops_on_time_cap(uam4):
    r = one_ray(uam4, 1.0, t_cap=0.2)
    assert r.stop_reason == "time_cap"
    assert r.stop_time_s == pytest.approx(0.2)
    # constant acceleration (0.04 m/s^2) for 0.2 s: 0.5 a t^2 = 0.8 mm
    assert r.distance_m == pytest.approx(0.5 * (0.1 / (3.95 - 0.79) / 0.79) * 0.2**2, rel=0.05)


def test_thresholds_can_be_disabled(uam3):
    r = one_ray(uam3, math.pi, max_uav_translation=math.inf, t_cap=3.5)
    assert r.stop_reason == "time_cap"
    assert r.uav_translation_m > 0.02


def test_eq17_variant_reaches_the_rays(uam3):
    full = one_ray(uam3, 0.0)
    variant = scan(uam3, angles=[0.0], workers=1, eq17="no-omega")
    assert variant.settings.eq17 == "no-omega"
    assert variant.rays[0].max_ee_error_m > 2 * full.max_ee_error_m


def test_acceleration_sets_the_speed(uam3):
    s = scan(uam3, angles=[0.0], workers=1, acceleration=0.1, ta=0.5, t_cap=0.1)
    assert s.settings.speed == pytest.approx(0.05)
    assert s.settings.acceleration == pytest.approx(0.1)


# ---------------------------------------------------------------------- summary
@pytest.fixture(scope="module")
def scans8(uam3, uam4):
    """8 rays of the paper's scan for 3 and 4 DOF (about 2 s)."""
    return scan(uam3, rays=8, workers=1), scan(uam4, rays=8, workers=1)


def test_scan_directions_counts_and_region(scans8):
    s3, s4 = scans8
    assert np.allclose(s3.angles, np.arange(8) * math.pi / 4)
    counts = s3.stop_counts()
    assert list(counts)[:4] == list(REQUIRED_REASONS)
    assert sum(counts.values()) == 8
    # the left and right rays end on the UAV translation; straight down on joint speed
    by_deg = {round(math.degrees(r.angle_rad)): r for r in s3.rays}
    assert by_deg[0].stop_reason == by_deg[180].stop_reason == "uav_translation"
    assert by_deg[270].stop_reason == "joint_speed"
    # region: a polygon around the start, and the 4-DOF one is larger
    poly = s3.polygon()
    assert poly.shape == (8, 2)
    assert s3.area_m2 == pytest.approx(polygon_area(poly))
    assert 0.01 < s3.area_m2 < 0.2
    assert s4.area_m2 > s3.area_m2
    cmp = workspace.compare(s3, s4)
    assert cmp["area_ratio"] == pytest.approx(s4.area_m2 / s3.area_m2)
    assert set(cmp["sector_mean_distance_m"]) == {"right", "up", "left", "down"}
    sectors = s3.sectors()
    assert sum(v["rays"] for v in sectors.values()) == 8


def test_summary_json_and_csv(scans8, tmp_path):
    s3, _ = scans8
    d = s3.to_dict()
    json.dumps(d)  # serialisable
    assert d["rays"] == 8 and d["area_m2"] == s3.area_m2
    assert set(REQUIRED_REASONS) <= set(d["stop_counts"])
    assert d["wall_time_s"] > 0
    path = s3.write_csv(tmp_path / "ws.csv")
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 8
    assert [r["stop_reason"] for r in rows] == s3.reasons
    assert float(rows[2]["stop_z_m"]) == s3.rays[2].stop_point[2]  # exact round trip
    assert not list(tmp_path.glob(".*tmp"))  # no temporary left behind
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's 0o600
    with pytest.raises(FileNotFoundError):
        s3.write_csv(tmp_path / "missing" / "ws.csv")


def test_polygon_area_shoelace():
    square = np.array([[0, 0], [2, 0], [2, 1], [0, 1]], float)
    assert polygon_area(square) == pytest.approx(2.0)
    assert polygon_area(square[::-1]) == pytest.approx(2.0)
    hexagon = np.column_stack([np.cos(np.arange(6) * np.pi / 3), np.sin(np.arange(6) * np.pi / 3)])
    assert polygon_area(hexagon) == pytest.approx(3 * math.sqrt(3) / 2)
    assert polygon_area(square[:2]) == 0.0


def test_figure19_plot(scans8, tmp_path):
    pytest.importorskip("matplotlib")
    from pinuam.viz.workspace_plot import draw_uam_xz, plot_workspace, plot_workspaces

    s3, s4 = scans8
    fig = plot_workspace(s3, tmp_path / "ws.png")
    png = (tmp_path / "ws.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(t.startswith("UAV translation") for t in labels)
    assert "UAV CoG" in labels and "EE start" in labels
    plot_workspaces([s3, s4], tmp_path / "both.png")
    assert (tmp_path / "both.png").stat().st_size > 10_000

    # the initial configuration drawn is the one the scan started from
    from matplotlib.figure import Figure

    uam = pinuam.UAM.from_spec(s3.spec)
    ax = Figure().subplots()
    pts = draw_uam_xz(ax, uam, uam.configuration(np.array(s3.settings.q0)))
    assert pts["ee"] == pytest.approx(np.array(s3.W_p_EE0)[[0, 2]], abs=1e-12)
    assert pts["joints"].shape == (3, 2) and pts["link_cogs"].shape == (3, 2)
    assert pts["joints"][0] == pytest.approx([uam.params.x0, uam.params.z0])
    assert pts["uav_cog"] == pytest.approx([0.0, 0.0])


# ---------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"rays": 0}, ParameterError),
        ({"rays": 2.5}, ParameterError),
        ({"angles": [0.0, float("nan")]}, ParameterError),
        ({"controller": "magic"}, ControllerError),
        ({"t_cap": -1.0}, ParameterError),
        ({"max_joint_speed": 0.0}, ParameterError),
        ({"speed": 0.1, "acceleration": 0.1}, ParameterError),
        ({"ta": 0.0}, ParameterError),
        ({"dt": 0.0}, ParameterError),
        ({"workers": 0}, ParameterError),
        ({"scheduler": "not an address"}, ParameterError),
        ({"eq17": "bogus"}, ParameterError),
    ],
)
def test_bad_input_is_refused_with_one_line(uam3, kwargs, error):
    with pytest.raises(error) as exc:
        scan(uam3, **{"rays": 4, **kwargs})
    assert "\n" not in str(exc.value)


def test_nullspace_needs_a_redundant_arm():
    with pytest.raises(ControllerError):
        scan(pinuam.UAM.planar(2), rays=4, workers=1)


# ---------------------------------------------------------------------- CLI
def test_cli_workspace_json_csv_plot(tmp_path, capsys):
    out, png = tmp_path / "ws.csv", tmp_path / "ws.png"
    code = main(
        [
            "workspace",
            "--dof",
            "3",
            "--rays",
            "6",
            "--t-cap",
            "1.5",
            "--workers",
            "1",
            "--json",
            "--output",
            str(out),
            "--plot",
            str(png),
            "--progress",  # stderr is not a terminal here: a bar only when asked
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    d = json.loads(captured.out)
    assert d["rays"] == 6
    assert set(REQUIRED_REASONS) <= set(d["stop_counts"])
    assert d["stop_counts"]["time_cap"] == 6  # 1.5 s is too short to reach any limit
    assert d["area_m2"] > 0 and d["wall_time_s"] > 0
    assert "workspace planar-3dof: 100%" in captured.err  # the progress bar
    assert len(list(csv.DictReader(out.open()))) == 6
    assert png.stat().st_size > 10_000


def test_cli_workspace_bad_value_is_one_line(capsys):
    assert main(["workspace", "--dof", "3", "--rays", "0", "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "rays must be a positive integer" in err and err.count("\n") == 1
