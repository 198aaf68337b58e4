"""Nothing left behind: a model passed to ``simulate`` goes when its last user does.

Issue 20: every model passed to ``simulate`` stayed in memory (938 MiB after 1,500
models), kept by the module-level table of :func:`pinuam.control.objectives.
body_kinematics`, a weak-key table whose values held their own key.
"""

from __future__ import annotations

import gc
import os
import sys
import weakref

import numpy as np
import pytest

from pinuam import UAM, simulate
from pinuam.control.objectives import body_kinematics

#: Short runs (25 steps): the test is about what stays, not about the loop.
T_MAX = 0.05


def _rss_mib() -> float:
    """The resident set size of this process [MiB] (Linux's /proc/self/statm)."""
    with open("/proc/self/statm") as f:
        pages = int(f.read().split()[1])
    return pages * os.sysconf("SC_PAGE_SIZE") / 2**20


@pytest.mark.parametrize("engine", ["python", "auto"])
def test_a_simulated_model_is_collected_once_its_result_is_dropped(engine):
    uam = UAM.planar(4)
    result = simulate(uam, t_max=T_MAX, engine=engine)
    ref = weakref.ref(uam)
    del uam
    gc.collect()
    # the Result keeps what it needs (arrays and the model's spec), not the model
    assert ref() is None
    assert result.meta.model is not None and result.n_steps > 0
    del result


def test_body_kinematics_is_shared_per_model_and_goes_with_it():
    uam = UAM.planar(3)
    a, b = body_kinematics(uam), body_kinematics(uam)
    assert a is b and a.uam is uam
    assert body_kinematics(uam, (0, 2)) is not a
    ref = weakref.ref(uam)
    del uam, a, b
    gc.collect()
    assert ref() is None


def test_a_shallow_copy_gets_its_own_body_kinematics():
    import copy

    uam = UAM.planar(3)
    body_kinematics(uam)
    twin = copy.copy(uam)
    assert body_kinematics(twin).uam is twin
    assert body_kinematics(uam).uam is uam


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/self/statm")
def test_many_models_in_one_process_do_not_grow_memory():
    """300 models, each simulated once: growth bounded and no model left alive.

    Before the fix each model kept ~0.5 MiB (its Pinocchio model, data and the run's
    evaluator): 300 models grew the process by 75-150 MiB. The issue's figure is at
    most 50 MiB for 1,500 models; 300 get a fifth of it and some slack (allocator).
    """
    simulate(UAM.planar(4), t_max=T_MAX)  # warm up: imports, the compiled loop
    gc.collect()
    before = _rss_mib()
    refs = []
    for _ in range(300):
        uam = UAM.planar(4)
        result = simulate(uam, t_max=T_MAX)
        assert np.isfinite(result.metrics().max_ee_error_m)
        refs.append(weakref.ref(uam))
        del uam, result
    gc.collect()
    assert sum(r() is not None for r in refs) == 0
    assert _rss_mib() - before < 25.0


def test_the_per_model_tables_drop_a_model_they_outlive():
    """The weak-key tables of the posture, rotors and limit checks let their model go."""
    from pinuam.actuation.rotors import _DEFAULT_ROTORS, default_rotors
    from pinuam.posture import _PAPER_POSTURES, paper_posture
    from pinuam.violations import _POOLS, step_generalized_forces

    uam = UAM.planar(4)
    result = simulate(uam, t_max=T_MAX)
    paper_posture(uam)
    default_rotors(uam)
    step_generalized_forces(uam, result)
    assert uam in _PAPER_POSTURES and uam in _DEFAULT_ROTORS and uam.model in _POOLS
    sizes = len(_PAPER_POSTURES), len(_DEFAULT_ROTORS), len(_POOLS)
    refs = [weakref.ref(uam), weakref.ref(uam.model)]
    del uam, result
    gc.collect()
    assert all(r() is None for r in refs)
    assert (len(_PAPER_POSTURES), len(_DEFAULT_ROTORS), len(_POOLS)) == tuple(n - 1 for n in sizes)
