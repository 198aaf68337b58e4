"""Rotor thrusts of full-plant runs drawn as arrows on the rotors.

A run of the full plant (``pinuam.simulate(..., plant="full")``) records each rotor's thrust
per row (``extras["rotor_thrust"]``) and the rotors' positions and axes in B
(:func:`~pinuam.viz.runs.run_rotors`); each drawn pose gets one arrow per rotor, from the
rotor along its thrust axis, its length proportional to the thrust: a quarter of the arm's
reach at the hover thrust ``m g / n``.
"""

from __future__ import annotations

import numpy as np

from ...result import quat_to_matrix
from ..runs import run_rotors
from ..style import THRUST_COLOR
from .geometry import arrow_matrix
from .scene import Run, SceneObject

__all__ = ["HOVER_ARROW", "add_thrust_arrows", "arrow_matrix"]

#: Arrow length at the hover thrust, as a fraction of the arm's reach.
HOVER_ARROW = 0.25
_GRAVITY = 9.81


def add_thrust_arrows(
    obj: SceneObject,
    parent: dict,
    run: Run,
    row: int,
    reach: float,
    opacity: float = 1.0,
) -> bool:
    """Arrows of the rotor thrusts of row ``row`` (a group ``thrust t=...``); False if none.

    Args:
        obj: The scene object.
        parent: The node it goes in.
        run: The run (a full-plant result, its UAM and offset).
        row: Result row.
        reach: The arm's reach [m] (the arrows' length scale).
        opacity: Opacity of the arrows.
    """
    r = run.result
    rotors = [] if r is None else run_rotors(r)
    if r is None or not rotors:
        return False
    thrust = np.asarray(r.extras["rotor_thrust"][row], float)
    hover = run.uam.m_total * _GRAVITY / len(rotors)
    R = quat_to_matrix(np.asarray(r.W_quat_B[row], float)[None, :])[0]
    p_B = np.asarray(r.W_p_B[row], float) + run.offset
    group = obj.group(f"thrust t={r.t[row]:.2f}s")
    parent["children"].append(group)
    shaft = obj.geometry("arrow:shaft", _unit_cylinder(1.0))
    head = obj.geometry("arrow:head", _unit_cylinder(0.0))
    mid = obj.material(THRUST_COLOR, opacity)
    radius = 0.012 * reach
    for i, ((pos, axis), f) in enumerate(zip(rotors, thrust, strict=True)):
        length = HOVER_ARROW * reach * max(float(f), 0.0) / hover
        if length <= 1e-6:
            continue
        a_W, o_W = R @ axis, p_B + R @ pos
        head_len = min(0.35 * length, 0.06 * reach)
        body = arrow_matrix(o_W, a_W, length - head_len, radius)
        tip = arrow_matrix(o_W + (length - head_len) * a_W, a_W, head_len, 2.5 * radius)
        obj.mesh(group, f"rotor_{i}", shaft, mid, body)
        obj.mesh(group, f"rotor_{i}_head", head, mid, tip)
    return True


def _unit_cylinder(top: float) -> dict:
    return {
        "type": "CylinderGeometry",
        "radiusTop": top,
        "radiusBottom": 1.0,
        "height": 1.0,
        "radialSegments": 16,
    }
