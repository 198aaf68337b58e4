"""benchmarks/ee_error_dt.py: the max EE error of every controller is O(dt)."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "ee_error_dt.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("ee_error_dt", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def rows(bench):
    # the first 1.5 s of the hextilt's horizontal line (about 1 s of wall time)
    return bench.ee_error_table(("pseudoinverse", "generalized-jacobian"), (1.0, 0.5), t_max=1.5)


def test_ee_error_halves_with_dt(bench, rows):
    assert [r["stop_reason"] for r in rows] == ["time_cap"] * 4
    ratios = bench.halving_ratios(rows)
    assert set(ratios) == {"pseudoinverse", "generalized-jacobian"}
    for controller, rs in ratios.items():
        assert len(rs) == 1 and 1.6 < rs[0] < 2.5, (controller, rs)


def test_table_and_json(bench, rows, tmp_path, monkeypatch):
    table = bench.format_table(rows)
    assert table.splitlines()[0].startswith("| controller | dt = 1 ms | dt = 0.5 ms |")
    assert len(table.splitlines()) == 4
    out = tmp_path / "e.json"
    monkeypatch.setattr(bench, "ee_error_table", lambda *a, **k: rows)
    assert bench.main(["--quick", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert data["rows"] == rows and data["t_max_s"] == bench.QUICK_T_MAX
    assert set(data["halving_ratios"]) == {"pseudoinverse", "generalized-jacobian"}


def test_a_diverged_run_is_marked_and_left_out_of_the_ratios(bench):
    rows = [
        {
            "controller": "c",
            "dt_ms": 2.0,
            "max_ee_error_mm": 9.0,
            "stop_reason": "diverged",
            "sim_time_s": 2.96,
            "wall_time_s": 0.1,
        },
        {
            "controller": "c",
            "dt_ms": 1.0,
            "max_ee_error_mm": 0.02,
            "stop_reason": "completed",
            "sim_time_s": 15.0,
            "wall_time_s": 1.0,
        },
        {
            "controller": "c",
            "dt_ms": 0.5,
            "max_ee_error_mm": 0.01,
            "stop_reason": "completed",
            "sim_time_s": 15.0,
            "wall_time_s": 2.0,
        },
    ]
    assert bench.halving_ratios(rows) == {"c": [2.0]}
    assert "| c | diverged at 2.96 s | 0.02 | 0.01 | 2.00 |" in bench.format_table(rows)
