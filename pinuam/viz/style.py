"""The paper palette: one table of colours, labels and markers for every viewer.

Matplotlib figures (:mod:`pinuam.viz.plots`) take the ``"#rrggbb"`` strings as they are;
meshcat scenes (:mod:`pinuam.viz.meshcat`) convert them with :func:`rgb` (floats in
[0, 1]) or :func:`rgb_int` (three.js ``0xRRGGBB``), so a colour is the same in both.
Pure Python: importing this module imports neither matplotlib nor meshcat.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

__all__ = [
    "BACKGROUND_BOTTOM",
    "BACKGROUND_TOP",
    "CONTROLLERS",
    "CONTROLLER_COLORS",
    "CONTROLLER_LABELS",
    "EE_COLOR",
    "EE_DESIRED_COLOR",
    "EE_PATH_COLOR",
    "GHOST_RGBA",
    "JOINT_COLOR",
    "LINK_COG_COLOR",
    "LINK_COLOR",
    "MARKERS",
    "MOUNT_COLOR",
    "OTHER_CONTROLLER_COLOR",
    "REASON_COLOURS",
    "REASON_LABELS",
    "THRUST_COLOR",
    "UAV_COG_COLOR",
    "UAV_COLOR",
    "MarkerStyle",
    "controller_color",
    "controller_label",
    "rgb",
    "rgb_int",
]

#: The two IK controllers of the paper, in the paper's column order (left, right).
CONTROLLERS = ("pseudoinverse", "nullspace")

#: The paper's display names of the controllers, as its captions name them.
CONTROLLER_LABELS = {
    "pseudoinverse": "minimum joint velocities (eq. 9)",
    "nullspace": "gradient projection (eq. 10-15)",
}

#: Colour of each controller (titles and curves that stand for a controller).
CONTROLLER_COLORS = {
    "pseudoinverse": "#1f77b4",
    "nullspace": "#d95f02",
}
#: Colour of a controller not in :data:`CONTROLLER_COLORS`.
OTHER_CONTROLLER_COLOR = "#333333"

#: Paper colours of the drawn arm (Figures 7/9/.../17), ``"#rrggbb"``.
LINK_COLOR = "#1f3fbf"
UAV_COG_COLOR = "#10a010"
JOINT_COLOR = "#000000"
LINK_COG_COLOR = "#2ecc40"
EE_COLOR = "#d62728"
UAV_COLOR = "#737373"
MOUNT_COLOR = "#333333"  # dark grey: a bracket, darker than the UAV bar, not warm like the ghosts
#: The actual EE path (red) and the desired EE path (black in 3D, red in the 2D strobe).
EE_PATH_COLOR = EE_COLOR
EE_DESIRED_COLOR = "#0d0d0d"
#: Ghosts of the 3D stroboscopic view: a translucent orange (RGBA in [0, 1]).
GHOST_RGBA = (1.0, 0.45, 0.0, 0.3)
#: Rotor thrust arrows of full-plant runs (3D views).
THRUST_COLOR = "#7b3294"
#: Light background of the meshcat pages (top and bottom of meshcat's gradient).
BACKGROUND_TOP = "#ffffff"
BACKGROUND_BOTTOM = "#d1d9e6"


#: Marker colour per stop reason (Figure 19: green joint speed, red UAV translation,
#: blue EE error; grey time cap; the extra reasons of pinuam in other colours).
REASON_COLOURS = {
    "joint_speed": "#2ca02c",
    "uav_translation": "#d62728",
    "ee_error": "#1f77b4",
    "time_cap": "#7f7f7f",
    "singular": "#17becf",
    "diverged": "#000000",
    "joint_limit": "#ff7f0e",
    "completed": "#9467bd",
    "error": "#e377c2",
}
#: Legend text per stop reason.
REASON_LABELS = {
    "joint_speed": "joint speed",
    "uav_translation": "UAV translation",
    "ee_error": "EE error",
    "time_cap": "time cap",
    "singular": "singular",
    "diverged": "diverged",
    "joint_limit": "joint limit",
    "completed": "completed",
    "error": "error",
}


@dataclass(frozen=True)
class MarkerStyle:
    """How one kind of point of the arm is drawn.

    Attributes:
        color: Face colour, ``"#rrggbb"``.
        size: Matplotlib marker size [pt].
        relative_radius: Meshcat sphere radius as a fraction of the mean link length.
        edge_width: Matplotlib marker edge width [pt] (black edges).
        label: Legend label.
    """

    color: str
    size: float
    relative_radius: float
    edge_width: float
    label: str


#: The paper's markers, by kind of point.
MARKERS = {
    "uav_cog": MarkerStyle(UAV_COG_COLOR, 11.0, 0.2, 0.6, "UAV CoG"),
    "joint": MarkerStyle(JOINT_COLOR, 6.0, 0.085, 1.3, "joints"),
    "link_cog": MarkerStyle(LINK_COG_COLOR, 4.0, 0.07, 0.4, "link CoG"),
    "ee": MarkerStyle(EE_COLOR, 6.0, 0.08, 0.5, "EE"),
}


def controller_label(name: str) -> str:
    """The paper's display name of a controller (``name`` itself when it has none).

    Args:
        name: A controller name or run label, e.g. ``"nullspace"``.

    Returns:
        E.g. ``"gradient projection (eq. 10-15)"``.
    """
    return CONTROLLER_LABELS.get(name, name)


def controller_color(name: str) -> str:
    """Colour ``"#rrggbb"`` of a controller (:data:`OTHER_CONTROLLER_COLOR` if unknown).

    Args:
        name: A controller name, e.g. ``"pseudoinverse"``.
    """
    return CONTROLLER_COLORS.get(name, OTHER_CONTROLLER_COLOR)


def rgb(color: str | Sequence[float]) -> tuple[float, float, float]:
    """A palette colour as RGB floats in [0, 1].

    Args:
        color: ``"#rrggbb"`` or a sequence of 3 (or 4, the alpha is dropped) floats.

    Raises:
        ValueError: ``color`` is neither.
    """
    if isinstance(color, str):
        s = color.lstrip("#")
        if len(s) != 6:
            raise ValueError(f"expected a colour '#rrggbb', got {color!r}")
        r, g, b = (int(s[i : i + 2], 16) / 255.0 for i in (0, 2, 4))
        return (r, g, b)
    c = [float(x) for x in color]
    if len(c) not in (3, 4):
        raise ValueError(f"expected 3 or 4 colour components, got {color!r}")
    return (c[0], c[1], c[2])


def rgb_int(color: str | Sequence[float]) -> int:
    """A colour as the integer ``0xRRGGBB`` of three.js (components clipped to [0, 1]).

    Args:
        color: ``"#rrggbb"`` or RGB(A) floats in [0, 1].
    """
    r, g, b = (int(round(255 * min(max(x, 0.0), 1.0))) for x in rgb(color))
    return (r << 16) | (g << 8) | b
