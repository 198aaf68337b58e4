"""Optimal control of the UAM with Crocoddyl (the ``ocp`` extra: ``pip install "pinuam[ocp]"``).

:func:`redundancy_plan`: the UAV keeps its hover PID under the paper plant and only the
arm's motion is optimised; the best plan FDDP finds, a local optimum (``pinuam optimal
--problem redundancy``, ``docs/optimal.md``; ``redundancy_bound`` is its deprecated name).
:func:`whole_body_optimum`: rotor thrusts and joint torques decided within their limits
(``--problem whole-body``), on Crocoddyl's multibody models. :class:`MPCController`: a
receding-horizon redundancy controller for :func:`pinuam.simulate`;
:class:`WholeBodyMPC`: the whole-body problem re-solved at 100 Hz on the full plant.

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
    redundancy_plan,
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
from .whole_body_mpc import WholeBodyMPC  # noqa: E402

__all__ = [
    "MPCController",
    "OCPRun",
    "PlanTracking",
    "PlanarPaperStep",
    "RedundancyActionModel",
    "RedundancyWeights",
    "SolverSettings",
    "WholeBodyMPC",
    "WholeBodyOCP",
    "WholeBodyRun",
    "WholeBodySettings",
    "WholeBodyWeights",
    "planar_state",
    "redundancy_bound",
    "redundancy_plan",
    "redundancy_problem",
    "state_from_result",
    "thrusters",
    "whole_body_optimum",
    "whole_body_problem",
]
