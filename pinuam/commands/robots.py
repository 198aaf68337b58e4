"""``pinuam robots``: every robot that loads, with its DOF, masses and source.

Each robot is loaded (cached per process) to print its numbers: the example-robot-data
aerial manipulators (:data:`pinuam.robots.ROBOTS`), the generated planar arms, and the
UAMs composed from :data:`pinuam.compose.BASES` x :data:`pinuam.compose.ARMS`.
"""

from __future__ import annotations

import argparse
from functools import lru_cache
from typing import Any

from ..actuation.rotors import default_rotors
from ..compose import ARMS, BASES
from ..experiment import COMPOSE_MOUNT
from ..model import UAM
from ..robots import ROBOTS
from .common import print_json

__all__ = ["BASE_ROTORS", "catalogue", "register", "run"]

#: Generated planar arms listed with numbers (any n >= 2 loads).
_PLANAR_SHOWN = (2, 3, 4, 5)

#: Rotors of each :data:`~pinuam.compose.BASES` entry, which a composed UAM gets: ``iris``
#: has four rotor links (``iris__rotor_0..3``), ``hector`` is the Hector quadrotor (one
#: body link, four rotors in its mesh), ``box`` is a bare generated body. Their
#: arm lengths and thrusts are not recorded: the full plant takes them from
#: ``[plant] rotors``.
BASE_ROTORS: dict[str, int | None] = {"iris": 4, "hector": 4, "box": None}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``robots`` subcommand."""
    p = sub.add_parser(
        "robots",
        help="list every robot that loads (DOF, masses, source)",
        description="Every robot pinuam loads: example-robot-data aerial manipulators, the "
        "generated planar arms and the composed UAMs (base + arm, arm 0.1 m below the base, "
        "z down). Each is loaded to print its numbers.",
    )
    p.add_argument("--json", action="store_true", help="print the list as one JSON object")
    p.set_defaults(func=run)


def _row(
    name: str, kind: str, uam: UAM, use: str, base_rotors: int | None = None
) -> dict[str, Any]:
    """One robot's numbers; ``base_rotors``: the rotor count of a composed UAM's base."""
    rotors = default_rotors(uam)
    return {
        "name": name,
        "kind": kind,
        "dof": uam.n_dof,
        "m_base_kg": round(uam.m_base, 4),
        "m_arm_kg": round(uam.m_man, 4),
        "m_total_kg": round(uam.m_total, 4),
        "ee_frame": uam.ee_frame,
        "full_plant_rotors": None if rotors is None else len(rotors),
        "rotors": base_rotors if rotors is None else len(rotors),
        "source": uam.source,
        "use": use,
    }


@lru_cache(maxsize=1)
def catalogue() -> dict[str, Any]:
    """Every robot that loads, each loaded once (cached): rows and the parts."""
    rows = [
        _row(name, "example-robot-data", UAM.from_example_robot_data(name), f"--robot {name}")
        for name in ROBOTS
    ]
    rows += [
        _row(f"planar-{n}dof", "generated", UAM.planar(n), f"--dof {n}") for n in _PLANAR_SHOWN
    ]
    for base in BASES:
        for arm, spec in ARMS.items():
            if spec.description.startswith("alias of"):
                continue
            uam = UAM.compose(base, arm, COMPOSE_MOUNT)
            use = f'robot = "{base}+{arm}"'
            rows.append(_row(f"{base}+{arm}", "composed", uam, use, BASE_ROTORS.get(base)))
    return {
        "robots": rows,
        "planar": "planar-<n>dof (any n >= 2): Table 1, 4.2 kg base, n x 0.625 kg links",
        "bases": {k: (v or "generated box, 1.5 kg") for k, v in BASES.items()},
        "arms": {k: a.description for k, a in ARMS.items()},
        "compose_mount": {"xyz_m": list(COMPOSE_MOUNT[0]), "rpy_rad": list(COMPOSE_MOUNT[1])},
    }


def _rotors_cell(row: dict[str, Any]) -> str:
    """``6`` (the full plant's default rotors), ``4*`` (a composed UAM's base) or ``-``."""
    if row["full_plant_rotors"] is not None:
        return str(row["full_plant_rotors"])
    return "-" if row["rotors"] is None else f"{row['rotors']}*"


def _format(cat: dict[str, Any]) -> str:
    """The catalogue as aligned text."""
    head = ("name", "kind", "DOF", "base [kg]", "arm [kg]", "total [kg]", "rotors", "source")
    rows = [head] + [
        (r["name"], r["kind"], str(r["dof"]), f"{r['m_base_kg']:.3f}", f"{r['m_arm_kg']:.3f}",
         f"{r['m_total_kg']:.3f}", _rotors_cell(r), r["source"])
        for r in cat["robots"]
    ]  # fmt: skip
    widths = [max(len(row[i]) for row in rows) for i in range(len(head))]
    lines = [
        "  ".join(c.rjust(w) if 2 <= i <= 6 else c.ljust(w) for i, (c, w) in
                  enumerate(zip(row, widths, strict=True))).rstrip()
        for row in rows
    ]  # fmt: skip
    lines += [
        "",
        cat["planar"],
        "composed: BASE+ARM, the arm 0.1 m below the base, z down (rpy = pi, 0, 0); "
        "rotors 'N*': the base's N rotors, whose layout and thrust the full plant takes "
        "from [plant] rotors = {layout = ..., arm_length = ..., thrust_max = ...}; "
        "'-': a base without rotors",
        "  bases: " + ", ".join(f"{k} ({v})" for k, v in cat["bases"].items()),
        "  arms:  " + ", ".join(f"{k} ({v})" for k, v in cat["arms"].items()),
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Print the catalogue."""
    cat = catalogue()
    if args.json:
        print_json(cat)
    else:
        print(_format(cat))
    return 0
