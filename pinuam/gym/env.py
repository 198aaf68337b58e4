r"""A Gymnasium 1.x environment: a UAM tracking an EE path under its hover PID.

* **observation** (float32): the Pinocchio state ``q`` (7 + n), ``v`` (6 + n; the base
  twist LOCAL in B), the EE position in W (3), the target EE position and velocity in W
  (3 + 3), and the time left in the episode [s];
* **action**: joint-rate commands (n) [rad/s], clipped to ``±qd_max``, held for
  ``frame_skip`` plant steps of the paper plant (prescribed joint rates, base by eq. 16,
  the trimmed Table 3 hover PID);
* **reward** per env step: ``-dt_env (w_ee |e_EE|² + w_base |W_p_B - W_p_B0|² +
  w_tilt tilt²)`` — tracking minus base disturbance;
* **termination**: tilt beyond ``max_tilt``, EE error beyond ``max_ee_error`` or a
  non-finite state (reward ``-fail_penalty``); **truncation** at the trajectory's end.

``reset(seed=..., options={"trajectory": ..., "q0": ...})`` starts at hover, with the
joint angles perturbed by ``init_noise`` [rad] (uniform, from the env's seeded RNG).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..errors import ParameterError
from ..model import UAM
from ..trajectories import Trajectory
from .core import SteppedRun

__all__ = ["UAMTrackingEnv", "make_uam"]


def make_uam(robot: str | int | UAM) -> UAM:
    """A UAM from ``4`` / ``"planar-4"`` (the paper's arm), a robot name, or a :class:`UAM`."""
    if isinstance(robot, UAM):
        return robot
    if isinstance(robot, int) or str(robot).isdigit():
        return UAM.planar(int(robot))
    name = str(robot)
    if name.startswith("planar-"):
        return UAM.planar(int(name.split("-", 1)[1].removesuffix("dof")))
    return UAM.from_example_robot_data(name)


class UAMTrackingEnv(gym.Env):
    """A UAM whose arm tracks an EE path by joint-rate commands (module docstring).

    Args:
        robot: ``4`` / ``"planar-4"``, an example-robot-data name, or a :class:`UAM`.
        trajectory: A trajectory name or :class:`~pinuam.trajectories.Trajectory`.
        frame_skip: Plant steps per env step.
        t_max: Episode cap [s] (default the trajectory's end).
        qd_max: Action bound [rad/s].
        init_noise: Half-width of the initial joint-angle perturbation [rad].
        w_ee: Weight of the squared EE error [1/(m² s)].
        w_base: Weight of the squared base displacement [1/(m² s)].
        w_tilt: Weight of the squared tilt [1/(rad² s)].
        max_tilt: Tilt that ends the episode [rad].
        max_ee_error: EE error that ends the episode [m].
        fail_penalty: Reward of the step that ends an episode early.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        robot: str | int | UAM = 4,
        trajectory: str | Trajectory = "horizontal-line",
        *,
        frame_skip: int = 5,
        t_max: float | None = None,
        qd_max: float = 2.0,
        init_noise: float = 0.0,
        w_ee: float = 1e4,
        w_base: float = 1e3,
        w_tilt: float = 1e2,
        max_tilt: float = 0.5,
        max_ee_error: float = 0.1,
        fail_penalty: float = 100.0,
    ) -> None:
        if int(frame_skip) < 1:
            raise ParameterError(f"frame_skip must be >= 1, got {frame_skip!r}")
        self.uam = make_uam(robot)
        self.frame_skip, self.t_max = int(frame_skip), t_max
        self.qd_max, self.init_noise = float(qd_max), float(init_noise)
        self.weights = (float(w_ee), float(w_base), float(w_tilt))
        self.max_tilt, self.max_ee_error = float(max_tilt), float(max_ee_error)
        self.fail_penalty = float(fail_penalty)
        self.run = SteppedRun(self.uam, trajectory, t_max=t_max)
        n, nq, nv = self.uam.n_dof, self.uam.model.nq, self.uam.model.nv
        self.action_space = spaces.Box(-self.qd_max, self.qd_max, (n,), dtype=np.float32)
        self._obs_size = nq + nv + 10
        self.observation_space = spaces.Box(-np.inf, np.inf, (self._obs_size,), dtype=np.float32)

    @property
    def env_dt(self) -> float:
        """Time per env step [s]."""
        return self.run.dt * self.frame_skip

    def _target(self) -> tuple[np.ndarray, np.ndarray]:
        k = self.run.k
        return self.run.W_p_des[k], self.run.W_v_des[k]

    def _obs(self) -> np.ndarray:
        r = self.run
        p, vd = self._target()
        left = (r.n_steps - r.k) * r.dt
        return np.concatenate([r.q, r.v, r.W_p_EE, p, vd, [left]]).astype(np.float32)

    def _info(self) -> dict[str, Any]:
        r = self.run
        p, _ = self._target()
        return {
            "t": r.k * r.dt,
            "ee_error_m": float(np.linalg.norm(r.W_p_EE - p)),
            "base_translation_m": float(np.linalg.norm(r.q[:2])),
            "tilt_rad": r.tilt,
        }

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Hover at the start of the path (options: ``trajectory``, ``q0``)."""
        super().reset(seed=seed)
        options = options or {}
        if "trajectory" in options:
            self.run = SteppedRun(self.uam, options["trajectory"], t_max=self.t_max)
        q_arm = np.asarray(options.get("q0", self.run.q_arm0), dtype=float)
        if self.init_noise:
            q_arm = q_arm + self.np_random.uniform(-self.init_noise, self.init_noise, q_arm.shape)
        self.run.reset(q_arm)
        return self._obs(), self._info()

    def _action(self, action: np.ndarray) -> np.ndarray:
        """``action`` as float joint rates of the action space's shape ``(n,)``."""
        shape = (self.uam.n_dof,)  # the action space's
        try:
            qd = np.asarray(action, dtype=float)
        except (TypeError, ValueError):
            raise ParameterError(
                f"action must be {shape[0]} joint rates [rad/s], shape {shape}; "
                f"got {type(action).__name__}"
            ) from None
        if qd.shape != shape:
            raise ParameterError(
                f"action must have shape {shape} (one joint rate per arm joint [rad/s]), "
                f"got shape {qd.shape}"
            )
        return qd

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the joint rates ``action`` for ``frame_skip`` plant steps.

        Raises:
            ParameterError: ``action`` is not ``n`` numbers (one joint rate per arm
                joint [rad/s], the shape of :attr:`action_space`).
        """
        qd = np.clip(self._action(action), -self.qd_max, self.qd_max)
        taken = self.run.advance(qd, self.frame_skip)
        info = self._info()
        w_ee, w_base, w_tilt = self.weights
        finite = bool(np.all(np.isfinite(self.run.q)))
        failed = not finite or self.run.failed or info["tilt_rad"] > self.max_tilt
        failed = failed or info["ee_error_m"] > self.max_ee_error
        cost = w_ee * info["ee_error_m"] ** 2 + w_base * info["base_translation_m"] ** 2
        cost += w_tilt * info["tilt_rad"] ** 2
        reward = -self.fail_penalty if failed else -cost * taken * self.run.dt
        truncated = not failed and self.run.k >= self.run.n_steps
        obs = self._obs() if finite else np.zeros(self._obs_size, np.float32)
        return obs, float(reward), failed, truncated, info
