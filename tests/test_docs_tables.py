"""benchmarks/docs_tables.py: the docs' run tables are what the JSON gives, and a sample
of the documented rows reruns to the digits the docs print."""

from __future__ import annotations

import importlib.util
import re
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
    "hextilt_flying_arm_5 · nullspace · full",  # chaotic: that it still is
)


@pytest.mark.parametrize("label", SAMPLE)
def test_documented_row_reruns(tables, real_plant, data, label):
    old = tables.row_by_label(data, label)
    new = real_plant.measure(label, old["spec"], perturb=True)  # and the 1e-9 mass rerun
    if new["engine"] != old["engine"] and tables.chaotic_reasons(old):
        pytest.skip(f"chaotic row of the {old['engine']} engine, rerun by {new['engine']}")
    assert bool(tables.chaotic_reasons(new)) == bool(tables.chaotic_reasons(old))
    if tables.chaotic_reasons(old):
        # A chaotic run's stop, its time and its maxima hang on the last bits of the
        # arithmetic (a 1e-9 mass change moves them; so do another CPU's kernels and any
        # change of the order of a sum): what reproduces is that it is chaotic.
        return
    assert new["stop"] == old["stop"]
    assert new["violation_kinds"] == old["violation_kinds"]
    keys = ("translation_mm", "rotation_mrad", "ee_error_mm")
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


def test_real_plant_reading_claims(tables, data):
    """The "Reading" bullets of docs/real_plant.md, against the JSON they summarise."""
    rows = {r["label"]: r for key in ("robots", "disturbances", "rotor_tau") for r in data[key]}
    chaotic = {label for label, r in rows.items() if tables.chaotic_reasons(r)}
    # the 12 cases complete under the full plant, within every limit, none chaotic
    full = [r for r in data["paper_cases"] if r["spec"]["plant"] == "full"]
    assert len(full) == 12
    assert all(r["ok"] and not r["violation_kinds"] and not tables.chaotic_reasons(r) for r in full)
    # ... the pseudoinverse's EE error shrinks a little under the full plant
    paper = {
        r["label"].rsplit(" · ", 1)[0]: r
        for r in data["paper_cases"]
        if r["spec"]["plant"] == "paper"
    }
    for r in full:
        key = r["label"].rsplit(" · ", 1)[0]
        if r["spec"]["controller"] == "pseudoinverse":
            assert r["ee_error_mm"] < paper[key]["ee_error_mm"], key
    # ... the null space still cuts the base displacement about as much as under the paper
    # plant, and still lowers the rotation and the arm torque in all six pairs
    from pinuam.paper import mean_reductions

    red = {
        plant: mean_reductions(
            {
                (r["spec"]["trajectory"], int(r["spec"]["robot"][-1]), r["spec"]["controller"]):
                tables._paper_metrics(r)
                for r in data["paper_cases"] if r["spec"]["plant"] == plant
            }
        )["mean_reduction_base_displacement"]
        for plant in ("paper", "full")
    }  # fmt: skip
    assert abs(red["full"] - red["paper"]) < 0.05 and red["full"] > 0.5
    for r in full:
        if r["spec"]["controller"] == "nullspace":
            pinv = next(
                x for x in full if x["label"] == r["label"].replace("nullspace", "pseudoinverse")
            )
            assert r["rotation_mrad"] < pinv["rotation_mrad"]
            assert r["torque_Nm"] < pinv["torque_Nm"]
    # the paper's UAV cannot fly in wind: the planar breeze run diverges
    assert rows["planar 4-DOF · nullspace · wind breeze"]["stop"] == "diverged"
    # the SE(3) loop holds the base: every full-plant translation below its paper-plant one
    for label, r in rows.items():
        if label.endswith(" · full") and label not in chaotic:
            assert r["translation_mm"] < rows[label[: -len("full")] + "paper"]["translation_mm"]
    # the friction feed-forward: without it every IK lags by some tens of millimetres;
    # with it the EE error is the frictionless arm's, to the printed digits
    for c in ("pseudoinverse", "generalized-jacobian"):
        full = rows[f"hextilt_flying_arm_5 · {c} · full"]
        no_ff = rows[f"hextilt_flying_arm_5 · {c} · full, no servo friction ff"]
        no_fric = rows[f"hextilt_flying_arm_5 · {c} · full, no joint friction"]
        assert not chaotic & {full["label"], no_ff["label"], no_fric["label"]}
        assert 10 < no_ff["ee_error_mm"] < 100 and full["ee_error_mm"] < 0.1
        assert tables.sig(full["ee_error_mm"]) == tables.sig(no_fric["ee_error_mm"])
    # the hextilt's null space saturates its servos under RotorS time constants (chaotic)
    ns = rows["hextilt_flying_arm_5 · nullspace · full"]
    assert ns["label"] in chaotic and "servo_saturation" in ns["violation_kinds"]
    # (the limits table: its positions crossed, saturations, no joint torque past a limit)
    assert {"joint_position", "rotor_saturation"} <= set(ns["violation_kinds"])
    assert "joint_torque" not in ns["violation_kinds"]
    circle = tables.row_by_label(data, tables.CIRCLE_RUN)
    assert circle["ok"] and circle["violation_kinds"] == ["joint_position"]
    # ... with faster motors it still saturates its servos, but its EE error is millimetres;
    # at the RotorS time constants (the last row, the robots' default) hundreds of them
    taus = [label for label in rows if label.startswith("tau_up") and label.endswith("nullspace")]
    assert all(label in chaotic for label in taus)
    assert all("servo_saturation" in rows[label]["violation_kinds"] for label in taus)
    assert all(tables.magnitude(rows[label]["ee_error_mm"]) == "~10⁰" for label in taus[:-1])
    assert rows[taus[-1]]["ee_error_mm"] > 100
    # the generalized Jacobian never saturates there, hundredths of a millimetre
    gj = [label for label in rows if label.startswith("tau_up") and label.endswith("-jacobian")]
    assert len(gj) == 5 and not chaotic & set(gj)
    assert all(0.01 < rows[label]["ee_error_mm"] < 0.1 for label in gj)
    # disturbances: +10 % mass saturates a servo and presses a joint into its stop (order
    # 10² mm); inertia and CoG errors cost millimetres, within every limit
    mass = rows["hextilt · generalized-jacobian · mass +10 %"]
    inertia = rows["hextilt · generalized-jacobian · inertia -20 %, CoG +20 %"]
    assert mass["label"] in chaotic and tables.magnitude(mass["ee_error_mm"]) == "~10²"
    assert {"joint_position", "servo_saturation"} <= set(mass["violation_kinds"])
    assert 1 < inertia["ee_error_mm"] < 10 and inertia["label"] not in chaotic
    assert not inertia["violation_kinds"]
    # noise saturates the servos (millimetres); wind the servos and rotors, the arm in its
    # stops, hundreds of millimetres, >10 % off at 1e-9
    for label in ("noise low", "noise high", "wind breeze", "wind gusty"):
        assert f"hextilt · generalized-jacobian · {label}" in chaotic
    for label in ("noise low", "noise high"):
        r = rows[f"hextilt · generalized-jacobian · {label}"]
        assert 1 < r["ee_error_mm"] < 100 and "servo_saturation" in r["violation_kinds"]
    for label in ("wind breeze", "wind gusty"):
        r = rows[f"hextilt · generalized-jacobian · {label}"]
        assert 100 < r["ee_error_mm"] < 1000
        assert {"joint_position", "servo_saturation"} <= set(r["violation_kinds"])
        p = r["perturbed"]
        assert max(tables._rel(p[k], r[k]) for k in tables._METRIC_KEYS) > 0.1
    gusty = rows["hextilt · generalized-jacobian · wind gusty"]
    assert "rotor_saturation" in gusty["violation_kinds"]
    # the integrator is first order below 0.5 ms: the error halves with the step (5d);
    # coarser, the ratio is below 2
    errors = [c["error"] for c in data["convergence"]]
    assert 1.8 < errors[-3] / errors[-2] < 2.2 and 1.8 < errors[-2] / errors[-1] < 2.2
    assert errors[0] / errors[1] < 1.8
    # 5a-c (integrators.json): W-frame Euler and RK4 hold the spin's speed to rounding,
    # Euler drifts on the tumble, RK4 does not; open loop orders 1 and 4; closed loop 1
    integ = tables.load("integrators")
    tumble = {(r["method"], r["motion"]): r for r in integ["tumble_table"]}
    assert tumble[("explicit-local", "spin about z")]["speed"] > 1e-2
    for m in ("euler", "rk4"):
        assert abs(tumble[(m, "spin about z")]["speed"]) < 1e-10
    assert tumble[("euler", "tumble")]["energy"] > 1e-3
    assert abs(tumble[("rk4", "tumble")]["energy"]) < 1e-10
    for r in integ["open_loop_table"]:
        expect = 1.0 if r["method"] == "euler" else 4.0
        assert all(abs(p - expect) < 0.1 for p in r["orders"]), r
    for r in integ["closed_loop_table"]:
        assert all(0.5 < p < 1.2 for p in r["orders"]), r
    rk4 = {r["robot"]: r for r in integ["closed_loop_table"] if r["method"] == "rk4"}
    for r in integ["closed_loop_table"]:
        if r["method"] == "euler":  # smaller, not by an order
            assert all(
                0.1 * e < g < e for e, g in zip(r["errors"], rk4[r["robot"]]["errors"], strict=True)
            )


def test_inline_values(tables):
    """``<!-- value:NAME -->`` spans are rewritten from the JSON, and an unknown name fails."""
    seen: set[str] = set()
    text = "base <!-- value:base_reduction -->99<!-- /value --> % (paper 57 %)"
    new = tables.rewrite(text, {}, seen)
    value = tables.VALUES["base_reduction"][1](tables.load("real_plant"))
    assert value == "64"
    assert new == f"base <!-- value:base_reduction -->{value}<!-- /value --> % (paper 57 %)"
    assert "value:base_reduction" in seen
    assert new != text  # 99 was stale
    with pytest.raises(SystemExit, match="unknown value"):
        tables.rewrite("<!-- value:nope -->1<!-- /value -->", {}, set())


def test_inline_values_print_the_json(tables, data):
    """A few spans against the JSON by hand (not through their own renderers)."""
    cases = tables._case_rows(data["paper_cases"], "paper")
    assert tables.VALUES["tilted3_opt_torque"][1](data) == "0.108"
    assert abs(cases[("tilted-line", 3, "nullspace")]["torque_Nm"] - 0.108) <= 5e-4
    assert tables.VALUES["lines4_rotation"][1](data) == "6.0 / 5.8"
    ee = [r["ee_error_mm"] for r in cases.values()]
    assert (round(min(ee), 2), round(max(ee), 2)) == (0.08, 0.16)
    ws = tables.load("workspace")
    area = ws["compare"]["area_m2"]
    assert tables.VALUES["ws_area_ratio"][1](ws) == f"{area[1] / area[0]:.2f}" == "1.65"
    assert tables.VALUES["ws_farther"][1](ws) == f"{100 * ws['compare']['farther_fraction']:.0f}"


# ------------------------------------------------------------------ numbers outside the generator
#: The docs whose prose this guard scans for run numbers (the generated blocks and spans aside).
SURVEYED = (
    "docs/reproduction.md",
    "docs/controllers.md",
    "docs/workspace.md",
    "docs/optimal.md",
    "docs/generalized_jacobian.md",
    "docs/tutorial.md",
    "docs/index.md",
    "README.md",
    "benchmarks/README.md",
)

#: A number with a run unit: ``0.08 mm``, ``6.0 / 5.8 mrad``, ``−4.3/+3.2 mm``, ``0.79 (1.1) mrad``.
_RUN_NUMBER = re.compile(
    r"(?<![\w.])[-+−]?\d[\d.,]*(?:\s*[-–/…]\s*[-+−]?\d[\d.]*)*"  # noqa: RUF001
    r"(?:\s*\([^()]*\))?\s*(?:mm|mrad)\b"  # ``0.79 (1.1) mrad``: ours (the paper's)
)

#: Every such number the surveyed prose may hold outside a generated block or span, and why.
#: (doc, the number as the scan finds it, whitespace collapsed): reason. ``checked`` entries
#: are asserted by :func:`test_allowed_numbers_hold`.
ALLOWED = {
    # the paper's own value (Table 6, 3 DOF optimised tilted line): checked against pinuam.paper
    ("docs/reproduction.md", "3.2 mrad"): "checked",
    # one-off design-time studies the text labels "not regenerated by benchmarks/"
    ("docs/reproduction.md", "6.4 mrad"): "study",
    ("docs/reproduction.md", "2.75 mrad"): "study",  # its 0.6 row is checked against the JSON
    # robot geometry (example-robot-data URDFs), inputs of the runs
    ("docs/controllers.md", "61 mm"): "parameter",
    ("docs/controllers.md", "7.9 mm"): "parameter",
    ("docs/controllers.md", "0.5 mm"): "parameter",
    ("docs/controllers.md", "−4.3/+3.2 mm"): "parameter",  # noqa: RUF001
    ("docs/controllers.md", "+2.4 mm"): "parameter",
    # dt v_max / 2 at 2 ms and 0.5 ms, a formula of the inputs: checked
    ("docs/controllers.md", "0.032 mm"): "checked",
    ("docs/controllers.md", "0.0079 mm"): "checked",
    # a test's threshold (tests/test_real_robots.py, the 3-D line)
    ("docs/controllers.md", "1 mm"): "parameter",
    # the Section 5 EE-error stop threshold (an input of the scans), three times
    ("docs/workspace.md", "5 mm"): "parameter",
    # the paper's Section 4 errors (Table 7, 3 DOF horizontal line: 3.6 and 6.6): checked
    ("docs/workspace.md", "6.6 mm"): "checked",
    # the done-when bound of the plans' EE error, optimal_table.json's plan_ee_le_1mm: checked
    ("docs/optimal.md", "1 mm"): "checked",
    # a test's threshold (tests/test_ocp_whole_body.py, the pose plan's position)
    ("docs/optimal.md", "5 mm"): "parameter",
}


def tables_value_span() -> re.Pattern[str]:
    """docs_tables' inline-value pattern (the guard skips exactly what the generator fills)."""
    return _load("docs_tables")._VALUE


def _prose_numbers(text: str) -> list[str]:
    text = re.sub(r"<!-- table:([\w:.-]+):begin -->.*?<!-- table:\1:end -->", "", text, flags=re.S)
    text = tables_value_span().sub("V", text)
    return [" ".join(m.group(0).split()) for m in _RUN_NUMBER.finditer(text)]


def _table_run_cells(text: str) -> list[str]:
    """Numbers in the cells of hand-written tables whose column header names mm or mrad."""
    text = re.sub(r"<!-- table:([\w:.-]+):begin -->.*?<!-- table:\1:end -->", "", text, flags=re.S)
    text = tables_value_span().sub("V", text)
    out, units = [], None
    for line in text.splitlines():
        if not line.startswith("|"):
            units = None
            continue
        cells = [c.strip() for c in line.strip("|").split("|")]
        if units is None:  # a header row
            units = [bool(re.search(r"\[(mm|mrad)\]", c)) for c in cells]
        elif not set(line) <= set("|-: "):
            out += [c for c, u in zip(cells, units, strict=False) if u and re.search(r"\d", c)]
    return out


def test_no_unchecked_run_numbers():
    """A doc quotes a number in mm or mrad only from the generator or from :data:`ALLOWED`."""
    found = set()
    for doc in SURVEYED:
        for number in _prose_numbers((ROOT / doc).read_text(encoding="utf-8")):
            found.add((doc, number))
            assert (doc, number) in ALLOWED, (
                f"{doc}: {number!r} quotes a run outside a generated span: make it a "
                "<!-- value:NAME --> of benchmarks/docs_tables.py, or allow it in ALLOWED"
            )
        text = (ROOT / doc).read_text(encoding="utf-8")
        # a comment that starts a line would end the paragraph in Python-Markdown
        assert not re.search(r"^\s*<!-- value:", text, re.M), f"{doc}: a span starts a line"
        cells = _table_run_cells(text)
        assert not cells, f"{doc}: table cells in mm/mrad outside a generated span: {cells}"
    assert not set(ALLOWED) - found, f"stale ALLOWED entries: {set(ALLOWED) - found}"
    assert _prose_numbers("a <!-- value:x -->0.08<!-- /value --> mm and 0.3 mrad") == ["0.3 mrad"]
    assert _prose_numbers("rotation 0.79 (1.1) mrad, V (0.05) mm") == ["0.79 (1.1) mrad"]
    table = (
        "| run | EE [mm] | t [s] |\n|---|---|---|\n| a | 0.12 | 15 |\n"
        "| b | <!-- value:x -->1<!-- /value --> | 3 |"
    )
    assert _table_run_cells(table) == ["0.12"]


def test_allowed_numbers_hold(tables, data):
    """The ``checked`` entries of :data:`ALLOWED`, to their printed digits."""
    from pinuam.paper import Case, paper_value

    assert 1e3 * paper_value(Case("tilted-line", 3, "nullspace"), "max_rotation_rad") == (
        pytest.approx(3.2)
    )
    hl3 = [Case("horizontal-line", 3, c) for c in ("nullspace", "pseudoinverse")]
    assert [1e3 * paper_value(c, "max_ee_error_m") for c in hl3] == pytest.approx([3.6, 6.6])
    v_max = 0.1 / (3.95 - 0.79)  # the line stages' peak speed (Table 2, eq. 21)
    assert tables.load("workspace")["scans"]["3"]["settings"]["speed"] == pytest.approx(v_max)
    assert f"{1e3 * 2e-3 * v_max / 2:.3f}" == "0.032"
    assert f"{1e3 * 0.5e-3 * v_max / 2:.4f}" == "0.0079"
    rows = tables.load("optimal_table")
    assert all(r["plan_ee_le_1mm"] for r in rows)
    assert all(r["metrics"]["redundancy-plan"]["max_ee_error_m"] < 1e-3 for r in rows)
    # the study's f = 0.6 row is the default posture: the optimised runs of the paper plant
    cases = tables._case_rows(data["paper_cases"], "paper")
    opt = [cases[(t, d, "nullspace")] for d in (3, 4) for t in ("horizontal-line", "circle")]
    cells = [f"{r['rotation_mrad']:.2f} / {r['torque_Nm']:.3f}" for r in opt]
    row = "| **0.6** | " + " | ".join(f"**{c}**" for c in cells) + " |"
    assert row in (ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8")


def test_reproduction_paper_values():
    """The paper's numbers docs/reproduction.md quotes in parentheses, against pinuam.paper."""
    from pinuam.paper import Case, paper_value

    def p(traj, dof, ctrl, key, scale=1.0):
        return f"{scale * paper_value(Case(traj, dof, ctrl), key):.3g}"

    h3 = ("horizontal-line", 3, "nullspace")
    expected = [
        f"m ({float(p(*h3, 'max_translation_right_m')):.3f} / "
        f"{float(p(*h3, 'max_translation_left_m')):.3f})",
        f"({p(*h3, 'max_torque_Nm')}) N·m; 4 DOF",
        f"({p('horizontal-line', 4, 'nullspace', 'max_torque_Nm')}) N·m; circle",
        f"({p('circle', 3, 'nullspace', 'max_rotation_rad', 1e3)}) mrad",
        f"({p('circle', 3, 'nullspace', 'max_torque_Nm')}) N·m.",
    ]
    torques = [
        paper_value(Case(t, d, "pseudoinverse"), "max_torque_Nm")
        for t in ("horizontal-line", "tilted-line")
        for d in (3, 4)
    ]
    expected.append(f"(paper {min(torques):.2f}-{max(torques):.2f})")
    text = " ".join((ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").split())
    text = _load("docs_tables")._VALUE.sub("V", text)
    for e in expected:
        assert e in text, e


def test_reproduction_paper_claims():
    """What docs/reproduction.md's "What does not match" says of the paper's own tables."""
    from pinuam.paper import paper_metrics

    pm = paper_metrics()
    text = " ".join((ROOT / "docs" / "reproduction.md").read_text(encoding="utf-8").split())
    # 2: the tilted 3-DOF optimised case within 10 % of the horizontal one, bar its torque
    tilted, horizontal = (
        pm[("tilted-line", 3, "nullspace")],
        pm[("horizontal-line", 3, "nullspace")],
    )
    for key in ("max_rotation_rad", "max_translation_right_m", "max_translation_left_m"):
        assert abs(tilted[key] / horizontal[key] - 1) < 0.10, key
    assert (tilted["max_torque_Nm"], horizontal["max_torque_Nm"]) == (0.012, 0.13)
    assert "torque 0.012 N·m." in text and "is 0.13 N·m;" in text
    # 3: the non-optimised 4-DOF lines 9.0 / 9.6 mrad, torques alike, ~50 % above 3 DOF
    lines = [(t, d) for t in ("horizontal-line", "tilted-line") for d in (3, 4)]
    rot = {k: 1e3 * pm[(*k, "pseudoinverse")]["max_rotation_rad"] for k in lines}
    assert f"against {rot[('horizontal-line', 4)]:.1f} / {rot[('tilted-line', 4)]:.1f}." in text
    torques = [pm[(*k, "pseudoinverse")]["max_torque_Nm"] for k in lines if k[1] == 4]
    assert f"({min(torques):.2f}-{max(torques):.2f} N·m)" in text
    for t in ("horizontal-line", "tilted-line"):
        assert 1.4 < rot[(t, 4)] / rot[(t, 3)] < 1.65, t  # "50 % larger"
    # 4: the paper's 4-DOF non-optimised circle, right and left
    c4 = pm[("circle", 4, "pseudoinverse")]
    right, left = c4["max_translation_right_m"], c4["max_translation_left_m"]
    assert f"non-optimised: {right:.3f} right, {left:.2f} left)" in text
