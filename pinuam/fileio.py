"""Atomic output files: written whole or not at all.

Every file pinuam writes (results, CSVs, figures, URDFs, HTML) goes through
:func:`atomic_output`: the content is written to a temporary file in the
target folder, given the permissions an ordinary new file would have
(``tempfile.mkstemp`` creates 0o600 files), then renamed over the target with
``os.replace``. An exception removes the temporary and leaves the target as it was;
an :class:`OSError` names the final path, never the temporary.

:func:`check_output_path` refuses, before any work, an empty path, a path whose
folder is missing, a folder, and (given ``suffixes``) a suffix the writer does not
produce: a suffix is never changed or added silently.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from pathlib import Path

from .errors import ParameterError

__all__ = [
    "read_complete_lines",
    "FIGURE_SUFFIXES",
    "atomic_output",
    "check_output_folder",
    "check_output_path",
    "output_mode",
    "write_text_atomic",
]

#: Suffixes of the figure formats pinuam writes (matplotlib picks the format from it).
FIGURE_SUFFIXES = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff", ".webp")


def output_mode(path: str | os.PathLike[str]) -> int:
    """Permission bits for a new output file: those of the file it replaces, else 0o666 - umask."""
    try:
        return os.stat(path).st_mode & 0o777
    except OSError:
        mask = os.umask(0)
        os.umask(mask)
        return 0o666 & ~mask


def check_output_path(
    path: str | os.PathLike[str],
    what: str = "output",
    suffixes: Sequence[str] | None = None,
) -> Path:
    """Refuse, before any work is done, a file path that cannot be written.

    Args:
        path: The output file.
        what: How messages name it (e.g. ``"--output"``).
        suffixes: The suffixes the writer produces (e.g. ``(".npz",)``), compared
            case-insensitively; ``None`` accepts any.

    Raises:
        ParameterError: an empty path, or a suffix not in ``suffixes``.
        FileNotFoundError: its folder does not exist.
        IsADirectoryError: the path is an existing folder.
    """
    if not str(os.fspath(path)).strip():
        raise ParameterError(f"{what}: empty file name")
    path = Path(path)
    if suffixes is not None and path.suffix.lower() not in {x.lower() for x in suffixes}:
        expected = suffixes[0] if len(suffixes) == 1 else f"one of {', '.join(suffixes)}"
        raise ParameterError(f"{what} must end in {expected}, got {str(path)!r}")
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
        ParameterError: ``path`` is empty.
        FileNotFoundError: the output folder does not exist.
        IsADirectoryError: ``path`` is a folder.
        OSError: the file cannot be written; the message names ``path``, not the temporary.
    """
    path = check_output_path(path)
    folder = path.parent if str(path.parent) else Path(".")
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{path.name}.", suffix=suffix)
    except OSError as exc:
        raise _named_error(exc, path, None) from None
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, output_mode(path))
        os.replace(tmp, path)
    except OSError as exc:
        _remove(tmp)
        raise _named_error(exc, path, tmp) from None
    except BaseException:
        _remove(tmp)
        raise


def _remove(tmp: str) -> None:
    """Remove the temporary ``tmp`` if it is still there."""
    try:
        os.unlink(tmp)
    except FileNotFoundError:
        pass


def _named_error(exc: OSError, path: Path, tmp: str | None) -> OSError:
    """``exc`` about the final ``path``: the temporary's name never reaches a message."""
    if exc.errno is not None:
        return OSError(exc.errno, f"cannot write {path}: {exc.strerror}")
    text = str(exc)
    if tmp is not None:
        text = text.replace(tmp, str(path)).replace(os.path.basename(tmp), path.name)
    return OSError(f"cannot write {path}: {text}")


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_output`) and return the path."""
    with atomic_output(path) as tmp, open(tmp, "w", newline="") as f:
        f.write(text)
    return Path(path)


def read_complete_lines(path: str | os.PathLike[str], what: str, repair: bool = False) -> list[str]:
    """The complete lines of an append-only file (a resumable CSV), in order.

    A last line without its newline (an interrupted write) is dropped; with ``repair`` it
    is also cut from the file, so that appending can go on.

    Args:
        path: The file.
        what: Its kind, for the error (``"sweep"``, ``"workspace"``).
        repair: Truncate the file after its last complete line.

    Raises:
        FileNotFoundError: no such file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{what} file not found: {path}")
    data = path.read_bytes()
    complete = data[: data.rfind(b"\n") + 1]  # up to the last newline
    if repair and len(complete) != len(data):
        with open(path, "r+b") as f:
            f.truncate(len(complete))
    return complete.decode("utf-8").splitlines()
