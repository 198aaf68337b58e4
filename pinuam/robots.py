"""Finding the aerial manipulators shipped by example-robot-data.

example-robot-data 6 installs its robot files under a ``cmeel.prefix`` tree
and ships no Python module; the files are found through the distribution's
metadata (:mod:`importlib.metadata`), never by importing a loader package.
``package://example-robot-data/...`` mesh URIs resolve against the ``share``
folder returned by :func:`package_dirs`.
"""

from __future__ import annotations

import importlib.metadata as md
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from .errors import ModelError

if TYPE_CHECKING:
    from .model import UAM

__all__ = [
    "ROBOTS",
    "RobotSpec",
    "package_dirs",
    "robot_spec",
    "robot_urdf_path",
    "robots_dir",
    "share_dir",
    "spec_of",
]


@dataclass(frozen=True)
class RobotSpec:
    """Where an example-robot-data aerial manipulator lives, and how pinuam runs it.

    Attributes:
        name: Registry name, e.g. ``"hextilt_flying_arm_5"``.
        urdf: URDF path relative to the ``example-robot-data/robots`` folder.
        ee_frame: Name of the end-effector frame in the URDF.
        description: One line for ``pinuam info``.
        task_axes: Body axes of the EE position task the arm can track: ``(0, 1, 2)``
            for an arm with enough joints for 3D, ``(0, 2)`` (the xz plane) for an arm
            whose joints all turn about the body y axis.
        q_seed: Seed of the initial-posture solve [rad] (see
            :func:`pinuam.posture.balanced_posture`); ``None``: the generic seed.
        cog_axes: Body axes on which the arm CoG is put under the UAV CoG in the
            initial posture: only those the arm can reach (``(0,)``: x only).
        posture_note: Why this posture, for the docs and ``pinuam info``.
        dt: Time step of ``pinuam simulate`` for this robot [s] (the paper's 2 ms unless
            the robot's small inertias need less, see ``dt_note``).
        dt_note: Why this time step.
    """

    name: str
    urdf: str
    ee_frame: str
    description: str
    task_axes: tuple[int, ...] = (0, 1, 2)
    q_seed: tuple[float, ...] | None = None
    cog_axes: tuple[int, ...] = (0, 1)
    posture_note: str = ""
    dt: float = 2e-3
    dt_note: str = ""


#: The aerial manipulators of example-robot-data that pinuam knows by name.
ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            "hextilt_flying_arm_5",
            "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
            "flying_arm_5__gripper",
            "tilted-rotor hexacopter with a 5-DOF arm",
            # joints 1-3 turn about -y_B (the xz plane), joint 4 about the forearm
            # (it alone moves the EE along y), joint 5 spins the gripper on its axis:
            # 4 effective joints for the 3 position axes, redundant by one
            task_axes=(0, 1, 2),
            q_seed=(0.228, -1.147, 1.238, 0.0, 0.0),
            cog_axes=(0,),
            posture_note=(
                "The paper's rule for our arms: x_G = 0, the EE on the vertical through joint 1 "
                "(x_EE = 0), a bent zig-zag (+, -, +) with the wrist straight (q4 = q5 = 0); the "
                "shallowest such posture inside the joint limits (EE 0.26 m below the arm base, "
                "limit margin 0.43 rad, the best conditioned). y_G = 7.9 mm is the arm's "
                "mounting offset: no joint removes it within the limits (q4 reaches y_G = 0.5 mm "
                "only at its 1.67 rad limit) and the 3D task leaves it untouchable (only q4 moves "
                "the EE along y)"
            ),
            dt=5e-4,
            dt_note=(
                "The loop's explicit attitude damping is stable for kD dt < 2 I: with Table 3's "
                "kD = 3 N m s/rad and the hextilt's yaw inertia (3.4e-3 kg m2 with the arm) "
                "2 ms is at the limit already. The generalized Jacobian, which holds the arm "
                "still in the world, leaves the PID a lighter base: on the horizontal line it "
                "completes at 1 ms and 2 ms alone (EE error 0.017 / 0.036 mm), but with the "
                "null-space term it diverges (at 13.76 s with 1 ms, at 2.96 s with 2 ms); "
                "0.5 ms is stable for every controller"
            ),
        ),
        RobotSpec(
            "borinot_flying_arm_2",
            "borinot_description/urdf/borinot_flying_arm_2.urdf",
            "flying_arm_2__ee",
            "Borinot quadrotor with a 2-DOF arm",
            # both joints turn about -y_B: a planar arm in the xz plane, 2 joints for the
            # 2 task axes, not redundant
            task_axes=(0, 2),
            q_seed=(-0.86, 1.3),
            cog_axes=(0,),
            posture_note=(
                "x_G = 0 with the elbow bent 1.3 rad, which puts the EE right under the UAV "
                "CoG (x_EE = 0) 0.27 m below it; y_G = -61 mm (the arm hangs off the body's "
                "xz plane) cannot change, the joints all turn about y"
            ),
        ),
    )
}


def spec_of(uam: UAM) -> RobotSpec | None:
    """The :class:`RobotSpec` of a UAM loaded with ``UAM.from_example_robot_data``, else None."""
    source = getattr(uam, "source", "") or ""
    if source.startswith("example-robot-data:"):
        return ROBOTS.get(source.split(":", 1)[1])
    return None


@lru_cache(maxsize=1)
def share_dir() -> Path:
    """The ``share`` folder holding ``example-robot-data/robots`` (a mesh package dir).

    Raises:
        ModelError: example-robot-data is not installed or its files are missing.
    """
    try:
        dist = md.distribution("example-robot-data")
    except md.PackageNotFoundError:
        raise ModelError(
            "example-robot-data is not installed: pip install example-robot-data"
        ) from None
    for f in dist.files or ():
        parts = Path(str(f)).parts
        if "example-robot-data" in parts and "robots" in parts:
            i = parts.index("example-robot-data")
            root = Path(str(dist.locate_file(Path(*parts[:i]))))
            if (root / "example-robot-data" / "robots").is_dir():
                return root
    raise ModelError("example-robot-data is installed but its robots folder was not found")


def robots_dir() -> Path:
    """The ``example-robot-data/robots`` folder."""
    return share_dir() / "example-robot-data" / "robots"


def package_dirs() -> list[str]:
    """Package folders that resolve ``package://example-robot-data/...`` URIs."""
    return [str(share_dir())]


def robot_spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of ``name``.

    Raises:
        ModelError: ``name`` is not one of :data:`ROBOTS`.
    """
    try:
        return ROBOTS[name]
    except KeyError:
        raise ModelError(
            f"unknown robot {name!r}; known robots: {', '.join(sorted(ROBOTS))}"
        ) from None


def robot_urdf_path(name: str) -> Path:
    """Absolute path of the URDF of robot ``name``.

    Raises:
        ModelError: ``name`` is not one of :data:`ROBOTS`.
        FileNotFoundError: the URDF is missing from the installed example-robot-data.
    """
    path = robots_dir() / robot_spec(name).urdf
    if not path.is_file():
        raise FileNotFoundError(f"URDF of {name} not found at {path}")
    return path
