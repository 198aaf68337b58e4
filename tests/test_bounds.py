"""Bounds of :mod:`pinuam.params`: a run too big is refused in one line, before any work.

Issue 20: ``simulate --dof 100000`` and the robot ``planar-1000000dof`` hung, 1,000 to
2,000 joints and ``--dt 1e-9`` raised ``MemoryError``, ``--rays 1e8`` took 6.5 GB.
"""

from __future__ import annotations

import gc
import tracemalloc

import pytest

from pinuam import UAM, PaperParams, ParameterError, simulate
from pinuam import params as bounds
from pinuam.cli import main
from pinuam.params import check_rays, check_run_memory, check_steps
from pinuam.sim.full_plant import FullPlant
from pinuam.sim.setup import run_columns


def _one_line_cli_error(capsys, argv: list[str], word: str) -> None:
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and word in err, err


# ------------------------------------------------------------------------- joints
@pytest.mark.parametrize("n", [bounds.MAX_DOF + 1, 100_000, 1_000_000])
def test_too_many_joints_are_refused_before_the_model_is_built(n):
    with pytest.raises(ParameterError, match="MAX_DOF") as info:
        UAM.planar(n)
    assert "\n" not in str(info.value) and str(n) in str(info.value)
    with pytest.raises(ParameterError, match="MAX_DOF"):
        PaperParams(n_dof=n)


def test_the_largest_arm_allowed_builds():
    assert PaperParams(n_dof=bounds.MAX_DOF).n_dof == bounds.MAX_DOF


def test_a_robot_name_past_the_joint_bound_is_refused():
    from pinuam.experiment import _robot_from_name

    with pytest.raises(ParameterError, match="MAX_DOF"):
        _robot_from_name("planar-1000000dof")


def test_simulate_bounds_the_joints_of_any_model(uam4, monkeypatch):
    monkeypatch.setattr(bounds, "MAX_DOF", 3)  # the bound is read when checked
    with pytest.raises(ParameterError, match="arm joints.*MAX_DOF"):
        simulate(uam4, t_max=0.01)


def test_cli_dof_bound(capsys):
    _one_line_cli_error(capsys, ["simulate", "--dof", "100000"], "--dof must be an integer")


# -------------------------------------------------------------------------- steps
@pytest.mark.parametrize("dt", [1e-9, 1e-300])
def test_too_many_steps_are_refused(uam3, dt):
    with pytest.raises(ParameterError, match="MAX_STEPS") as info:
        simulate(uam3, dt=dt)
    assert "\n" not in str(info.value)


def test_too_many_physics_steps_are_refused(uam3):
    with pytest.raises(ParameterError, match="physics_dt.*MAX_STEPS"):
        simulate(uam3, plant=FullPlant(physics_dt=1e-9), t_max=1.0)


def test_check_steps_takes_the_bound_and_refuses_past_it():
    check_steps(float(bounds.MAX_STEPS))
    for steps in (bounds.MAX_STEPS + 1.0, float("inf"), float("nan")):
        with pytest.raises(ParameterError, match="MAX_STEPS"):
            check_steps(steps)


def test_cli_dt_bound(capsys):
    _one_line_cli_error(capsys, ["simulate", "--dt", "1e-9"], "MAX_STEPS")


# ------------------------------------------------------------------------- memory
def test_a_run_over_the_memory_cap_is_refused(uam3, monkeypatch):
    rows = 7500 + 1  # the paper's 15 s at 2 ms
    need = rows * run_columns(uam3) * 8
    monkeypatch.setattr(bounds, "available_memory", lambda: None)
    monkeypatch.setattr(bounds, "MAX_RUN_BYTES", need - 8)
    with pytest.raises(ParameterError, match="MAX_RUN_BYTES") as info:
        simulate(uam3)
    assert "\n" not in str(info.value) and f"{rows} rows" in str(info.value)
    monkeypatch.setattr(bounds, "MAX_RUN_BYTES", need)
    check_run_memory(rows, run_columns(uam3))  # at the cap: accepted


def test_the_memory_cap_follows_the_memory_available(monkeypatch):
    monkeypatch.setattr(bounds, "available_memory", lambda: 2 * 2**20)  # 2 MiB free
    with pytest.raises(ParameterError, match="MAX_MEMORY_FRACTION"):
        check_run_memory(1000, 200)  # 1.5 MiB > half of 2 MiB
    check_run_memory(100, 200)


def test_available_memory_is_a_positive_count_or_unknown():
    avail = bounds.available_memory()
    assert avail is None or avail > 0


@pytest.mark.parametrize("engine", ["python", "auto"])
@pytest.mark.parametrize("plant", ["paper", "full"])
def test_run_columns_bounds_the_measured_peak(uam4, plant, engine):
    """The estimate is not below what a run's peak grows by per row (tracemalloc)."""
    simulate(uam4, "circle", t_max=0.1, plant=plant, engine=engine)  # warm up
    peaks = []
    for t_max in (0.5, 1.5):
        gc.collect()
        tracemalloc.start()
        r = simulate(uam4, "circle", t_max=t_max, plant=plant, engine=engine)
        peaks.append((len(r.t), tracemalloc.get_traced_memory()[1]))
        tracemalloc.stop()
        del r
    (r1, p1), (r2, p2) = peaks
    per_row = (p2 - p1) / (r2 - r1) / 8
    estimate = run_columns(uam4, full_plant=plant == "full")
    assert 0 < per_row <= estimate
    assert estimate < 3.0 * per_row  # an estimate, not a blanket


# --------------------------------------------------------------------------- rays
def test_check_rays():
    assert check_rays(720) == 720
    for bad in (0, bounds.MAX_RAYS + 1, 10**8, 1.5, True):
        with pytest.raises(ParameterError, match="rays"):
            check_rays(bad)


def test_cli_rays_bound(capsys):
    _one_line_cli_error(capsys, ["workspace", "--rays", "100000000", "--quiet"], "MAX_RAYS")


def test_a_batch_is_bounded_as_one_run(uam3, monkeypatch):
    """The runs of a batch advance together, so their arrays are summed."""
    from pinuam import SimOptions, simulate_batch

    rows = 500 + 1  # 1 s at 2 ms
    one = rows * run_columns(uam3) * 8
    monkeypatch.setattr(bounds, "available_memory", lambda: None)
    monkeypatch.setattr(bounds, "MAX_RUN_BYTES", int(1.5 * one))
    opts = SimOptions(t_max=1.0)
    assert len(simulate_batch(uam3, ["circle"], options=opts)) == 1
    with pytest.raises(ParameterError, match="batch of 2 runs.*fewer runs") as info:
        simulate_batch(uam3, ["circle"] * 3, options=opts)
    assert "\n" not in str(info.value)


def test_check_run_size_lets_a_caller_check_its_own_runs_up_front(uam3):
    from pinuam.sim.setup import check_run_size

    check_run_size(uam3, 15.0, 2e-3)
    check_run_size(uam3, 15.0, 2e-3, FullPlant())
    with pytest.raises(ParameterError, match="MAX_STEPS"):
        check_run_size(uam3, 1e9, 2e-3)  # a workspace ray's time cap of 1e9 s
    with pytest.raises(ParameterError, match="physics_dt"):
        check_run_size(uam3, 15.0, 2e-3, FullPlant(physics_dt=1e-8))


def test_a_workspace_scan_is_bounded_before_any_ray() -> None:
    """The library's scan, not only the CLI: rays and each ray's time cap (issue 20)."""
    from pinuam import workspace

    uam = UAM.planar(3)
    with pytest.raises(ParameterError, match="MAX_RAYS"):
        workspace.scan(uam, rays=10**8, executor="serial")
    with pytest.raises(ParameterError, match="MAX_STEPS|memory"):
        workspace.scan(uam, rays=4, t_cap=1e9, executor="serial")
