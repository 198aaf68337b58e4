"""Backwards-compatible alias of :mod:`pinuam.viz.meshcat` (import that instead)."""

from __future__ import annotations

from .meshcat import *  # noqa: F403
from .meshcat import __all__  # noqa: F401
