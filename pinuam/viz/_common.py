"""Helpers shared by the meshcat views and the matplotlib figures (numpy and Pinocchio only).

Everything here is in the inertial frame W (z up) in metres unless stated otherwise.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import ControllerError, ModelError
from ..model import UAM
from ..result import Result

#: The two IK controllers of the paper, in the paper's column order (left, right).
CONTROLLERS = ("pseudoinverse", "nullspace")

#: Long labels of the controllers, as the paper's captions name them.
CONTROLLER_LABELS = {
    "pseudoinverse": "minimum joint velocities (eq. 9)",
    "nullspace": "gradient projection (eq. 10-15)",
}

#: What the drawing functions accept: one result, a list, or a dict ``label -> Result``.
Results = Result | Sequence[Result] | Mapping[str, Result]

_PLANAR_NAME = re.compile(r"^planar-(\d+)dof$")


def controller_choice(name: str) -> tuple[str, ...]:
    """``"both"`` → both controllers, else the one named.

    Raises:
        ControllerError: ``name`` is not ``pseudoinverse``, ``nullspace`` or ``both``.
    """
    key = str(name).strip().lower()
    if key == "both":
        return CONTROLLERS
    if key not in CONTROLLERS:
        raise ControllerError(
            f"unknown controller {name!r}; choose one of: {', '.join(CONTROLLERS)}, both"
        )
    return (key,)


def uam_for_result(result: Result) -> UAM:
    """Rebuild the UAM a result was computed with, from ``result.meta['robot']``.

    Recorded ``meta['params']`` (generated planar UAMs) rebuild that exact arm;
    otherwise ``"planar-<n>dof"`` gives :meth:`UAM.planar(n) <pinuam.model.UAM.planar>` with
    the Table 1 parameters and an example-robot-data name gives that robot.

    Raises:
        ModelError: the result names a robot that cannot be rebuilt from its name (a
            custom URDF or custom parameters): pass the UAM explicitly instead.
    """
    from ..robots import ROBOTS

    name = str(result.meta.get("robot", ""))
    params = result.meta.get("params")
    if params:  # a generated planar UAM records its PaperParams
        from ..params import PaperParams

        return UAM.planar(int(params["n_dof"]), PaperParams(**params))
    m = _PLANAR_NAME.match(name)
    if m:
        return UAM.planar(int(m.group(1)))
    if name in ROBOTS:
        return UAM.from_example_robot_data(name)
    raise ModelError(
        f"cannot rebuild robot {name!r} of this result from its name; pass the UAM "
        "(CLI: --urdf FILE --ee FRAME)"
    )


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


def label_results(results: Results) -> list[tuple[str, Result]]:
    """Normalise one result, a sequence of results or a mapping ``label -> result``.

    Labels default to ``result.meta['controller']`` (made unique with a suffix).

    Raises:
        ValueError: no result given, or an item is not a :class:`Result`.
    """
    if isinstance(results, Result):
        items = [(None, results)]
    elif isinstance(results, Mapping):
        items = [(str(k), v) for k, v in results.items()]
    elif isinstance(results, Sequence) and not isinstance(results, str | bytes):
        items = [(None, r) for r in results]
    else:
        raise ValueError(f"expected a Result, a list or a dict of results, got {type(results)}")
    if not items:
        raise ValueError("no result to draw")
    out: list[tuple[str, Result]] = []
    seen: set[str] = set()
    for label, r in items:
        if not isinstance(r, Result):
            raise ValueError(f"expected a pinuam Result, got {type(r).__name__}")
        base = label or str(r.meta.get("controller", "run"))
        name, i = base, 2
        while name in seen:
            name, i = f"{base}-{i}", i + 1
        seen.add(name)
        out.append((name, r))
    return out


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


def stage_bounds(result: Result) -> list[tuple[float, float]]:
    """Start and end times [s] of the trajectory stages (Table 2 stages, circle arcs).

    Read from ``result.meta['trajectory_spec']``; one stage spanning the run when the
    trajectory has no stages. Stages are clipped to the simulated time (early stops).
    """
    spec = result.meta.get("trajectory_spec") or {}
    t0, t1 = float(result.t[0]), float(result.t[-1])
    edges: list[float]
    if spec.get("stages_s"):
        edges = list(np.concatenate([[0.0], np.cumsum(spec["stages_s"])]))
    elif isinstance(spec.get("stages"), int) and spec.get("duration_s"):
        k = int(spec["stages"])
        edges = list(np.linspace(0.0, float(spec["duration_s"]), k + 1))
    else:
        edges = [t0, t1]
    out = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        a, b = max(a, t0), min(b, t1)
        if b > a:
            out.append((a, b))
    return out or [(t0, t1)]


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
