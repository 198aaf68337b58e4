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

import weakref
from collections.abc import Sequence

import numpy as np

from .errors import ModelError
from .kinematics import BodyKinematics
from .model import UAM
from .robots import RobotSpec, spec_of

__all__ = [
    "DEPTH_FRACTION",
    "LIMIT_MARGIN",
    "MIN_INVERSE_CONDITION",
    "TASK_CENTRE_ABOVE_START",
    "balanced_posture",
    "default_task_axes",
    "generic_seed",
    "paper_posture",
    "solve_posture",
]

#: Depth of the task centre below joint 1 as a fraction of the stretched reach.
DEPTH_FRACTION = 0.6
#: Height of the task centre above the EE start [m] (radius of the paper's circle).
TASK_CENTRE_ABOVE_START = 0.07


def solve_posture(
    uam: UAM,
    q_seed: np.ndarray | Sequence[float],
    *,
    B_p_EE: np.ndarray | None = None,
    ee_axes: Sequence[int] = (0, 2),
    cog_axes: Sequence[int] = (0,),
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
    body = BodyKinematics(uam)
    q = np.array(q_seed, dtype=float)
    for _ in range(max_iter):
        f = body.frame(q)
        p_ee, J_ee, p_g, J_g = f.B_r_EE, f.B_J_full[:3, 6:], f.B_p_G, f.B_J_G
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


_PAPER_POSTURES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def paper_posture(uam: UAM) -> np.ndarray:
    """Initial joint angles of the paper's runs for a generated planar UAM (see module doc).

    Solved once per model (a copy is returned): every run of a scan starts from it.
    """
    q = _PAPER_POSTURES.get(uam)
    if q is None:
        q = _PAPER_POSTURES[uam] = _paper_posture(uam)
    return q.copy()


def _paper_posture(uam: UAM) -> np.ndarray:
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


#: Smallest ``sigma_min / sigma_max`` of the task Jacobian accepted at an initial posture.
MIN_INVERSE_CONDITION = 0.05
#: Margin kept from the joint limits by an initial posture [rad].
LIMIT_MARGIN = 0.05


def generic_seed(uam: UAM) -> np.ndarray:
    """Bent seed for an arm we know nothing about [rad].

    A third of the way to the upper limit (pi where unlimited), alternating in sign from
    joint to joint.
    """
    up = np.where(np.isfinite(uam.q_upper), uam.q_upper, np.pi)
    return np.array([(up[i] / 3) * (1 if i % 2 == 0 else -1) for i in range(uam.n_dof)])


def default_task_axes(uam: UAM) -> tuple[int, ...]:
    """The EE position axes ``uam`` tracks by default.

    Its robot spec's, else (x, z) for a planar UAM or an arm of fewer than 3 joints, else
    (x, y, z).
    """
    spec = spec_of(uam)
    if spec is not None:
        return tuple(spec.task_axes)
    return (0, 2) if uam.is_planar or uam.n_dof < 3 else (0, 1, 2)


def _within_limits(uam: UAM, q: np.ndarray, margin: float) -> bool:
    """Whether ``q`` [rad] keeps ``margin`` [rad] from every joint limit."""
    return bool(np.all(q >= uam.q_lower + margin) and np.all(q <= uam.q_upper - margin))


def balanced_posture(
    uam: UAM,
    q_seed: np.ndarray | Sequence[float] | None = None,
    *,
    cog_axes: Sequence[int] | None = None,
    task_axes: Sequence[int] | None = None,
) -> np.ndarray:
    """Initial joint angles of an arm we did not design: CoGs aligned, non-singular.

    The paper's rule (Section 4.1: arm CoG under the UAV CoG, non-singular posture,
    hover equilibrium) applied to any URDF:

    1. the seed is ``q_seed``, else the robot's :attr:`RobotSpec.q_seed
       <pinuam.robots.RobotSpec>` (a bent, non-singular posture with the EE well
       below the UAV body, chosen per robot: see ``docs/controllers.md``), else
       :func:`generic_seed`;
    2. the minimum-norm Newton correction of :func:`solve_posture` puts the arm CoG
       on the UAV CoG's vertical, ``B_p_G[a] = 0`` (eq. 14), on the axes ``cog_axes``
       (default: the robot's :attr:`RobotSpec.cog_axes`, else x for a planar UAM and
       x, y otherwise);
    3. an axis the arm cannot reach within its joint limits (keeping
       :data:`LIMIT_MARGIN`) is dropped: by default y when the x, y solve fails. Such an
       offset is the arm's *mounting offset* — for the hextilt, y_G = 7.9 mm, which its
       wrist joint reduces to 0.5 mm only at its 1.67 rad limit, i.e. not at all in
       practice. A least-squares minimum of ``x_G^2 + y_G^2`` would instead park that
       joint on its limit with a sideways wrist; we keep the reachable condition exact
       (x_G = 0: no pitch moment, the paper's objective at its optimum, so the
       null-space term starts at zero) and leave the mounting offset to the hover
       controller;
    4. the result must lie within the joint limits and be non-singular for the task
       (``sigma_min / sigma_max`` of the task Jacobian at least
       :data:`MIN_INVERSE_CONDITION`).

    Args:
        uam: The model.
        q_seed: Seed joint angles (n) [rad].
        cog_axes: Body axes of the CoG condition, a subset of (0, 1).
        task_axes: Axes of the non-singularity check (default :func:`default_task_axes`).

    Returns:
        The joint angles (n) [rad].

    Raises:
        ModelError: no posture satisfies the rule (give ``q0`` explicitly).
    """
    n = uam.n_dof
    spec = spec_of(uam)
    seed = _posture_seed(uam, spec, q_seed)
    explicit = cog_axes is not None or spec is not None
    if cog_axes is None:
        cog_axes = tuple(spec.cog_axes) if spec is not None else ((0,) if uam.is_planar else (0, 1))
    axes_cog = tuple(int(a) for a in cog_axes)
    if n < len(axes_cog):
        return seed.copy()
    candidates = [axes_cog]
    if not explicit and len(axes_cog) > 1:
        candidates.append((axes_cog[0],))  # y unreachable: x only (docstring, step 3)
    q = _aligned_posture(uam, seed, candidates)
    _check_non_singular(uam, q, task_axes)
    return q


def _posture_seed(
    uam: UAM, spec: RobotSpec | None, q_seed: np.ndarray | Sequence[float] | None
) -> np.ndarray:
    """The seed [rad]: ``q_seed``, else the robot spec's, else :func:`generic_seed`.

    Raises:
        ModelError: the seed does not hold one angle per joint.
    """
    n = uam.n_dof
    if q_seed is None:
        q_seed = spec.q_seed if spec is not None and spec.q_seed is not None else None
    seed = generic_seed(uam) if q_seed is None else np.asarray(q_seed, dtype=float)
    if seed.shape != (n,):
        raise ModelError(f"{uam.name}: the posture seed needs {n} joint angles, got {seed.size}")
    return seed


def _aligned_posture(uam: UAM, q_seed: np.ndarray, candidates: list[tuple[int, ...]]) -> np.ndarray:
    """The first posture within the limits with the CoG aligned on one of ``candidates``.

    Raises:
        ModelError: no candidate gives one (the last failure, one line).
    """
    errors = []
    for axes in candidates:
        try:
            qc = solve_posture(uam, q_seed, cog_axes=axes)
        except ModelError as exc:
            errors.append(str(exc))
            continue
        if _within_limits(uam, qc, LIMIT_MARGIN):
            return qc
        errors.append(
            f"{uam.name}: the posture with the CoG aligned on axes {axes} leaves the joint limits"
        )
    raise ModelError(f"{errors[-1]}; give q0 (or a q_seed) explicitly")


def _check_non_singular(uam: UAM, q: np.ndarray, task_axes: Sequence[int] | None) -> None:
    """Check that ``q`` [rad] is well conditioned for the task axes.

    Raises:
        ModelError: ``sigma_min / sigma_max`` of the task Jacobian is below
            :data:`MIN_INVERSE_CONDITION`.
    """
    n = uam.n_dof
    axes = list(task_axes) if task_axes is not None else list(default_task_axes(uam))
    if n >= len(axes):
        J_ee = BodyKinematics(uam).frame(q).B_J_full[:3, 6:]
        sv = np.linalg.svd(J_ee[axes], compute_uv=False)
        if not sv[-1] >= MIN_INVERSE_CONDITION * sv[0]:
            raise ModelError(
                f"{uam.name}: the balanced posture {np.round(q, 3).tolist()} rad is nearly "
                f"singular for the task axes {tuple(axes)} (sigma_min/sigma_max = "
                f"{sv[-1] / sv[0]:.3g}); give q0 (or a q_seed) explicitly"
            )
