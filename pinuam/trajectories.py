"""Desired end-effector trajectories (eq. 21-22, Section 4.1 and Section 5).

A trajectory gives the EE *displacement from its start* ``W_dp(t)`` [m] and
velocity ``W_v(t)`` [m/s], both in the inertial frame W (3 components; the
paper's trajectories lie in the xz plane, y = 0). The simulation adds the
initial EE position. Sampling is vectorised: ``sample(t)`` takes an array of
times [s] and returns two ``(N, 3)`` arrays.

Trapezoid and the paper's typo
------------------------------
Eq. 21 is the trapezoidal speed profile of one stage. With ``t_a = 0.79 s``
and ``a_max = 0.4 m/s²`` a stage would travel about 1 m, not 0.1 m; the
durations of Table 2 fit the stated displacements at ``a_max ≈ 0.04 m/s²``.
We therefore derive the peak speed from each stage's displacement ``d`` and
duration ``T``: ``v_max = d / (T - t_a)`` (the area of the trapezoid), and the
acceleration is ``v_max / t_a`` (0.040 m/s² for the paper's stages).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .enums import normalize_name
from .errors import TrajectoryError, require_positive
from .params import check_magnitude

__all__ = [
    "PAPER_STAGES",
    "PAPER_TA",
    "TRAJECTORIES",
    "Circle",
    "Ray",
    "Trajectory",
    "Waypoints",
    "circle",
    "get_trajectory",
    "horizontal_line",
    "tilted_line",
    "trapezoid",
]

#: Acceleration time of the paper's line stages [s].
PAPER_TA = 0.79
#: Stage durations of Table 2 [s].
PAPER_STAGES = (3.95, 7.10, 3.95)


class Trajectory:
    """Base class: a named EE displacement profile in W."""

    name: str = "trajectory"
    #: Length in time [s]; ``math.inf`` for the open-ended workspace rays.
    duration: float = 0.0

    def __str__(self) -> str:
        """The display name (e.g. in ``pinuam simulate``'s headline)."""
        return self.name

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Displacement and velocity at the times ``t`` (1-D array) → two (N, 3) arrays."""
        raise NotImplementedError

    def describe(self) -> dict[str, Any]:
        """The trajectory's parameters, JSON-ready (recorded in the result)."""
        return {"trajectory": self.name, "duration_s": self.duration}

    def stages(self) -> list[tuple[float, float]]:
        """Start and end times of the trajectory's stages [s] (one stage by default)."""
        return [(0.0, float(self.duration))]


def trapezoid(
    t: np.ndarray, distance: float, duration: float, ta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 21 along one axis: arc length ``s(t)`` [m] and speed ``ds/dt`` [m/s].

    ``v_max = distance / (duration - ta)`` so that the stage covers ``distance``
    exactly (see module docstring). Outside ``[0, duration]`` the profile holds
    its end values.
    """
    t = np.asarray(t, dtype=float)
    vmax = distance / (duration - ta)
    tc = np.clip(t, 0.0, duration)
    acc = vmax / ta
    s = np.where(
        tc < ta,
        0.5 * acc * tc**2,
        np.where(
            tc < duration - ta,
            0.5 * vmax * ta + vmax * (tc - ta),
            distance - 0.5 * acc * (duration - tc) ** 2,
        ),
    )
    v = np.where(tc < ta, acc * tc, np.where(tc < duration - ta, vmax, acc * (duration - tc)))
    v = np.where((t < 0) | (t > duration), 0.0, v)
    return s, v


@dataclass
class Waypoints(Trajectory):
    """Straight stages through waypoints, each with the trapezoid of eq. 21.

    Args:
        points: (m, 3) or (m, 2) waypoints as displacements from the start [m]
            (2 columns are read as x, z). The first must be the origin; it is
            prepended when missing.
        durations: Duration of each stage [s] (m - 1 values).
        ta: Acceleration (= deceleration) time of every stage [s].
        name: Display name.
    """

    points: np.ndarray
    durations: Sequence[float]
    ta: float = PAPER_TA
    name: str = "waypoints"
    duration: float = field(init=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] not in (2, 3) or not np.all(np.isfinite(pts)):
            raise TrajectoryError("waypoints must be a finite (m, 2) or (m, 3) array of metres")
        check_magnitude("a waypoint coordinate", float(np.max(np.abs(pts), initial=0.0)), "m")
        if pts.shape[1] == 2:
            pts = np.column_stack([pts[:, 0], np.zeros(len(pts)), pts[:, 1]])
        if not np.allclose(pts[0], 0.0):
            pts = np.vstack([np.zeros(3), pts])
        if len(pts) < 2:
            raise TrajectoryError("waypoints need at least one stage (two points)")
        durs = tuple(float(d) for d in np.atleast_1d(self.durations))
        if len(durs) != len(pts) - 1:
            raise TrajectoryError(
                f"{len(pts) - 1} stages need {len(pts) - 1} durations, got {len(durs)}"
            )
        self.ta = check_magnitude("ta", require_positive("ta", self.ta, "s"), "s")
        for d in durs:
            check_magnitude("stage duration", require_positive("stage duration", d, "s"), "s")
            if d <= 2 * self.ta:
                raise TrajectoryError(
                    f"stage duration {d} s must exceed twice the acceleration time ({self.ta} s)"
                )
        self.points = pts
        self.durations = durs
        self.duration = float(sum(durs))
        self._t0 = np.concatenate([[0.0], np.cumsum(durs)])

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Displacement [m] and velocity [m/s] in W at the times ``t`` [s] → two (N, 3) arrays."""
        t = np.asarray(t, dtype=float)
        p = np.zeros((t.size, 3))
        v = np.zeros((t.size, 3))
        for i, T in enumerate(self.durations):
            delta = self.points[i + 1] - self.points[i]
            dist = float(np.linalg.norm(delta))
            if dist == 0.0:
                continue
            u = delta / dist
            s, sd = trapezoid(t - self._t0[i], dist, T, self.ta)
            p += s[:, None] * u
            v += sd[:, None] * u
        return p, v

    def stage_peak_speeds(self) -> list[float]:
        """``v_max`` of each stage [m/s] (derived, see module docstring)."""
        return [
            float(np.linalg.norm(self.points[i + 1] - self.points[i])) / (T - self.ta)
            for i, T in enumerate(self.durations)
        ]

    def describe(self) -> dict[str, Any]:
        """Name, duration [s], ``ta`` [s], waypoints [m] and stage durations [s], JSON-ready."""
        return {
            "trajectory": self.name,
            "duration_s": self.duration,
            "ta_s": self.ta,
            "points_m": self.points.tolist(),
            "stages_s": list(self.durations),
        }

    def stages(self) -> list[tuple[float, float]]:
        """Each straight stage's start and end times [s]."""
        ends = np.cumsum(self.durations)
        starts = np.concatenate([[0.0], ends[:-1]])
        return [(float(a), float(b)) for a, b in zip(starts, ends, strict=True)]


@dataclass
class Circle(Trajectory):
    """Circle in the W xz plane starting from its bottom point (trajectory 3).

    The paper defers the profile to its ref. [17], which we don't have. Our
    choice: the circle is run counter-clockwise in the xz plane (x right, z up:
    from the bottom the EE first moves to +x, like the lines), in ``stages``
    equal arcs; along each arc the arc length follows the trapezoid of eq. 21
    (``ta`` acceleration time, peak speed from the arc length and stage time),
    so the EE starts and stops every stage at rest with continuous velocity.

    Args:
        diameter: [m] (paper: 0.14).
        duration: Total time [s] (paper: 15).
        n_stages: Number of equal arcs (paper: 2).
        ta: Acceleration time of each stage [s].
        turns: Number of full turns.
    """

    diameter: float = 0.14
    duration: float = 15.0
    n_stages: int = 2
    ta: float = PAPER_TA
    turns: float = 1.0
    name: str = "circle"

    def __post_init__(self) -> None:
        check_magnitude("diameter", require_positive("diameter", self.diameter, "m"), "m")
        check_magnitude("duration", require_positive("duration", self.duration, "s"), "s")
        check_magnitude("turns", require_positive("turns", self.turns))
        if int(self.n_stages) != self.n_stages or self.n_stages < 1:
            raise TrajectoryError(f"n_stages must be a positive integer, got {self.n_stages}")
        self.n_stages = int(self.n_stages)
        self.ta = check_magnitude("ta", require_positive("ta", self.ta, "s"), "s")
        if self.duration / self.n_stages <= 2 * self.ta:
            raise TrajectoryError("each circle stage must last more than twice ta")

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Displacement [m] and velocity [m/s] in W at the times ``t`` [s] → two (N, 3) arrays."""
        t = np.asarray(t, dtype=float)
        r = 0.5 * self.diameter
        T = self.duration / self.n_stages
        arc = 2 * math.pi * self.turns / self.n_stages  # angle per stage [rad]
        theta = np.zeros(t.size)
        thetad = np.zeros(t.size)
        for i in range(self.n_stages):
            s, sd = trapezoid(t - i * T, arc, T, self.ta)
            theta += s
            thetad += sd
        p = np.column_stack([r * np.sin(theta), np.zeros(t.size), r * (1.0 - np.cos(theta))])
        v = np.column_stack(
            [r * np.cos(theta) * thetad, np.zeros(t.size), r * np.sin(theta) * thetad]
        )
        return p, v

    def describe(self) -> dict[str, Any]:
        """Name, duration [s], diameter [m], stages and ``ta`` [s], JSON-ready."""
        return {
            "trajectory": self.name,
            "duration_s": self.duration,
            "diameter_m": self.diameter,
            "stages": self.n_stages,
            "ta_s": self.ta,
        }

    def stages(self) -> list[tuple[float, float]]:
        """The equal arcs' start and end times [s]."""
        T = self.duration / self.n_stages
        return [(i * T, (i + 1) * T) for i in range(self.n_stages)]


def _ray_unit(d: Any) -> np.ndarray:
    """The unit vector in W of a ray direction: an xz-plane angle [rad] or a 2- or 3-vector.

    Raises:
        TrajectoryError: not numbers, a non-finite angle or component, or a zero vector.
    """
    try:
        u = np.asarray(d, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        u = np.array([np.nan])
    if np.ndim(d) == 0:
        a = float(u[0])
        if not math.isfinite(a):
            raise TrajectoryError(f"ray direction angle must be a finite number [rad], got {d!r}")
        return np.array([math.cos(a), 0.0, math.sin(a)])
    if u.size == 2:
        u = np.array([u[0], 0.0, u[1]])
    with np.errstate(over="ignore"):  # a norm past the largest float is refused below
        n = float(np.linalg.norm(u)) if u.size == 3 and np.all(np.isfinite(u)) else 0.0
    if not n > 0 or not math.isfinite(n):
        raise TrajectoryError(
            f"ray direction must be an angle [rad] or a finite, non-zero 2- or 3-vector, got {d!r}"
        )
    return u / n


@dataclass
class Ray(Trajectory):
    """Workspace ray of Section 5: constant acceleration, then constant speed, no end.

    Args:
        direction: Unit direction in W (3,), or an angle [rad] in the xz plane
            measured from +x toward +z.
        ta: Acceleration time [s].
        speed: Speed after the acceleration phase [m/s]; default the paper's line
            stages' peak speed ``0.1 / (3.95 - 0.79)`` = 0.0316 m/s.
    """

    direction: float | Sequence[float] | np.ndarray = 0.0
    ta: float = PAPER_TA
    speed: float = 0.1 / (PAPER_STAGES[0] - PAPER_TA)
    name: str = "ray"
    duration: float = math.inf

    def __post_init__(self) -> None:
        self.unit = _ray_unit(self.direction)
        self.ta = check_magnitude("ta", require_positive("ta", self.ta, "s"), "s")
        self.speed = check_magnitude("speed", require_positive("speed", self.speed, "m/s"), "m/s")

    @property
    def acceleration(self) -> float:
        """Acceleration of the first phase, ``speed / ta`` [m/s²]."""
        return self.speed / self.ta

    def sample(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Displacement [m] and velocity [m/s] in W at the times ``t`` [s] → two (N, 3) arrays."""
        t = np.maximum(np.asarray(t, dtype=float), 0.0)
        a = self.acceleration
        s = np.where(t < self.ta, 0.5 * a * t**2, 0.5 * a * self.ta**2 + self.speed * (t - self.ta))
        sd = np.where(t < self.ta, a * t, self.speed)
        return s[:, None] * self.unit, sd[:, None] * self.unit

    def describe(self) -> dict[str, Any]:
        """Name, unit direction in W, ``ta`` [s] and speed [m/s], JSON-ready."""
        return {
            "trajectory": self.name,
            "direction": self.unit.tolist(),
            "ta_s": self.ta,
            "speed_mps": self.speed,
        }

    def stages(self) -> list[tuple[float, float]]:
        """One open-ended stage."""
        return [(0.0, math.inf)]


def horizontal_line(
    amplitude: float = 0.1, stages: Sequence[float] = PAPER_STAGES, ta: float = PAPER_TA
) -> Waypoints:
    """Trajectory 1: right ``+amplitude``, left to ``-amplitude``, back to the start (x in W)."""
    a = float(amplitude)
    pts = [[0, 0, 0], [a, 0, 0], [-a, 0, 0], [0, 0, 0]]
    return Waypoints(np.array(pts, float), tuple(stages), ta, name="horizontal-line")


def tilted_line(
    dx: float = 0.1, dz: float = 0.02, stages: Sequence[float] = PAPER_STAGES, ta: float = PAPER_TA
) -> Waypoints:
    """Trajectory 2: to the right-bottom ``(+dx, -dz)``, to the top-left ``(-dx, +dz)``, back."""
    pts = [[0, 0, 0], [dx, 0, -dz], [-dx, 0, dz], [0, 0, 0]]
    return Waypoints(np.array(pts, float), tuple(stages), ta, name="tilted-line")


def circle(
    diameter: float = 0.14, duration: float = 15.0, stages: int = 2, ta: float = PAPER_TA
) -> Circle:
    """Trajectory 3: circle of ``diameter`` from its bottom point (see :class:`Circle`)."""
    return Circle(diameter=diameter, duration=duration, n_stages=stages, ta=ta)


#: The paper's trajectories by name.
TRAJECTORIES: dict[str, Callable[[], Trajectory]] = {
    "horizontal-line": horizontal_line,
    "tilted-line": tilted_line,
    "circle": circle,
}


def get_trajectory(name: str | Trajectory) -> Trajectory:
    """A trajectory by name (``horizontal-line``, ``tilted-line``, ``circle``), or ``name`` itself.

    Raises:
        TrajectoryError: unknown name.
    """
    if isinstance(name, Trajectory):
        return name
    key = normalize_name(name)
    if key not in TRAJECTORIES:
        raise TrajectoryError(
            f"unknown trajectory {name!r}; choose one of: {', '.join(TRAJECTORIES)}"
        )
    return TRAJECTORIES[key]()
