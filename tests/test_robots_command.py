"""``pinuam robots``: every robot that loads, with its numbers."""

from __future__ import annotations

import json
import time

import pytest

from pinuam.cli import main
from pinuam.compose import ARMS, BASES
from pinuam.robots import ROBOTS


def test_robots_json_lists_everything(capsys):
    t0 = time.perf_counter()
    assert main(["robots", "--json"]) == 0
    assert time.perf_counter() - t0 < 5.0
    doc = json.loads(capsys.readouterr().out)
    names = {r["name"] for r in doc["robots"]}
    assert set(ROBOTS) <= names
    assert {"planar-3dof", "planar-4dof"} <= names
    assert {f"{b}+so101" for b in BASES} <= names
    assert set(doc["bases"]) == set(BASES) and set(doc["arms"]) == set(ARMS)
    row = next(r for r in doc["robots"] if r["name"] == "planar-4dof")
    assert row["dof"] == 4
    assert row["m_total_kg"] == pytest.approx(4.2 + 4 * 0.625)
    assert row["m_base_kg"] + row["m_arm_kg"] == pytest.approx(row["m_total_kg"], abs=1e-3)


def test_robots_text(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    assert "hextilt_flying_arm_5" in out and "iris+so101" in out
    assert "planar-<n>dof (any n >= 2)" in out
    assert "bases:" in out and "arms:" in out


def test_listed_names_load_in_an_experiment(capsys):
    from pinuam.experiment import parse_experiment

    main(["robots", "--json"])
    doc = json.loads(capsys.readouterr().out)
    for row in doc["robots"][:8]:
        uam = parse_experiment({"robot": row["name"]}).robot.build()
        assert uam.n_dof == row["dof"]


def test_hector_is_a_base_and_loads(capsys):
    """example-robot-data's Hector quadrotor is offered as a base (it ships two multirotors)."""
    from pinuam.experiment import COMPOSE_MOUNT
    from pinuam.model import UAM

    assert "hector" in BASES
    uam = UAM.compose("hector", "so101", COMPOSE_MOUNT)
    assert uam.n_dof == 5
    assert uam.m_base == pytest.approx(1.477, abs=0.2)  # the Hector body, the arm's base link
    main(["robots", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert "hector" in doc["bases"]
    assert "hector+so101" in {r["name"] for r in doc["robots"]}


def test_composed_robots_show_their_bases_rotor_count(capsys):
    """The rotors column: a composed UAM gets its base's rotors (never the word 'give')."""
    from pinuam.commands.robots import BASE_ROTORS

    assert set(BASE_ROTORS) == set(BASES)
    main(["robots", "--json"])
    rows = {r["name"]: r for r in json.loads(capsys.readouterr().out)["robots"]}
    assert rows["iris+so101"]["rotors"] == 4 and rows["hector+ur5"]["rotors"] == 4
    assert rows["box+so101"]["rotors"] is None
    assert (
        rows["hextilt_flying_arm_5"]["rotors"] == rows["hextilt_flying_arm_5"]["full_plant_rotors"]
    )
    main(["robots"])
    lines = capsys.readouterr().out.splitlines()
    cells = {line.split()[0]: line.split()[6] for line in lines[1:] if "composed" in line}
    assert cells["iris+so101"] == "4*" and cells["box+ur3"] == "-"
    assert not any(" give " in f" {line} " for line in lines[:-4])


def test_a_hector_robot_loads_in_an_experiment():
    from pinuam.experiment import parse_experiment

    uam = parse_experiment({"robot": "hector+so101"}).robot.build()
    assert uam.name == "hector+so101" and uam.n_dof == 5
