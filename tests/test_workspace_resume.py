"""Workspace scans append finished rays to their CSV and resume after an interruption."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest

import pinuam
from pinuam import workspace
from pinuam.errors import ParameterError, PinuamError

SCAN = dict(rays=8, t_cap=0.4, workers=1)


@pytest.fixture(scope="module")
def uam3():
    return pinuam.UAM.planar(3)


@pytest.fixture(scope="module")
def whole(uam3, tmp_path_factory):
    path = tmp_path_factory.mktemp("whole") / "ws.csv"
    return workspace.scan(uam3, output=path, **SCAN), path.read_bytes()


def _interrupt_after(n):
    def progress(done, total):
        if done >= n:
            raise KeyboardInterrupt

    return progress


def test_interrupted_scan_keeps_finished_rays_and_resumes(uam3, whole, tmp_path):
    ref, ref_bytes = whole
    path = tmp_path / "ws.csv"
    with pytest.raises(KeyboardInterrupt):
        workspace.scan(uam3, output=path, progress=_interrupt_after(3), **SCAN)
    rows = workspace.read_scan_csv(path)
    # the third ray's whole batch (two rays a batch here) is on disk
    assert [r.index for _, r in rows] == [0, 1, 2, 3]
    assert [r for _, r in rows] == list(ref.rays[:4])

    seen = []
    res = workspace.scan(uam3, output=path, progress=lambda d, t: seen.append(d), **SCAN)
    assert res.resumed == 4
    assert seen == [4, 5, 6, 7, 8]  # only the missing rays ran
    assert res.rays == ref.rays and res.area_m2 == ref.area_m2
    assert path.read_bytes() == ref_bytes  # the same file as an uninterrupted scan

    again = workspace.scan(uam3, output=path, **SCAN)  # nothing left to do
    assert again.resumed == 8 and again.rays == ref.rays


def test_rows_are_written_as_batches_finish(uam3, tmp_path):
    """A batch's rays are on disk, all of them, before progress hears of the first."""
    path = tmp_path / "ws.csv"
    counts = []

    def progress(done, total):
        counts.append(len(path.read_text().splitlines()) - 1)  # rows on disk already

    workspace.scan(uam3, output=path, progress=progress, **SCAN)
    assert counts == [2, 2, 4, 4, 6, 6, 8, 8]  # batches of two rays (one worker, 8 rays)


def test_settings_mismatch_is_refused_unless_restart(uam3, whole, tmp_path):
    ref, _ = whole
    path = tmp_path / "ws.csv"
    with pytest.raises(KeyboardInterrupt):
        workspace.scan(uam3, output=path, progress=_interrupt_after(2), **SCAN)
    before = path.read_bytes()
    with pytest.raises(PinuamError, match="other settings") as info:
        workspace.scan(uam3, output=path, **{**SCAN, "t_cap": 0.3})
    assert "\n" not in str(info.value)
    assert path.read_bytes() == before  # left alone
    with pytest.raises(PinuamError, match="other settings"):
        workspace.scan(uam3, output=path, **{**SCAN, "rays": 6})
    res = workspace.scan(uam3, output=path, restart=True, **{**SCAN, "t_cap": 0.3})
    assert res.resumed == 0 and len(workspace.read_scan_csv(path)) == 8


def test_partial_last_line_is_dropped(uam3, whole, tmp_path):
    ref, ref_bytes = whole
    path = tmp_path / "ws.csv"
    lines = ref_bytes.decode().splitlines(keepends=True)
    path.write_text("".join(lines[:4]) + lines[4][:25])  # header, 3 rows, a cut row
    res = workspace.scan(uam3, output=path, **SCAN)
    assert res.resumed == 3 and res.rays == ref.rays
    assert path.read_bytes() == ref_bytes


def test_bad_output_files(uam3, tmp_path):
    other = tmp_path / "other.csv"
    other.write_text("a,b\n1,2\n")
    with pytest.raises(PinuamError, match="not a pinuam workspace file"):
        workspace.scan(uam3, output=other, **SCAN)
    with pytest.raises(ParameterError, match=r"must end in \.csv"):
        workspace.scan(uam3, output=tmp_path / "ws.txt", **SCAN)
    assert not (tmp_path / "ws.txt").exists()
    with pytest.raises(FileNotFoundError):
        workspace.scan(uam3, output=tmp_path / "missing" / "ws.csv", **SCAN)


def test_write_csv_round_trips(whole, tmp_path):
    ref, ref_bytes = whole
    path = ref.write_csv(tmp_path / "copy.csv")
    assert path.read_bytes() == ref_bytes
    assert [r for _, r in workspace.read_scan_csv(path)] == list(ref.rays)


ARGS = [
    "workspace",
    "--dof",
    "3",
    "--rays",
    "40",
    "--workers",
    "1",
    "--t-cap",
    "3",
    "--max-uav-translation",
    "off",
    "--max-joint-speed",
    "off",
    "--max-ee-error",
    "off",
    "--engine",
    "python",  # the reference loop: slow enough to be interrupted mid-scan
    "--quiet",
]


@pytest.mark.slow
def test_sigint_to_the_command_then_resume(uam3, tmp_path):
    path = tmp_path / "ws.csv"
    cmd = [sys.executable, "-m", "pinuam", *ARGS, "--output", str(path)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            if path.exists() and len(path.read_text().splitlines()) >= 4:  # header + 3 rays
                break
            time.sleep(0.01)
        assert proc.poll() is None, "the scan ended before the interrupt"
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert b"run the same command again to resume" in err
    kept = workspace.read_scan_csv(path)
    assert 3 <= len(kept) < 40
    assert [r.index for _, r in kept] == list(range(len(kept)))

    out = subprocess.run(cmd + ["--json"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    import json

    d = json.loads(out.stdout)
    assert d["resumed"] == len(kept)

    ref_path = tmp_path / "ref.csv"
    ref = workspace.scan(
        uam3,
        rays=40,
        t_cap=3.0,
        max_uav_translation=float("inf"),
        max_joint_speed=float("inf"),
        max_ee_error=float("inf"),
        workers=1,
        output=ref_path,
        engine="python",  # the command's engine: the same code, the same bytes
    )
    assert path.read_bytes() == ref_path.read_bytes()
    assert d["area_m2"] == ref.area_m2
    assert not [p for p in os.listdir(tmp_path) if p.startswith(".")]  # no temporary left


def test_a_row_holding_nan_runs_again(uam3, whole, tmp_path):
    ref, ref_bytes = whole
    path = tmp_path / "ws.csv"
    lines = ref_bytes.decode().splitlines(keepends=True)
    fields = lines[3].split(",")
    fields[workspace.CSV_COLUMNS.index("stop_x_m")] = "nan"  # ray 2, damaged
    path.write_text("".join(lines[:3]) + ",".join(fields) + "".join(lines[4:]))
    res = workspace.scan(uam3, output=path, **SCAN)
    assert res.resumed == 7 and res.rays == ref.rays
    assert path.read_bytes() == ref_bytes


def test_a_header_cut_short_is_written_again_before_any_row(uam3, whole, tmp_path):
    _, ref_bytes = whole
    path = tmp_path / "ws.csv"
    path.write_text(",".join(workspace.CSV_COLUMNS)[:25])  # killed while writing the header
    with pytest.raises(KeyboardInterrupt):  # a second interruption
        workspace.scan(uam3, output=path, progress=_interrupt_after(3), **SCAN)
    assert [r.index for _, r in workspace.read_scan_csv(path)] == [0, 1, 2, 3]  # readable
    res = workspace.scan(uam3, output=path, **SCAN)
    assert res.resumed == 4 and path.read_bytes() == ref_bytes


def test_an_edited_model_is_the_one_scanned(tmp_path):
    """Workers rebuild the model from its spec: an edit of its pin.Model must reach them."""
    uam = pinuam.UAM.planar(3)
    plain = workspace.scan(uam, output=tmp_path / "plain.csv", **SCAN)
    j = uam.arm_joint_ids[-1]
    uam.model.inertias[j].mass = 3.0 * uam.model.inertias[j].mass  # a heavier last link
    assert workspace.edited_model(uam) is uam.model
    serial = workspace.scan(uam, **SCAN)
    assert serial.scan_key != plain.scan_key
    assert serial.rays != plain.rays  # the edit changes where the rays stop
    parallel = workspace.scan(uam, **dict(SCAN, workers=2))
    assert parallel.executor == "process" and parallel.rays == serial.rays
    with pytest.raises(PinuamError, match="other settings"):  # the unedited scan's file
        workspace.scan(uam, output=tmp_path / "plain.csv", **SCAN)
    assert workspace.edited_model(pinuam.UAM.planar(3)) is None


def test_the_arm_mass_follows_an_edit_of_the_model():
    """``m_man`` (and ``m_total``) are read from the pin.Model, never a stale cached value."""
    uam = pinuam.UAM.planar(3)
    m_man, m_total = uam.m_man, uam.m_total
    j = uam.arm_joint_ids[-1]
    uam.model.inertias[j].mass = 3.0 * uam.model.inertias[j].mass
    assert uam.m_man == pytest.approx(m_man + 2.0 * 0.625)
    assert uam.m_total == pytest.approx(m_total + 2.0 * 0.625)
