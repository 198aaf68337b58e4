"""Parameter sweeps: tidy CSV, failing runs kept as rows, resume, validation, CLI."""

from __future__ import annotations

import csv
import json

import pytest

from pinuam import sweep
from pinuam.cli import main
from pinuam.errors import ControllerError, ParameterError, PinuamError, TrajectoryError
from pinuam.params import PaperParams
from pinuam.result import METRIC_KEYS
from pinuam.sweep import (
    COLUMNS,
    PARAM_COLUMNS,
    SweepGrid,
    grid_from_strings,
    link_params,
    read_sweep,
    run_sweep,
)

#: 2 x 2 x 2 = 8 short runs (0.3 s simulated each; < 1 s in all).
GRID = SweepGrid(k0=(0.0, 2000.0), dof=(3, 4), controller=("pseudoinverse", "nullspace"))
T_MAX = 0.3


def strip_wall(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_grid_normalises_and_orders():
    g = grid_from_strings(
        k0="0, 500,500",
        dof="3,4",
        trajectory="Horizontal_Line,circle",
        controller="pinv,null-space",
    )
    assert g.k0 == (0.0, 500.0)  # duplicates dropped
    assert g.dof == (3, 4)
    assert g.trajectory == ("horizontal-line", "circle")
    assert g.controller == ("pseudoinverse", "nullspace")
    assert len(g) == 16
    pts = g.points()
    assert len(pts) == 16 and set(pts[0]) == set(PARAM_COLUMNS) - {"t_max_s"}
    assert pts[0]["k0"] == 0.0 and pts[-1]["k0"] == 500.0  # product order, k0 slowest


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"k0": "-1"}, ParameterError),
        ({"k0": "abc"}, ParameterError),
        ({"k0": ","}, ParameterError),
        ({"dof": "1"}, ParameterError),
        ({"dof": "3.5"}, ParameterError),
        ({"trajectory": "square"}, TrajectoryError),
        ({"controller": "magic"}, ControllerError),
        ({"dt": "0"}, ParameterError),
        ({"dt": "inf"}, ParameterError),
        ({"link_mass": "-0.5"}, ParameterError),
        ({"link_length": "0"}, ParameterError),
    ],
)
def test_invalid_values_refused_with_one_line(kwargs, error):
    with pytest.raises(error) as exc:
        grid_from_strings(**kwargs)
    assert isinstance(exc.value, ValueError) and "\n" not in str(exc.value)


def test_cli_refuses_before_anything_starts(tmp_path, capsys):
    out = tmp_path / "s.csv"
    assert main(["sweep", "--k0", "0,-5", "--output", str(out), "--no-progress"]) == 2
    assert "k0 must be non-negative" in capsys.readouterr().err
    assert not out.exists()


def test_link_scaling():
    assert link_params(3, 0.625, 0.13) == PaperParams(n_dof=3)
    p = link_params(4, 1.25, 0.26)
    assert p.a_link_cog == pytest.approx(0.117 * 2)
    assert p.I_link_yy == pytest.approx(2.99e-4 * 2 * 4)
    assert p.m_link == 1.25 and p.l_link == 0.26 and p.n_dof == 4


def test_sweep_rows_hold_parameters_and_every_metric(tmp_path):
    rep = run_sweep(GRID, tmp_path / "s.csv", t_max=T_MAX, workers=1)
    assert rep.computed == 8 and rep.resumed == 0
    with (tmp_path / "s.csv").open() as f:
        reader = csv.DictReader(f)
        assert tuple(reader.fieldnames) == COLUMNS
        raw = list(reader)
    assert len(raw) == 8
    assert set(METRIC_KEYS) <= set(raw[0])
    assert [r["stop_reason"] for r in raw] == ["time_cap"] * 8
    rows = read_sweep(tmp_path / "s.csv")
    assert rows == rep.rows
    assert [(r["k0"], r["dof"], r["controller"]) for r in rows][:3] == [
        (0.0, 3, "pseudoinverse"),
        (0.0, 3, "nullspace"),
        (0.0, 4, "pseudoinverse"),
    ]
    assert all(r["sim_time_s"] == pytest.approx(T_MAX) for r in rows)
    # pseudoinverse ignores k0: identical metrics for k0 = 0 and 2000
    assert strip_wall([rows[0]])[0] | {"k0": 0} == strip_wall([rows[4]])[0] | {"k0": 0}


def test_bad_points_are_refused_before_any_run_and_diverged_runs_are_rows(tmp_path):
    from pinuam.errors import ControllerError

    # a 2-DOF arm is not redundant for the null-space controller: refused up front
    bad = SweepGrid(k0=(2000.0,), dof=(2, 3), controller=("nullspace",))
    with pytest.raises(ControllerError, match="planar-2dof: the nullspace controller needs"):
        run_sweep(bad, tmp_path / "bad.csv", t_max=0.5, workers=1)
    assert not (tmp_path / "bad.csv").exists()
    grid = SweepGrid(k0=(2000.0, 1e6), dof=(3,), controller=("nullspace",))
    rep = run_sweep(grid, tmp_path / "f.csv", t_max=0.5, workers=1)
    by = {r["k0"]: r for r in rep.rows}
    # k0 = 1e6 makes the loop blow up: a regular row with its stop reason
    assert by[1e6]["stop_reason"] == "diverged" and by[1e6]["sim_time_s"] < 0.5
    assert by[2000.0]["stop_reason"] == "time_cap"


def test_error_rows_are_retried_on_resume(tmp_path):
    path = tmp_path / "e.csv"
    grid = SweepGrid(k0=(2000.0,), dof=(3,), controller=("nullspace",))
    first = run_sweep(grid, path, t_max=0.2, workers=1)
    row = dict(first.rows[0], stop_reason="error: RuntimeError: a transient failure")
    path.write_text(path.read_text().splitlines()[0] + "\n" + sweep._format_row(row))
    again = run_sweep(grid, path, t_max=0.2, workers=1)
    assert again.computed == 1 and again.rows[0]["stop_reason"] == "time_cap"


class Interrupt(Exception):
    pass


def test_interrupted_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    full = run_sweep(GRID, tmp_path / "full.csv", t_max=T_MAX, workers=1)

    part = tmp_path / "part.csv"

    def stop_after_three(done, total):
        if done == 3:
            raise Interrupt

    with pytest.raises(Interrupt):
        run_sweep(GRID, part, t_max=T_MAX, workers=1, progress=stop_after_three)
    assert len(read_sweep(part)) == 3  # finished rows were flushed
    with part.open("a") as f:  # and the process died in the middle of the next write
        f.write("0.0,4,horizontal-line,nullspace,0.002,0.6")

    calls = []
    resumed = run_sweep(GRID, part, t_max=T_MAX, workers=1, progress=lambda d, t: calls.append(d))
    assert resumed.resumed == 3 and resumed.computed == 5
    assert calls[0] == 3 and calls[-1] == 8
    assert strip_wall(resumed.rows) == strip_wall(full.rows)
    assert strip_wall(read_sweep(part)) == strip_wall(read_sweep(full.path))

    again = run_sweep(GRID, part, t_max=T_MAX, workers=1)
    assert again.computed == 0 and again.rows == read_sweep(part)


def test_resume_keeps_rows_of_other_points_and_restart_drops_them(tmp_path):
    path = tmp_path / "s.csv"
    run_sweep(SweepGrid(k0=(0.0,), dof=(3,)), path, t_max=T_MAX, workers=1)
    rep = run_sweep(SweepGrid(k0=(500.0,), dof=(3,)), path, t_max=T_MAX, workers=1)
    assert rep.computed == 1 and len(rep.rows) == 1
    assert [r["k0"] for r in read_sweep(path)] == [500.0, 0.0]
    run_sweep(SweepGrid(k0=(500.0,), dof=(3,)), path, t_max=T_MAX, workers=1, restart=True)
    assert [r["k0"] for r in read_sweep(path)] == [500.0]


def test_a_foreign_file_is_not_overwritten(tmp_path):
    path = tmp_path / "other.csv"
    path.write_text("a,b\n1,2\n")
    with pytest.raises(PinuamError, match="not a pinuam sweep file"):
        run_sweep(GRID, path, t_max=T_MAX, workers=1)
    assert path.read_text() == "a,b\n1,2\n"
    with pytest.raises(FileNotFoundError):
        run_sweep(GRID, tmp_path / "missing" / "s.csv", t_max=T_MAX, workers=1)


def test_process_sweep_equals_serial(tmp_path):
    grid = SweepGrid(k0=(0.0, 2000.0), dof=(3,), trajectory=("circle", "tilted-line"))
    serial = run_sweep(grid, tmp_path / "a.csv", t_max=T_MAX, workers=1)
    par = run_sweep(grid, tmp_path / "b.csv", t_max=T_MAX, workers=2)
    assert par.executor == "process"
    assert strip_wall(par.rows) == strip_wall(serial.rows)


def test_cli_sweep(tmp_path, capsys):
    out = tmp_path / "sweep.csv"
    args = [
        "sweep",
        "--k0",
        "0,2000",
        "--dof",
        "3",
        "--trajectory",
        "horizontal-line",
        "--t-max",
        "0.2",
        "--workers",
        "1",
        "--output",
        str(out),
        "--json",
    ]
    assert main([*args, "--progress"]) == 0  # stderr is not a terminal: a bar when asked
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert d["runs"] == 2 and d["computed"] == 2 and d["stop_counts"] == {"time_cap": 2}
    assert "sweep: 100%" in cap.err and "2/2" in cap.err
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["resumed"] == 2
    assert len(read_sweep(out)) == 2


def test_resume_does_not_reuse_rows_of_another_time_cap(tmp_path):
    from pinuam.sweep import grid_from_strings, read_sweep, run_sweep

    out = tmp_path / "s.csv"
    grid = grid_from_strings(k0="0,2000", dof="3", trajectory="horizontal-line")
    first = run_sweep(grid, out, t_max=0.5, workers=1)
    assert first.computed == 2
    second = run_sweep(grid, out, t_max=1.0, workers=1)
    assert second.computed == 2 and second.resumed == 0, "a different cap is a different run"
    rows = read_sweep(out)
    assert sorted(r["sim_time_s"] for r in rows) == [0.5, 0.5, 1.0, 1.0]
    assert {r["t_max_s"] for r in rows} == {0.5, 1.0}
    third = run_sweep(grid, out, t_max=1.0, workers=1)
    assert third.computed == 0 and third.resumed == 2


def test_a_row_holding_nan_runs_again(tmp_path):
    path = tmp_path / "n.csv"
    grid = SweepGrid(k0=(0.0, 2000.0), dof=(3,), controller=("nullspace",))
    first = run_sweep(grid, path, t_max=0.2, workers=1)
    lines = path.read_text().splitlines(keepends=True)
    damaged = dict(first.rows[1], max_rotation_rad=float("nan"))
    path.write_text("".join(lines[:2]) + sweep._format_row(damaged))
    again = run_sweep(grid, path, t_max=0.2, workers=1)
    assert again.computed == 1 and again.resumed == 1
    assert again.rows[1]["max_rotation_rad"] == first.rows[1]["max_rotation_rad"]
    assert len(sweep.read_sweep(path)) == 2  # the NaN row is gone
