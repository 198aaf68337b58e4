"""Every number a violation or warning quotes is in the array it names (issue 19)."""

from __future__ import annotations

import re

import numpy as np
import pytest

import pinuam
from pinuam import UAM
from pinuam.actuation.rotors import default_rotors, paper_default
from pinuam.sim.full_plant import FullPlant
from pinuam.trajectories import Waypoints
from pinuam.violations import (
    SATURATION_KINDS,
    Violation,
    ViolationKind,
    _sig3,
    check_run,
    joint_torques,
    rotor_thrusts_for,
    summary_lines,
)

K = ViolationKind
NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _array(result, name, uam, rotors):
    """The array a violation names: a result field, an extra, or a named reconstruction."""
    if name == "inverse_dynamics":
        return joint_torques(uam, result)
    if name == "rotor_thrust_needed":
        return rotor_thrusts_for(result, rotors)
    if name in result.extras:
        return np.asarray(result.extras[name], float)
    return np.asarray(getattr(result, name), float)


def _column(result, v, name, uam, rotors):
    a = _array(result, name, uam, rotors)
    return a if a.ndim == 1 else a[:, v.index - 1]


def _quoted(v: Violation, count: int) -> set[str]:
    """The texts a line about ``v`` may quote: its values, limits, times and counts."""
    values = [v.worst_value, v.limit, abs(v.limit), v.first_time_s]
    values += [x for x in (v.other_limit, v.achieved, v.duration_s) if x is not None]
    if v.other_limit is not None:
        values.append(abs(v.other_limit))
    allowed = {_sig3(float(x)) for x in values}
    allowed |= {_sig3(float(x)).lstrip("-") for x in values}
    return allowed | {str(v.index), str(count), "0"}


def _check(result, uam, rotors):
    vs = result.violations
    assert vs, "the run should cross some limit"
    for v in vs:
        col = _column(result, v, v.source, uam, rotors)
        ok = col[np.isfinite(col)]
        # the quoted peak is an extreme of the array it names
        assert v.worst_value in (ok.max(), ok.min()), (v, v.source)
        if v.kind in SATURATION_KINDS:
            assert v.source.endswith("_cmd") and v.duration_s > 0
            if v.achieved is not None:
                gave = _column(result, v, v.achieved_source, uam, rotors)
                assert np.any(gave == v.achieved), (v, v.achieved_source)
        # every number of its line is one of its own (in the array, a limit, a time)
        allowed = _quoted(v, 1)
        for token in NUMBER.findall(v.describe()):
            assert token in allowed or token.lstrip("-") in allowed, (token, v.describe())
    for line in summary_lines(vs):
        kind = next(k for k in K if line.startswith(f"warning: {_head(k)}"))
        group = [v for v in vs if v.kind is kind]
        allowed = set().union(*(_quoted(v, len(group)) for v in group))
        for token in NUMBER.findall(line):
            assert token in allowed or token.lstrip("-") in allowed, (token, line)


def _head(kind):
    from pinuam.violations import _SUMMARY_HEAD

    return _SUMMARY_HEAD[kind]


@pytest.fixture(scope="module")
def hextilt():
    return UAM.from_example_robot_data("hextilt_flying_arm_5")


@pytest.mark.parametrize(
    ("controller", "trajectory", "t_max"),
    [("nullspace", "horizontal-line", None), ("pseudoinverse", "circle", 8.0)],
)
def test_hextilt_full_plant_quotes_only_recorded_values(hextilt, controller, trajectory, t_max):
    r = pinuam.simulate(hextilt, trajectory, controller, plant="full", t_max=t_max)
    _check(r, hextilt, default_rotors(hextilt))
    tau = r.extras["joint_torque"]
    for v in r.violations:
        if v.kind is K.JOINT_TORQUE:  # an achieved torque past the effort limit
            assert abs(v.worst_value) <= np.abs(tau).max()
    # the servos clip: the torque commands are saturation, not reached torques
    assert not any(v.kind is K.JOINT_TORQUE for v in r.violations)
    assert all(v.source != "joint_torque_cmd" or v.kind is K.SERVO_SATURATION for v in r.violations)


def test_planar_full_plant_saturation_is_reported_as_such():
    uam = UAM.planar(4)
    plant = FullPlant(effort_limit=0.02, velocity_limit=0.5)
    r = pinuam.simulate(uam, "circle", "nullspace", plant=plant, t_max=2.0)
    _check(r, uam, default_rotors(uam))
    kinds = {v.kind for v in r.violations}
    assert K.SERVO_SATURATION in kinds and K.RATE_SATURATION in kinds
    sat = next(v for v in r.violations if v.kind is K.SERVO_SATURATION)
    assert abs(sat.achieved) <= 0.02 + 1e-12 < abs(sat.worst_value)
    line = sat.describe()
    assert line.startswith(f"servo {sat.index} torque saturated: asked ")
    assert "gave" in line and "(limit ±0.0200 N·m) for " in line


def test_paper_plant_quotes_only_recorded_or_reconstructed_values():
    uam = UAM.planar(4)
    r = pinuam.simulate(uam, Waypoints([[0, 0], [2.0, 0]], durations=(5,)), "nullspace")
    rotors = paper_default()
    r.violations = check_run(r, uam, rotors=rotors)
    _check(r, uam, rotors)
    assert {v.source for v in r.violations} <= {"qd", "joint_torque", "rotor_thrust_needed"}
