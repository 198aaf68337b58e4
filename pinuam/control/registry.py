"""The one registry of IK controllers by name, and the factory that builds them.

Nothing mutates :data:`CONTROLLERS` on import: it is a read-only mapping built here
from the controller classes. :func:`make_controller` is the one place where a
controller name (any spelling :func:`pinuam.enums.normalize_name` accepts, or an alias)
becomes a controller.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType

from ..enums import normalize_name
from ..errors import ControllerError, require_nonnegative
from .base import IKController, Objective
from .generalized import GeneralizedJacobian
from .ik import NullSpace, Pseudoinverse
from .limits import JointLimits

__all__ = ["ALIASES", "CONTROLLERS", "canonical_controller", "make_controller"]


def _pseudoinverse(k0: float, objective: Objective | None, limits: JointLimits | None):
    return Pseudoinverse(limits=limits)


def _nullspace(k0: float, objective: Objective | None, limits: JointLimits | None):
    return NullSpace(objective=objective, k0=k0, limits=limits)


def _gj(k0: float, objective: Objective | None, limits: JointLimits | None):
    return GeneralizedJacobian(limits=limits)


def _gj_nullspace(k0: float, objective: Objective | None, limits: JointLimits | None):
    return GeneralizedJacobian(objective=objective, k0=k0, limits=limits)


_Factory = Callable[[float, "Objective | None", "JointLimits | None"], IKController]

#: Controller factories by name: ``pseudoinverse`` (eq. 9), ``nullspace`` (eq. 10-11),
#: ``generalized-jacobian`` and ``generalized-jacobian-nullspace``
#: (:mod:`pinuam.control.generalized`).
CONTROLLERS: Mapping[str, _Factory] = MappingProxyType(
    {
        "pseudoinverse": _pseudoinverse,
        "nullspace": _nullspace,
        "generalized-jacobian": _gj,
        "generalized-jacobian-nullspace": _gj_nullspace,
    }
)

#: Names of the controllers that take a secondary objective and its weight ``k0``.
USES_OBJECTIVE = frozenset({"nullspace", "generalized-jacobian-nullspace"})

#: Other spellings accepted by :func:`make_controller`.
ALIASES: Mapping[str, str] = MappingProxyType(
    {
        "pinv": "pseudoinverse",
        "null-space": "nullspace",
        "optimized": "nullspace",
        "non-optimized": "pseudoinverse",
        "gj": "generalized-jacobian",
        "generalized": "generalized-jacobian",
        "gj-nullspace": "generalized-jacobian-nullspace",
        "generalized-nullspace": "generalized-jacobian-nullspace",
    }
)


def canonical_controller(name: object) -> str:
    """The registry name of a controller spelling, e.g. ``"Null_Space"`` → ``"nullspace"``.

    Raises:
        ControllerError: unknown name.
    """
    key = normalize_name(name)
    key = ALIASES.get(key, key)
    if key not in CONTROLLERS:
        raise ControllerError(
            f"unknown controller {name!r}; choose one of: {', '.join(CONTROLLERS)}"
        )
    return key


def make_controller(
    name: str | IKController,
    *,
    k0: float = 2e3,
    objective: Objective | None = None,
    limits: JointLimits | None = None,
) -> IKController:
    """Build a controller by name, or return ``name`` if it already is one.

    ``pseudoinverse`` and ``generalized-jacobian`` take no objective (giving one is an
    error); ``nullspace`` and ``generalized-jacobian-nullspace`` use ``objective``
    (default :class:`~pinuam.control.objectives.CogOffset`) with weight ``k0``.

    Raises:
        ControllerError: unknown name, an objective for a controller without one, or
            ``limits`` not a JointLimits.
        ParameterError: negative ``k0``.
    """
    if isinstance(name, IKController):
        return name
    key = canonical_controller(name)
    k0 = require_nonnegative("k0", k0)
    if objective is not None and key not in USES_OBJECTIVE:
        raise ControllerError(
            f"the {key} controller takes no secondary objective; use one of: "
            f"{', '.join(sorted(USES_OBJECTIVE))}"
        )
    return CONTROLLERS[key](k0, objective, limits)
