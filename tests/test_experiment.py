"""Experiment files: parsing, validation before any run, running, outputs, ``pinuam run``."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import pytest

import pinuam
from pinuam.cli import main
from pinuam.errors import ControllerError, ModelError, ParameterError, TrajectoryError
from pinuam.experiment import (
    Experiment,
    RobotKind,
    load_experiment,
    parse_experiment,
    prepare,
    run_experiment,
    write_outputs,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _write(tmp_path: Path, text: str, name: str = "exp.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_paper_case_file_parses_into_typed_records():
    exp = load_experiment(EXAMPLES / "paper_case.toml")
    assert isinstance(exp, Experiment)
    assert exp.robot.kind is RobotKind.PLANAR and exp.robot.params.n_dof == 4
    assert exp.trajectory.name == "circle"
    assert [c.name for c in exp.controllers] == ["pseudoinverse", "nullspace"]
    assert exp.options.dt == 2e-3
    with pytest.raises(AttributeError):
        exp.name = "x"  # frozen


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('robot = "planar-3dof"\nfoo = 1', "unknown key 'foo'; allowed keys: name"),
        ("[robot]\ndof = 3\nmass = 2", "[robot]: unknown key 'mass'"),
        ('robot = "planar-3dof"\n[output]\npng = true', "[output]: unknown key 'png'"),
        ('robot = "planar-3dof"\n[plant]\nkind = "full"\nwnd = "gusty"', "unknown key 'wnd'"),
        ('robot = "planar-3dof"\n[options]\ndt = "fast"', "options.dt must be a finite number"),
        ('robot = "planar-3dof"\n[plant]\nwind = "gusty"', 'only apply to kind = "full"'),
        ('robot = "planar-3dof"\n[plant]\nkind = "full"\nwind = "hurricane"', "unknown wind"),
        ("[robot]\ndof = 1", "n_dof must be an integer >= 2"),
        ('[robot]\nurdf = "x.urdf"', "needs ee"),
        ('robot = "planar-3dof"\ncontrollers = ["pseudoinverse", "pinv"]', "used twice"),
        (
            'robot = "planar-3dof"\n[[controllers]]\nname = "pseudoinverse"\nk0 = 5.0',
            "need a null-space controller",
        ),
        ("trajectory = 'circle'", "needs robot"),
    ],
)
def test_bad_files_are_one_line_errors(tmp_path, text, message):
    with pytest.raises(ParameterError) as exc:
        load_experiment(_write(tmp_path, text))
    assert message in str(exc.value)
    assert "\n" not in str(exc.value)


def test_unknown_names_are_typed_errors(tmp_path):
    with pytest.raises(ControllerError, match="unknown controller"):
        load_experiment(_write(tmp_path, 'robot = "planar-3dof"\ncontrollers = ["magic"]'))
    with pytest.raises(TrajectoryError, match="stage duration"):
        load_experiment(_write(tmp_path, 'robot = "planar-3dof"\n[trajectory]\n'
                                         "waypoints = [[0.05, 0]]\ndurations = [1.0]"))  # fmt: skip
    exp = load_experiment(_write(tmp_path, 'robot = "no_such_robot"'))
    with pytest.raises(ModelError):
        prepare(exp)


def test_not_toml_names_the_file(tmp_path):
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_experiment(_write(tmp_path, "robot = \n"))


def test_prepare_fails_before_any_run(tmp_path, monkeypatch):
    """The second controller cannot run (not redundant): nothing is simulated."""
    calls = []
    monkeypatch.setattr("pinuam.experiment.simulate", lambda *a, **k: calls.append(1))
    exp = parse_experiment({"robot": "borinot_flying_arm_2",
                            "controllers": ["pseudoinverse", "nullspace"]})  # fmt: skip
    with pytest.raises(ControllerError, match="redundant"):
        run_experiment(exp)
    assert not calls


def test_full_plant_without_rotors_is_refused_before_running():
    exp = parse_experiment({"robot": "box+so101", "plant": "full"})
    with pytest.raises(ParameterError, match="rotors"):
        prepare(exp)


def test_robot_forms():
    assert parse_experiment({"robot": "planar-5dof"}).robot.build().n_dof == 5
    exp = parse_experiment({"robot": {"dof": 3, "m_link": 0.4}})
    assert exp.robot.build().params.m_link == 0.4
    comp = parse_experiment({"robot": {"compose": {"base": "iris", "arm": "so101",
                             "mount": {"xyz": [0, 0, -0.1], "rpy": [math.pi, 0, 0]}}}})  # fmt: skip
    uam = comp.robot.build()
    assert uam.source == "compose:iris+so101" and uam.n_dof == 5
    with pytest.raises(ParameterError, match="mass budget|thrust-to-weight"):
        parse_experiment({"robot": {"compose": {"base": "box", "arm": "panda",
                                                "max_thrust": 40.0}}}).robot.build()  # fmt: skip


def test_run_and_outputs(tmp_path):
    exp = load_experiment(EXAMPLES / "my_arm_waypoints.toml").with_options(t_max=0.5)
    exp = exp.with_output(dir=str(tmp_path / "o"))
    done = run_experiment(exp)
    assert list(done.results) == ["pseudoinverse", "nullspace"]
    assert all(r.stop_reason == "time_cap" for r in done.results.values())
    paths = write_outputs(done)
    assert sorted(paths) == sorted(exp.output_files())
    names = sorted(p.name for p in paths)
    assert names == ["my_arm.json", "my_arm_nullspace.npz", "my_arm_pseudoinverse.npz",
                     "my_arm_strobe.png", "my_arm_timeseries.png"]  # fmt: skip
    doc = json.loads((tmp_path / "o" / "my_arm.json").read_text())
    assert set(doc["runs"]) == {"pseudoinverse", "nullspace"}
    r = pinuam.Result.load(tmp_path / "o" / "my_arm_nullspace.npz")
    assert r.q.shape[1] == 5
    assert "pseudoinverse" in done.table() and "EE err [mm]" in done.table()


def test_seeds_multiply_the_runs(tmp_path):
    exp = parse_experiment({
        "robot": "planar-3dof", "controllers": ["pseudoinverse"],
        "plant": {"kind": "full", "wind": "breeze", "seeds": [1, 2]},
        "options": {"t_max": 0.2}, "output": {"dir": str(tmp_path), "plot": False},
    })  # fmt: skip
    done = run_experiment(exp)
    assert list(done.results) == ["pseudoinverse-seed1", "pseudoinverse-seed2"]
    a, b = (r.W_p_B for r in done.results.values())
    assert not (a == b).all()  # different gusts


def test_cli_run(tmp_path, capsys):
    rc = main(["run", str(EXAMPLES / "paper_case.toml"), "--t-max", "0.3", "--out",
               str(tmp_path / "o")])  # fmt: skip
    out = capsys.readouterr()
    assert rc == 0, out.err
    assert "paper_case" in out.out and "nullspace" in out.out
    assert (tmp_path / "o" / "paper_case_timeseries.png").is_file()
    rc = main(["run", str(EXAMPLES / "paper_case.toml"), "--t-max", "0.3", "--json", "--out",
               str(tmp_path / "o")])  # fmt: skip
    assert rc == 0
    assert set(json.loads(capsys.readouterr().out)) == {"pseudoinverse", "nullspace"}


def test_cli_run_errors(tmp_path, capsys):
    path = _write(tmp_path, 'robot = "planar-3dof"\nspeed = 3')
    assert main(["run", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("pinuam run: error: experiment: unknown key 'speed'")
    assert main(["run", str(tmp_path / "missing.toml")]) == 2


def test_cli_run_exit_3_on_divergence(tmp_path, monkeypatch, capsys):
    path = _write(tmp_path, 'robot = "planar-3dof"\n[output]\nnpz = false\njson = false\n'
                            "plot = false\n")  # fmt: skip
    real = pinuam.experiment.simulate

    def diverging(*args, **kwargs):
        res = real(*args, **{**kwargs, "options": kwargs["options"].with_(t_max=0.1)})
        res.stop_reason = "diverged"
        return res

    monkeypatch.setattr("pinuam.experiment.simulate", diverging)
    assert main(["run", str(path)]) == 3
    assert "diverged" in capsys.readouterr().err


# ============================================================================ issue 20
@pytest.mark.parametrize(
    "text",
    [
        'robot = "planar-3dof"\ndeep = ' + "[" * 5000 + "1" + "]" * 5000,
        'robot = "planar-3dof"\ndeep = ' + "{ a = " * 5000 + "1" + " }" * 5000,
        'robot = "planar-3dof"\n' + ".".join(["a"] * 5000) + " = 1",
        'robot = "planar-3dof"\n[' + ".".join(["a"] * 5000) + "]",
        'robot = "planar-3dof"\ndeep = ' + "[" * 17 + "1" + "]" * 17,
    ],
)
def test_deep_nesting_is_refused_before_parsing(tmp_path, text):
    with pytest.raises(ParameterError, match="nested more than 16 levels") as info:
        load_experiment(_write(tmp_path, text))
    assert "\n" not in str(info.value) and "exp.toml" in str(info.value)


def test_brackets_and_dots_in_strings_and_comments_do_not_nest(tmp_path):
    deep = "[" * 40 + "." * 40
    text = (f'name = "x"  # {deep}\ndescription = "{deep}"\n'
            f"robot = 'planar-3dof'\n[output]\ndir = '''{deep}'''\n")  # fmt: skip
    assert load_experiment(_write(tmp_path, text)).description == deep


def test_deep_dicts_are_refused_without_recursion():
    data: dict = {"robot": "planar-3dof"}
    inner = data
    for _ in range(100_000):
        inner["x"] = {}
        inner = inner["x"]
    with pytest.raises(ParameterError, match="nested more than 16 levels"):
        parse_experiment(data)


def test_a_file_that_is_not_utf8_names_the_file(tmp_path):
    path = tmp_path / "bin.toml"
    path.write_bytes(b'robot = "planar-3dof"\nname = "\xff"\n')
    with pytest.raises(ParameterError, match=r"bin.toml: not UTF-8 text \(byte 30\)"):
        load_experiment(path)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('name = "a/b"\nrobot = "planar-3dof"', "name 'a/b' cannot be part of a file name"),
        ('name = ".."\nrobot = "planar-3dof"', "cannot be part of a file name"),
        ('name = "a\\\\b"\nrobot = "planar-3dof"', "cannot be part of a file name"),
        (
            'robot = "planar-3dof"\n[[controllers]]\nname = "nullspace"\nlabel = "x\\ty"',
            "label 'x\\ty' cannot be part",
        ),
        (f'name = "{"n" * 250}"\nrobot = "planar-3dof"', "bytes long; at most 255"),
        (
            'robot = "planar-3dof"\n[[controllers]]\nname = "nullspace"\nlabel = "A"\n'
            '[[controllers]]\nname = "pseudoinverse"\nlabel = "a"',
            "two runs would write",
        ),
    ],
)
def test_output_names_are_checked_when_the_file_is_read(tmp_path, text, message):
    with pytest.raises(ParameterError, match=re.escape(message)):
        load_experiment(_write(tmp_path, text))


def test_pinuam_run_checks_every_output_before_the_first_run(tmp_path, capsys, monkeypatch):
    """A label that would fail at write time, or a folder in the way, loses no run."""
    calls = []
    monkeypatch.setattr("pinuam.experiment.simulate", lambda *a, **k: calls.append(1))
    path = _write(tmp_path, 'robot = "planar-3dof"\ncontrollers = [{name = "nullspace", '
                            'label = "no/such/folder"}]')  # fmt: skip
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "label 'no/such/folder'" in err
    ok = _write(tmp_path, 'name = "e"\nrobot = "planar-3dof"', "ok.toml")
    (tmp_path / "o" / "e.json").mkdir(parents=True)  # a folder where the JSON goes
    assert main(["run", str(ok), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "e.json" in err and "folder" in err
    assert not calls


def test_output_files_lists_what_write_outputs_writes():
    exp = parse_experiment({"name": "e", "robot": "planar-3dof",
                            "controllers": ["pseudoinverse", "nullspace"]})  # fmt: skip
    assert [p.name for p in exp.output_files("d")] == [
        "e_pseudoinverse.npz", "e_nullspace.npz", "e.json", "e_timeseries.png", "e_strobe.png",
    ]  # fmt: skip


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"dt": 1e-12, "t_max": 8.0}, "8e+12 steps; at most 1e+07"),
        ({"dt": 1.0, "t_max": 0.5}, "longer than the 0.5 s to simulate"),
    ],
)
def test_the_run_length_is_checked_before_the_first_run(monkeypatch, options, message):
    calls = []
    monkeypatch.setattr("pinuam.experiment.simulate", lambda *a, **k: calls.append(1))
    exp = parse_experiment({"robot": "planar-3dof", "options": options,
                            "output": {"npz": False, "json": False, "plot": False}})  # fmt: skip
    with pytest.raises(ParameterError, match=re.escape(message)):
        run_experiment(exp)
    assert not calls
