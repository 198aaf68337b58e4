"""Geometry shared by the meshcat views and the matplotlib figures (numpy and Pinocchio only).

Everything here is in the inertial frame W (z up) in metres unless stated otherwise. What a
run says about itself (robot, controller, stages) is :mod:`pinuam.viz.runs`'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ModelError
from ..model import UAM
from ..result import Result

__all__ = [
    "ArmPoints",
    "arm_points",
    "check_result_matches",
    "configuration",
    "ghost_indices",
]


def check_result_matches(uam: UAM, result: Result, tol: float = 1e-4) -> None:
    """Raise :class:`ModelError` unless ``result`` was computed with ``uam``'s kinematics.

    Checks the number of arm joints, then that the forward kinematics of the first and
    last rows put the EE where the result recorded it (within ``tol`` m): a planar UAM
    with custom :class:`~pinuam.params.PaperParams` has the same name as Table 1's.
    """
    n = result.q.shape[1] if result.q.ndim == 2 else 0
    if n != uam.n_dof:
        raise ModelError(
            f"result has {n} joint angles per row but {uam.name} has {uam.n_dof} arm joints"
        )
    data = uam.model.createData()
    for k in (0, len(result.t) - 1):
        pin.framesForwardKinematics(uam.model, data, configuration(result, k))
        err = float(np.linalg.norm(data.oMf[uam.ee_frame_id].translation - result.W_p_EE[k]))
        if not err <= tol:
            raise ModelError(
                f"result does not fit {uam.name}: its EE is {err * 1e3:.1f} mm from the model's "
                f"at t = {result.t[k]:.2f} s (other link lengths?); pass the UAM it was run with"
            )


def configuration(result: Result, k: int) -> np.ndarray:
    """Full Pinocchio configuration ``[W_p_B, quat xyzw, q_arm]`` of row ``k``."""
    return np.concatenate([result.W_p_B[k], result.W_quat_B[k], result.q[k]])


def ghost_indices(result: Result, n: int) -> np.ndarray:
    """Rows of ``n`` instants evenly spaced in time from the start, the final row excluded.

    The instants are ``t_0 + i (t_end - t_0) / n`` for ``i = 0..n-1``; with the solid final
    pose at ``t_end`` they make ``n + 1`` evenly spaced poses.

    Raises:
        ValueError: ``n`` is negative.
    """
    if int(n) != n or n < 0:
        raise ValueError(f"number of ghosts must be a non-negative integer, got {n!r}")
    t = np.asarray(result.t, float)
    if n == 0 or t.size < 2:
        return np.zeros(0, dtype=int)
    times = t[0] + (t[-1] - t[0]) * np.arange(int(n)) / int(n)
    return np.unique(np.clip(np.searchsorted(t, times - 1e-12), 0, t.size - 1))


@dataclass(frozen=True)
class ArmPoints:
    """The points the paper draws for one configuration, in W [m].

    Attributes:
        uav_cog: UAV (base body) CoG (3,).
        joints: Arm joint origins, base to tip (n, 3).
        link_cogs: CoG of each arm link (n, 3).
        ee: End-effector frame origin (3,).
    """

    uav_cog: np.ndarray
    joints: np.ndarray
    link_cogs: np.ndarray
    ee: np.ndarray

    @property
    def chain(self) -> np.ndarray:
        """Polyline joint 1 → ... → joint n → EE (n + 1, 3): the links drawn as lines."""
        return np.vstack([self.joints, self.ee[None, :]])


def arm_points(uam: UAM, q: np.ndarray, data: pin.Data | None = None) -> ArmPoints:
    """UAV CoG, joints, link CoGs and EE of configuration ``q`` (size ``nq``) in W."""
    model = uam.model
    data = data if data is not None else model.createData()
    pin.forwardKinematics(model, data, np.asarray(q, float))
    pin.updateFramePlacement(model, data, uam.ee_frame_id)
    base = data.oMi[UAM.BASE_JOINT_ID]
    uav_cog = base.act(np.asarray(model.inertias[UAM.BASE_JOINT_ID].lever, float))
    joints = np.array([data.oMi[j].translation for j in uam.arm_joint_ids])
    cogs = np.array(
        [data.oMi[j].act(np.asarray(model.inertias[j].lever, float)) for j in uam.arm_joint_ids]
    )
    ee = np.array(data.oMf[uam.ee_frame_id].translation)
    return ArmPoints(np.array(uav_cog), joints, cogs, ee)
