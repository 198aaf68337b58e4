"""Reading a result ``.npz`` defensively: every problem is one :class:`ResultFileError`.

:meth:`pinuam.result.Result.load` reads through :func:`read_result_file`, which never
trusts the file:

1. the zip directory is read first; an archive of more than :data:`MAX_MEMBERS`
   members, a member that is not ``NAME.npy``, an encrypted one, one compressed by a
   method other than stored or deflate, or declared uncompressed sizes adding up to
   more than ``max_bytes`` (default :data:`MAX_RESULT_BYTES`) is refused **before
   anything is decompressed** (a zip bomb never reaches ``zlib``);
2. each member's ``.npy`` header is parsed (never a pickle: object dtypes are
   refused) and the byte count its shape and dtype imply must equal the size the zip
   directory declares, so no array larger than the declared size is ever allocated;
3. the data is then read (bounded by the declared size; a bad deflate stream or a CRC
   mismatch is refused) and checked against the schema of :mod:`pinuam.result`:
   every array of :data:`ROW_COLUMNS` present, floating point, one row per sample
   (``t`` gives the row count ``N >= 1``), the stated columns, ``q`` and ``qd`` alike;
   a plant's extra arrays 1-D or 2-D with ``N`` rows; ``meta`` a JSON object whose
   ``schema`` (absent in files older than the key: version 1) is one of
   :data:`SUPPORTED_SCHEMAS`; ``t`` finite and increasing, and every array finite
   unless the run's ``stop_reason`` is ``"diverged"`` (whose last row may not be).
"""

from __future__ import annotations

import json
import math
import os
import tokenize
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
from numpy.lib import format as npy_format

from .errors import ResultFileError

__all__ = [
    "DERIVED_COLUMNS",
    "MAX_MEMBERS",
    "MAX_RESULT_BYTES",
    "RESULT_SCHEMA",
    "ROW_COLUMNS",
    "SUPPORTED_SCHEMAS",
    "read_result_file",
]

#: The schema version :meth:`~pinuam.result.Result.save` writes as ``meta["schema"]``.
RESULT_SCHEMA = 1
#: The schema versions this pinuam reads (a file without ``meta["schema"]`` is version 1).
SUPPORTED_SCHEMAS = (1,)
#: Default limit of the summed declared uncompressed sizes of a result file [bytes] (1 GiB).
MAX_RESULT_BYTES = 1 << 30
#: Most members a result archive may have.
MAX_MEMBERS = 1024

#: Required arrays: key -> columns (0: a 1-D array of N rows; ``None``: the joints, n >= 1).
ROW_COLUMNS: dict[str, int | None] = {
    "t": 0, "W_p_B": 3, "W_quat_B": 4, "B_nu_B": 6, "B_a_B": 6, "q": None, "qd": None,
    "W_p_EE": 3, "W_p_EE_des": 3, "U": 4, "B_w_arm": 6, "B_p_G": 3,
}  # fmt: skip
#: Arrays derived from the others on save (checked when present, never required).
DERIVED_COLUMNS: dict[str, int] = {"base": 3, "ee": 2, "ee_des": 2, "torque": 0}

_COMPRESSIONS = (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED)
#: What reading a damaged archive member can raise (zlib, zip, numpy header errors:
#: numpy tokenizes and evaluates the header's text).
_READ_ERRORS = (zlib.error, zipfile.BadZipFile, EOFError, OSError, ValueError,
                NotImplementedError, RuntimeError, tokenize.TokenError, SyntaxError,
                TypeError, KeyError, OverflowError, MemoryError)  # fmt: skip


class _Bad(Exception):
    """A problem found in the file (turned into a :class:`ResultFileError` naming it)."""


def read_result_file(
    path: str | os.PathLike[str], max_bytes: int = MAX_RESULT_BYTES
) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """The checked ``(meta, arrays)`` of a result ``.npz`` (module docstring for the checks).

    Args:
        path: The ``.npz`` file.
        max_bytes: Limit of the summed declared uncompressed sizes [bytes].

    Returns:
        ``meta`` (the parsed JSON object) and every array but ``meta``, float64.

    Raises:
        FileNotFoundError: no such file.
        ResultFileError: anything else wrong with it, in one line naming the file.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"result file not found: {path}")
    try:
        raw = _read_archive(path, max_bytes)
        meta = _meta(raw.pop("meta", None))
        arrays = _checked_arrays(raw, str(meta.get("stop_reason", "")))
    except _Bad as exc:
        raise ResultFileError(f"{path} is not a pinuam result file ({exc})") from None
    return meta, arrays


def _read_archive(path: Path, max_bytes: int) -> dict[str, np.ndarray]:
    """Every member of the archive, after the directory checks of step 1."""
    try:
        zf = zipfile.ZipFile(path)
    except (zipfile.BadZipFile, EOFError, OSError, ValueError, NotImplementedError) as exc:
        raise _Bad(f"not an .npz archive: {_reason(exc)}") from None
    with zf:
        infos = zf.infolist()
        _check_directory(infos, max_bytes)
        return {info.filename[:-4]: _read_member(zf, info) for info in infos}


def _check_directory(infos: list[zipfile.ZipInfo], max_bytes: int) -> None:
    """Step 1: member names, encryption, compression and declared sizes."""
    if not infos:
        raise _Bad("an empty archive")
    if len(infos) > MAX_MEMBERS:
        raise _Bad(f"{len(infos)} members, more than {MAX_MEMBERS}")
    total = 0
    for info in infos:
        name = info.filename
        if not name.endswith(".npy") or len(name) <= 4 or "/" in name:
            raise _Bad(f"member {name!r} is not an array (NAME.npy)")
        if info.flag_bits & 0x1:
            raise _Bad(f"member {name!r} is encrypted")
        if info.compress_type not in _COMPRESSIONS:
            raise _Bad(f"member {name!r} uses compression method {info.compress_type}; "
                       "allowed: stored (0), deflate (8)")  # fmt: skip
        total += info.file_size
    if total > max_bytes:
        raise _Bad(f"declares {total} bytes uncompressed, more than the limit of {max_bytes} bytes")


def _read_member(zf: zipfile.ZipFile, info: zipfile.ZipInfo) -> np.ndarray:
    """Step 2 and the reading of step 3: one ``.npy`` member, sized by its header."""
    key = info.filename[:-4]
    try:
        with zf.open(info) as fp:
            version = npy_format.read_magic(fp)
            if version == (1, 0):
                shape, fortran, dtype = npy_format.read_array_header_1_0(fp)
            elif version == (2, 0):
                shape, fortran, dtype = npy_format.read_array_header_2_0(fp)
            else:
                raise _Bad(f"{key}: .npy format version {version} is not supported")
            if dtype.hasobject:
                raise _Bad(f"{key}: object arrays (pickles) are not allowed")
            nbytes = math.prod(shape) * dtype.itemsize
            if nbytes != info.file_size - fp.tell():
                raise _Bad(f"{key}: its header declares {nbytes} bytes of data, the archive "
                           f"{info.file_size - fp.tell()}")  # fmt: skip
            data = bytearray(fp.read(nbytes))
            fp.read()  # the end of the stream: zipfile checks the CRC here
    except _READ_ERRORS as exc:
        raise _Bad(f"{key}: {_reason(exc)}") from None
    if len(data) != nbytes:
        raise _Bad(f"{key}: truncated")
    try:
        return np.frombuffer(data, dtype).reshape(shape, order="F" if fortran else "C")
    except (ValueError, TypeError) as exc:  # e.g. a zero-size dtype
        raise _Bad(f"{key}: {_reason(exc)}") from None


def _reason(exc: BaseException) -> str:
    """An exception as one line: its message, or its type's name when it has none."""
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _meta(value: np.ndarray | None) -> dict[str, Any]:
    """The ``meta`` JSON object, with a supported ``schema`` version."""
    if value is None:
        raise _Bad("no meta")
    if value.shape != () or value.dtype.kind != "U":
        raise _Bad(f"meta must be a text scalar, got dtype {value.dtype} shape {value.shape}")
    try:
        meta = json.loads(str(value))
    except (ValueError, RecursionError) as exc:
        raise _Bad(f"meta is not JSON: {_reason(exc)}") from None
    if not isinstance(meta, dict):
        raise _Bad(f"meta must be a JSON object, got {type(meta).__name__}")
    schema = meta.get("schema", 1)
    if isinstance(schema, bool) or schema not in SUPPORTED_SCHEMAS:
        supported = ", ".join(map(str, SUPPORTED_SCHEMAS))
        raise _Bad(f"unknown schema version {schema!r}; this pinuam reads {supported}")
    return meta


def _checked_arrays(raw: dict[str, np.ndarray], stop_reason: str) -> dict[str, np.ndarray]:
    """Step 3: dtypes, shapes, row counts and finiteness; the arrays as native float64."""
    missing = [k for k in ROW_COLUMNS if k not in raw]
    if missing:
        raise _Bad(f"no {', '.join(missing)}")
    arrays: dict[str, np.ndarray] = {}
    for key, a in raw.items():
        if a.dtype.kind != "f":
            raise _Bad(f"{key} has dtype {a.dtype}; expected floating point")
        arrays[key] = a.astype(np.float64)
    t = arrays["t"]
    if t.ndim != 1 or t.size == 0:
        raise _Bad(f"t must be a non-empty 1-D array, got shape {t.shape}")
    n_rows, n_dof = t.shape[0], arrays["q"].shape[1:2]
    for key, a in arrays.items():
        _check_shape(key, a, n_rows, n_dof)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise _Bad("t must be finite and increasing")
    if stop_reason != "diverged":
        bad = next((k for k, a in arrays.items() if not np.all(np.isfinite(a))), None)
        if bad is not None:
            raise _Bad(f"{bad} is not finite in a run that did not diverge")
    return arrays


def _check_shape(key: str, a: np.ndarray, n_rows: int, n_dof: tuple[int, ...]) -> None:
    """One array has ``n_rows`` rows and the columns its key asks for."""
    columns = ROW_COLUMNS.get(key, DERIVED_COLUMNS.get(key, -1))
    if columns is None:  # q and qd: (N, n), n >= 1
        expected: tuple[int, ...] | None = (n_rows, *n_dof) if n_dof and n_dof[0] else None
    elif columns == -1:  # a plant's extra array: (N,) or (N, m)
        expected = a.shape if a.ndim in (1, 2) and a.shape[0] == n_rows else None
    else:
        expected = (n_rows,) if columns == 0 else (n_rows, columns)
    if expected is None or a.shape != expected:
        want = {None: f"({n_rows}, n >= 1)", -1: f"({n_rows},) or ({n_rows}, m)"}.get(
            columns, str(expected)
        )
        raise _Bad(f"{key} has shape {a.shape}; expected {want} (one row per sample of t)")
