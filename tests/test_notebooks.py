"""The notebooks: stored without outputs, and they run (``pytest --nbmake notebooks``).

The README's single ``pytest -q`` runs them too, through this file (in a subprocess, so the
notebooks' kernels are separate processes that nbmake starts and stops).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
EXPECTED = ("01_paper_reproduction.ipynb", "02_workspace.ipynb", "03_your_own_arm.ipynb")


def test_notebooks_exist_and_are_saved_without_outputs():
    names = sorted(p.name for p in NOTEBOOKS.glob("*.ipynb"))
    assert set(EXPECTED) <= set(names)
    for name in names:
        nb = json.loads((NOTEBOOKS / name).read_text())
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert cell["outputs"] == [] and cell["execution_count"] is None, name
        assert nb["metadata"]["kernelspec"]["name"] == "python3"


@pytest.mark.slow
def test_notebooks_run_with_nbmake():
    pytest.importorskip("nbmake")
    pytest.importorskip("ipykernel")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            "--nbmake",
            "-q",
            "-p",
            "no:cacheprovider",
            "--nbmake-timeout=120",
            str(NOTEBOOKS),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=NOTEBOOKS.parent,
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr[-2000:]
    assert f"{len(list(NOTEBOOKS.glob('*.ipynb')))} passed" in proc.stdout
