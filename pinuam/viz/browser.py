"""Headless Chromium: screenshots of pages (static HTML or a live meshcat URL).

Chromium is started with ``--headless --no-sandbox --disable-gpu
--enable-unsafe-swiftshader`` (``--use-gl=swiftshader`` gives blank WebGL pages),
a fresh profile folder and no background networking, always under a timeout;
its helper processes (crash handlers escape the process group) are killed by
pid afterwards, so none outlives a screenshot.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

__all__ = [
    "find_chromium",
    "screenshot",
]


def find_chromium() -> str | None:
    """Path of a Chromium/Chrome executable on PATH, or ``None``."""
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def _kill_processes_using(token: str, wait: float = 2.0) -> None:
    """SIGKILL the live processes whose command line contains ``token``, and wait.

    ``token`` is a unique folder of ours; zombies of other parents count as gone.
    """
    proc_dir = Path("/proc")
    if not proc_dir.is_dir():
        return
    me = os.getpid()

    def matching() -> list[int]:
        pids = []
        for d in proc_dir.iterdir():
            if not d.name.isdigit() or int(d.name) == me:
                continue
            try:
                cmdline = (d / "cmdline").read_bytes()
                state = (d / "stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if state != "Z" and token.encode() in cmdline:
                pids.append(int(d.name))
        return pids

    deadline = time.monotonic() + wait
    pids = matching()
    while pids and time.monotonic() < deadline:
        for pid in pids:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGKILL)
        time.sleep(0.05)
        pids = matching()


#: Headless flags of every screenshot (the profile, size and target are added per call).
_CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def _run_chromium(cmd: list[str], timeout: float) -> bytes:
    """Run Chromium in its own session with a fresh profile; kill all it started; its stderr."""
    with tempfile.TemporaryDirectory(prefix="pinuam-chromium-") as profile:
        cmd = [cmd[0], f"--user-data-dir={profile}", *cmd[1:]]
        # chromium's crash handlers leave its session; with their database in our profile
        # folder (XDG_CONFIG_HOME) they are recognisable as ours and reaped below
        env = dict(
            os.environ,
            XDG_CONFIG_HOME=os.path.join(profile, "config"),
            XDG_CACHE_HOME=os.path.join(profile, "cache"),
        )
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            start_new_session=True,
            env=env,
        )
        try:
            _, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            err = b"timed out"
        finally:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(proc.pid, signal.SIGKILL)  # our own session: chromium's helpers
            proc.wait()
            _kill_processes_using(profile)
    return err or b""


def screenshot(
    url: str | os.PathLike,
    png: str | os.PathLike,
    *,
    size: tuple[int, int] = (800, 600),
    budget_ms: int = 5000,
    timeout: float = 60.0,
    chromium: str | None = None,
) -> Path:
    """Screenshot a page (an ``http://`` URL or an HTML file) with headless Chromium.

    Chromium runs in its own session with a fresh profile folder; when it returns (or
    after ``timeout`` s) its whole process group is killed, so nothing stays behind. A
    browser that timed out is tried once more.
    WebGL is rendered by SwiftShader (``--enable-unsafe-swiftshader``).

    Args:
        url: A URL, or a path to an HTML file.
        png: Output PNG file.
        size: Window width and height [px].
        budget_ms: Virtual time the page gets to load and render [ms].
        timeout: Wall-clock limit [s].
        chromium: Browser executable; default :func:`find_chromium`.

    Raises:
        FileNotFoundError: no Chromium, or the HTML file does not exist.
        RuntimeError: Chromium did not write the screenshot.
    """
    exe = chromium or find_chromium()
    if exe is None:
        raise FileNotFoundError("chromium not found on PATH (Debian: apt-get install chromium)")
    target = str(url)
    if "://" not in target:
        p = Path(target)
        if not p.is_file():
            raise FileNotFoundError(f"HTML file not found: {p}")
        target = p.resolve().as_uri()
    png = Path(png).resolve()
    if png.exists():
        png.unlink()
    flags = [f"--virtual-time-budget={int(budget_ms)}", f"--window-size={size[0]},{size[1]}"]
    cmd = [exe, *_CHROMIUM_FLAGS, *flags, f"--screenshot={png}", target]
    err = _run_chromium(cmd, timeout)
    if err == b"timed out" and not png.is_file():
        # headless Chromium now and then never ends a page's virtual-time budget (a page
        # animating with requestAnimationFrame; seen in CI on an otherwise idle machine): the
        # process group is gone, a second, fresh browser normally renders it at once
        err = _run_chromium(cmd, timeout)
    if not png.is_file() or png.stat().st_size == 0:
        tail = (err or b"").decode("utf-8", "replace").strip().splitlines()[-1:] or [""]
        raise RuntimeError(f"chromium wrote no screenshot of {target}: {tail[0]}")
    return png
