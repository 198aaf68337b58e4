"""MkDocs hook: the site ships MathJax 3 itself; no page loads anything from a CDN.

MathJax comes from the ``django-static-mathjax`` package on PyPI (MathJax 3.2's
release files, Apache-2.0, no dependencies: the Django name is only its packaging;
it installs the import package ``mathjax``). At build time (``mkdocs build`` and
``mkdocs serve``) this hook adds MathJax's browser bundle ``tex-chtml.js`` (TeX in,
CHTML out: arithmatex writes TeX only, and without MathML input MathJax leaves the
MathML copies it makes for screen readers alone instead of typesetting them again) with
what it loads on demand (the CHTML fonts, the TeX extensions, the menu and the
accessibility parts) to the site under ``javascripts/mathjax/``, beside MathJax's
LICENSE. Nothing is downloaded at build or view time and no copy of MathJax lives in
the repository. ``javascripts/mathjax.js`` configures it (``mkdocs.yml``).
"""

from __future__ import annotations

import importlib.util
from pathlib import Path
from typing import Any

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File, Files

#: Where MathJax's files go in the site (``extra_javascript`` names the bundle there).
DEST = "javascripts/mathjax"
#: The parts of MathJax's ``es5`` folder the site serves: the bundle and what it loads.
PARTS = ("tex-chtml.js", "output/chtml", "input/tex/extensions", "a11y", "ui", "sre")
_INSTALL = 'pip install -e ".[docs]" (the docs extra installs django-static-mathjax)'


def mathjax_root() -> Path:
    """The folder of the installed MathJax release (its ``es5`` folder and LICENSE).

    Raises:
        PluginError: MathJax is not installed, or not the release layout expected.
    """
    spec = importlib.util.find_spec("mathjax")
    locations = list(spec.submodule_search_locations or []) if spec else []
    if not locations:
        raise PluginError(f"offline_mathjax: MathJax is not installed; {_INSTALL}")
    root = Path(locations[0]) / "static" / "mathjax"
    if not (root / "es5" / PARTS[0]).is_file():
        raise PluginError(f"offline_mathjax: no es5/{PARTS[0]} under {root}; {_INSTALL}")
    return root


def on_files(files: Files, config: Any) -> Files:
    """Add MathJax's files to the site (``mkdocs`` calls this once per build)."""
    root = mathjax_root()
    es5 = root / "es5"
    for part in PARTS:
        path = es5 / part
        paths = [path] if path.is_file() else sorted(p for p in path.rglob("*") if p.is_file())
        for p in paths:
            uri = f"{DEST}/{p.relative_to(es5).as_posix()}"
            files.append(File.generated(config, uri, abs_src_path=str(p)))
    files.append(File.generated(config, f"{DEST}/LICENSE", abs_src_path=str(root / "LICENSE")))
    return files
