"""A Gymnasium 1.x environment of a UAM tracking an EE path (``pip install "pinuam[gym]"``).

``gymnasium.make("pinuam/UAMTracking-v0", robot=4, trajectory="circle")`` or
:class:`UAMTrackingEnv` directly; :func:`make_vector_env` for a
``gymnasium.vector.SyncVectorEnv``. Importing this package without Gymnasium raises
:class:`~pinuam.extras.MissingExtra`.
"""

from __future__ import annotations

from typing import Any

from ..extras import require

gym = require("gymnasium")

from .core import SteppedRun  # noqa: E402
from .env import UAMTrackingEnv, make_uam  # noqa: E402
from .policies import (  # noqa: E402
    Policy,
    controller_policy,
    nullspace_policy,
    pseudoinverse_policy,
    random_policy,
)

__all__ = [
    "ENV_ID",
    "Policy",
    "SteppedRun",
    "UAMTrackingEnv",
    "controller_policy",
    "make_uam",
    "make_vector_env",
    "nullspace_policy",
    "pseudoinverse_policy",
    "random_policy",
]

#: The registered Gymnasium id.
ENV_ID = "pinuam/UAMTracking-v0"

if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="pinuam.gym.env:UAMTrackingEnv")


def make_vector_env(num_envs: int, **kwargs: Any) -> Any:
    """``num_envs`` copies of :class:`UAMTrackingEnv` (``kwargs``) in a ``SyncVectorEnv``."""
    return gym.vector.SyncVectorEnv([lambda: UAMTrackingEnv(**kwargs) for _ in range(num_envs)])
