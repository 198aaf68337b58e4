"""Capture what C++ libraries write on file descriptor 2 (urdfdom's parser messages).

Python's ``sys.stderr`` does not see writes of compiled code to fd 2, so
:func:`captured_stderr` swaps fd 2 itself for a temporary file (``os.dup`` /
``os.dup2``) for the duration of a block: nothing reaches the terminal, and the
text is available afterwards, e.g. to fold urdfdom's first error into a one-line
:class:`~pinuam.errors.ModelError`.
"""

from __future__ import annotations

import logging
import os
import sys
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass

__all__ = ["CapturedText", "captured_stderr", "first_message"]

_log = logging.getLogger(__name__)


@dataclass
class CapturedText:
    """The text written on fd 2 inside :func:`captured_stderr` (filled in on exit).

    Attributes:
        text: Everything written, decoded as UTF-8 (invalid bytes replaced).
    """

    text: str = ""


@contextmanager
def captured_stderr() -> Iterator[CapturedText]:
    """Redirect fd 2 to a temporary file inside the block; yield its text holder.

    The captured lines are logged at DEBUG level on the ``pinuam`` logger (``-vv``).
    Where fd 2 cannot be duplicated (no such descriptor), the block runs uncaptured.
    """
    out = CapturedText()
    try:
        saved = os.dup(2)
    except OSError:
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        _flush_std_streams()
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            _flush_std_streams()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.text = tmp.read().decode("utf-8", errors="replace")
    for line in out.text.splitlines():
        if line.strip():
            _log.debug("captured stderr: %s", line.rstrip())


def _flush_std_streams() -> None:
    """Flush Python's stderr buffer so that its text lands on the right side of a swap."""
    try:
        sys.stderr.flush()
    except (AttributeError, OSError, ValueError):
        pass


def first_message(text: str) -> str:
    """The first meaningful line of urdfdom's output: ``Error:`` stripped, source lines skipped.

    ``Error:   No name given for the robot.`` (then ``at line 121 in model.cpp``) gives
    ``No name given for the robot.``; ``""`` when there is none.
    """
    for line in text.splitlines():
        s = line.strip()
        if not s or s.startswith("at line "):
            continue
        for prefix in ("Error:", "Warning:", "Info:", "Debug:"):
            if s.startswith(prefix):
                s = s[len(prefix) :].strip()
                break
        if s:
            return s
    return ""
