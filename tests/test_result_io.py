"""Reading result files defensively: every damaged file is one ResultFileError line."""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

import pinuam
from pinuam.cli import main
from pinuam.errors import PinuamError, ResultFileError
from pinuam.result_io import RESULT_SCHEMA, read_result_file


@pytest.fixture(scope="module")
def saved(tmp_path_factory):
    """A short real run, saved, and its arrays."""
    path = tmp_path_factory.mktemp("res") / "run.npz"
    pinuam.simulate(pinuam.UAM.planar(3), "horizontal-line", "nullspace", t_max=0.05).save(path)
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    return path, arrays


def _write(path, arrays, **meta_changes):
    meta = json.loads(str(arrays["meta"]))
    meta.update(meta_changes)
    np.savez_compressed(path, **{**arrays, "meta": np.array(json.dumps(meta))})
    return path


def test_save_writes_the_schema_version_and_load_reads_it_back(saved):
    path, arrays = saved
    assert json.loads(str(arrays["meta"]))["schema"] == RESULT_SCHEMA
    back = pinuam.Result.load(path)
    assert back.q.shape == arrays["q"].shape and back.q.flags.writeable


def test_a_file_older_than_the_schema_key_still_loads(saved, tmp_path):
    path, arrays = saved
    meta = json.loads(str(arrays["meta"]))
    del meta["schema"]
    old = tmp_path / "old.npz"
    np.savez_compressed(old, **{**arrays, "meta": np.array(json.dumps(meta))})
    assert pinuam.Result.load(old).n_steps == len(arrays["t"]) - 1


@pytest.mark.parametrize("schema", [2, 99, "1", None, True])
def test_an_unknown_schema_version_is_refused(saved, tmp_path, schema):
    bad = _write(tmp_path / "s.npz", saved[1], schema=schema)
    with pytest.raises(ResultFileError, match="unknown schema version"):
        pinuam.Result.load(bad)


def test_the_declared_sizes_are_checked_before_anything_is_decompressed(
    saved, tmp_path, monkeypatch
):
    path, arrays = saved
    big = tmp_path / "big.npz"
    np.savez_compressed(big, **{**arrays, "rotor_thrust": np.zeros((len(arrays["t"]), 40_000))})
    assert big.stat().st_size < 200_000  # a small file declaring ~8 MB of zeros
    opened = []
    monkeypatch.setattr(zipfile.ZipFile, "open", lambda *a, **k: opened.append(a) or 1 / 0)
    with pytest.raises(ResultFileError, match="more than the limit of 1000000 bytes"):
        pinuam.Result.load(big, max_bytes=1_000_000)
    assert opened == []  # refused from the zip directory alone


def test_a_header_promising_more_data_than_the_archive_holds_allocates_nothing(tmp_path):
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(
        buf, {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
    )
    bomb = tmp_path / "bomb.npz"
    with zipfile.ZipFile(bomb, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("t.npy", buf.getvalue() + bytes(80))
    with pytest.raises(ResultFileError, match="declares 8000000000000 bytes"):
        read_result_file(bomb)


def test_a_damaged_deflate_stream_is_a_one_line_error(saved, tmp_path):
    path, _ = saved
    data = bytearray(path.read_bytes())
    with zipfile.ZipFile(path) as zf:
        info = zf.getinfo("q.npy")
    start = info.header_offset + 30 + len(info.filename) + len(info.extra)
    data[start + 5 : start + 25] = bytes(range(20))  # inside q's deflate stream
    bad = tmp_path / "bad.npz"
    bad.write_bytes(bytes(data))
    with pytest.raises(ResultFileError, match=r"q: (error|BadZipFile)") as info_:
        pinuam.Result.load(bad)
    assert "\n" not in str(info_.value) and str(bad) in str(info_.value)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"t": np.arange(3.0)}, "one row per sample"),
        ({"q": None}, "no q"),
        ({"U": np.zeros((2, 2), np.int64)}, "dtype int64"),
        ({"qd": "shape"}, r"qd has shape"),
        ({"W_p_B": "nan"}, "W_p_B is not finite"),
    ],
)
def test_bad_arrays_name_the_array(saved, tmp_path, change, message):
    _, arrays = saved
    new = dict(arrays)
    for key, value in change.items():
        if value is None:
            del new[key]
        elif isinstance(value, str) and value == "shape":
            new[key] = arrays[key][:, :-1]
        elif isinstance(value, str):
            new[key] = arrays[key].copy()
            new[key][3, 0] = np.nan
        else:
            new[key] = value
    bad = tmp_path / "bad.npz"
    np.savez_compressed(bad, **new)
    with pytest.raises(ResultFileError, match=message):
        pinuam.Result.load(bad)


def test_a_diverged_run_may_end_on_a_non_finite_row(saved, tmp_path):
    _, arrays = saved
    q = arrays["q"].copy()
    q[-1] = np.nan
    path = _write(tmp_path / "d.npz", {**arrays, "q": q}, stop_reason="diverged")
    assert np.isnan(pinuam.Result.load(path).q[-1]).all()


@pytest.mark.parametrize(
    "meta",
    [
        {"dt": "fast"},
        {"stop_reason": ["x"]},
        {"model": 7},
        {"q0": [0.1] * 9},
        {"stages": [[0.0, 1.0, 2.0]]},
        {"task_axes": [7]},
        {"plant_spec": {"rotors": {"rotors": [{"position_B": {}}]}}},
    ],
)
def test_a_bad_meta_is_a_result_file_error(saved, tmp_path, meta):
    bad = _write(tmp_path / "m.npz", saved[1], **meta)
    with pytest.raises(ResultFileError, match="bad meta"):
        pinuam.Result.load(bad)


def test_result_file_error_is_a_pinuam_error_and_a_value_error():
    assert issubclass(ResultFileError, PinuamError) and issubclass(ResultFileError, ValueError)
    assert pinuam.ResultFileError is ResultFileError


@pytest.mark.parametrize("command", ["plot", "view"])
def test_the_cli_reports_a_damaged_file_in_one_line(saved, tmp_path, capsys, command):
    path, _ = saved
    bad = tmp_path / "cut.npz"
    bad.write_bytes(path.read_bytes()[:-30])
    out = (
        ["-o", str(tmp_path / "p.png")]
        if command == "plot"
        else ["--html", str(tmp_path / "v.html")]
    )
    assert main([command, "--result", str(bad), *out]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not a pinuam result file" in err and str(bad) in err


def test_an_npy_header_numpy_cannot_tokenize_is_a_result_file_error(tmp_path):
    text = "{'descr': '<f8', 'fortran_order': False, 'shape': (3, }"
    header = text.encode("latin1") + b" " * (117 - len(text)) + b"\n"
    npy = b"\x93NUMPY\x01\x00" + len(header).to_bytes(2, "little") + header + bytes(24)
    bad = tmp_path / "tok.npz"
    with zipfile.ZipFile(bad, "w") as zf:
        zf.writestr("t.npy", npy)
    with pytest.raises(ResultFileError, match=r"t: (TokenError|ValueError|SyntaxError)"):
        read_result_file(bad)


def test_a_zero_size_dtype_is_a_result_file_error(tmp_path):
    bad = tmp_path / "v0.npz"
    np.savez(bad, t=np.zeros(3, "V0"))
    with pytest.raises(ResultFileError, match="t: ValueError"):
        read_result_file(bad)
