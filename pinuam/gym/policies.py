"""Reference policies for :class:`~pinuam.gym.env.UAMTrackingEnv`: the paper's controllers."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from ..control.base import IKController
from ..control.ik import NullSpace, Pseudoinverse
from .env import UAMTrackingEnv

__all__ = [
    "Policy",
    "controller_policy",
    "nullspace_policy",
    "pseudoinverse_policy",
    "random_policy",
]

Policy = Callable[[np.ndarray], np.ndarray]


def controller_policy(env: UAMTrackingEnv, ctrl: IKController, ee_gain: float = 20.0) -> Policy:
    """An IK controller as a policy: eq. 17 with EE feedback ``ee_gain`` [1/s], then the IK.

    The policy reads the env's state (the observation it is called with is the same
    state); ``ctrl.reset`` is called on the first call after each env reset.
    """
    last_k = [-1]

    def policy(obs: np.ndarray) -> np.ndarray:  # noqa: ARG001 (the env's state is read)
        run = env.run
        kin = run.kin
        if run.k == 0 and last_k[0] != 0:
            ctrl.reset(kin)
        last_k[0] = run.k
        p_des, v_des = run.W_p_des[run.k], run.W_v_des[min(run.k + 1, run.n_steps)]
        W_v = v_des + ee_gain * (p_des - run.W_p_EE)
        B_v = kin.W_R_B.T @ W_v - kin.B_J_full[:3, :6] @ run.v[:6]
        qd = ctrl.joint_velocity(kin, B_v[kin.task_rows])
        return np.clip(qd, -env.qd_max, env.qd_max).astype(np.float32)

    return policy


def nullspace_policy(env: UAMTrackingEnv, k0: float = 2e3, ee_gain: float = 20.0) -> Policy:
    """The paper's null-space controller (eq. 10-11, CoG objective) as a policy."""
    return controller_policy(env, NullSpace(k0=k0), ee_gain)


def pseudoinverse_policy(env: UAMTrackingEnv, ee_gain: float = 20.0) -> Policy:
    """The paper's pseudoinverse controller (eq. 9) as a policy."""
    return controller_policy(env, Pseudoinverse(), ee_gain)


def random_policy(env: UAMTrackingEnv, scale: float = 0.1) -> Policy:
    """Uniform random joint rates in ``±scale·qd_max``, from the action space's RNG."""

    def policy(obs: np.ndarray) -> np.ndarray:  # noqa: ARG001
        return (scale * env.action_space.sample()).astype(np.float32)

    return policy
