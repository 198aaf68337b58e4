"""Executors: serial, local processes and Dask give identical results; dask stays optional."""

from __future__ import annotations

import dataclasses
import io
import math
import subprocess
import sys
import threading

import pytest

import pinuam
from pinuam import executors
from pinuam.errors import ParameterError
from pinuam.sweep import SweepGrid, run_sweep
from pinuam.workspace import scan

#: Six directions, short cap: every stop reason but EE error shows up, in ~1 s serial.
SCAN = {"rays": 6, "t_cap": 4.0}


def _square(x):  # module level: picklable for the process pool
    return x * x


def _fail_on_three(x):
    if x == 3:
        raise RuntimeError("task 3 failed")
    return x


@pytest.fixture(scope="module")
def serial_scan(uam3):
    return scan(uam3, workers=1, **SCAN)


def test_choose_executor():
    assert executors.choose_executor("auto", workers=1) == ("serial", 1)
    assert executors.choose_executor("auto", workers=4, n_tasks=2) == ("process", 2)
    assert executors.choose_executor("auto", workers=4, n_tasks=1) == ("serial", 1)
    assert executors.choose_executor("auto", workers=2, scheduler="tcp://127.0.0.1:8786") == (
        "dask",
        2,
    )
    assert executors.choose_executor("serial", workers=8) == ("serial", 1)
    for bad in (
        {"executor": "threads"},
        {"workers": 0},
        {"workers": True},
        {"executor": "dask"},
        {"executor": "process", "scheduler": "tcp://h:1"},
        {"scheduler": "tcp://host"},
        {"scheduler": "tcp://host:99999"},
    ):
        with pytest.raises(ParameterError) as exc:
            executors.choose_executor(**bad)
        assert "\n" not in str(exc.value)


def test_run_tasks_process_pool_returns_every_index():
    out = dict(executors.run_tasks(_square, range(7), workers=2))
    assert out == {i: i * i for i in range(7)}
    assert dict(executors.run_tasks(_square, range(3), executor="serial")) == {0: 0, 1: 1, 2: 4}


def test_a_raising_task_propagates_and_the_pool_shuts_down():
    with pytest.raises(RuntimeError, match="task 3 failed"):
        list(executors.run_tasks(_fail_on_three, range(6), workers=2))
    # the pool's workers are gone
    assert not [
        p
        for p in __import__("multiprocessing").active_children()
        if "Process" in type(p).__name__ and p.is_alive()
    ]


def test_cached_uam_once_per_thread(uam3):
    spec = uam3.spec()
    a = executors.cached_uam(spec)
    assert executors.cached_uam(dataclasses.replace(spec)) is a  # equal spec: a cache hit
    assert a.n_dof == 3 and a is not uam3
    other = []
    t = threading.Thread(target=lambda: other.append(executors.cached_uam(spec)))
    t.start()
    t.join()
    assert other[0] is not a  # one Pinocchio data per thread
    assert executors.cached_uam(pinuam.UAM.planar(4).spec()).n_dof == 4


def test_serial_scan_shows_the_stop_reasons(serial_scan):
    reasons = set(serial_scan.reasons)
    assert {"uav_translation", "joint_speed"} <= reasons


def test_process_scan_identical_to_serial(uam3, serial_scan):
    par = scan(uam3, workers=2, **SCAN)
    assert par.executor == "process" and par.workers == 2
    assert par.rays == serial_scan.rays  # exact float equality, every field
    assert par.area_m2 == serial_scan.area_m2
    assert par.stop_counts() == serial_scan.stop_counts()


def test_default_path_does_not_import_dask():
    code = (
        "import sys, pinuam\n"
        "from pinuam.workspace import scan\n"
        "from pinuam.cli import build_parser\n"
        "build_parser()\n"
        "if __name__ == '__main__':\n"
        "    s = scan(pinuam.UAM.planar(3), rays=2, t_cap=0.2, workers=2)\n"
        "    assert s.executor == 'process', s.executor\n"
        "    bad = sorted(m for m in sys.modules if m.split('.')[0] in ('dask', 'distributed'))\n"
        "    assert not bad, bad\n"
        "    print('ok')\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_progress_bar_without_a_terminal():
    buf = io.StringIO()
    bar = executors.ProgressBar(20, "rays", stream=buf)
    for i in range(1, 21):
        bar(i, 20)
    bar.close()
    assert buf.getvalue() == ""  # silent unless forced (tests/test_progress.py)


# ---------------------------------------------------------------------- Dask
@pytest.fixture(scope="module")
def dask_cluster():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    try:
        yield cluster
    finally:
        cluster.close()
        assert cluster.status.name == "closed"


def test_dask_scan_identical_to_serial(uam3, serial_scan, dask_cluster):
    d = scan(uam3, scheduler=dask_cluster.scheduler_address, **SCAN)
    assert d.executor == "dask"
    assert d.rays == serial_scan.rays
    assert d.area_m2 == serial_scan.area_m2


def test_dask_with_a_client_and_a_sweep(dask_cluster, tmp_path):
    from distributed import Client

    grid = SweepGrid(k0=(0.0, 2000.0), dof=(3,), controller=("nullspace",))
    serial = run_sweep(grid, tmp_path / "serial.csv", t_max=0.3, workers=1)
    with Client(dask_cluster) as client:
        d = run_sweep(grid, tmp_path / "dask.csv", t_max=0.3, scheduler=client)
        assert client.status == "running"  # a caller's client is left open
    assert d.executor == "dask"
    strip = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in serial.rows]
    assert [{k: v for k, v in r.items() if k != "wall_time_s"} for r in d.rows] == strip


def test_ray_angles_are_exact():
    from pinuam.workspace import ray_angles

    a = ray_angles(720)
    assert a[0] == 0.0 and a[180] == pytest.approx(math.pi / 2, abs=1e-15)
    assert len(a) == 720 and a[-1] < 2 * math.pi


def test_cli_workspace_and_sweep_on_dask(dask_cluster, tmp_path, capsys):
    import json

    from pinuam.cli import main

    addr = dask_cluster.scheduler_address
    assert (
        main(
            [
                "workspace",
                "--dof",
                "3",
                "--rays",
                "4",
                "--t-cap",
                "0.5",
                "--scheduler",
                addr,
                "--json",
                "--no-progress",
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert d["executor"] == "dask" and d["rays"] == 4 and d["stop_counts"]["time_cap"] == 4
    out = tmp_path / "s.csv"
    assert (
        main(
            [
                "sweep",
                "--k0",
                "0,2000",
                "--dof",
                "3",
                "--t-max",
                "0.2",
                "--scheduler",
                addr,
                "--output",
                str(out),
                "--json",
                "--no-progress",
            ]
        )
        == 0
    )
    d = json.loads(capsys.readouterr().out)
    assert d["executor"] == "dask" and d["computed"] == 2


def test_sigterm_leaves_no_worker_process_behind():
    """SIGTERM during a parallel scan: exit 143, and the whole process group is gone."""
    import os
    import signal
    import subprocess
    import sys
    import time

    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "pinuam",
            "workspace",
            "--dof",
            "3",
            "--rays",
            "400",
            "--workers",
            "2",
            "--no-progress",
            "--engine",
            "python",  # the reference loop: the workers stay busy long enough
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    pgid = os.getpgid(proc.pid)
    try:
        time.sleep(4.0)  # workers started and busy
        assert proc.poll() is None
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
        assert proc.returncode == 128 + signal.SIGTERM, err
        assert b"terminated (SIGTERM)" in err
        deadline = time.time() + 10
        while time.time() < deadline:
            try:
                os.killpg(pgid, 0)
            except ProcessLookupError:
                break
            time.sleep(0.2)
        else:
            raise AssertionError("worker processes outlived the terminated scan")
    finally:
        try:
            os.killpg(pgid, signal.SIGKILL)
        except ProcessLookupError:
            pass
