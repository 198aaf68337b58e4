"""``pinuam simulate --waypoints --durations [--ta]``."""

from __future__ import annotations

import json

import pytest

from pinuam.cli import main


def test_waypoints_run(capsys):
    rc = main(["simulate", "--dof", "4", "--waypoints", "0.05,0;0.05,0.05;0,0", "--durations",
               "3,3,4", "--ta", "0.5", "--t-max", "0.5", "--json"])  # fmt: skip
    assert rc == 0
    assert json.loads(capsys.readouterr().out)["stop_reason"] == "time_cap"


def test_waypoints_headline_names_the_path(capsys):
    rc = main(["simulate", "--waypoints", "0.05,0,0.01;0,0,0", "--durations", "3,3",
               "--t-max", "0.2"])  # fmt: skip
    assert rc == 0
    assert "· waypoints ·" in capsys.readouterr().out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--waypoints", "0.05,0", "--durations", "3", "--trajectory", "circle"], "not both"),
        (
            ["--waypoints", "0.05,0", "--durations", "3", "--trajectory", "horizontal-line"],
            "not both",
        ),
        (["--waypoints", "0.05,0"], "needs --durations"),
        (["--durations", "3"], "--durations goes with --waypoints"),
        (["--ta", "0.3"], "--ta goes with --waypoints"),
        (["--waypoints", "0.05;0,0", "--durations", "3,3"], "points of 2 (x,z) or 3"),
        (["--waypoints", "0.05,a", "--durations", "3"], "bad waypoint coordinate"),
        (["--waypoints", "0.05,0;0,0", "--durations", "3"], "2 stages need 2 durations"),
        (["--waypoints", "0.05,0", "--durations", "1", "--ta", "0.5"], "twice the acceleration"),
    ],
)
def test_waypoint_errors(capsys, argv, message):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pinuam simulate: error: ") and message in err
    assert err.count("\n") == 1
