"""Ctrl-C loses nothing: partial runs are written, multi-run commands resume (issue 19).

Each test sends a real SIGINT to a ``pinuam`` subprocess mid-run, with bounded waits,
and leaves no process behind.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import psutil
import pytest

from pinuam.cli import main
from pinuam.result import Result

ROOT = Path(__file__).resolve().parents[1]
TIMEOUT_S = 120.0

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX SIGINT")


def _env() -> dict[str, str]:
    path = os.environ.get("PYTHONPATH", "")
    return {**os.environ, "PYTHONPATH": f"{ROOT}{os.pathsep}{path}" if path else str(ROOT)}


def _spawn(code_or_args: list[str], cwd: Path) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [sys.executable, *code_or_args], cwd=cwd, env=_env(), text=True,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )  # fmt: skip


def _wait_until(p: subprocess.Popen[str], ready, what: str) -> None:
    """Poll ``ready()`` until true; fail (killing ``p``) if ``p`` ends or time runs out."""
    t_end = time.monotonic() + TIMEOUT_S
    while not ready():
        if p.poll() is not None or time.monotonic() > t_end:
            p.kill()
            out, err = p.communicate(timeout=30)
            pytest.fail(f"never {what} (rc {p.returncode}): {err[-2000:]}")
        time.sleep(0.02)


def _interrupt(p: subprocess.Popen[str]) -> tuple[int, str, str]:
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate(timeout=30)
    return p.returncode, out, err


def test_simulate_output_keeps_the_rows_of_an_interrupted_run(tmp_path):
    out = tmp_path / "run.npz"
    # the Python loop with a 0.1 ms physics step: tens of seconds, ample time to stop it
    args = ["simulate", "--dof", "4", "--plant", "full", "--physics-dt", "1e-4",
            "--engine", "python", "-o", str(out)]  # fmt: skip
    p = _spawn(["-m", "pinuam", *args], tmp_path)
    proc = psutil.Process(p.pid)
    _wait_until(p, lambda: sum(proc.cpu_times()[:2]) > 4.0, "spent 4 s of CPU")
    rc, _, err = _interrupt(p)
    assert rc == 130, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted: wrote "), lines
    r = Result.load(out)
    assert r.stop_reason == "interrupted" and not r.ok
    assert f"{len(r.t)} rows" in lines[0] and str(out) in lines[0]
    assert 1 < len(r.t) < 7501 and np.isfinite(r.q).all()
    assert not list(tmp_path.glob("*.tmp*"))  # written whole


EXPERIMENT = """\
    name = "four"
    robot = "planar-4dof"
    trajectory = "horizontal-line"
    controllers = ["pseudoinverse", "nullspace",
                   {{ name = "nullspace", label = "ns-k100", k0 = 100.0 }},
                   {{ name = "nullspace", label = "ns-k300", k0 = 300.0 }}]

    [options]
    dt = {dt}
    t_max = {t_max}

    [output]
    dir = "out"
    plot = false
"""

#: Runs ``pinuam run`` with the Python loop (the compiled one is too fast to interrupt).
PYTHON_LOOP = """\
import sys
import pinuam.experiment as e
real = e.simulate
def python_loop(*args, options, **kw):
    return real(*args, options=options.with_(engine="python"), **kw)
e.simulate = python_loop
from pinuam.cli import main
sys.exit(main(["run", sys.argv[1]]))
"""


def _manifests(folder: Path) -> list[Path]:
    return sorted(folder.glob("*.npz.run.json"))


def test_run_writes_each_run_as_it_ends_and_resumes(tmp_path, capsys, monkeypatch):
    toml = tmp_path / "four.toml"
    toml.write_text(textwrap.dedent(EXPERIMENT.format(dt=2e-4, t_max=6.0)))
    out = tmp_path / "out"
    p = _spawn(["-c", PYTHON_LOOP, str(toml)], tmp_path)
    _wait_until(p, lambda: len(_manifests(out)) >= 3, "finished 3 runs")
    proc = psutil.Process(p.pid)
    cpu = sum(proc.cpu_times()[:2])
    _wait_until(p, lambda: sum(proc.cpu_times()[:2]) > cpu + 0.5, "started the 4th run")
    rc, _, err = _interrupt(p)
    assert rc == 130, err
    assert "interrupted: 3 of 4 run(s) complete written to out" in err
    assert len(_manifests(out)) == 3 and not (out / "four.json").exists()
    partial = Result.load(out / "four_ns-k300.npz")
    assert partial.stop_reason == "interrupted"
    kept = {m: m.stat().st_mtime_ns for m in _manifests(out)}

    # the rerun keeps the 3 complete runs and runs the 4th
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(toml)]) == 0
    err = capsys.readouterr().err
    assert err.count("(complete and current)") == 3 and "ns-k300: kept" not in err
    assert len(_manifests(out)) == 4
    assert all(m.stat().st_mtime_ns == t for m, t in kept.items())
    doc = json.loads((out / "four.json").read_text())
    assert list(doc["runs"]) == ["pseudoinverse", "nullspace", "ns-k100", "ns-k300"]
    assert all(r["ok"] and r["failure"] is None for r in doc["runs"].values())
    assert Result.load(out / "four_ns-k300.npz").stop_reason == "time_cap"

    # another t_max: no run is current any more
    toml.write_text(textwrap.dedent(EXPERIMENT.format(dt=2e-4, t_max=5.0)))
    assert main(["run", str(toml)]) == 0
    assert "(complete and current)" not in capsys.readouterr().err
    assert Result.load(out / "four_nullspace.npz").t[-1] == pytest.approx(5.0)


def test_a_damaged_npz_is_not_kept(tmp_path, capsys, monkeypatch):
    toml = tmp_path / "four.toml"
    toml.write_text(textwrap.dedent(EXPERIMENT.format(dt=0.002, t_max=0.2)))
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(toml)]) == 0
    capsys.readouterr()
    npz = tmp_path / "out" / "four_nullspace.npz"
    npz.write_bytes(npz.read_bytes()[:-10])  # cut short: its hash no longer matches
    assert main(["run", str(toml)]) == 0
    err = capsys.readouterr().err
    assert err.count("(complete and current)") == 3 and "nullspace: kept" not in err.replace(
        "ns-k", ""
    )
    assert Result.load(npz).ok


def test_paper_save_keeps_the_cases_done_and_resumes(tmp_path, capsys):
    save = tmp_path / "cases"
    p = _spawn(["-m", "pinuam", "paper", "--engine", "python", "--quiet", "--save", str(save)],
               tmp_path)  # fmt: skip
    _wait_until(p, lambda: len(_manifests(save)) >= 3, "finished 3 cases")
    rc, out, err = _interrupt(p)
    assert rc == 130, err
    n = len(_manifests(save))
    assert 3 <= n < 12 and out == ""
    assert err.strip().splitlines()[-1].startswith(f"interrupted: {n} of 12 cases done, kept in ")
    kept = {m: m.stat().st_mtime_ns for m in _manifests(save)}
    assert main(["paper", "--quiet", "--json", "--save", str(save)]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert len(doc["cases"]) == 12 and all(c["stop_reason"] == "completed" for c in doc["cases"])
    assert len(_manifests(save)) == 12
    assert all(m.stat().st_mtime_ns == t for m, t in kept.items())  # not run again


def test_simulate_both_interrupted_writes_the_finished_run_and_the_rows(tmp_path, capsys):
    import argparse
    import dataclasses

    import pinuam
    from pinuam.commands import simulate as simulate_cmd

    uam = pinuam.UAM.planar(4)
    done = pinuam.simulate(uam, "horizontal-line", "pseudoinverse", t_max=0.2)
    cut = pinuam.simulate(uam, "horizontal-line", "nullspace", t_max=0.1)
    cut = dataclasses.replace(cut, stop_reason="interrupted")
    args = argparse.Namespace(output=str(tmp_path / "r.npz"))
    rc = simulate_cmd._interrupted(args, {"pseudoinverse": done}, "nullspace", cut)
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 130 and len(err) == 2
    assert err[1] == (f"interrupted: nullspace: wrote {len(cut.t)} rows (t = 0 to 0.1 s) to "
                      f"{tmp_path / 'r.nullspace.npz'}")  # fmt: skip
    assert Result.load(tmp_path / "r.pseudoinverse.npz").ok
    assert Result.load(tmp_path / "r.nullspace.npz").stop_reason == "interrupted"


def test_a_full_plant_experiment_resumes_across_processes(tmp_path, capsys, monkeypatch):
    """The spec hash of a full-plant run (rotors, wind, seeds) is the same in every process."""
    toml = tmp_path / "wind.toml"
    toml.write_text(
        textwrap.dedent("""\
        name = "wind"
        robot = "planar-3dof"
        controllers = ["pseudoinverse"]
        [plant]
        kind = "full"
        wind = "gusty"
        seeds = [1, 2]
        rotors = { layout = "quad_x", arm_length = 0.25, thrust_max = 30.0 }
        [options]
        t_max = 0.2
        [output]
        dir = "out"
        plot = false
    """)
    )
    p = _spawn(["-m", "pinuam", "run", str(toml)], tmp_path)
    _, err = p.communicate(timeout=TIMEOUT_S)
    assert p.returncode == 0, err
    monkeypatch.chdir(tmp_path)
    assert main(["run", str(toml)]) == 0
    assert capsys.readouterr().err.count("(complete and current)") == 2
    toml.write_text(toml.read_text().replace('"gusty"', '"breeze"'))
    assert main(["run", str(toml)]) == 0
    assert "(complete and current)" not in capsys.readouterr().err
