"""What a run says about itself: the one place of :mod:`pinuam.viz` that reads ``Result.meta``.

The matplotlib figures, the meshcat scenes and the ``pinuam view`` / ``pinuam plot`` commands
ask these accessors for a run's robot, controller, trajectory and stages instead of reading
``result.meta`` themselves. Each accessor reads an attribute of a typed ``RunMeta`` when the
result has one and falls back to the keys of the dictionary it is today.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..errors import ControllerError, ModelError
from ..model import UAM
from ..result import Result
from ._common import check_result_matches
from .style import CONTROLLERS

__all__ = [
    "controller_choice",
    "run_caption",
    "run_controller",
    "run_labels",
    "run_robot",
    "run_rotors",
    "run_stages",
    "run_trajectory",
    "run_trajectory_spec",
    "run_uam",
    "run_uams",
]

#: What the drawing functions accept: one result, a list, or a dict ``label -> Result``.
Results = Result | Sequence[Result] | Mapping[str, Result]

_PLANAR_NAME = re.compile(r"^planar-(\d+)dof$")


def _meta(result: Result, key: str, default: Any = None) -> Any:
    """``result.meta.<key>`` (typed meta) or ``result.meta[key]`` (dict meta)."""
    meta = result.meta
    if isinstance(meta, Mapping):
        return meta.get(key, default)
    return getattr(meta, key, default)


def _text(value: Any, default: str) -> str:
    return default if value is None else str(value)


def run_controller(result: Result, default: str = "") -> str:
    """Name of the controller the run used, e.g. ``"nullspace"`` (``default`` if unknown)."""
    return _text(_meta(result, "controller"), default)


def run_trajectory(result: Result, default: str = "") -> str:
    """Name of the run's trajectory, e.g. ``"circle"`` (``default`` if unknown)."""
    return _text(_meta(result, "trajectory"), default)


def run_robot(result: Result, default: str = "") -> str:
    """Name of the run's robot, e.g. ``"planar-4dof"`` (``default`` if unknown)."""
    return _text(_meta(result, "robot"), default)


def run_rotors(result: Result) -> list[tuple[np.ndarray, np.ndarray]]:
    """Position and thrust axis in B of each rotor of a full-plant run, with its thrusts.

    Returns:
        ``[(position_B (3,), axis_B (3,)), ...]`` in the column order of
        ``result.extras["rotor_thrust"]``; ``[]`` when the run recorded no rotor thrusts
        (the paper's plant) or no rotor geometry.
    """
    thrust = result.extras.get("rotor_thrust") if result.extras else None
    spec = _meta(result, "plant_spec") or {}
    rotors = (spec.get("rotors") or {}).get("rotors") or []
    if thrust is None or np.ndim(thrust) != 2 or np.shape(thrust)[1] != len(rotors):
        return []
    out = []
    for rotor in rotors:
        axis = np.asarray(rotor["axis_B"], float)
        out.append((np.asarray(rotor["position_B"], float), axis / np.linalg.norm(axis)))
    return out


def run_caption(result: Result) -> str:
    """``"<robot> · <trajectory>"`` of a run (the parts it records)."""
    parts = [run_robot(result), run_trajectory(result)]
    return " · ".join(p for p in parts if p)


def run_trajectory_spec(result: Result) -> dict:
    """The trajectory's description (:meth:`Trajectory.describe`), ``{}`` if not recorded."""
    return dict(_meta(result, "trajectory_spec") or {})


def run_uam(result: Result) -> UAM:
    """Rebuild the UAM a result was computed with.

    A typed meta's ``model`` spec is built; recorded ``params`` (generated planar UAMs)
    rebuild that exact arm; otherwise ``"planar-<n>dof"`` gives
    :meth:`UAM.planar(n) <pinuam.model.UAM.planar>` with the Table 1 parameters and an
    example-robot-data name gives that robot.

    Raises:
        ModelError: the result names a robot that cannot be rebuilt from its name (a
            custom URDF or custom parameters): pass the UAM explicitly instead.
    """
    spec = _meta(result, "model")
    if spec is not None and hasattr(spec, "build"):
        return spec.build()
    params = _meta(result, "params")
    if params:  # a generated planar UAM records its PaperParams
        from ..params import PaperParams

        return UAM.planar(int(params["n_dof"]), PaperParams(**params))
    name = run_robot(result)
    m = _PLANAR_NAME.match(name)
    if m:
        return UAM.planar(int(m.group(1)))
    from ..robots import ROBOTS

    if name in ROBOTS:
        return UAM.from_example_robot_data(name)
    raise ModelError(
        f"cannot rebuild robot {name!r} of this result from its name; pass the UAM "
        "(CLI: --urdf FILE --ee FRAME)"
    )


def run_uams(runs: Sequence[tuple[str, Result]], uam: UAM | None = None) -> list[UAM]:
    """The UAM of each labelled run, checked against it (rebuilt once per robot).

    Args:
        runs: ``(label, result)`` pairs, as :func:`run_labels` returns them.
        uam: The UAM of every run; default :func:`run_uam` of each.

    Raises:
        ModelError: a result does not fit its UAM, or its robot cannot be rebuilt.
    """
    cache: dict[str, UAM] = {}
    out = []
    for _, r in runs:
        if uam is None:
            key = repr(_meta(r, "model")) + run_robot(r) + repr(_meta(r, "params"))
            if key not in cache:
                cache[key] = run_uam(r)
            u = cache[key]
        else:
            u = uam
        check_result_matches(u, r)
        out.append(u)
    return out


def _stage_edges(spec: dict, t0: float, t1: float) -> list[float]:
    """Stage boundaries [s] from a trajectory description (one stage if it has none)."""
    if spec.get("stages_s"):
        return [float(e) for e in np.concatenate([[0.0], np.cumsum(spec["stages_s"])])]
    if isinstance(spec.get("stages"), int) and spec.get("duration_s"):
        k = int(spec["stages"])
        return [float(e) for e in np.linspace(0.0, float(spec["duration_s"]), k + 1)]
    return [t0, t1]


def run_stages(result: Result) -> list[tuple[float, float]]:
    """Start and end times [s] of the trajectory stages (Table 2 stages, circle arcs).

    Read from the typed meta's ``stages`` when recorded, else from the trajectory's
    description; one stage spanning the run when the trajectory has no stages. Stages are
    clipped to the simulated time (early stops).
    """
    t0, t1 = float(result.t[0]), float(result.t[-1])
    stages = _meta(result, "stages")
    if not stages:
        edges = _stage_edges(run_trajectory_spec(result), t0, t1)
        stages = list(zip(edges[:-1], edges[1:], strict=True))
    out = []
    for a, b in stages:
        a, b = max(float(a), t0), min(float(b), t1)
        if b > a:
            out.append((a, b))
    return out or [(t0, t1)]


def run_labels(results: Results) -> list[tuple[str, Result]]:
    """Normalise one result, a sequence of results or a mapping ``label -> result``.

    Labels default to the run's controller (:func:`run_controller`, ``"run"`` if unknown),
    made unique with a suffix.

    Raises:
        ValueError: no result given, or an item is not a :class:`Result`.
    """
    if isinstance(results, Result):
        items: list[tuple[str | None, Any]] = [(None, results)]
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
        base = label or run_controller(r, "run")
        name, i = base, 2
        while name in seen:
            name, i = f"{base}-{i}", i + 1
        seen.add(name)
        out.append((name, r))
    return out


def controller_choice(name: str) -> tuple[str, ...]:
    """``"both"`` → both controllers of the paper, else the one named.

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
