"""Seeded fuzzing of the files pinuam reads: experiment files and result files.

Every case mutates a real file (an ``examples/*.toml`` experiment, or the ``.npz`` of a
short run saved to ``tmp_path``) with a fixed seed, so each run of the suite tries the
same files, and calls the CLI in-process. The command must either fail with exit 2 and
exactly one line on stderr (``pinuam CMD: error: ...``, no traceback), or, for a
harmless mutation, succeed with exit 0 and write what it was asked for. Mutation kinds
that can never be harmless (a truncated archive, a zip bomb, ...) must fail.

Experiment files go through ``pinuam run FILE --check`` (parse, validate and prepare
everything a run needs, run nothing: the whole suite stays within seconds).
"""

from __future__ import annotations

import io
import json
import random
import re
import struct
import zipfile
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import pinuam
from pinuam.cli import main

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.toml"))
SEED = 20260420
N_EXPERIMENTS = 120
N_RESULTS = 96
N_VIEW = 4  # result files also tried with ``pinuam view`` (meshcat is slower)
#: The arrays every result file holds (``pinuam.result_io.ROW_COLUMNS``).
KEYS = ("t", "W_p_B", "W_quat_B", "B_nu_B", "B_a_B", "q", "qd", "W_p_EE", "W_p_EE_des", "U",
        "B_w_arm", "B_p_G")  # fmt: skip


def _check_cli(argv: list[str], capsys, must_fail: bool, made: Path | None) -> str:
    """Run ``pinuam argv``: exit 2 with one stderr line, or exit 0 having written ``made``."""
    rc = main(argv)
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert "Traceback" not in captured.err
    if rc == 2:
        assert len(err.splitlines()) == 1, captured.err
        assert err.startswith(f"pinuam {argv[0]}: error: "), err
        return err
    assert not must_fail, f"exit {rc}: {captured.err}"
    assert rc == 0, f"exit {rc}: {captured.err}"
    assert made is None or made.is_file()
    return ""


# ============================================================================ result files
@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> tuple[bytes, dict[str, np.ndarray]]:
    """The bytes and arrays of a short real run's ``.npz``."""
    path = tmp_path_factory.mktemp("fuzz") / "run.npz"
    pinuam.simulate(pinuam.UAM.planar(3), "horizontal-line", "nullspace", t_max=0.05).save(path)
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    return path.read_bytes(), arrays


def _npz(arrays: dict[str, np.ndarray], compress: bool = True) -> bytes:
    buf = io.BytesIO()
    (np.savez_compressed if compress else np.savez)(buf, **arrays)
    return buf.getvalue()


def _meta_with(arrays: dict[str, np.ndarray], **changes) -> dict[str, np.ndarray]:
    meta = json.loads(str(arrays["meta"]))
    meta.update(changes)
    return {**arrays, "meta": np.array(json.dumps(meta))}


def _flip_bytes(rng, variant, data, arrays):
    # stored, not deflated, every other time: the flips reach the .npy headers
    out = bytearray(data if variant % 2 == 0 else _npz(arrays, compress=False))
    for _ in range(rng.randint(1, 6)):
        out[rng.randrange(len(out))] ^= 1 << rng.randrange(8)
    return bytes(out), False


def _truncate(rng, variant, data, arrays):
    return data[: rng.randrange(len(data))], True


def _drop_array(rng, variant, data, arrays):
    key = rng.choice(["meta", *KEYS])
    return _npz({k: v for k, v in arrays.items() if k != key}), True


def _wrong_shape(rng, variant, data, arrays):
    key = rng.choice(list(KEYS))
    a = arrays[key]
    bad = rng.choice(
        [a[:-1], a[..., :-1] if a.ndim == 2 else a[:, None, None], a.reshape(-1), a[None], a[0]]
    )
    if bad.shape == a.shape:
        bad = np.concatenate([a, a[:1]])
    return _npz({**arrays, key: bad}), True


def _wrong_dtype(rng, variant, data, arrays):
    key = rng.choice(list(KEYS))
    dtype = [np.int64, np.complex128, np.bool_, "U8", object][variant % 5]
    bad = arrays[key].astype(dtype)
    if dtype is object:
        return _npz({**arrays, key: bad}, compress=False), True  # a pickle inside
    return _npz({**arrays, key: bad}), True


def _non_finite(rng, variant, data, arrays):
    key = rng.choice(list(KEYS))
    bad = arrays[key].copy()
    bad.reshape(-1)[rng.randrange(bad.size)] = rng.choice([np.nan, np.inf, -np.inf])
    return _npz({**arrays, key: bad}), True


def _bad_meta(rng, variant, data, arrays):
    n_dof = arrays["q"].shape[1]
    metas = [
        np.array("{not json"),
        np.array("[1, 2]"),
        np.array("[" * 100_000 + "]" * 100_000),
        np.array(3.0),
        np.array(["{}", "{}"]),
        _meta_with(arrays, schema=rng.choice([0, 2, 99, "1", None, True]))["meta"],
        _meta_with(arrays, stop_reason=["x"])["meta"],
        _meta_with(arrays, model={"kind": "warp-drive"})["meta"],
        _meta_with(arrays, model=7)["meta"],
        _meta_with(arrays, stages=5)["meta"],
        _meta_with(arrays, q0=[0.1] * (n_dof + 1))["meta"],
        _meta_with(arrays, violations=[{"kind": "nope"}])["meta"],
        _meta_with(arrays, dt="fast")["meta"],
    ]
    return _npz({**arrays, "meta": metas[(variant + rng.randrange(2) * 5) % len(metas)]}), True


def _inconsistent_rows(rng, variant, data, arrays):
    t = arrays["t"]
    choice = rng.randrange(3)
    if choice == 0:  # every array one row short but t
        bad = {k: (v[:-1] if k not in ("t", "meta") else v) for k, v in arrays.items()}
    elif choice == 1:  # time running backwards
        bad = {**arrays, "t": t[::-1].copy()}
    else:  # an extra array of the wrong length
        bad = {**arrays, "rotor_thrust": np.zeros((len(t) + 3, 4))}
    return _npz(bad), True


def _patch_central(data: bytes, offset: int, fmt: str, value: int) -> bytes:
    """``data`` with the field at ``offset`` of every central-directory entry set to ``value``."""
    out = bytearray(data)
    for m in re.finditer(b"PK\x01\x02", data):
        struct.pack_into(fmt, out, m.start() + offset, value)
    return bytes(out)


def _zip_bomb(rng, variant, data, arrays):
    kind = variant % 4
    if kind == 0:  # the directory declares ~4 GiB uncompressed
        return _patch_central(data, 24, "<I", 0xFFFFFFF0), True
    if kind == 1:  # an .npy header promising 10^12 rows in a few bytes
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            header = {"descr": "<f8", "fortran_order": False, "shape": (10**12,)}
            npy = io.BytesIO()
            np.lib.format.write_array_header_1_0(npy, header)
            zf.writestr("t.npy", npy.getvalue() + b"\0" * 64)
        return buf.getvalue(), True
    if kind == 2:  # more members than a result file may have
        buf = io.BytesIO()
        with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
            for i in range(rng.randint(1100, 1300)):
                zf.writestr(f"x{i}.npy", b"")
        return buf.getvalue(), True
    # encrypted, or an unknown compression method
    return _patch_central(data, rng.choice([8, 10]), "<H", rng.choice([1, 99])), True


def _not_an_archive(rng, variant, data, arrays):
    buf = io.BytesIO()
    np.save(buf, arrays["q"])
    choices = [b"", buf.getvalue(), rng.randbytes(200), b"PK\x05\x06" + b"\0" * 18]
    return choices[variant % len(choices)], True


def _strange_members(rng, variant, data, arrays):
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for k, v in arrays.items():
            npy = io.BytesIO()
            np.save(npy, v)
            zf.writestr(f"{k}.npy", npy.getvalue())
        zf.writestr(["readme.txt", "sub/t.npy", ".npy"][variant % 3], b"hello")
    return buf.getvalue(), True


def _harmless(rng, variant, data, arrays):
    choice = variant % 4
    if choice == 0:  # a plant's extra array of the right length
        return _npz({**arrays, "extra_series": np.ones((len(arrays["t"]), 2))}), False
    if choice == 1:  # stored, not deflated
        return _npz(arrays, compress=False), False
    if choice == 2:  # a diverged run may end on a non-finite row
        q = arrays["q"].copy()
        q[-1] = np.nan
        return _npz({**_meta_with(arrays, stop_reason="diverged"), "q": q}), False
    return _npz(_meta_with(arrays, wall_time_s=1.5, comment="hello")), False


RESULT_MUTATIONS: tuple[Callable, ...] = (
    _flip_bytes, _truncate, _drop_array, _wrong_shape, _wrong_dtype, _non_finite, _bad_meta,
    _inconsistent_rows, _zip_bomb, _not_an_archive, _strange_members, _harmless,
)  # fmt: skip


@pytest.mark.parametrize("case", range(N_RESULTS))
def test_mutated_result_files(case, saved_run, tmp_path, capsys):
    data, arrays = saved_run
    rng = random.Random(SEED + case)
    mutate = RESULT_MUTATIONS[case % len(RESULT_MUTATIONS)]
    content, must_fail = mutate(rng, case // len(RESULT_MUTATIONS), data, arrays)
    path = tmp_path / "mutated.npz"
    path.write_bytes(content)
    if case < N_VIEW:
        out = tmp_path / "view.html"
        err = _check_cli(
            ["view", "--result", str(path), "--html", str(out)], capsys, must_fail, out
        )
    else:
        out = tmp_path / "plot.png"
        err = _check_cli(["plot", "--result", str(path), "-o", str(out)], capsys, must_fail, out)
    if err:
        assert str(path) in err, err  # names the file
        with pytest.raises(pinuam.ResultFileError):
            pinuam.Result.load(path)
    else:
        back = pinuam.Result.load(path)
        with np.load(path) as z:  # a correct result: what the file holds
            for key in KEYS:
                np.testing.assert_array_equal(getattr(back, key), z[key])


def test_every_result_mutation_kind_is_tried():
    assert N_RESULTS >= 50 and N_RESULTS >= 2 * len(RESULT_MUTATIONS)


# ============================================================================ experiment files
_ODD_VALUES = (
    "-1", "0", "1e308", "-inf", "nan", "inf", '"x"', '""', "true", "[]", "{}", "[1, [2]]",
    '"a/b"', '"../up"', "1979-05-27", "{ a = 1 }", "[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]",
    '"' + "n" * 300 + '"', "2.5", "3", '"nullspace"', '"planar-3dof"',
)  # fmt: skip
_KEY_LINE = re.compile(r"^(\s*[A-Za-z_][A-Za-z0-9_.]*\s*=\s*)(.*)$")


def _key_lines(text: str) -> list[int]:
    return [i for i, line in enumerate(text.splitlines()) if _KEY_LINE.match(line)]


def _replace_value(rng, text):
    lines = text.splitlines()
    i = rng.choice(_key_lines(text))
    lines[i] = _KEY_LINE.sub(lambda m: m.group(1) + rng.choice(_ODD_VALUES), lines[i])
    return "\n".join(lines), False


def _rename_key(rng, text):
    lines = text.splitlines()
    i = rng.choice(_key_lines(text))
    lines[i] = re.sub(r"^(\s*)([A-Za-z_])", lambda m: m.group(1) + "x" + m.group(2), lines[i])
    return "\n".join(lines), True


def _drop_or_duplicate_line(rng, text):
    lines = text.splitlines()
    i = rng.randrange(len(lines))
    if rng.random() < 0.5:
        del lines[i]
    else:
        lines.insert(i, lines[i])
    return "\n".join(lines), False


def _garble(rng, text):
    chars = list(text)
    for _ in range(rng.randint(1, 4)):
        chars[rng.randrange(len(chars))] = rng.choice("[]{}=\"'#\n\\,.\x00\x7f")
    return "".join(chars), False


def _cut(rng, text):
    return text[: rng.randrange(len(text))], False


def _deep_nesting(rng, text):
    depth = rng.choice([40, 600, 5000, 20000])
    kind = rng.randrange(3)
    if kind == 0:
        value = "[" * depth + "1" + "]" * depth
    elif kind == 1:
        value = "{ a = " * depth + "1" + " }" * depth
    else:
        value = "1"
        return f"{'.'.join(['a'] * depth)} = {value}\n" + text, True
    return f"deep = {value}\n" + text, True


def _bad_output_name(rng, text):
    bad = rng.choice(['"a/b"', '"."', '".."', '"x\\u0000y"', '"' + "n" * 300 + '"', '"a\\nb"'])
    if rng.random() < 0.5 or "[[controllers]]" not in text:
        return f"name = {bad}\n" + re.sub(r"(?m)^name = .*$", "", text, count=1), True
    return text.replace("[[controllers]]\n", f"[[controllers]]\nlabel = {bad}\n", 1), True


def _not_text(rng, text):
    raw = text.encode()
    pos = rng.randrange(len(raw))
    return raw[:pos] + rng.choice([b"\xff\xfe", b"\xc3\x28", b"\x80"]) + raw[pos:], True


EXPERIMENT_MUTATIONS: tuple[Callable, ...] = (
    _replace_value, _rename_key, _drop_or_duplicate_line, _garble, _cut, _deep_nesting,
    _bad_output_name, _not_text,
)  # fmt: skip


@pytest.mark.parametrize("case", range(N_EXPERIMENTS))
def test_mutated_experiment_files(case, tmp_path, capsys, monkeypatch):
    rng = random.Random(SEED + 10_000 + case)
    source = EXAMPLES[case % len(EXAMPLES)]
    mutate = EXPERIMENT_MUTATIONS[(case // len(EXAMPLES)) % len(EXPERIMENT_MUTATIONS)]
    content, must_fail = mutate(rng, source.read_text())
    path = tmp_path / source.name
    if isinstance(content, bytes):
        path.write_bytes(content)
    else:
        path.write_text(content, encoding="utf-8")
    monkeypatch.chdir(tmp_path)  # output folders land here
    err = _check_cli(["run", str(path), "--check"], capsys, must_fail, None)
    if err and mutate is _deep_nesting:
        assert "nest" in err, err


def test_every_experiment_mutation_kind_is_tried():
    assert N_EXPERIMENTS >= 100
    assert N_EXPERIMENTS >= len(EXAMPLES) * len(EXPERIMENT_MUTATIONS)


def test_the_keys_are_the_schema_keys():
    assert set(KEYS) == set(pinuam.result_io.ROW_COLUMNS)
