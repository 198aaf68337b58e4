"""Failures say so: ``Result.ok`` and exit status 3 for every run that did not end (issue 19)."""

from __future__ import annotations

import dataclasses

import pytest

import pinuam
from pinuam.cli import main
from pinuam.enums import StopReason


@pytest.fixture(scope="module")
def short_run():
    return pinuam.simulate(pinuam.UAM.planar(4), "horizontal-line", "nullspace", t_max=0.1)


@pytest.mark.parametrize("reason", list(StopReason))
def test_ok_is_false_for_every_stop_but_the_asked_end(short_run, reason):
    r = dataclasses.replace(short_run, stop_reason=reason)
    expected = reason in (StopReason.COMPLETED, StopReason.TIME_CAP)
    assert r.ok is expected
    if expected:
        assert r.failure() is None
    else:
        line = r.failure()
        assert line.startswith(f"stopped '{reason}' at t = 0.100 s of ") and "\n" not in line


def test_a_run_stopped_at_a_joint_limit_exits_3_and_says_why(capsys):
    status = main(["simulate", "--robot", "hextilt_flying_arm_5", "--trajectory", "circle",
                   "--controller", "pseudoinverse", "--limits", "--t-max", "4"])  # fmt: skip
    err = capsys.readouterr().err.splitlines()
    assert status == 3
    errors = [x for x in err if x.startswith("error: ")]
    assert len(errors) == 1 and errors[0].startswith("error: stopped 'joint_limit' at t = ")
    assert errors[0].endswith(" of 4.00 s (row " + errors[0].split("(row ")[1])


def test_a_completed_run_with_violations_still_exits_0(capsys):
    status = main(["simulate", "--robot", "hextilt_flying_arm_5", "--trajectory", "circle",
                   "--t-max", "8"])  # fmt: skip
    err = capsys.readouterr().err
    assert status == 0 and "joint position limits crossed" in err and "error:" not in err


def test_a_multi_line_error_message_is_printed_on_one_line(capsys) -> None:
    """A library's exception text (Dask's spans lines) reaches stderr as one line, exit 2."""
    import argparse

    from pinuam.cli import _run
    from pinuam.executors import SchedulerError

    def boom(_args: argparse.Namespace) -> int:
        raise SchedulerError("lost the Dask scheduler: cancelled.\nClient lost the connection.")

    rc = _run(argparse.Namespace(command="sweep", func=boom))
    err = capsys.readouterr().err
    assert rc == 2
    assert err.count("\n") == 1 and "cancelled. Client lost the connection." in err
