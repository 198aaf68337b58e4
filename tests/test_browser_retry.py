"""pinuam.viz.browser.screenshot: a browser that hangs is killed and tried once more.

A stand-in browser (a shell script, no Chromium needed) hangs on its first call and writes
the screenshot on its second, as headless Chromium does when it now and then never ends a
page's virtual-time budget.
"""

from __future__ import annotations

import os
import stat
import sys

import pytest

from pinuam.viz import browser

FAKE = """#!{python}
import os, sys, time
marker = {marker!r}
if not os.path.exists(marker):
    open(marker, "w").close()
    time.sleep(30)  # hung: the timeout kills the whole process group
png = next(a.split("=", 1)[1] for a in sys.argv if a.startswith("--screenshot="))
with open(png, "wb") as f:
    f.write(b"\\x89PNG fake")
"""


def _fake_browser(tmp_path, hang_always: bool = False):
    marker = tmp_path / "first-call-done"
    exe = tmp_path / "fake-chromium"
    src = FAKE.format(python=sys.executable, marker=str(marker))
    if hang_always:
        src = src.replace("if not os.path.exists(marker):", "if True:")
    exe.write_text(src)
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    (tmp_path / "page.html").write_text("<html><body>hello</body></html>")
    return exe, marker


@pytest.mark.skipif(os.name != "posix", reason="a POSIX shebang script")
def test_a_hung_browser_is_tried_once_more(tmp_path):
    exe, marker = _fake_browser(tmp_path)
    png = browser.screenshot(tmp_path / "page.html", tmp_path / "out.png", timeout=2.0,
                             chromium=str(exe))  # fmt: skip
    assert marker.exists() and png.read_bytes().startswith(b"\x89PNG")


@pytest.mark.skipif(os.name != "posix", reason="a POSIX shebang script")
def test_a_browser_that_always_hangs_is_a_one_line_error(tmp_path):
    exe, _ = _fake_browser(tmp_path, hang_always=True)
    with pytest.raises(RuntimeError, match="wrote no screenshot .*: timed out$") as info:
        browser.screenshot(tmp_path / "page.html", tmp_path / "out.png", timeout=1.0,
                           chromium=str(exe))  # fmt: skip
    assert "\n" not in str(info.value)
