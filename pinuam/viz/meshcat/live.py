"""Live meshcat: the server on loopback, started and reliably stopped.

Meshcat 0.3.2's ``Visualizer.close()`` is broken (it raises), so :class:`LiveViewer`
terminates the server subprocess itself. Never call meshcat's ``get_image()``: without a
connected browser it blocks forever.
"""

from __future__ import annotations

import collections
import contextlib
import io
import subprocess
import threading
from typing import IO, Any

import meshcat

__all__ = [
    "LiveViewer",
]


class LiveViewer:
    """Meshcat's server on loopback (a subprocess) with a visualizer connected to it.

    Use as a context manager, or call :meth:`close`: it terminates the server process
    (``SIGTERM``, then ``SIGKILL`` after ``timeout`` s) and waits for it, so no server
    outlives the viewer (meshcat 0.3.2's ``Visualizer.close()`` raises instead).

    Attributes:
        vis: The ``meshcat.Visualizer``.
        url: The page to open in a browser, ``http://127.0.0.1:<port>/static/``.
        pid: Process id of the server subprocess.
    """

    def __init__(self) -> None:
        """Start the server and connect a visualizer to it."""
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            self.vis = meshcat.Visualizer()
        proc: subprocess.Popen = self.vis.window.server_proc
        self._proc: subprocess.Popen | None = proc
        self.url: str = self.vis.url()
        self.pid: int = proc.pid
        # drain the server's pipes: a full pipe (a log line per page load) would block it
        self._log: collections.deque[str] = collections.deque(maxlen=500)
        self._drains = [
            threading.Thread(target=self._drain, args=(stream,), daemon=True)
            for stream in (proc.stdout, proc.stderr)
            if stream is not None
        ]
        for t in self._drains:
            t.start()

    def _drain(self, stream: IO[bytes]) -> None:
        with contextlib.suppress(Exception):
            for line in iter(stream.readline, b""):
                self._log.append(line.decode("utf-8", "replace"))

    @property
    def running(self) -> bool:
        """True while the server process is alive."""
        return self._proc is not None and self._proc.poll() is None

    @property
    def server_log(self) -> str:
        """The server's last output lines (websocket ``opened:``/``closed:``, HTTP warnings)."""
        return "".join(self._log)

    def close(self, timeout: float = 5.0) -> None:
        """Terminate the server subprocess and wait for it (idempotent).

        Args:
            timeout: Seconds to wait after ``SIGTERM`` before ``SIGKILL``.
        """
        proc, self._proc = self._proc, None
        if proc is None:
            return
        with contextlib.suppress(Exception):
            self.vis.window.zmq_socket.close(linger=0)
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        for t in self._drains:  # the pipes reach EOF once the server is gone
            t.join(timeout=2.0)
        for stream in (proc.stdout, proc.stderr):
            if stream is not None:
                with contextlib.suppress(Exception):
                    stream.close()

    def __enter__(self) -> LiveViewer:
        """The viewer itself."""
        return self

    def __exit__(self, *exc: Any) -> None:
        """Stop the server."""
        self.close()

    def __del__(self) -> None:  # last resort; close() is the contract
        """Stop the server if :meth:`close` was not called."""
        with contextlib.suppress(Exception):
            self.close(timeout=1.0)
