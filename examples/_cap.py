"""Shared by the example scripts: the simulated-time cap of a quick run.

``PINUAM_EXAMPLE_T_MAX=1.0 python examples/paper_case.py`` caps every run at 1 s of
simulated time (the tests do this); unset, the runs go to the end of their trajectory.
"""

from __future__ import annotations

import os


def t_max(default: float | None = None) -> float | None:
    """The cap [s] from ``PINUAM_EXAMPLE_T_MAX``, else ``default``."""
    text = os.environ.get("PINUAM_EXAMPLE_T_MAX", "").strip()
    return float(text) if text else default
