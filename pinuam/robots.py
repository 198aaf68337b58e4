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

from .errors import ModelError


@dataclass(frozen=True)
class RobotSpec:
    """Where an example-robot-data aerial manipulator lives and which frame is its EE.

    Attributes:
        name: Registry name, e.g. ``"hextilt_flying_arm_5"``.
        urdf: URDF path relative to the ``example-robot-data/robots`` folder.
        ee_frame: Name of the end-effector frame in the URDF.
        description: One line for ``pinuam info``.
    """

    name: str
    urdf: str
    ee_frame: str
    description: str


#: The aerial manipulators of example-robot-data that pinuam knows by name.
ROBOTS: dict[str, RobotSpec] = {
    spec.name: spec
    for spec in (
        RobotSpec(
            "hextilt_flying_arm_5",
            "hextilt_description/urdf/hextilt_flying_arm_5.urdf",
            "flying_arm_5__gripper",
            "tilted-rotor hexacopter with a 5-DOF arm",
        ),
        RobotSpec(
            "borinot_flying_arm_2",
            "borinot_description/urdf/borinot_flying_arm_2.urdf",
            "flying_arm_2__ee",
            "Borinot quadrotor with a 2-DOF arm",
        ),
    )
}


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
            root = Path(dist.locate_file(Path(*parts[:i])))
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
    """Absolute path of the URDF of robot ``name``."""
    path = robots_dir() / robot_spec(name).urdf
    if not path.is_file():
        raise FileNotFoundError(f"URDF of {name} not found at {path}")
    return path
