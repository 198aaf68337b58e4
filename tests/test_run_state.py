"""A run advanced from outside (``start_run`` / ``RunState``) is the run ``simulate`` makes."""

from __future__ import annotations

import numpy as np
import pytest

import pinuam
from pinuam.sim import SimOptions, fast
from pinuam.sim.loop import start_run

ENGINES = ["python"] + (["compiled"] if fast.available() else [])


@pytest.fixture(scope="module")
def uam4() -> pinuam.UAM:
    return pinuam.UAM.planar(4)


@pytest.mark.parametrize("engine", ENGINES)
def test_advancing_in_pieces_is_the_whole_run(uam4, engine) -> None:
    opts = SimOptions(t_max=1.0, engine=engine)
    whole = pinuam.simulate(uam4, "circle", "nullspace", options=opts)
    state = start_run(uam4, "circle", "nullspace", options=opts)
    assert state.k == 0 and state.stop_reason is None
    np.testing.assert_array_equal(state.q[7:], whole.q[0])
    np.testing.assert_array_equal(state.q[:3], whole.W_p_B[0])
    taken = [state.advance(n) for n in (1, 7, 100, 33, 10_000)]
    assert sum(taken) == whole.n_steps == state.k and taken[-1] == whole.n_steps - 141
    assert state.stop_reason == whole.stop_reason == "time_cap"
    assert state.advance(5) == 0  # ended: nothing more
    r = state.result()
    assert r.meta.engine == engine
    for name in ("q", "W_p_B", "W_quat_B", "B_nu_B", "W_p_EE"):
        np.testing.assert_allclose(getattr(r, name), getattr(whole, name), rtol=0, atol=1e-12)


@pytest.mark.parametrize("engine", ENGINES)
def test_the_state_between_calls_is_the_recorded_row(uam4, engine) -> None:
    state = start_run(uam4, "horizontal-line", "pseudoinverse", options=SimOptions(engine=engine))
    state.advance(250)
    whole = pinuam.simulate(uam4, "horizontal-line", "pseudoinverse", engine=engine, t_max=0.5)
    np.testing.assert_allclose(state.q[7:], whole.q[250], rtol=0, atol=1e-12)
    np.testing.assert_allclose(state.q[:3], whole.W_p_B[250], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match="read-only"):
        state.q[0] = 1.0


@pytest.mark.parametrize("engine", ENGINES)
def test_a_stop_ends_the_stepping(uam4, engine) -> None:
    from pinuam.sim import StopCriteria

    opts = SimOptions(engine=engine, stop=StopCriteria(max_ee_error=1e-9))
    state = start_run(uam4, "circle", "pseudoinverse", options=opts)
    while state.advance(16):
        pass
    whole = pinuam.simulate(uam4, "circle", "pseudoinverse", options=opts)
    assert state.stop_reason == whole.stop_reason == "ee_error" and state.k == whole.n_steps
