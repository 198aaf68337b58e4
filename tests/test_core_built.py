"""The compiled core is built, loads and matches the running Pinocchio (no skipif, on purpose).

``tests/test_fast.py`` skips its module when the compiled loop cannot run; these tests
must not, or a core built against another Pinocchio would pass CI green (a core that is
missing stops ``import pinuam``, so the whole run, before any test). The ``smoke``
tests (all of these) are those CI runs again on the installed wheel, in a venv with no
compiler (``.ci/wheel``; ``[tool.cibuildwheel]`` in ``pyproject.toml``).
"""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import pinuam
from pinuam.errors import CoreNotBuilt
from pinuam.sim import fast

pytestmark = pytest.mark.smoke  # every test here: quick, and needs no extra


def test_the_core_is_built_and_matches_the_running_pinocchio() -> None:
    assert fast.available(), fast.unavailable_reason()
    info = fast.build_info()
    assert info["available"] is True and "reason" not in info
    assert info["pinocchio_headers"].count(".") == 2


def test_a_paper_run_takes_the_compiled_loop() -> None:
    res = pinuam.simulate(pinuam.UAM.planar(3), "circle", "nullspace", t_max=0.2)
    assert res.meta.engine == "compiled"


def test_a_core_for_another_pinocchio_is_reported(monkeypatch) -> None:
    monkeypatch.setattr(fast.pin, "__version__", "9.9.9")
    assert not fast.available()
    why = fast.unavailable_reason()
    assert why is not None and "Pinocchio 9.9.9 runs" in why and "\n" not in why
    assert fast.build_info()["reason"] == why


def test_import_without_the_core_is_one_line(tmp_path: Path) -> None:
    """A copy of the package without its binary: ``import pinuam`` says how to get it."""
    src = Path(pinuam.__file__).parent
    shutil.copytree(src, tmp_path / "pinuam", ignore=shutil.ignore_patterns("_fastloop*"))
    out = subprocess.run(
        [sys.executable, "-c", "import pinuam"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 1
    last = out.stderr.strip().splitlines()[-1]
    assert last.startswith("pinuam.errors.CoreNotBuilt: pinuam's compiled core"), out.stderr
    assert "pip install" in last and "C++17 compiler" in last and "wheel" in last
    assert out.stderr.count('File "') == 2, out.stderr  # <string> and pinuam/__init__.py
    assert issubclass(CoreNotBuilt, ImportError)
