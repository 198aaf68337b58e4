"""Per-run result files that say whether they are complete and current (resumable commands).

``pinuam run`` and ``pinuam paper --save`` write each run's ``.npz`` as the run ends,
then a manifest beside it, ``NAME.npz.run.json``::

    {"spec_sha256": "...", "npz_sha256": "...", "stop_reason": "completed"}

``spec_sha256`` is the SHA-256 of everything that decides the run's rows (the caller's
spec, as canonical JSON: :func:`spec_hash`); ``npz_sha256`` that of the file's bytes.
A rerun keeps a run (:func:`kept_run`) only when its manifest exists, names the same
spec and the file's bytes still hash to ``npz_sha256``: the file is then complete
(written whole, atomically, before its manifest) and current (the same run). Anything
else (no manifest, another spec, a damaged or replaced file) runs it again. A run
stopped by Ctrl-C is written without a manifest: its rows are kept, and redone.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from enum import Enum
from pathlib import Path
from typing import Any

import numpy as np

from .fileio import write_text_atomic
from .result import Result

__all__ = ["RUN_MANIFEST_SUFFIX", "kept_run", "manifest_path", "save_run", "spec_hash"]

#: Suffix of the manifest beside a run's ``.npz`` (``NAME_LABEL.npz.run.json``).
RUN_MANIFEST_SUFFIX = ".run.json"


def _plain(obj: Any) -> Any:
    """``obj`` as JSON data: arrays as lists, dataclasses as dicts of their fields.

    Raises:
        TypeError: an object with none of these forms whose ``repr`` names a memory
            address (it would differ from one process to the next).
    """
    if isinstance(obj, np.ndarray | np.generic):
        return obj.tolist()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        d = {f.name: getattr(obj, f.name) for f in dataclasses.fields(obj)}
        return {"__type__": type(obj).__name__, **d}
    if isinstance(obj, Enum):
        return obj.value
    if isinstance(obj, set | frozenset):
        return sorted(obj, key=repr)
    text = repr(obj)
    if " at 0x" in text:
        raise TypeError(f"no stable form for a spec: {text}")
    return text


def spec_hash(spec: Any) -> str:
    """SHA-256 of ``spec`` as canonical JSON (sorted keys; arrays and dataclasses as data).

    Raises:
        TypeError: a part of ``spec`` has no form that is the same in every process.
    """
    text = json.dumps(spec, sort_keys=True, default=_plain, allow_nan=True)
    return hashlib.sha256(text.encode()).hexdigest()


def _file_hash(path: Path) -> str:
    """SHA-256 of a file's bytes."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def manifest_path(npz: Path) -> Path:
    """The manifest path of a run's ``.npz``."""
    return npz.with_name(npz.name + RUN_MANIFEST_SUFFIX)


def kept_run(npz: Path, spec: str) -> Result | None:
    """The run in ``npz`` when it is complete and current, else ``None`` (run it again).

    Complete and current: its manifest exists, names ``spec`` (the run's
    :func:`run_spec_hash`) and the SHA-256 of the ``.npz`` bytes, and the file reads.
    """
    try:
        m = json.loads(manifest_path(npz).read_text())
        if m.get("spec_sha256") != spec or m.get("npz_sha256") != _file_hash(npz):
            return None
        return Result.load(npz)
    except (OSError, ValueError, TypeError, AttributeError):
        return None


def save_run(result: Result, npz: Path, spec: str) -> Path:
    """Write the ``.npz``, then its manifest (both atomically): complete and current.

    The manifest (``NAME.npz.run.json``) holds ``spec`` (the run's spec hash), the
    SHA-256 of the ``.npz`` bytes and the stop reason; :func:`kept_run` reads it.
    """
    result.save(npz)
    doc = {"spec_sha256": spec, "npz_sha256": _file_hash(npz),
           "stop_reason": str(result.stop_reason)}  # fmt: skip
    write_text_atomic(manifest_path(npz), json.dumps(doc, indent=2) + "\n")
    return npz
