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


needs_mkdocs = pytest.mark.skipif(
    importlib.util.find_spec("mkdocs") is None,
    reason='the docs extra is not installed (pip install -e ".[docs]")',
)


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> tuple[subprocess.CompletedProcess, Path]:
    """``mkdocs build --strict`` once for the module (about 15 s): its process and site."""
    out = tmp_path_factory.mktemp("docs") / "site"
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},  # Material's end-of-life banner
    )
    return proc, out


@needs_mkdocs
def test_mkdocs_build_strict(site):
    proc, out = site
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "WARNING" not in proc.stdout + proc.stderr, proc.stderr
    api = (out / "api" / "pinuam.dynamics" / "index.html").read_text()
    assert '<div class="arithmatex">' in api  # the docstrings' .. math:: blocks
    assert ".. math::" not in api and ":math:`" not in api


def test_the_site_config_loads_nothing_from_the_network():
    yaml = pytest.importorskip("yaml")
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    assets = config.get("extra_javascript", []) + config.get("extra_css", [])
    assert assets and not [a for a in assets if "://" in str(a)]
    assert "javascripts/mathjax/tex-chtml.js" in assets
    assert config["hooks"] == ["docs/_ext/offline_mathjax.py"]
    assert config["theme"]["font"] is False  # no Google Fonts


REMOTE_ASSET = re.compile(r"<(?:script|link|img)\b[^>]*\b(?:src|href)=\"(?:https?:)?//", re.I)


@needs_mkdocs
def test_the_built_site_ships_mathjax_and_references_no_remote_asset(site):
    proc, out = site
    assert proc.returncode == 0, proc.stderr
    mathjax = out / "javascripts" / "mathjax"
    assert (mathjax / "tex-chtml.js").stat().st_size > 500_000
    assert list((mathjax / "output" / "chtml" / "fonts" / "woff-v2").glob("*.woff"))
    assert (mathjax / "input" / "tex" / "extensions" / "ams.js").is_file()
    assert "Apache License" in (mathjax / "LICENSE").read_text()
    pages = sorted(out.rglob("*.html"))
    assert len(pages) > 30
    remote = [str(p.relative_to(out)) for p in pages if REMOTE_ASSET.search(p.read_text())]
    assert not remote, remote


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


def _serve(folder: Path):
    """A loopback HTTP server of ``folder`` in a thread; the server and the paths it served."""
    import functools
    import http.server
    import threading

    served: list[str] = []

    class Handler(http.server.SimpleHTTPRequestHandler):
        def log_message(self, format, *args):  # noqa: A002 - the base class's name
            served.append(self.path)

    handler = functools.partial(Handler, directory=str(folder))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server, served


def _dump_dom(chromium: str, url: str, timeout: float = 90.0) -> str:
    """The page's DOM after its scripts ran, every host but 127.0.0.1 unresolvable."""
    import signal
    import tempfile

    from pinuam.viz.browser import _kill_processes_using

    with tempfile.TemporaryDirectory(prefix="pinuam-docs-chromium-") as profile:
        cmd = [chromium, "--headless", "--no-sandbox", "--disable-gpu",
               "--enable-unsafe-swiftshader", "--disable-background-networking",
               "--no-first-run", "--disable-component-update", "--disable-sync",
               f"--user-data-dir={profile}",
               "--host-resolver-rules=MAP * ~NOTFOUND, EXCLUDE 127.0.0.1",
               "--virtual-time-budget=15000", "--dump-dom", url]  # fmt: skip
        env = {**os.environ, "XDG_CONFIG_HOME": profile, "XDG_CACHE_HOME": profile}
        proc = subprocess.Popen(
            cmd,
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            stdin=subprocess.DEVNULL,
            start_new_session=True,
            env=env,
        )
        try:
            out, _ = proc.communicate(timeout=timeout)
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # its own session: chromium's helpers
            except (ProcessLookupError, PermissionError):
                pass
            proc.wait()
            _kill_processes_using(profile)
    return out.decode("utf-8", "replace")


@pytest.mark.browser
@needs_mkdocs
def test_the_maths_renders_in_a_browser_with_no_network(site):
    """Headless Chromium, every host but loopback unresolvable: MathJax typesets each formula
    of a page from the site's own files (its script, then its fonts)."""
    import shutil

    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("needs headless chromium")
    proc, out = site
    assert proc.returncode == 0, proc.stderr
    page = out / "tutorial" / "index.html"  # inline and display maths
    n_maths = page.read_text().count('class="arithmatex"')
    assert n_maths >= 3
    server, served = _serve(out)
    try:
        dom = _dump_dom(chromium, f"http://127.0.0.1:{server.server_port}/tutorial/")
    finally:
        server.shutdown()
        server.server_close()
    assert dom.count("<mjx-container") == n_maths, "MathJax did not typeset every formula"
    assert "<mjx-merror" not in dom  # no TeX error
    assert "/javascripts/mathjax/tex-chtml.js" in served
    # a browser fetches a font only to draw text in it: the glyphs are drawn (with their
    # CSS dropped, the formulas are blank and only MathJax_Zero is fetched)
    fonts = {p.rpartition("/")[2] for p in served if "/output/chtml/fonts/" in p}
    assert {"MathJax_Main-Regular.woff", "MathJax_Math-Italic.woff"} <= fonts, fonts
