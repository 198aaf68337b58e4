"""Output in the paper's units, --controller both, output paths, urdfdom's stderr."""

from __future__ import annotations

import errno
import json
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import pinuam
from pinuam.cli import main
from pinuam.errors import ModelError, ParameterError
from pinuam.fileio import atomic_output, check_output_path
from pinuam.result import METRIC_KEYS, format_sig, metric_reductions


@pytest.fixture(scope="module")
def pair():
    uam = pinuam.UAM.planar(4)
    return {
        c: pinuam.simulate(uam, "horizontal-line", c, t_max=1.0)
        for c in ("pseudoinverse", "nullspace")
    }


# ---------------------------------------------------------------------- units
def test_format_sig():
    assert format_sig(0.0123456) == "0.0123"
    assert format_sig(15.0) == "15.0"
    assert format_sig(12345.0) == "12300"
    assert format_sig(0.5) == "0.500"
    assert format_sig(-3.14159) == "-3.14"
    assert format_sig(0.0) == "0"
    assert format_sig(float("nan")) == "nan"
    assert format_sig(1.23456e-7) == "1.23e-07"


def test_metrics_format_in_the_papers_units(pair):
    m = pair["nullspace"].metrics()
    text = m.format()
    assert pair["nullspace"].summary() == text
    lines = dict(line.strip().split(": ", 1) for line in text.splitlines())
    assert lines["max rotation"] == f"{format_sig(m.max_rotation_rad * 1e3)} mrad"
    assert lines["max translation right"] == f"{format_sig(m.max_translation_right_m * 1e3)} mm"
    assert lines["max torque"] == f"{format_sig(m.max_torque_Nm)} N·m"
    assert lines["max EE error"] == f"{format_sig(m.max_ee_error_m * 1e3)} mm"
    assert lines["max joint speed"].endswith(" rad/s")
    assert lines["stop reason"] == "time_cap"
    assert "e-" not in text and len(max(text.split(), key=len)) < 12  # no 17-digit floats


def test_json_keys_are_unchanged(capsys):
    assert main(["simulate", "--t-max", "0.2", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert tuple(d) == METRIC_KEYS


def test_controller_both_text(capsys, pair):
    assert main(["simulate", "--controller", "both", "--t-max", "1"]) == 0
    out = capsys.readouterr().out
    assert "pseudoinverse vs nullspace" in out
    head, *rows = out.splitlines()[1:]
    assert head.split() == ["pseudoinverse", "nullspace", "reduction"]
    red = metric_reductions(pair["pseudoinverse"].metrics(), pair["nullspace"].metrics())
    row = next(r for r in rows if r.startswith("max base displacement [mm]"))
    assert row.endswith(f"{format_sig(100 * red['base_displacement'])} %")
    for label in ("max rotation [mrad]", "max torque [N·m]", "max EE error [mm]"):
        assert next(r for r in rows if r.startswith(label)).endswith("%")


def test_controller_both_json_and_output(capsys, tmp_path, pair):
    out = tmp_path / "run.npz"
    argv = ["simulate", "--controller", "both", "--t-max", "1", "--json", "-o", str(out)]
    assert main(argv) == 0
    cap = capsys.readouterr()
    d = json.loads(cap.out)
    assert list(d) == ["pseudoinverse", "nullspace", "reduction"]
    assert tuple(d["nullspace"]) == METRIC_KEYS
    assert set(d["reduction"]) == {"base_displacement", "rotation", "torque", "ee_error"}
    ref = metric_reductions(pair["pseudoinverse"].metrics(), pair["nullspace"].metrics())
    assert d["reduction"]["torque"] == pytest.approx(ref["torque"])
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "run.nullspace.npz",
        "run.pseudoinverse.npz",
    ]
    back = pinuam.Result.load(tmp_path / "run.pseudoinverse.npz")
    assert back.meta.controller == "pseudoinverse"
    assert cap.err.count("wrote ") == 2


def test_controller_both_keeps_the_exit_status(capsys):
    # a diverging null-space weight: exit 3, and each warning says which run it is about
    status = main(["simulate", "--controller", "both", "--k0", "1e12", "--t-max", "1"])
    err = capsys.readouterr().err
    assert status == 3
    assert "nullspace: " in err and "diverged" in err
    assert all(line.startswith(("nullspace: ", "pseudoinverse: ")) for line in err.splitlines())


# ---------------------------------------------------------------------- paths
def test_check_output_path(tmp_path):
    with pytest.raises(ParameterError, match="empty file name"):
        check_output_path("", "--output")
    with pytest.raises(ParameterError, match=r"--output must end in \.npz, got"):
        check_output_path(tmp_path / "a.csv", "--output", (".npz",))
    with pytest.raises(ParameterError, match="one of .png, .svg"):
        check_output_path(tmp_path / "a", "--plot", (".png", ".svg"))
    assert check_output_path(tmp_path / "A.NPZ", "--output", (".npz",)).name == "A.NPZ"


def test_result_save_never_changes_the_suffix(pair, tmp_path):
    res = pair["nullspace"]
    for name in ("out.csv", "out", "out.npz.bak"):
        with pytest.raises(ParameterError, match=r"\.npz"):
            res.save(tmp_path / name)
    assert list(tmp_path.iterdir()) == []
    assert res.save(tmp_path / "out.npz").name == "out.npz"


@pytest.mark.parametrize(
    "argv, expected",
    [
        (["simulate", "-o", "{d}/out.csv"], ".npz"),
        (["simulate", "-o", ""], "empty file name"),
        (["sweep", "--dof", "3", "-o", "{d}/s.txt", "--quiet"], ".csv"),
        (["sweep", "--dof", "3", "-o", "", "--quiet"], "empty file name"),
        (["workspace", "--rays", "4", "-o", "{d}/ws.txt", "--quiet"], ".csv"),
        (["workspace", "--rays", "4", "-o", "", "--quiet"], "empty file name"),
        (["workspace", "--rays", "4", "--plot", "{d}/ws.txt", "--quiet"], ".png"),
        (["plot", "--t-max", "0.1", "-o", "{d}/fig.txt"], ".png"),
        (["plot", "--t-max", "0.1", "-o", ""], "empty file name"),
        (["view", "--t-max", "0.1", "--html", "{d}/page.txt"], ".html"),
        (["view", "--t-max", "0.1", "--html", ""], "empty file name"),
    ],
)
def test_cli_refuses_bad_output_paths(argv, expected, tmp_path, capsys):
    argv = [a.format(d=tmp_path) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith(f"pinuam {argv[0]}: error: ")
    assert expected in err
    assert list(tmp_path.iterdir()) == []  # nothing written


def _no_space(tmp, *args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device", str(tmp))


def test_write_errors_name_the_final_path(pair, tmp_path, monkeypatch):
    monkeypatch.setattr(np, "savez_compressed", _no_space)
    with pytest.raises(OSError) as info:
        pair["nullspace"].save(tmp_path / "run.npz")
    msg = str(info.value)
    assert "run.npz" in msg and "tmp" not in msg.replace(str(tmp_path), "")
    assert info.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []  # temporary removed

    with pytest.raises(OSError) as info, atomic_output(tmp_path / "x.txt") as tmp:
        raise OSError(f"custom failure writing {tmp}")
    assert (
        str(info.value)
        == f"cannot write {tmp_path / 'x.txt'}: custom failure writing {tmp_path / 'x.txt'}"
    )


def test_cli_write_error_is_one_line_without_temporary(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(np, "savez_compressed", _no_space)
    out = tmp_path / "run.npz"
    assert main(["simulate", "--t-max", "0.1", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"cannot write {out}: No space left on device" in err
    assert ".tmp" not in err and list(tmp_path.iterdir()) == []


def test_unwritable_folder_names_the_final_path(tmp_path, monkeypatch):
    import tempfile

    def refuse(*args, **kwargs):
        raise PermissionError(errno.EACCES, "Permission denied", str(tmp_path / ".x.abc.tmp"))

    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    with pytest.raises(PermissionError, match=r"cannot write .*x\.txt: Permission denied"):
        with atomic_output(tmp_path / "x.txt"):
            pass


# ---------------------------------------------------------------------- urdfdom's stderr
BAD = (
    '<robot name="x"><link name="a"/><joint name="j" type="revolute">'
    '<parent link="a"/><child link="b"/></joint></robot>'
)


def test_bad_urdf_error_folds_urdfdoms_message(tmp_path, capfd):
    path = tmp_path / "bad.urdf"
    path.write_text(BAD)
    with pytest.raises(ModelError) as info:
        pinuam.UAM.from_urdf(path, "ee")
    assert "does not specify limits" in str(info.value)
    assert "\n" not in str(info.value)
    cap = capfd.readouterr()
    assert cap.err == "" and cap.out == ""


@pytest.mark.parametrize(
    "text, reason",
    [
        (BAD, "Joint [j] is of type REVOLUTE but it does not specify limits"),
        ("<robot><link name='a'/></robot>", "No name given for the robot."),
        ("not xml <", "XML_ERROR_PARSING"),
    ],
)
def test_bad_urdf_cli_prints_exactly_one_line(text, reason, tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(text)
    cmd = [sys.executable, "-m", "pinuam", "info", "--urdf", str(path), "--ee", "ee"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith("pinuam info: error: cannot load URDF")
    assert reason in out.stderr
    assert out.stdout == ""


def test_library_load_leaks_nothing_on_fd2(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text(BAD)
    code = textwrap.dedent(
        f"""
        import pinuam
        from pinuam.urdf import planar_uam_urdf
        try:
            pinuam.UAM.from_urdf({str(path)!r}, "ee")
        except pinuam.errors.ModelError as exc:
            print(exc)
        good = {str(tmp_path / "good.urdf")!r}
        open(good, "w").write(planar_uam_urdf(n_dof=3))
        uam = pinuam.UAM.from_urdf(good, "ee")
        uam.visual_model
        print("ok")
        """
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stderr == ""
    assert out.stdout.splitlines()[-1] == "ok"
    assert "does not specify limits" in out.stdout
