"""The docs site: `mkdocs build --strict` passes, every public module has an API page,
and docs/tutorial.md runs (every ```python block, in order, in one namespace)."""

from __future__ import annotations

import importlib.util
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
TUTORIAL = DOCS / "tutorial.md"

# not public API: the CLI (documented by `pinuam --help`) and private helpers
NOT_IN_API = re.compile(r"^pinuam\.(cli|__main__|commands(\..*)?|.*\._\w+|viz\.meshcat_view)$")
# packages whose own page covers their submodules (through their __all__)
COVERED_BY_PACKAGE = ("pinuam.sim.", "pinuam.control.", "pinuam.actuation.", "pinuam.ocp.",
                      "pinuam.gym.", "pinuam.viz.meshcat.")  # fmt: skip


def python_blocks(text: str) -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.M | re.S)


def public_modules() -> list[str]:
    mods = []
    for path in sorted((ROOT / "pinuam").rglob("*.py")):
        rel = path.relative_to(ROOT).with_suffix("")
        parts = list(rel.parts[:-1]) if rel.name == "__init__" else list(rel.parts)
        name = ".".join(parts)
        if NOT_IN_API.match(name) or name.startswith(COVERED_BY_PACKAGE):
            continue
        mods.append(name)
    return mods


def test_every_public_module_has_an_api_page_in_the_nav():
    nav = (ROOT / "mkdocs.yml").read_text()
    for mod in public_modules():
        page = DOCS / "api" / f"{mod}.md"
        assert page.is_file(), f"no API page {page.relative_to(ROOT)} for {mod}"
        assert f"::: {mod}\n" in page.read_text()
        assert f"api/{mod}.md" in nav, f"{page.relative_to(ROOT)} is not in mkdocs.yml's nav"


def test_tutorial_runs(capsys):
    blocks = python_blocks(TUTORIAL.read_text())
    assert len(blocks) >= 5
    namespace: dict = {"__name__": "tutorial"}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{TUTORIAL.name}[block {i}]", "exec"), namespace)
    assert "my-projection" in capsys.readouterr().out


def test_rst_docstrings_extension():
    pytest.importorskip("griffe")  # the docs extra (CI installs it after the tests)
    sys.path.insert(0, str(DOCS / "_ext"))
    try:
        from rst_docstrings import rst_to_markdown
    finally:
        sys.path.pop(0)
    text = (
        "Intro :math:`a_B` and :func:`~pinuam.sim.simulate`.\n"
        "\n"
        ".. math::\n"
        "\n"
        "    x = y\n"
        "        + z\n"
        "\n"
        "Args:\n"
        "    lo, hi: Limits.\n"
        "    uam: Model.\n"
    )
    assert rst_to_markdown(text) == (
        "Intro $a_B$ and `simulate`.\n"
        "\n"
        "$$\n"
        "x = y\n"
        "    + z\n"
        "$$\n"
        "\n"
        "Args:\n"
        "    lo: As ``hi``.\n"
        "    hi: Limits.\n"
        "    uam: Model."
    )
    assert rst_to_markdown("  .. math:: e^x\n  text") == "  $$\n  e^x\n  $$\n\n  text"


# about 10 s (under the 20 s of the `slow` mark)
@pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None,
    reason='the docs extra is not installed (pip install -e ".[docs]")',
)
def test_mkdocs_build_strict(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},  # Material's end-of-life banner
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "WARNING" not in proc.stdout + proc.stderr, proc.stderr
    api = (tmp_path / "site" / "api" / "pinuam.dynamics" / "index.html").read_text()
    assert '<div class="arithmatex">' in api  # the docstrings' .. math:: blocks
    assert ".. math::" not in api and ":math:`" not in api


def test_citation_cff_carries_the_publication_record():
    """CITATION.cff: the paper's journal, year, volume, issue, article number and DOI, and no
    invented or placeholder author (CFF requires one: the authors named after the DOI)."""
    yaml = pytest.importorskip("yaml")
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert cff["cff-version"] == "1.2.0"
    for key in ("authors", "title", "message"):  # the root's required keys
        assert cff[key]
    paper = cff["preferred-citation"]
    assert (paper["type"], paper["journal"], paper["year"]) == ("article", "Robotics", 2023)
    assert (paper["volume"], paper["issue"], paper["start"]) == (12, 2, 31)
    assert paper["doi"] == "10.3390/robotics12020031"
    assert str(paper["date-published"]) == "2023-02-21"
    assert paper["title"].startswith("Null-Space Minimization of Center of Gravity")
    assert [a["name"] for a in paper["authors"]] == ["The authors of doi:10.3390/robotics12020031"]
    assert "not named" not in (ROOT / "CITATION.cff").read_text()
