"""``-v`` / ``-vv``: the ``pinuam`` logger says on stderr what a command runs."""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path

from pinuam.cli import main

ROOT = Path(__file__).resolve().parents[1]


def _info_lines(err: str, level: str = "INFO") -> list[str]:
    prefix = f"pinuam: {level}: "
    return [line[len(prefix) :] for line in err.splitlines() if line.startswith(prefix)]


def test_quiet_by_default(capsys):
    assert main(["info", "--json"]) == 0
    err = capsys.readouterr().err
    assert "pinuam: INFO" not in err and "pinuam: DEBUG" not in err


def test_v_says_which_robot_and_how_long(capsys):
    assert main(["-v", "info", "--robot", "borinot_flying_arm_2"]) == 0
    err = capsys.readouterr().err
    info = _info_lines(err)
    assert info[0].startswith("info: pinuam ")
    assert "robot: example-robot-data's borinot_flying_arm_2" in info
    assert info[-1].startswith("info: exit status 0 after ") and info[-1].endswith(" s")
    assert not _info_lines(err, "DEBUG")  # -v is INFO only


def test_v_after_the_subcommand_and_the_generated_robot(capsys):
    assert main(["info", "-v", "--dof", "3"]) == 0
    info = _info_lines(capsys.readouterr().err)
    assert "robot: the generated planar UAM (Table 1) with 3 arm joint(s)" in info


def test_v_simulate_says_controller_plant_engine_and_where_output_goes(capsys, tmp_path):
    out = tmp_path / "run.npz"
    argv = ["-v", "simulate", "--t-max", "0.02", "--controller", "pseudoinverse", "-o", str(out)]
    assert main(argv) == 0
    info = _info_lines(capsys.readouterr().err)
    assert "controller pseudoinverse, plant paper, engine auto, trajectory horizontal-line" in info
    assert f"output (--output): {out}" in info
    wrote = [line for line in info if line.startswith(f"wrote {out} (")]
    assert wrote and wrote[0].endswith(f"({out.stat().st_size} bytes)")


def test_vv_adds_arguments_versions_and_start_up_time(capsys):
    assert main(["-vv", "simulate", "--t-max", "0.02", "--json"]) == 0
    captured = capsys.readouterr()
    json.loads(captured.out)  # the log stays out of stdout
    debug = _info_lines(captured.err, "DEBUG")
    assert any(line.startswith("arguments: ") and "t_max=0.02" in line for line in debug)
    versions = next(line for line in debug if line.startswith("versions: "))
    assert "pinocchio " in versions and "numpy " in versions
    assert any(line.startswith("compiled loop: ") for line in debug)
    assert any(line.startswith("start-up (imports and argument parsing): ") for line in debug)


def test_the_logger_is_restored_after_main(capsys):
    logger = logging.getLogger("pinuam")
    before = (logger.level, logger.propagate, list(logger.handlers))
    main(["-vv", "info", "--json"])
    capsys.readouterr()
    assert (logger.level, logger.propagate, list(logger.handlers)) == before


def test_log_goes_to_stderr_only_in_a_real_process():
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(
        [sys.executable, "-m", "pinuam", "-v", "info", "--json"],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(proc.stdout)
    assert "pinuam: INFO: robot: the generated planar UAM" in proc.stderr
