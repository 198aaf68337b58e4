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


# ---------------------------------------------------------------------- process hygiene
def _workspace_cmd(*extra):
    return [sys.executable, "-m", "pinuam", "workspace", "--dof", "3", "--quiet", *extra]


@pytest.mark.parametrize("command", ["workspace", "sweep"])
def test_sigkill_of_the_command_leaves_no_descendant(command, tmp_path):
    """SIGKILL mid-run: the forkserver, the resource tracker and the workers all end."""
    import time

    psutil = pytest.importorskip("psutil")
    if command == "workspace":
        cmd = _workspace_cmd("--rays", "400", "--workers", "2", "--engine", "python")
    else:
        k0 = ",".join(str(10 * i) for i in range(400))
        cmd = [sys.executable, "-m", "pinuam", "sweep", "--k0", k0, "--dof", "3", "--t-max",
               "60", "--workers", "2", "--quiet", "--output", str(tmp_path / "s.csv")]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    kids = []
    try:
        parent = psutil.Process(proc.pid)
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:  # 2 workers + the forkserver + the tracker
            kids = parent.children(recursive=True)
            if len(kids) >= 4:
                break
            time.sleep(0.05)
        assert len(kids) >= 4, f"the scan started {len(kids)} processes"
        time.sleep(1.0)  # the workers are busy with their first batches
        assert proc.poll() is None
        proc.kill()
        proc.wait(timeout=10)
        _, alive = psutil.wait_procs(kids, timeout=5)
        assert not alive, f"{len(alive)} descendants outlived the killed scan"
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for kid in kids:  # only the processes of this command
            try:
                kid.kill()
            except psutil.Error:
                pass


def test_workers_end_when_the_lifeline_closes():
    """The worker's watch thread ends the process at EOF on its lifeline (no parent left)."""
    import multiprocessing

    ctx = multiprocessing.get_context("spawn")
    reader, writer = ctx.Pipe(duplex=False)
    code = (
        "import sys, time\n"
        "from multiprocessing.connection import Connection\n"
        "from pinuam import executors\n"
        "executors._init_process_worker(Connection(int(sys.argv[1]), writable=False))\n"
        "time.sleep(30)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code, str(reader.fileno())], pass_fds=(reader.fileno(),)
    )
    try:
        reader.close()
        writer.close()  # the "parent" is gone: the only write end closes
        assert proc.wait(timeout=20) == 1
    finally:
        if proc.poll() is None:
            proc.kill()


# ---------------------------------------------------------------------- scans from scripts
README_SNIPPET = """\
import pathlib
import pinuam
from pinuam import workspace

with open(pathlib.Path(__file__).with_suffix(".log"), "a") as log:  # top-level work
    log.write("top level ran\\n")
{guard}scan = workspace.scan(pinuam.UAM.planar(3), rays=4, t_cap=0.3, workers=2)
{indent}print(scan.executor, len(scan.rays))
"""


@pytest.mark.parametrize("guard", [False, True])
def test_a_script_scans_without_rerunning_its_top_level(tmp_path, guard):
    """The README snippet as a script, guard or no guard: its top level runs once."""
    indent = "    " if guard else ""
    text = README_SNIPPET.format(
        guard='if __name__ == "__main__":\n    ' if guard else "", indent=indent
    )
    script = tmp_path / "scan_script.py"
    script.write_text(text)
    out = subprocess.run(
        [sys.executable, str(script)], capture_output=True, text=True, timeout=120, cwd=tmp_path
    )
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["process", "4"]
    assert script.with_suffix(".log").read_text().splitlines() == ["top level ran"]


def test_worker_context_leaves_out_the_parents_main():
    from multiprocessing import spawn

    ctx = executors.worker_context("spawn")
    assert executors.worker_context("forkserver").get_start_method() == "forkserver"
    with pytest.raises(ParameterError, match="unknown start method"):
        executors.worker_context("threads")
    executors._launch.clean = True
    try:
        assert "init_main_from_path" not in spawn.get_preparation_data("x")
        assert "init_main_from_name" not in spawn.get_preparation_data("x")
    finally:
        executors._launch.clean = False
    assert ctx.get_start_method() == "spawn"
    got = dict(executors.run_tasks(_square, [1, 2, 3], workers=2, start_method="spawn"))
    assert got == {0: 1, 1: 4, 2: 9}


# ---------------------------------------------------------------------- Dask faults
def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _stop_group(proc):
    """End a process started in its own session, with its children (SIGCONT first)."""
    import os
    import signal

    for sig in (signal.SIGCONT, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
    proc.wait(timeout=10)


@pytest.fixture
def dask_processes():
    """A real scheduler and one worker on 127.0.0.1, as processes this test can kill."""
    import time

    pytest.importorskip("distributed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "start_new_session": True}
    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", str(port), "--no-dashboard"], **quiet,
    )  # fmt: skip
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
         "--no-nanny", "--no-dashboard"], **quiet,
    )  # fmt: skip
    try:
        from distributed import Client

        deadline = time.monotonic() + 60
        while True:  # the worker has joined
            try:
                with Client(address, timeout="2s", set_as_default=False) as c:
                    if c.scheduler_info()["workers"]:
                        break
            except OSError:
                pass
            assert time.monotonic() < deadline, "the Dask cluster did not start"
            time.sleep(0.5)
        yield address, sched
    finally:
        _stop_group(worker)
        _stop_group(sched)


def _rows(path):
    try:
        return max(0, len(path.read_text().splitlines()) - 1)
    except FileNotFoundError:
        return 0


def _fault_mid_run(cmd, path, sched, fault):
    """Start ``cmd``, apply ``fault`` to the scheduler once rows are on disk; (rc, stderr, s)."""
    import signal
    import time

    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 60
        while _rows(path) < 2 and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        assert proc.poll() is None and _rows(path) >= 2, "no rows before the fault"
        sched.send_signal(signal.SIGKILL if fault == "kill" else signal.SIGSTOP)
        t0 = time.monotonic()
        _, err = proc.communicate(timeout=executors.DASK_TIMEOUT_S + 20)
        return proc.returncode, err, time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


SLOW_SCAN = ("--rays", "240", "--t-cap", "1", "--engine", "python", "--workers", "8")


@pytest.mark.slow
@pytest.mark.parametrize("fault", ["kill", "stop"])
def test_a_lost_or_stopped_scheduler_is_one_line_and_the_rows_stay(dask_processes, tmp_path, fault):
    from pinuam.workspace import read_scan_csv

    address, sched = dask_processes
    path = tmp_path / "ws.csv"
    cmd = _workspace_cmd(*SLOW_SCAN, "--scheduler", address, "--output", str(path))
    rc, err, seconds = _fault_mid_run(cmd, path, sched, fault)
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("pinuam workspace: error: ")
    assert address in lines[0] and "run the same scan (command) again to resume" in lines[0]
    assert seconds < executors.DASK_TIMEOUT_S + 5
    kept = read_scan_csv(path)  # a valid file: the rows written so far
    assert len(kept) >= 2 and f"{len(kept)} of 240 rays are in {path}" in lines[0]


@pytest.mark.slow
def test_a_sweep_on_a_killed_scheduler_is_one_line(dask_processes, tmp_path):
    from pinuam.sweep import read_sweep

    address, sched = dask_processes
    path = tmp_path / "sweep.csv"
    k0 = ",".join(str(100 * i) for i in range(60))
    cmd = [sys.executable, "-m", "pinuam", "sweep", "--k0", k0, "--dof", "3", "--t-max", "1",
           "--workers", "8", "--quiet", "--scheduler", address, "--output", str(path)]  # fmt: skip
    rc, err, seconds = _fault_mid_run(cmd, path, sched, "kill")
    assert rc == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "run the same sweep (command) again to resume" in lines[0], err
    assert seconds < executors.DASK_TIMEOUT_S + 5
    assert len(read_sweep(path)) >= 2


def test_a_mute_scheduler_is_refused_within_the_timeout(tmp_path):
    """A port on 127.0.0.1 that accepts connections and never answers."""
    import socket
    import time

    pytest.importorskip("distributed")
    with socket.socket() as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)
        address = f"tcp://127.0.0.1:{listener.getsockname()[1]}"
        t0 = time.monotonic()
        out = subprocess.run(
            _workspace_cmd("--rays", "4", "--scheduler", address),
            capture_output=True,
            text=True,
            timeout=executors.DASK_TIMEOUT_S + 30,
        )
        seconds = time.monotonic() - t0
    assert out.returncode == 2, out.stderr
    assert out.stderr.strip().splitlines() == [
        f"pinuam workspace: error: cannot connect to the Dask scheduler at {address}: "
        f"no answer within {executors.DASK_TIMEOUT_S:g} s"
    ]
    assert seconds < executors.DASK_TIMEOUT_S + 15  # the interpreter's start included
