"""The simulation: options, the plant seam, the step functions, the recorder and the loop.

:func:`simulate` runs one trajectory (Section 3.2) and returns a
:class:`~pinuam.result.Result`. Its parts, each with one job:

* :mod:`~pinuam.sim.options`: :class:`SimOptions` and :class:`StopCriteria`;
* :mod:`~pinuam.sim.setup`: defaults resolved and conflicts refused before any work;
* :mod:`~pinuam.sim.step`: eq. 17 and the stop checks;
* :mod:`~pinuam.sim.plant`: the :class:`Plant` interface and the paper's plant;
* :mod:`~pinuam.sim.recorder`: the rows, turned into the result;
* :mod:`~pinuam.sim.loop`: :func:`simulate`, the orchestrator, and
  :func:`simulate_batch`, many runs in lockstep;
* :mod:`~pinuam.sim.fast`: the compiled loop (the paper's plant in C++), equal to the
  Python loop to 1e-12.
"""

from ..enums import Engine, Eq17Variant, StopReason
from ..errors import JointLimitReached, SingularTask, StopSimulation
from ..kinematics import BodyKinematics, StepKinematics
from .loop import RunSpec, simulate, simulate_batch, simulate_runs
from .options import SimOptions, StopCriteria
from .plant import PaperPlant, Plant
from .setup import default_dt

#: Variants of eq. 17 (for the reproduction study; the default is the paper's equation).
EQ17_VARIANTS = Eq17Variant.values()

__all__ = [
    "EQ17_VARIANTS",
    "BodyKinematics",
    "Engine",
    "Eq17Variant",
    "JointLimitReached",
    "PaperPlant",
    "RunSpec",
    "Plant",
    "SimOptions",
    "SingularTask",
    "StepKinematics",
    "StopCriteria",
    "StopReason",
    "StopSimulation",
    "default_dt",
    "simulate",
    "simulate_batch",
    "simulate_runs",
]
