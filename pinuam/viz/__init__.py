"""Figures and viewers. Import the submodules explicitly (``pinuam.viz.workspace_plot``).

This package imports nothing heavy (no matplotlib, no meshcat) on its own.
"""

__all__ = []
