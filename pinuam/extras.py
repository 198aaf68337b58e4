"""The optional extras of :mod:`pinuam.ocp` and :mod:`pinuam.gym`, imported on demand."""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import PinuamError

__all__ = ["CROCODDYL_TOL", "MissingExtra", "crocoddyl_status", "require", "require_crocoddyl"]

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


#: Largest difference accepted between Crocoddyl's forward dynamics and ``pin.aba``
#: (relative to the acceleration's size) before its Pinocchio is called incompatible.
CROCODDYL_TOL = 1e-9


def crocoddyl_status() -> dict:
    """Whether Crocoddyl is installed and computes with the Pinocchio that runs here.

    libcrocoddyl 3.2 links an unversioned ``libpinocchio_default.so``: with a Pinocchio it
    was not built for (4.1 for the 3.2.1 wheel) it loads, runs, and returns wrong numbers
    (its ABA was 14.7 off, its frame residuals zero). So this calls
    ``DifferentialActionModelFreeFwdDynamics.calc`` on Pinocchio's sample manipulator at a
    random state and compares ``xout`` with ``pin.aba`` (``docs/optimal.md``).

    Returns:
        ``available``, ``crocoddyl`` and ``pinocchio`` versions, ``aba_error`` (max
        absolute difference, relative to ``max(1, |a|)``) and ``ok``.
    """
    import importlib.util

    import numpy as np
    import pinocchio as pin

    out: dict = {"available": importlib.util.find_spec("crocoddyl") is not None}
    out["pinocchio"] = pin.__version__
    if not out["available"]:
        return out
    import crocoddyl

    out["crocoddyl"] = str(getattr(crocoddyl, "__version__", "?"))
    model = pin.buildSampleModelManipulator()
    state = crocoddyl.StateMultibody(model)
    actuation = crocoddyl.ActuationModelFull(state)
    dam = crocoddyl.DifferentialActionModelFreeFwdDynamics(
        state, actuation, crocoddyl.CostModelSum(state, actuation.nu)
    )
    data = dam.createData()
    rng = np.random.default_rng(0)
    q = pin.randomConfiguration(model, -np.ones(model.nq), np.ones(model.nq))
    v, u = rng.standard_normal(model.nv), rng.standard_normal(actuation.nu)
    dam.calc(data, np.concatenate([q, v]), u)
    ref = pin.aba(model, model.createData(), q, v, u)
    err = float(np.max(np.abs(np.asarray(data.xout) - ref))) / max(1.0, float(np.max(np.abs(ref))))
    out["aba_error"] = err
    out["ok"] = bool(err <= CROCODDYL_TOL)
    return out


def require_crocoddyl() -> ModuleType:
    """:func:`require` ``crocoddyl``, and refuse one that disagrees with ``pin.aba``.

    Raises:
        MissingExtra: Crocoddyl is not installed, or computes with another Pinocchio than
            the one that runs (the message names the versions and the fix).
    """
    module = require("crocoddyl")
    status = crocoddyl_status()
    if not status.get("ok", False):
        raise MissingExtra(
            f"crocoddyl {status.get('crocoddyl')} disagrees with Pinocchio {status['pinocchio']} "
            f"by {status.get('aba_error', float('nan')):.3g} on pin.aba (it was built for "
            'another Pinocchio): pip install "pinuam[ocp]" installs the pair that works '
            "(pin 4.0.x)"
        )
    return module
