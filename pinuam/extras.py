"""The optional extras of :mod:`pinuam.ocp` and :mod:`pinuam.gym`, imported on demand."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import PinuamError

__all__ = ["MissingExtra", "require"]

_EXTRAS = {"crocoddyl": ("optimal-control", "ocp"), "gymnasium": ("gymnasium", "gym")}


class MissingExtra(PinuamError):
    """An optional extra of pinuam is not installed (the message names the install command)."""


def require(module: str) -> ModuleType:
    """Import ``module`` (``"crocoddyl"`` or ``"gymnasium"``) or raise :class:`MissingExtra`.

    Raises:
        MissingExtra: the package is not installed; the one-line message says how to
            install it, e.g. ``the optimal-control extra is not installed: pip install
            "pinuam[ocp]"``.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        what, extra = _EXTRAS[module]
        raise MissingExtra(
            f'the {what} extra is not installed: pip install "pinuam[{extra}]"'
        ) from None
