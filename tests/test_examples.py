"""Every example script runs (capped at a short simulated time) and exits 0."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = ["paper_case.py", "custom_arm.py", "experiment_file.py", "composed_full_plant_wind.py",
           "workspace_dask.py"]  # fmt: skip


def _run(script: str, *args: str, tmp_path: Path) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PINUAM_EXAMPLE_T_MAX": "0.5", "MPLBACKEND": "Agg"}
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=240,
    )  # fmt: skip


@pytest.mark.parametrize("script", [s for s in SCRIPTS if s != "workspace_dask.py"])
def test_example_runs(script, tmp_path):
    args = (str(tmp_path / "out"),) if script == "experiment_file.py" else ()
    proc = _run(script, *args, tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()
    if script == "experiment_file.py":
        assert (tmp_path / "out" / "paper_case.json").is_file()


def _children(pid: int) -> set[int]:
    out = set()
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                ppid = int((p / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                out.add(int(p.name))
    return out


def test_workspace_dask_example_leaves_no_process(tmp_path):
    pytest.importorskip("distributed")
    before = _children(os.getpid())
    proc = _run("workspace_dask.py", "4", tmp_path=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "4 rays" in proc.stdout
    assert _children(os.getpid()) - before == set()
    # no dask worker left anywhere that was started from this example's folder
    leftovers = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                cmd = (p / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
                cwd = os.readlink(p / "cwd")
            except OSError:
                continue
            if cwd == str(tmp_path) and ("distributed" in cmd or "multiprocessing" in cmd):
                leftovers.append(cmd)
    assert not leftovers, leftovers


@pytest.mark.parametrize("toml", sorted(p.name for p in EXAMPLES.glob("*.toml")))
def test_example_experiment_files_validate(toml, tmp_path):
    from pinuam.cli import main

    assert main(["run", str(EXAMPLES / toml), "--check", "--out", str(tmp_path / "o")]) == 0
