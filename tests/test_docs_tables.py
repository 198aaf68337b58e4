"""benchmarks/docs_tables.py: the docs' run tables are what the JSON gives, and a sample
of the documented rows reruns to the digits the docs print."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BENCH = ROOT / "benchmarks"


def _load(name: str):
    spec = importlib.util.spec_from_file_location(name, BENCH / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses and the lambdas look their module up
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def tables():
    return _load("docs_tables")


@pytest.fixture(scope="module")
def real_plant():
    return _load("real_plant")


@pytest.fixture(scope="module")
def data(tables):
    return tables.load("real_plant")


def test_docs_tables_are_current(tables, capsys):
    assert tables.main(["--check"]) == 0, capsys.readouterr().out


def test_printed_tolerance(tables):
    assert tables.printed_tolerance("139.5") == pytest.approx(0.05)
    assert tables.printed_tolerance("0.0142") == pytest.approx(5e-5)
    assert tables.printed_tolerance("15.0") == pytest.approx(0.05)
    assert tables.printed_tolerance("1.250e-04") == pytest.approx(5e-8)
    assert tables.printed_tolerance("12300") == pytest.approx(50)
    assert tables.magnitude(66.7) == "~10²"
    assert tables.magnitude(1572.0) == "~10³"
    assert tables.magnitude(0.5) == "~10⁰"  # log10 = -0.30 rounds to 0


def test_chaotic_reasons(tables):
    base = {"stop": "completed", "ok": True, "t_end_s": 15.0, "violation_kinds": []}
    metrics = {"translation_mm": 19.1, "rotation_mrad": 1.27, "torque_Nm": 0.2, "ee_error_mm": 1.0}
    row = {**base, **metrics, "perturbed": {**base, **metrics}}
    assert tables.chaotic_reasons(row) == []
    row["perturbed"] = {**base, **metrics, "ee_error_mm": 1.02}  # 2 % off
    assert tables.chaotic_reasons(row) == ["1e-9 mass: EE error 2 % off"]
    row["perturbed"] = {**base, **metrics, "ee_error_mm": 1.005}  # 0.5 %: not chaotic
    assert tables.chaotic_reasons(row) == []
    row["violation_kinds"] = ["joint_position", "servo_saturation"]
    assert tables.chaotic_reasons(row) == ["saturates (servo)"]
    row = {**row, "ok": False, "stop": "diverged", "t_end_s": 12.52}
    row["perturbed"] = {**base, **metrics, "stop": "singular", "t_end_s": 12.29}
    assert tables.chaotic_reasons(row) == [
        "saturates (servo)",
        "stops early",
        "1e-9 mass: singular at 12.3 s",
    ]


#: Rows the test reruns: cheap ones of each table (a few seconds in all), one chaotic.
SAMPLE = (
    "horizontal-line · 3 DOF · pseudoinverse · paper",
    "circle · 4 DOF · nullspace · full",
    "hextilt_flying_arm_5 · pseudoinverse · full",
    "borinot_flying_arm_2 · generalized-jacobian · full",
    "hextilt · generalized-jacobian · mass +10 %",
    "tau_up 5.0 ms, tau_down 5.0 ms · generalized-jacobian",
    "hextilt_flying_arm_5 · nullspace · full",  # chaotic: stop, time, orders of magnitude
)


@pytest.mark.parametrize("label", SAMPLE)
def test_documented_row_reruns(tables, real_plant, data, label):
    old = tables.row_by_label(data, label)
    new = real_plant.measure(label, old["spec"], perturb=True)  # and the 1e-9 mass rerun
    assert new["stop"] == old["stop"]
    assert new["violation_kinds"] == old["violation_kinds"]
    assert bool(tables.chaotic_reasons(new)) == bool(tables.chaotic_reasons(old))
    keys = ("translation_mm", "rotation_mrad", "ee_error_mm")
    if tables.chaotic_reasons(old):
        # quoted as the stop reason, its time to 0.1 s and orders of magnitude
        assert abs(new["t_end_s"] - old["t_end_s"]) <= 0.05
        for key in keys:
            assert tables.magnitude(new[key]) == tables.magnitude(old[key]), key
        return
    assert new["t_end_s"] == pytest.approx(old["t_end_s"])
    for key in (*keys, "translation_right_m", "translation_left_m", "torque_Nm"):
        printed = tables.sig(old[key])
        tol = tables.printed_tolerance(printed)
        assert abs(new[key] - float(printed)) <= tol * (1 + 1e-9), (key, printed, new[key])


def test_sample_rows_are_in_the_docs(tables, data):
    """The sampled rows are the ones the docs print (so the rerun checks the docs)."""
    real_plant_md = (ROOT / "docs" / "real_plant.md").read_text(encoding="utf-8")
    for label in SAMPLE[2:]:
        line = tables.run_table([tables.row_by_label(data, label)]).splitlines()[-1]
        assert line in real_plant_md, line
    # the paper cases: the cell of the 3-DOF pseudoinverse's EE error in table 4
    old = tables.row_by_label(data, SAMPLE[0])
    assert f"| Max EE error [mm] | {tables.sig(old['ee_error_mm'])} → " in real_plant_md


#: controllers.json rows the test reruns (the ``pinuam simulate`` command of each).
CLI_SAMPLE = (
    ("paper_cases", "3 DOF horizontal-line", "generalized-jacobian"),
    ("robots", "hextilt tilted-line", "pseudoinverse"),
    ("robots", "borinot horizontal-line", "nullspace"),  # refused
    ("robots_limits", "hextilt circle", "pseudoinverse"),  # chaotic: stops at a joint limit
)


@pytest.fixture(scope="module")
def controllers():
    return _load("controllers_table")


@pytest.mark.parametrize(("section", "case", "controller"), CLI_SAMPLE)
def test_documented_command_reruns(tables, controllers, section, case, controller):
    (old,) = [
        r
        for r in tables.load("controllers")[section]
        if (r["case"], r["controller"]) == (case, controller)
    ]
    new = controllers.run_argv(old["argv"])
    assert new["exit"] == old["exit"]
    line = tables.controllers_table([old]).splitlines()[-1]
    assert line in (ROOT / "docs" / "controllers.md").read_text(encoding="utf-8")
    if "stop_reason" not in old:  # a refusal: the same one line
        assert new["stderr"] == old["stderr"]
        return
    assert new["stop_reason"] == old["stop_reason"]
    assert abs(new["sim_time_s"] - old["sim_time_s"]) <= 0.005  # printed to 0.01 s
    printed = [c.strip() for c in line.split("|")[3:9]]
    for text, value in zip(printed, tables.controller_values(new), strict=True):
        if text.startswith("~"):
            assert tables.magnitude(value) == text
        else:
            assert abs(value - float(text)) <= tables.printed_tolerance(text) * (1 + 1e-9)


@pytest.mark.parametrize("dof", [3, 4])
def test_documented_workspace_rays_rerun(tables, dof):
    """The rays whose reach docs/workspace.md prints (0°, 180°, 270°), rerun one by one."""
    import math

    import pinuam
    from pinuam import workspace

    old = tables.load("workspace")["scans"][str(dof)]
    degrees = [int(d) for d in old["reach_m"]]
    angles = workspace.ray_angles(old["rays"])[[d * old["rays"] // 360 for d in degrees]]
    assert [math.degrees(a) for a in angles] == pytest.approx(degrees)
    scan = workspace.scan(pinuam.UAM.planar(dof), angles=angles, workers=1)
    table = tables.workspace_table(tables.load("workspace"))
    for deg, ray in zip(degrees, scan.rays, strict=True):
        printed = f"{old['reach_m'][str(deg)]:.3f}"
        assert printed in table
        assert abs(ray.distance_m - float(printed)) <= 5e-4 * (1 + 1e-9), (deg, ray.distance_m)
