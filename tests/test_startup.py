"""Start-up cost: ``import pinuam`` and ``pinuam --version`` load no heavy dependency.

Each check runs in a fresh interpreter and inspects its ``sys.modules`` (what an
import brings in does not depend on the machine's speed, unlike a timing).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("yourdfpy", "trimesh", "scipy", "meshcat", "matplotlib")


def _modules_after(code: str) -> set[str]:
    """Top-level packages in ``sys.modules`` after running ``code`` in a new interpreter."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
    }
    probe = f"{code}\nimport json, sys\nprint(json.dumps(sorted(sys.modules)))"
    out = subprocess.run(
        [sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True
    ).stdout
    return {name.partition(".")[0] for name in json.loads(out.splitlines()[-1])}


def test_import_pinuam_loads_no_heavy_dependency():
    loaded = _modules_after("import pinuam")
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))
    assert "pinocchio" not in loaded  # the public names are imported on first use


def test_the_public_names_load_no_viewer_nor_plotting_nor_urdf_library():
    """``from pinuam import UAM, simulate`` needs Pinocchio, not yourdfpy or the viewers."""
    loaded = _modules_after("from pinuam import UAM, simulate, Result, PaperParams")
    assert "pinocchio" in loaded
    assert not loaded & set(HEAVY), sorted(loaded & set(HEAVY))


def test_the_lazy_names_are_the_modules_objects():
    import pinuam
    from pinuam.model import UAM
    from pinuam.sim import simulate

    assert pinuam.UAM is UAM and pinuam.simulate is simulate
    assert pinuam.sim.simulate is simulate  # a subpackage is an attribute too
    assert set(pinuam.__all__) <= set(dir(pinuam))
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        _ = pinuam.nonexistent


def test_version_imports_neither_pinocchio_nor_numpy():
    code = "import sys\nsys.argv = ['pinuam', '--version']\nfrom pinuam.cli import main\nmain()"
    loaded = _modules_after(code)
    assert not loaded & {"pinocchio", "numpy", *HEAVY}, sorted(loaded & {"pinocchio", "numpy"})


def test_version_prints_the_version_and_exits_0():
    from pinuam import __version__

    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    for argv in (["--version"], ["-v", "--version"], ["--vers"]):
        proc = subprocess.run(
            [sys.executable, "-m", "pinuam", *argv], env=env, capture_output=True, text=True
        )
        assert (proc.returncode, proc.stdout, proc.stderr) == (0, f"pinuam {__version__}\n", "")


def test_version_after_a_subcommand_stays_an_error():
    from pinuam.cli import _asks_version

    assert _asks_version(["--version"]) and _asks_version(["-vv", "--versi"])
    assert not _asks_version(["info", "--version"])
    assert not _asks_version(["--ver"])  # ambiguous with --verbose: argparse says so
    assert not _asks_version(["--", "--version"])
