"""Initial postures: arm CoG under the UAV CoG, EE at the trajectory start, non-singular.

The paper (Section 4.1) starts every run in hover with "the base and
manipulator CoGs aligned and the manipulator in a non-singular configuration",
the 3 and 4 DOF arms at different EE heights, but gives no angles. Our choice
for the generated planar arms (documented in ``docs/reproduction.md``):

* the EE starts on the vertical through joint 1 (``x = x0`` in B). The centre of
  the region the paper's trajectories sweep (the circle's centre,
  :data:`TASK_CENTRE_ABOVE_START` = 0.07 m above the start; the lines stay within
  ±0.02 m of the start height) is put at :data:`DEPTH_FRACTION` = 0.6 of the
  stretched reach below joint 1 — the depth at which the smallest singular value
  of the 2xn task Jacobian is largest for both arms. The EE therefore starts
  0.304 m (3 DOF) and 0.382 m (4 DOF) below joint 1;
* ``x_G,man = 0`` (eq. 14), which makes the start a hover equilibrium;
* among the solutions, the one a damped Newton iteration reaches from a zig-zag
  seed ``(+s, -2s, +2s, -2s, ...)`` (a bent, non-singular "accordion").

For 3 DOF the three equations fix the posture (locally); for 4 DOF the
remaining freedom is resolved by the minimum-norm Newton step from the seed.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .errors import ModelError
from .model import UAM

#: Depth of the task centre below joint 1 as a fraction of the stretched reach.
DEPTH_FRACTION = 0.6
#: Height of the task centre above the EE start [m] (radius of the paper's circle).
TASK_CENTRE_ABOVE_START = 0.07


def _body_kinematics(uam: UAM, data, q_arm):
    """EE position and arm CoG in B, with their Jacobians (base at the identity)."""
    q = pin.neutral(uam.model)
    q[7:] = q_arm
    J = pin.computeFrameJacobian(uam.model, data, q, uam.ee_frame_id, pin.LOCAL_WORLD_ALIGNED)
    p_ee = data.oMf[uam.ee_frame_id].translation.copy()
    Jg = pin.jacobianSubtreeCenterOfMass(uam.model, data, q, uam.arm_root_joint)
    p_g = data.com[uam.arm_root_joint] - uam.B_p_CoGbase
    return p_ee, J[:3, 6:].copy(), p_g, Jg[:, 6:].copy()


def solve_posture(
    uam: UAM,
    q_seed,
    *,
    B_p_EE: np.ndarray | None = None,
    ee_axes=(0, 2),
    cog_axes=(0,),
    tol: float = 1e-12,
    max_iter: int = 200,
) -> np.ndarray:
    """Joint angles near ``q_seed`` with the arm CoG on the UAV CoG's vertical, EE optional.

    Solves ``p_G[cog_axes] = 0`` and, when ``B_p_EE`` is given,
    ``p_EE[ee_axes] = B_p_EE[ee_axes]`` (body frame B, relative to the base
    origin) by damped least-squares Newton steps of minimum norm.

    Raises:
        ModelError: no solution found (target out of reach or singular).
    """
    data = uam.model.createData()
    q = np.array(q_seed, dtype=float)
    for _ in range(max_iter):
        p_ee, J_ee, p_g, J_g = _body_kinematics(uam, data, q)
        res = [p_g[list(cog_axes)]]
        jac = [J_g[list(cog_axes)]]
        if B_p_EE is not None:
            res.append(p_ee[list(ee_axes)] - np.asarray(B_p_EE)[list(ee_axes)])
            jac.append(J_ee[list(ee_axes)])
        r = np.concatenate(res)
        A = np.vstack(jac)
        if np.linalg.norm(r) < tol:
            break
        lam = 1e-9
        dq = -A.T @ np.linalg.solve(A @ A.T + lam * np.eye(len(r)), r)
        step = np.linalg.norm(dq)
        if step > 0.3:
            dq *= 0.3 / step
        q = q + dq
    else:
        raise ModelError(
            f"{uam.name}: no initial posture found (residual {np.linalg.norm(r):.2e}); "
            "the EE start may be out of reach"
        )
    return q


def paper_posture(uam: UAM) -> np.ndarray:
    """Initial joint angles of the paper's runs for a generated planar UAM (see module doc)."""
    if uam.params is None:
        return balanced_posture(uam)
    p = uam.params
    n = uam.n_dof
    depth = DEPTH_FRACTION * p.reach + TASK_CENTRE_ABOVE_START
    target = np.array([p.x0, 0.0, p.z0 - depth])
    s = 0.6 if n == 2 else 0.5
    seed = np.array([s] + [(-2 * s if i % 2 else 2 * s) for i in range(1, n)])
    # 2 DOF: three equations, two unknowns: the EE target only (CoG left where it falls)
    cog_axes = () if n == 2 else (0,)
    q = solve_posture(uam, seed, B_p_EE=target, ee_axes=(0, 2), cog_axes=cog_axes)
    return np.arctan2(np.sin(q), np.cos(q))


def balanced_posture(uam: UAM, q_seed=None) -> np.ndarray:
    """Joint angles near ``q_seed`` with the arm CoG under the UAV CoG (x_G = y_G = 0).

    For robots not designed by us (example-robot-data): the seed defaults to
    mid-range bent joints (a third of the way to the upper limit, alternating
    sign), then the minimum-norm correction puts the CoG on the vertical.
    """
    n = uam.n_dof
    if q_seed is None:
        up = np.where(np.isfinite(uam.q_upper), uam.q_upper, np.pi)
        q_seed = np.array([(up[i] / 3) * (1 if i % 2 == 0 else -1) for i in range(n)])
    axes = (0,) if uam.planar else (0, 1)
    if n < len(axes):
        return np.asarray(q_seed, float)
    return solve_posture(uam, q_seed, cog_axes=axes)
