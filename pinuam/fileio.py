"""Atomic output files: written whole or not at all.

Every file pinuam writes (results, CSVs, figures, URDFs, HTML) goes through
:func:`atomic_output`: the content is written to a temporary file in the
target folder, given the permissions an ordinary new file would have
(``tempfile.mkstemp`` creates 0o600 files), then renamed over the target with
``os.replace``. An exception removes the temporary and leaves the target as it was.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "atomic_output",
    "check_output_folder",
    "check_output_path",
    "output_mode",
    "write_text_atomic",
]


def output_mode(path: str | os.PathLike[str]) -> int:
    """Permission bits for a new output file: those of the file it replaces, else 0o666 - umask."""
    try:
        return os.stat(path).st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def check_output_path(path: str | os.PathLike[str], what: str = "output") -> Path:
    """Refuse, before any work is done, a file path that cannot be written.

    Raises:
        FileNotFoundError: its folder does not exist.
        IsADirectoryError: the path is an existing folder.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"{what} folder does not exist: {folder}")
    if path.is_dir():
        raise IsADirectoryError(f"{what} path is a folder, not a file: {path}")
    return path


def check_output_folder(path: str | os.PathLike[str], what: str = "output") -> Path:
    """Refuse a folder path that cannot be created or used (its parent must exist).

    Raises:
        FileNotFoundError: the parent folder does not exist.
        NotADirectoryError: the path is an existing file.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NotADirectoryError(f"{what} path is a file, not a folder: {path}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise FileNotFoundError(f"{what} folder's parent does not exist: {parent}")
    return path


@contextmanager
def atomic_output(path: str | os.PathLike[str], suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path to write; on success it replaces ``path`` atomically.

    Args:
        path: The final file.
        suffix: Suffix of the temporary (e.g. ``".tmp.npz"`` for numpy, ``".tmp.png"``).

    Raises:
        FileNotFoundError: the output folder does not exist.
        IsADirectoryError: ``path`` is a folder.
    """
    path = check_output_path(path)
    folder = path.parent if str(path.parent) else Path(".")
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, output_mode(path))
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_output`) and return the path."""
    with atomic_output(path) as tmp, open(tmp, "w", newline="") as f:
        f.write(text)
    return Path(path)
