"""Ctrl-C stops a run ``interrupted`` and keeps its rows (``RunInterrupted``), in both loops."""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np
import pytest

import pinuam
from pinuam.control.base import IKController
from pinuam.errors import RunInterrupted
from pinuam.sim import RunSpec, fast

ENGINES = ["python"] + (["compiled"] if fast.available() else [])


class SlowGram(IKController):
    """Eq. 9, slowed down so that a run lasts long enough to be interrupted."""

    name = "slow-gram"

    def joint_velocity(self, kin, B_v_task):
        time.sleep(2e-4)
        J = kin.B_J_task
        return J.T @ np.linalg.solve(J @ J.T, B_v_task)


def sigint_after(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


@pytest.mark.parametrize("engine", ENGINES)
def test_ctrl_c_keeps_the_rows_computed_so_far(engine) -> None:
    uam = pinuam.UAM.planar(4)
    timer = sigint_after(0.3)
    try:
        with pytest.raises(RunInterrupted) as info:
            pinuam.simulate(uam, "circle", SlowGram(), engine=engine)
    finally:
        timer.cancel()
    assert isinstance(info.value, KeyboardInterrupt)
    r = info.value.result
    assert r.stop_reason == "interrupted" and r.meta.engine == engine
    assert 0 < r.n_steps < 7500
    assert np.all(np.isfinite(r.q)) and r.q.shape[0] == r.n_steps + 1
    # the rows kept are the uninterrupted run's rows
    ref = pinuam.simulate(uam, "circle", "pseudoinverse", t_max=r.t[-1], engine=engine)
    np.testing.assert_allclose(r.q, ref.q[: r.n_steps + 1], rtol=0, atol=1e-9)


@pytest.mark.skipif(not fast.available(), reason=str(fast.unavailable_reason()))
def test_ctrl_c_stops_a_compiled_batch_between_blocks() -> None:
    """No Python part: the compiled loop itself looks for a pending Ctrl-C."""
    hextilt = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    specs = [
        RunSpec(trajectory="horizontal-line", controller="pseudoinverse", plant="full")
        for _ in range(8)
    ]
    timer = sigint_after(0.3)
    try:
        with pytest.raises(RunInterrupted) as info:
            pinuam.simulate_runs(hextilt, specs)
    finally:
        timer.cancel()
    results = info.value.results
    assert len(results) == 8
    assert {str(r.stop_reason) for r in results} == {"interrupted"}
    assert all(0 < r.n_steps < 30000 for r in results)
