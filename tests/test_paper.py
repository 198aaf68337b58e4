"""The paper's findings as assertions, on the 12 runs of ``pinuam paper``."""

from __future__ import annotations

import dataclasses
import json

import pytest

from pinuam.cli import main
from pinuam.paper import (
    CASES,
    DOFS,
    TRAJECTORY_NAMES,
    format_tables,
    mean_reductions,
    paper_metrics,
    paper_value,
    reference,
    report,
)


def displacement(m):
    return max(m["max_translation_right_m"], m["max_translation_left_m"])


@pytest.fixture(scope="module")
def metrics(paper_results):
    return {k: r.metrics().as_dict() for k, r in paper_results.items()}


def test_all_cases_complete(metrics):
    assert len(metrics) == 12
    assert all(m["stop_reason"] == "completed" for m in metrics.values())


@pytest.mark.parametrize("traj", TRAJECTORY_NAMES)
@pytest.mark.parametrize("dof", DOFS)
def test_nullspace_lowers_base_displacement_and_torque(metrics, traj, dof):
    non, opt = metrics[(traj, dof, "pseudoinverse")], metrics[(traj, dof, "nullspace")]
    assert displacement(opt) < displacement(non)
    assert opt["max_torque_Nm"] < non["max_torque_Nm"]
    assert opt["max_rotation_rad"] < non["max_rotation_rad"]


@pytest.mark.parametrize("traj", ["horizontal-line", "tilted-line"])
def test_four_dof_gains_more_than_three_on_the_lines(metrics, traj):
    gain = {
        d: 1
        - displacement(metrics[(traj, d, "nullspace")])
        / displacement(metrics[(traj, d, "pseudoinverse")])
        for d in DOFS
    }
    assert gain[4] > gain[3]


def test_headline_reduction_and_line_translations(metrics):
    red = mean_reductions(metrics)
    assert red["mean_reduction_base_displacement"] >= 0.45  # paper: about 56 %
    for traj in ("horizontal-line", "tilted-line"):
        for d in DOFS:
            m = metrics[(traj, d, "pseudoinverse")]
            for side in ("max_translation_right_m", "max_translation_left_m"):
                ref = paper_value(
                    next(c for c in CASES if c.key == (traj, d, "pseudoinverse")), side
                )
                assert ref / 1.5 <= m[side] <= ref * 1.5


def test_papers_own_tables_give_its_headline():
    red = mean_reductions(paper_metrics())
    assert red["mean_reduction_base_displacement"] == pytest.approx(0.56, abs=0.015)
    assert red["mean_reduction_ee_error"] == pytest.approx(0.66, abs=0.015)


def test_packaged_reference_is_the_transcription():
    from pathlib import Path

    shared = Path(__file__).resolve().parents[2] / "shared" / "paper" / "reference-values.json"
    if not shared.is_file():
        pytest.skip("shared/ not beside the checkout")
    assert json.loads(shared.read_text()) == reference()


def test_tables_and_report(paper_results):
    text = format_tables(paper_results)
    for n in (4, 5, 6, 7):
        assert f"Table {n}" in text
    assert "(0.11)" in text and "Mean reduction" in text
    rep = report(paper_results)
    assert len(rep["cases"]) == 12
    assert {"trajectory", "dof", "controller", "max_rotation_rad"} <= set(rep["cases"][0])


def test_paper_cli_json(capsys):
    assert main(["paper", "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) >= {"cases", "mean_reduction_base_displacement", "mean_reduction_ee_error"}
    assert len(out["cases"]) == 12


def test_numbers_are_stable_against_the_golden_file(metrics):
    """The optimised loop gives the same numbers as the first, plain one (1e-9 relative).

    ``tests/data/paper_metrics_golden.json`` was written by the unoptimised loop; a
    deliberate physics change regenerates it (see its test for the one-liner).
    """
    from pathlib import Path

    golden = json.loads((Path(__file__).parent / "data" / "paper_metrics_golden.json").read_text())
    assert len(golden) == 12
    for key, ref in golden.items():
        t, d, c = key.split("|")
        ours = metrics[(t, int(d), c)]
        for name, value in ref.items():
            if isinstance(value, float):
                assert ours[name] == pytest.approx(value, rel=1e-9, abs=1e-15), (key, name)
            else:
                assert ours[name] == value, (key, name)


def test_paper_cli_writes_its_figures(tmp_path, monkeypatch):
    """``pinuam paper --figures DIR`` writes the figures (two cases keep it quick)."""
    from pinuam.cli import main
    from pinuam.commands import paper as paper_cmd

    monkeypatch.setattr(paper_cmd, "CASES", paper_cmd.CASES[:2])
    assert main(["paper", "--quiet", "--figures", str(tmp_path)]) == 0
    assert list(tmp_path.glob("*.png")), "no figure written"


# ============================================================================ issue 19
def test_tables_have_a_stop_row_and_the_report_says_ok(paper_results):
    from pinuam.paper import stop_cell

    text = format_tables(paper_results)
    stops = [line for line in text.splitlines() if line.startswith("Stop")]
    assert len(stops) == 3 and all(line.split()[1:] == ["completed"] * 4 for line in stops)
    md = format_tables(paper_results, markdown=True)
    assert "| Stop | completed | completed | completed | completed |" in md
    rep = report(paper_results)
    assert all(c["ok"] is True and c["failure"] is None for c in rep["cases"])
    r = next(iter(paper_results.values()))
    cut = dataclasses.replace(r, stop_reason="singular", t=r.t[:1351])
    assert stop_cell(cut) == "singular @ 2.70 s"
    key = next(iter(paper_results))
    table = format_tables({**paper_results, key: cut})
    assert "singular @ 2.70 s" in table
    bad = report({**paper_results, key: cut})["cases"][0]
    assert bad["ok"] is False and bad["failure"].startswith("stopped 'singular' at t = 2.70 s")


def test_paper_exits_3_when_a_case_fails(monkeypatch, capsys):
    from pinuam.commands import paper as paper_cmd

    real = paper_cmd.run_cases

    def one_fails(*args, **kwargs):
        out = real(*args, **kwargs)
        key = next(iter(out))
        out[key] = dataclasses.replace(out[key], stop_reason="ee_error")
        return out

    monkeypatch.setattr(paper_cmd, "CASES", paper_cmd.CASES[:2])
    monkeypatch.setattr(paper_cmd, "run_cases", one_fails)
    assert main(["paper", "--quiet"]) == 3
    err = capsys.readouterr().err.splitlines()
    assert [x for x in err if x.startswith("error:")] == [
        "error: horizontal-line 3dof pseudoinverse: stopped 'ee_error' at t = 15.0 s of 15.0 s "
        "(row 7500)"
    ]
