"""Optimal control of the UAM with Crocoddyl (the ``ocp`` extra: ``pip install "pinuam[ocp]"``).

:func:`redundancy_bound`: the UAV keeps its hover PID under the paper plant and only the
arm's motion is optimised (``pinuam optimal --problem redundancy``, ``docs/optimal.md``).
:func:`whole_body_optimum`: rotor thrusts and joint torques decided within their limits
(``--problem whole-body``). :class:`MPCController`: a receding-horizon redundancy
controller for :func:`pinuam.simulate`.

Importing this package without Crocoddyl, or with a Crocoddyl that computes with another
Pinocchio than the one that runs (:func:`~pinuam.extras.crocoddyl_status`), raises
:class:`~pinuam.extras.MissingExtra`.
"""

from __future__ import annotations

from ..extras import require_crocoddyl

require_crocoddyl()  # installed, and computing with the Pinocchio that runs here

from .mpc import MPCController  # noqa: E402
from .planar import PlanarPaperStep, planar_state, state_from_result  # noqa: E402
from .redundancy import (  # noqa: E402
    OCPRun,
    RedundancyActionModel,
    RedundancyWeights,
    SolverSettings,
    redundancy_bound,
    redundancy_problem,
)
from .tracking import PlanTracking  # noqa: E402
from .whole_body import (  # noqa: E402
    WholeBodyOCP,
    WholeBodyRun,
    WholeBodySettings,
    WholeBodyWeights,
    thrusters,
    whole_body_optimum,
    whole_body_problem,
)

__all__ = [
    "MPCController",
    "OCPRun",
    "PlanTracking",
    "PlanarPaperStep",
    "RedundancyActionModel",
    "RedundancyWeights",
    "SolverSettings",
    "WholeBodyOCP",
    "WholeBodyRun",
    "WholeBodySettings",
    "WholeBodyWeights",
    "planar_state",
    "redundancy_bound",
    "redundancy_problem",
    "state_from_result",
    "thrusters",
    "whole_body_optimum",
    "whole_body_problem",
]
