#!/usr/bin/env python3
"""Write every table of the docs that quotes a run from the benchmarks' JSON files.

Usage::

    python benchmarks/docs_tables.py           # rewrite the tables in place
    python benchmarks/docs_tables.py --check   # exit 1 when a doc's table differs

A generated table sits between two marker comments in the Markdown::

    <!-- table:NAME:begin -->
    ...generated, do not edit...
    <!-- table:NAME:end -->

``NAME`` is a key of :data:`TABLES`: a function of the loaded JSON files that returns the
table's Markdown. The prose around the markers stays hand-written. A doc that names a table
this script does not know, or a table the docs never place, is an error.

A number in the prose is an inline value, ``<!-- value:NAME -->TEXT<!-- /value -->``: ``NAME``
is a key of :data:`VALUES` (JSON file, renderer) and ``TEXT`` its rendering, rewritten and
checked like a table; a value the docs never place is an error too.

A run is **chaotic** (:func:`chaotic_reasons`) when it saturates a rotor, a servo or a joint
rate command, when it stops before the end it was asked for, or when a 1e-9 relative change
of the plant's masses (``perturbed`` in ``real_plant.json``) changes its stop, its stop time
by more than 2 ms (a control step at 500 Hz) or one of its metrics by more than 1 %. A
chaotic run is quoted only by its stop reason and time and the order of magnitude of its
metrics.
"""

from __future__ import annotations

import argparse
import difflib
import json
import math
import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pinuam.paper import (
    CONTROLLER_NAMES,
    DOFS,
    TABLE_OF,
    TRAJECTORY_NAMES,
    Case,
    mean_reductions,
    paper_metrics,
    paper_value,
)
from pinuam.result import OK_STOP_REASONS, format_sig
from pinuam.violations import SATURATION_KINDS, Violation, summary_lines

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

#: The Markdown files that may hold generated tables.
DOCS = (*sorted((ROOT / "docs").glob("*.md")), ROOT / "README.md", HERE / "README.md")

#: What a chaotic run's metric may change under the 1e-9 mass perturbation (relative).
CHAOS_REL = 0.01
#: ... and its stop time [s].
CHAOS_DT_S = 2e-3

MARK = "†"  # noqa: RUF001  (the mark of a chaotic run in the tables)

_SUP = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")  # noqa: RUF001


def load(name: str) -> Any:
    """``benchmarks/NAME.json``."""
    with open(HERE / f"{name}.json", encoding="utf-8") as f:
        return json.load(f)


# ---------------------------------------------------------------------- chaos and precision
def chaotic_reasons(row: dict[str, Any]) -> list[str]:
    """Why a ``real_plant.json`` run row is chaotic (empty: it is not). See the module doc."""
    reasons = []
    sat = sorted(k.split("_")[0] for k in row["violation_kinds"] if k in SATURATION_KINDS)
    if sat:
        reasons.append(f"saturates ({', '.join(sat)})")
    if not row["ok"]:
        reasons.append("stops early")
    p = row.get("perturbed")
    if p is not None:
        if p["stop"] != row["stop"] or abs(p["t_end_s"] - row["t_end_s"]) > CHAOS_DT_S:
            reasons.append(f"1e-9 mass: {p['stop']} at {p['t_end_s']:.1f} s")
        else:
            worst = max(_METRIC_KEYS, key=lambda k: _rel(p[k], row[k]))
            if _rel(p[worst], row[worst]) > CHAOS_REL:
                reasons.append(
                    f"1e-9 mass: {_METRIC_NAME[worst]} {100 * _rel(p[worst], row[worst]):.0f} % off"
                )
    return reasons


_METRIC_KEYS = ("translation_mm", "rotation_mrad", "torque_Nm", "ee_error_mm")
_METRIC_NAME = {
    "translation_mm": "translation",
    "rotation_mrad": "rotation",
    "torque_Nm": "torque",
    "ee_error_mm": "EE error",
}


def _rel(a: float, b: float) -> float:
    scale = max(abs(a), abs(b))
    return 0.0 if scale == 0 else abs(a - b) / scale


def magnitude(x: float) -> str:
    """The order of magnitude of ``x``: ``~10²`` for 66.7 (what a chaotic run reproduces)."""
    if not math.isfinite(x) or x <= 0:
        return str(x)
    return "~10" + str(round(math.log10(x))).translate(_SUP)


def sig(x: float) -> str:
    """``x`` to 3 significant figures (:func:`pinuam.result.format_sig`)."""
    return format_sig(x)


def _given(x: float) -> str:
    """A number the paper prints, as it prints it (no trailing zeros)."""
    return f"{x:.3g}"


def printed_tolerance(text: str) -> float:
    """Half a unit of the last digit ``text`` prints: ``139.5`` → 0.05, ``1.25e-04`` → 5e-7.

    A number without a decimal point counts 3 significant figures (``12300`` → 50).
    """
    text = text.strip()
    mant, _, exp = text.lower().partition("e")
    e = int(exp) if exp else 0
    if "." in mant:
        unit = 10.0 ** -len(mant.split(".")[1])
    else:
        digits = len(mant.lstrip("-"))
        unit = 10.0 ** max(digits - 3, 0)
    return 0.5 * unit * 10.0**e


# ---------------------------------------------------------------------- real_plant.json
def _stop_cell(row: dict[str, Any]) -> str:
    if row["ok"]:
        return str(row["stop"])
    return f"**{row['stop']}** at {row['t_end_s']:.1f} s"


def run_table(rows: list[dict[str, Any]]) -> str:
    """The table of a section of run rows (robots, disturbances, rotor time constants)."""
    out = [
        "| run | stop | max translation [mm] | max rotation [mrad] | max EE error [mm] "
        "| limits crossed | chaotic |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        why = chaotic_reasons(r)
        fmt = magnitude if why else sig
        label = f"{r['label']} {MARK}" if why else r["label"]
        out.append(
            f"| {label} | {_stop_cell(r)} | {fmt(r['translation_mm'])} "
            f"| {fmt(r['rotation_mrad'])} | {fmt(r['ee_error_mm'])} "
            f"| {', '.join(r['violation_kinds']) or '—'} | {'; '.join(why) or '—'} |"
        )
    return "\n".join(out)


def _case_rows(rows: list[dict[str, Any]], plant: str) -> dict[tuple, dict[str, Any]]:
    out = {}
    for r in rows:
        s = r["spec"]
        if s["plant"] == plant:
            out[(s["trajectory"], int(s["robot"].split(":")[1]), s["controller"])] = r
    return out


def _paper_metrics(r: dict[str, Any]) -> dict[str, float]:
    """A ``real_plant.json`` row as a :func:`pinuam.paper.mean_reductions` metrics dict."""
    return {
        "max_rotation_rad": 1e-3 * r["rotation_mrad"],
        "max_translation_right_m": r["translation_right_m"],
        "max_translation_left_m": r["translation_left_m"],
        "max_torque_Nm": r["torque_Nm"],
        "max_ee_error_m": 1e-3 * r["ee_error_mm"],
    }


#: Rows of Tables 4-6: label, unit, the metric of ``real_plant.json``, and of the paper.
_CASE_ROWS = (
    ("Maximum rotation", "mrad", "rotation_mrad", "max_rotation_rad", 1e3),
    ("Max translation right", "m", "translation_right_m", "max_translation_right_m", 1.0),
    ("Max translation left", "m", "translation_left_m", "max_translation_left_m", 1.0),
    ("Max arm torque on UAV", "N·m", "torque_Nm", "max_torque_Nm", 1.0),
)
_EE_ROW = ("Max EE error", "mm", "ee_error_mm", "max_ee_error_m", 1e3)
_COLS = [(d, c) for d in DOFS for c in CONTROLLER_NAMES]
_HEAD = "|  | " + " | ".join(
    f"{d} DOF {'opt.' if c == 'nullspace' else 'non-opt.'}" for d, c in _COLS
) + " |\n|---|---|---|---|---|"  # fmt: skip


def _cell(r: dict[str, Any] | None, key: str) -> str:
    if r is None:
        return "—"
    return (magnitude if chaotic_reasons(r) else sig)(r[key])


def _case_stop(r: dict[str, Any] | None) -> str:
    if r is None:
        return "—"
    return r["stop"] if r["ok"] else f"{r['stop']} @ {r['t_end_s']:.1f} s"


def plant_comparison(data: dict[str, Any]) -> str:
    """docs/real_plant.md, table 1: the 12 cases, each cell ``paper plant → full plant``."""
    paper = _case_rows(data["paper_cases"], "paper")
    full = _case_rows(data["paper_cases"], "full")
    lines: list[str] = []
    for traj in TRAJECTORY_NAMES:
        lines += [f"#### Table {TABLE_OF[traj]} — {traj}: paper plant → full plant", "", _HEAD]
        for label, unit, key, _, _ in (*_CASE_ROWS, _EE_ROW):
            cells = [
                f"{_cell(paper.get((traj, d, c)), key)} → {_cell(full.get((traj, d, c)), key)}"
                for d, c in _COLS
            ]
            lines.append(f"| {label} [{unit}] | " + " | ".join(cells) + " |")
        stops = [
            f"{_case_stop(paper.get((traj, d, c)))} → {_case_stop(full.get((traj, d, c)))}"
            for d, c in _COLS
        ]
        lines += ["| Stop | " + " | ".join(stops) + " |", ""]
    for name, rows in (("paper plant", paper), ("full plant", full)):
        red = mean_reductions({k: _paper_metrics(r) for k, r in rows.items()})
        lines.append(
            f"Mean reduction of the max horizontal base displacement, {name}: "
            f"{red['mean_reduction_base_displacement']:.0%}  "
        )
    chaotic = [r["label"] for r in data["paper_cases"] if chaotic_reasons(r)]
    lines.append(f"Chaotic runs among the 24: {', '.join(chaotic) or 'none'}.")
    return "\n".join(lines)


def paper_side_by_side(data: dict[str, Any]) -> str:
    """docs/reproduction.md: Tables 4-7 of the paper plant, each cell ``ours (paper)``."""
    ours = _case_rows(data["paper_cases"], "paper")
    lines: list[str] = []
    for traj in TRAJECTORY_NAMES:
        lines += [f"#### Table {TABLE_OF[traj]} — {traj}: ours (paper)", "", _HEAD]
        for label, unit, key, pkey, scale in _CASE_ROWS:
            cells = [
                f"{_cell(ours.get((traj, d, c)), key)} "
                f"({_given(scale * paper_value(Case(traj, d, c), pkey))})"
                for d, c in _COLS
            ]
            lines.append(f"| {label} [{unit}] | " + " | ".join(cells) + " |")
        lines += ["| Stop | " + " | ".join(_case_stop(ours.get((traj, *k))) for k in _COLS) + " |"]
        lines.append("")
    lines += ["#### Table 7 — maximum EE position error: ours (paper)", "", _HEAD]
    for traj in TRAJECTORY_NAMES:
        cells = [
            f"{_cell(ours.get((traj, d, c)), 'ee_error_mm')} "
            f"({_given(1e3 * paper_value(Case(traj, d, c), 'max_ee_error_m'))})"
            for d, c in _COLS
        ]
        lines.append(f"| {traj} [mm] | " + " | ".join(cells) + " |")
    red = mean_reductions({k: _paper_metrics(r) for k, r in ours.items()})
    pap = mean_reductions(paper_metrics())
    lines += [
        "",
        f"Mean reduction of the max horizontal base displacement: "
        f"{red['mean_reduction_base_displacement']:.0%} "
        f"(paper {pap['mean_reduction_base_displacement']:.0%})  ",
        f"Mean reduction of the max EE position error: {red['mean_reduction_ee_error']:.0%} "
        f"(paper {pap['mean_reduction_ee_error']:.0%})",
    ]
    return "\n".join(lines)


def eq17_table(data: dict[str, Any]) -> str:
    """docs/reproduction.md: the 12 cases' EE error and reductions under readings of eq. 17."""
    readings = [("full (default, as printed)", _case_rows(data["paper_cases"], "paper"))]
    names = {"no-rotation": "no rotation into body axes", "no-omega": "without omega x r"}
    for v, label in names.items():
        rows = [r for r in data["eq17_variants"] if r["spec"]["options"]["eq17"] == v]
        readings.append((label, _case_rows(rows, "paper")))
    out = [
        "| eq. 17 reading | EE error range [mm] | mean EE reduction | mean base reduction |",
        "|---|---|---|---|",
    ]
    for label, rows in readings:
        ee = [r["ee_error_mm"] for r in rows.values()]
        red = mean_reductions({k: _paper_metrics(r) for k, r in rows.items()})
        chaotic = any(chaotic_reasons(r) for r in rows.values())
        out.append(
            f"| {label}{' ' + MARK if chaotic else ''} | {min(ee):.2f}-{max(ee):.2f} "
            f"| {red['mean_reduction_ee_error']:.0%} "
            f"| {red['mean_reduction_base_displacement']:.0%} |"
        )
    pm = paper_metrics()
    ee = [1e3 * m["max_ee_error_m"] for m in pm.values()]
    red = mean_reductions(pm)
    out.append(
        f"| paper | {min(ee):.1f}-{max(ee):.1f} | {red['mean_reduction_ee_error']:.0%} "
        f"| {red['mean_reduction_base_displacement']:.0%} |"
    )
    return "\n".join(out)


def convergence_table(data: dict[str, Any]) -> str:
    """docs/real_plant.md, table 5d: the default plant's Euler error against its step."""
    out = [
        "| physics step h [ms] | error of the final state vs h = 0.025 ms "
        "| ratio to the next coarser |",
        "|---|---|---|",
    ]
    prev = None
    for row in data["convergence"]:
        e = row["error"]
        ratio = "" if prev is None else f"{prev / e:.2f}"
        out.append(f"| {1e3 * row['h_s']:g} | {e:.3e} | {ratio} |")
        prev = e
    return "\n".join(out)


def integrators_tumble_table(data: dict[str, Any]) -> str:
    """docs/real_plant.md, table 5a: the torque-free tumble's drifts (integrators.json)."""
    out = [
        "| step | motion | speed drift | energy drift | angular momentum drift |",
        "|---|---|---|---|---|",
    ]
    for r in data["tumble_table"]:
        out.append(
            f"| {r['method']} | {r['motion']} | {r['speed']:.2e} | {r['energy']:.2e} "
            f"| {r['momentum']:.2e} |"
        )
    return "\n".join(out)


def _orders_table(rows: list[dict[str, Any]], ref: str) -> str:
    """Tables 5b and 5c: the final-state error per physics step and the observed orders."""
    hs = ", ".join(f"{1e3 * h:g}" for h in rows[0]["h_s"])
    out = [
        f"| robot | integrator | error at h = {hs} ms{ref} | observed orders |",
        "|---|---|---|---|",
    ]
    for r in rows:
        if r["h_s"] != rows[0]["h_s"]:
            raise SystemExit("integrators.json: the rows of one table must share their steps")
        out.append(
            f"| {r['robot']} | {r['method']} | {', '.join(f'{e:.2e}' for e in r['errors'])} "
            f"| {', '.join(f'{p:.2f}' for p in r['orders'])} |"
        )
    return "\n".join(out)


def timing_table(data: dict[str, Any]) -> str:
    """docs/real_plant.md: the 4-DOF null-space circle's wall time under both plants."""
    t = data["timing"]
    return "\n".join(
        [
            "| 4-DOF null-space circle, 15 s | loop wall time [s] | real-time factor |",
            "|---|---|---|",
            f"| paper plant | {t['paper']['wall_s']:.3f} | {t['paper']['rtf']:.0f}x |",
            f"| full plant (1 kHz physics, 500 Hz control) | {t['full']['wall_s']:.3f} "
            f"| {t['full']['rtf']:.0f}x |",
            "",
            f"The whole `benchmarks/real_plant.py` took {data['runtime_s']:.0f} s "
            f"({data['cpus']} CPUs, Python {data['python']}, pinuam {data['pinuam_version']}).",
        ]
    )


def row_by_label(data: dict[str, Any], label: str) -> dict[str, Any]:
    for key in ("robots", "disturbances", "rotor_tau", "paper_cases", "limits"):
        for r in data[key]:
            if r["label"] == label:
                return r
    raise KeyError(label)


#: The run whose warnings docs/real_plant.md shows.
WARNINGS_RUN = "hextilt_flying_arm_5 · nullspace · full"


#: The hextilt's circle under the paper plant (``pinuam simulate --robot ... --trajectory circle``).
CIRCLE_RUN = "hextilt_flying_arm_5 · nullspace · paper · circle"


def warnings_block(data: dict[str, Any], label: str = WARNINGS_RUN) -> str:
    """docs/real_plant.md: the CLI's warning lines of run ``label``, from its record."""
    r = row_by_label(data, label)
    lines = summary_lines([Violation.from_dict(v) for v in r["violations"]])
    if r["failure"]:
        lines.append(f"error: {r['failure']}")
    return "```\n" + "\n".join(lines) + "\n```"


# ---------------------------------------------------------------------- controllers.json
_SHORT = {
    "pseudoinverse": "pinv",
    "nullspace": "nullspace",
    "generalized-jacobian": "GJ",
    "generalized-jacobian-nullspace": "GJ + nullspace",
}


def cli_chaotic_reasons(row: dict[str, Any]) -> list[str]:
    """:func:`chaotic_reasons` of a ``pinuam simulate --json`` row (``controllers.json``).

    These are paper-plant runs, without rotors or servos and without a perturbed rerun: a
    saturated joint rate command or an early stop makes them chaotic.
    """
    reasons = []
    if any("saturated" in line for line in row["stderr"]):
        reasons.append("saturates")
    if row["stop_reason"] not in OK_STOP_REASONS:
        reasons.append("stops early")
    return reasons


def controller_values(r: dict[str, Any]) -> tuple[float, ...]:
    """The numbers of a ``controllers.json`` row, in the table's units and column order."""
    return (1e3 * r["max_rotation_rad"], r["max_translation_right_m"],
            r["max_translation_left_m"], r["max_torque_Nm"], 1e3 * r["max_ee_error_m"],
            r["max_joint_speed_radps"])  # fmt: skip


def controllers_table(rows: list[dict[str, Any]]) -> str:
    """A table of docs/controllers.md: one ``pinuam simulate`` command per row."""
    out = [
        "| case | controller | max rotation [mrad] | max transl. right [m] "
        "| max transl. left [m] | max torque [N·m] | max EE error [mm] "
        "| max joint speed [rad/s] | stop |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        ctrl = _SHORT[r["controller"]]
        if "stop_reason" not in r:
            why = "not redundant" if "redundant" in " ".join(r["stderr"]) else "refused"
            out.append(f"| {r['case']} | {ctrl} | refused: {why} | | | | | | |")
            continue
        chaotic = cli_chaotic_reasons(r)
        values = controller_values(r)
        if chaotic:
            ctrl += f" {MARK}"
            cells = [magnitude(v) for v in values]
        else:
            formats = (sig, "{:.3f}".format, "{:.3f}".format, "{:.3f}".format, sig,
                       "{:.2f}".format)  # fmt: skip
            cells = [f(v) for f, v in zip(formats, values, strict=True)]
        if r["stop_reason"] in OK_STOP_REASONS:
            crossed = any("joint position limits crossed" in line for line in r["stderr"])
            stop = r["stop_reason"] + ("*" if crossed else "")
        else:
            stop = f"{r['stop_reason']} ({r['sim_time_s']:.2f} s)"
        out.append(f"| {r['case']} | {ctrl} | " + " | ".join(cells) + f" | {stop} |")
    return "\n".join(out)


# ---------------------------------------------------------------------- ee_error_dt.json
def ee_error_dt_table(data: dict[str, Any]) -> str:
    """docs/controllers.md: the max EE error against the time step (``ee_error_dt.py``)."""
    rows = data["rows"]
    dts = sorted({r["dt_ms"] for r in rows}, reverse=True)
    ctrls = list(dict.fromkeys(r["controller"] for r in rows))
    out = [
        "| controller | " + " | ".join(f"dt = {dt:g} ms" for dt in dts) + " | e(dt) / e(dt/2) |",
        "|---|" + "---|" * (len(dts) + 1),
    ]
    for c in ctrls:
        cells = []
        for dt in dts:
            (r,) = [r for r in rows if r["controller"] == c and r["dt_ms"] == dt]
            if r["stop_reason"] in OK_STOP_REASONS:
                cells.append(sig(r["max_ee_error_mm"]))
            else:  # chaotic: the stop, its time to the second (it moves by tenths)
                cells.append(f"{r['stop_reason']} {MARK} at ~{r['sim_time_s']:.0f} s")
        ratios = data["halving_ratios"][c]
        lo, hi = min(ratios), max(ratios)
        ratio = f"{lo:.2f}" if f"{lo:.2f}" == f"{hi:.2f}" else f"{lo:.2f}-{hi:.2f}"
        out.append(f"| {c} | " + " | ".join(cells) + f" | {ratio} |")
    return "\n".join(out)


# ---------------------------------------------------------------------- workspace.json
_REASON = {
    "joint_speed": "joint speed",
    "uav_translation": "UAV translation",
    "ee_error": "EE error",
    "time_cap": "time cap",
}


def _minus(text: str) -> str:
    return text.replace("-", "\u2212")  # the typographic minus of the doc


def _ws_rows(s: dict[str, Any]) -> list[str]:
    """One scan's column of :func:`workspace_table`, after the stop counts."""
    x0, _, z0 = s["ee_start_m"]
    ext, reach = s["extent"], s["reach_m"]
    return [
        f"({round(x0, 3) + 0.0:.0f}, {_minus(f'{z0:.3f}')}) m",  # + 0.0: no "-0"
        f"{reach['0']:.3f} / {reach['180']:.3f} m",
        f"{reach['270']:.3f} m",
        _minus(f"{ext['x_min_m']:+.3f} … {ext['x_max_m']:+.3f} m"),
        _minus(f"{ext['z_min_m']:+.3f} … {ext['z_max_m']:+.3f} m"),
        f"{s['mean_distance_m']:.3f} / {s['min_distance_m']:.3f} / {s['max_distance_m']:.3f} m",
        f"{1e3 * s['max_ee_error_m']:.2f} mm",
    ]


_WS_LABELS = (
    "EE start in W (x, z)",
    "reach along +x / \u2212x (ray 0° / 180°)",
    "reach straight down (270°, the arm stretched)",
    "extent from the start, x",
    "extent from the start, z",
    "mean / min / max distance",
    "largest EE error on any ray",
)


def workspace_table(data: dict[str, Any]) -> str:
    """docs/workspace.md: the 720-ray scans of the 3- and 4-DOF UAMs."""
    a, b = data["scans"]["3"], data["scans"]["4"]
    rows = [("rays", str(a["rays"]), str(b["rays"]))]
    colours = {"joint_speed": "green", "uav_translation": "red", "ee_error": "blue",
               "time_cap": "grey"}  # fmt: skip
    keys = list(colours) + sorted((set(a["stop_counts"]) | set(b["stop_counts"])) - set(colours))
    for key in keys:
        label = f"`{key}` ({colours[key]})" if key in colours else f"`{key}`"
        rows.append((label, str(a["stop_counts"].get(key, 0)), str(b["stop_counts"].get(key, 0))))

    def area(s: dict[str, Any]) -> str:
        return f"**{s['area_m2']:.4f} m²** ({1e4 * s['area_m2']:.0f} cm²)"

    rows.append(("**area**", area(a), f"{area(b)}, **×{data['compare']['area_ratio']:.2f}**"))
    rows += list(zip(_WS_LABELS, _ws_rows(a), _ws_rows(b), strict=True))
    out = ["| | 3 DOF | 4 DOF |", "| --- | --- | --- |"]
    out += [f"| {k} | {x} | {y} |" for k, x, y in rows]
    return "\n".join(out)


def workspace_sectors_table(data: dict[str, Any]) -> str:
    """docs/workspace.md: stop reasons and mean distance per sector of ray directions."""

    def cell(sec: dict[str, Any]) -> str:
        counts = sorted(sec["stop_counts"].items(), key=lambda kv: -kv[1])
        reasons = ", ".join(f"{n} {_REASON.get(k, k)}" for k, n in counts)
        return f"{reasons} · {sec['mean_distance_m']:.3f} m"

    a, b = data["scans"]["3"]["sectors"], data["scans"]["4"]["sectors"]
    out = ["| sector | 3 DOF | 4 DOF |", "| --- | --- | --- |"]
    out += [f"| {name} | {cell(a[name])} | {cell(b[name])} |" for name in a]
    return "\n".join(out)


def workspace_variants_table(data: dict[str, Any]) -> str:
    """docs/workspace.md: the Section 5 scans beside the other settings' (stop counts, area)."""

    def cell(v: dict[str, Any]) -> str:
        c = v["stop_counts"]
        counts = " / ".join(str(c.get(k, 0)) for k in _REASON)
        return f"{counts} · {v['area_m2']:.4f} m²"

    rows = [("Section 5 settings (above)", data["scans"])]
    rows += list(data["variants"].items())
    out = ["| run | 3 DOF | 4 DOF |", "| --- | --- | --- |"]
    out += [f"| {name} | {cell(v['3'])} | {cell(v['4'])} |" for name, v in rows]
    return "\n".join(out)


# ---------------------------------------------------------------------- optimal_table.json
#: The rows of ``optimal_table.json`` that are not the paper's controllers (own tables).
_OCP_ROWS = ("whole-body", "redundancy-plan")


def optimal_methods_table(rows: list[dict[str, Any]]) -> str:
    """docs/optimal.md: the paper's controllers (the pairs' runs ``optimal_table.py`` flew)."""
    out = [
        "| trajectory | DOF | method | max translation [mm] | max rotation [mrad] "
        "| max arm torque [N·m] | max EE error [mm] |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        for k, m in r["metrics"].items():
            if k in _OCP_ROWS:
                continue  # their own tables
            out.append(
                f"| {r['trajectory']} | {r['dof']} | {k} | {1e3 * m['max_translation_m']:.2f} "
                f"| {1e3 * m['max_rotation_rad']:.3f} | {m['max_torque_Nm']:.4f} "
                f"| {1e3 * m['max_ee_error_m']:.3f} |"
            )
    return "\n".join(out)


def optimal_plan_table(rows: list[dict[str, Any]]) -> str:
    """docs/optimal.md: the redundancy plan (the best plan FDDP found), flown, and its solve."""
    out = [
        "| trajectory | DOF | flown plan: max translation [mm] | max EE error [mm] "
        "| FDDP iterations (cap) | status | cost (warm → plan) "
        "| null space achieves, of the plan's reduction | solve time [s] |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r["metrics"]["redundancy-plan"]
        out.append(
            f"| {r['trajectory']} | {r['dof']} | {1e3 * m['max_translation_m']:.2f} "
            f"| {1e3 * m['max_ee_error_m']:.3f} | {r['iterations']} ({r['max_iter']}) "
            f"| {r['status']} | {r['warm_start_cost']:.3g} → {r['cost']:.3g} "
            f"| {100 * r['nullspace_share_of_plan_reduction']:.1f} % | {r['solve_time_s']:.1f} |"
        )
    return "\n".join(out)


def optimal_whole_body_table(rows: list[dict[str, Any]]) -> str:
    """docs/optimal.md: the whole-body optimum on every robot (``whole_body_table.json``)."""
    out = [
        "| robot | trajectory | max translation [mm] | max rotation [mrad] | max EE error [mm] "
        "| thrusts [N] | max joint torque [N·m] | Box-FDDP iterations | status "
        "| solve time [s] |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lo, hi = r["rotor_thrust_range_N"]
        out.append(
            f"| {r['robot']} | {r['trajectory']} | {1e3 * r['max_translation_m']:.2f} "
            f"| {1e3 * r['max_rotation_rad']:.3f} | {1e3 * r['max_ee_error_m']:.3f} "
            f"| {lo:.2f}-{hi:.2f} | {r['max_abs_joint_torque_Nm']:.3f} | {r['iterations']} "
            f"| {'converged' if r['converged'] else 'not converged'} "
            f"| {r['solve_time_s']:.2f} |"
        )
    return "\n".join(out)


def mpc_table(d: dict[str, Any]) -> str:
    """docs/optimal.md: WholeBodyMPC on the full plant, and the redundancy MPC's solve time."""
    out = [
        "| case | solves | wall median [ms] | wall p99 [ms] | wall max [ms] | CPU median [ms] "
        "| CPU p99 [ms] | iterations (mean) | max EE error [mm] | base [mm] / [mrad] "
        "| rotors saturated | run |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    red = None
    for c in d["cases"]:
        t = c["timing"]
        if "solve_times_s" not in c:
            red = c
            continue
        name = f"{c['robot']}, {c['trajectory']}" + (f", {c['wind']} wind" if c["wind"] else "")
        run = c["stop_reason"] + (
            "" if c["stop_reason"] == "completed" else f" at {c['t_end_s']:.2f} s"
        )
        out.append(
            f"| {name} | {t['solves']} | {1e3 * t['solve_time_median_s']:.2f} "
            f"| {1e3 * t['solve_time_p99_s']:.2f} | {1e3 * t['solve_time_max_s']:.2f} "
            f"| {1e3 * t['cpu_time_median_s']:.2f} | {1e3 * t['cpu_time_p99_s']:.2f} "
            f"| {t['iterations_mean']:.2f} | {1e3 * c['max_ee_error_m']:.3f} "
            f"| {1e3 * c['max_translation_m']:.2f} / {1e3 * c['max_rotation_rad']:.2f} "
            f"| {'yes' if c['rotors_saturated'] else 'no'} | {run} |"
        )
    load = d["machine"]
    out += [
        "",
        f"Load average {load['loadavg_start']} at the start, {load['loadavg_end']} at the end "
        f"({load['cpus']} cores).",
    ]
    if red is not None:
        t = red["timing"]
        out += [
            "",
            f"The redundancy MPC (`MPCController`, planar 4 DOF, 20 Hz, {t['solves']} solves): "
            f"median {1e3 * t['solve_time_median_s']:.1f} ms, max "
            f"{1e3 * t['solve_time_max_s']:.1f} ms against the {1e3 * t['budget_s']:.0f} ms "
            f"budget; max EE error {1e3 * red['max_ee_error_m']:.3f} mm.",
        ]
    return "\n".join(out)


def ocp_solvers_table(rows: list[dict[str, Any]]) -> str:
    """docs/optimal.md: Box-FDDP against mim-solvers' CSQP (``ocp_solvers.json``)."""
    out = [
        "| robot | problem | solver | cost | iterations | converged | wall time [ms] "
        "| largest bound violation |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        out.append(
            f"| {r['robot']} | {r['case']} | {r['solver']} | {r['cost']:.6g} "
            f"| {r['iterations']} | {r['converged']} | {1e3 * r['wall_time_median_s']:.2f} "
            f"| {r['max_bound_violation']:.1e} |"
        )
    return "\n".join(out)


# ---------------------------------------------------------------------- timings (not rerun)
def _by_engine(rows: list[dict[str, Any]], *keys: str) -> dict[tuple, dict[str, dict]]:
    out: dict[tuple, dict[str, dict]] = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), {})[r["engine"]] = r
    return out


def fast_cases_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: the 12 paper cases in both engines (``realtime.py``)."""
    out = [
        "| trajectory | DOF | controller | python | compiled | speed-up | compiled, whole call |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    for (t, n, c), e in _by_engine(data["cases"], "trajectory", "dof", "controller").items():
        p, f = e["python"], e["compiled"]
        out.append(
            f"| {t} | {n} | {c} | {1e3 * p['wall_s']:.1f} ms, {p['rtf']:.0f}x, "
            f"{p['us_per_step']:.2f} us | {1e3 * f['wall_s']:.2f} ms, {f['rtf']:.0f}x, "
            f"{f['us_per_step']:.2f} us | {p['wall_s'] / f['wall_s']:.1f}x "
            f"| {1e3 * f['call_s']:.1f} ms ({f['rtf_call']:.0f}x) |"
        )
    return "\n".join(out)


def fast_targets_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: issue 14's targets against what ``realtime.py`` measured."""
    tg, ws = data["targets"], data["workspace"]
    (circle,) = [
        r for r in data["cases"]
        if (r["trajectory"], r["dof"], r["controller"], r["engine"])
        == ("circle", 4, "nullspace", "compiled")
    ]  # fmt: skip
    full = data["full_plant_4dof_nullspace_circle"]["compiled"]
    met = lambda ok: "met" if ok else "**not met**"  # noqa: E731
    floor = data["floor_us"]["4"]["floor"]
    return "\n".join(
        [
            "| target (issue 14) | measured | |",
            "| --- | --- | --- |",
            f"| a paper-plant step <= 3x the bare-Pinocchio floor | {circle['us_per_step']:.2f} us "
            f"against {floor:.2f} us: {tg['step_over_floor']:.2f}x "
            f"| {met(tg['step_over_floor_met'])} |",
            f"| a paper-plant run >= 300x real time (4-DOF null-space circle) "
            f"| {tg['rtf_4dof_nullspace_circle']:.0f}x ({1e3 * circle['wall_s']:.1f} ms for 15 s; "
            f"the whole `simulate` call {1e3 * circle['call_s']:.1f} ms, "
            f"{circle['rtf_call']:.0f}x) | {met(tg['rtf_met'])} |",
            f"| a full-plant run >= 150x real time (1 kHz physics, 500 Hz control) "
            f"| {tg['rtf_full_plant']:.0f}x ({1e3 * full['wall_s']:.1f} ms, "
            f"{full['us_per_step']:.1f} us per control step; whole call "
            f"{1e3 * full['call_s']:.1f} ms) | {met(tg['rtf_full_plant_met'])} |",
            f"| {ws['rays']} rays x {{3, 4}} DOF <= 10 s together on {ws['cores']} cores "
            f"| {ws['all_cores_3_and_4dof_s']:.1f} s ({ws['all_cores_3dof_s']:.1f} + "
            f"{ws['all_cores_4dof_s']:.1f} s; 1 core {ws['1_core_3_and_4dof_s']:.1f} s) "
            f"| {met(tg['workspace_met'])} |",
        ]
    )


def fast_scaling_dof_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: the step's cost against the number of arm joints."""
    out = [
        "| n | controller | floor [us] | python [us/step] | compiled [us/step] |",
        "| --- | --- | --- | --- | --- |",
    ]
    for (n, c), e in _by_engine(data["scaling_dof"], "n_dof", "controller").items():
        p, f = e["python"], e["compiled"]
        out.append(
            f"| {n} | {c} | {p['floor_us']:.2f} | {p['us_per_step']:.2f} "
            f"({p['step_over_floor']:.1f}x) | {f['us_per_step']:.2f} "
            f"({f['step_over_floor']:.2f}x) |"
        )
    return "\n".join(out)


def fast_scaling_batch_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: the compiled batch's cost per step against the batch size."""
    out = [
        "| runs | steps in all | loop [us/step] | whole call [us/step] |",
        "| --- | --- | --- | --- |",
    ]
    for r in data["scaling_batch"]:
        out.append(
            f"| {r['batch']} | {r['steps']} | {r['loop_us_per_step']:.2f} "
            f"| {r['call_us_per_step']:.2f} |"
        )
    return "\n".join(out)


#: The user IK controllers of ``core_callbacks.py``, as the README names them.
_USER_IK = {
    "user-gram": "eq. 9 in numpy (`J^T (J J^T)^-1 b`: a 2x2 `solve`, two products)",
    "user-zero": "returns zeros (the loop's own cost around a Python call)",
}
_HEXTILT = {
    "pseudoinverse": "pseudoinverse",
    "nullspace": "nullspace (CoG)",
    "generalized-jacobian": "generalized Jacobian",
}


def callbacks_user_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: a Python IK controller called back by the compiled loop."""
    out = [
        "| controller | python loop | compiled loop, called back | speed-up |",
        "| --- | --- | --- | --- |",
    ]
    for key, label in _USER_IK.items():
        e = data["user_ik"][key]
        out.append(
            f"| {label} | {e['python']['us_per_step']:.2f} us/step "
            f"| {e['compiled']['us_per_step']:.2f} us/step | {e['speedup']:.2f}x |"
        )
    return "\n".join(out)


def callbacks_cost_text(data: dict[str, Any]) -> str:
    """docs/architecture.md: what a callback costs, in one paragraph (``core_callbacks.json``)."""
    zero, gram = data["user_ik"]["user-zero"], data["user_ik"]["user-gram"]
    return (
        "Measured by `python benchmarks/core_callbacks.py --json benchmarks/core_callbacks.json`:"
        " a Python controller that returns zeros runs the compiled loop at "
        f"{zero['compiled']['us_per_step']:.2f} µs per step, against "
        f"{zero['python']['us_per_step']:.1f} µs for the Python loop around the same controller. "
        "A real controller's own numpy work (a 2x2 `np.linalg.solve` and two products: "
        f"{gram['compiled']['us_per_step']:.2f} against {zero['compiled']['us_per_step']:.2f} µs "
        "in the compiled loop) then dominates both loops."
    )


def _timing_stop(r: dict[str, Any]) -> str:
    if r["stop"] in OK_STOP_REASONS:
        return r["stop"]
    return f"{r['stop']} at {r['simulated_s']:.1f} s"


def callbacks_hextilt_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md: the hextilt's full plant in both engines."""
    out = [
        "| controller | python loop | compiled loop | compiled, whole call | speed-up (loop) "
        "| stop (python / compiled) |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for key, label in _HEXTILT.items():
        e = data["hextilt_full_plant"][key]
        p, f = e["python"], e["compiled"]
        chaotic = any(r["stop"] not in OK_STOP_REASONS for r in (p, f))
        out.append(
            f"| {label}{' ' + MARK if chaotic else ''} | {p['us_per_step']:.1f} us/step, "
            f"{p['realtime_factor']:.1f}x | {f['us_per_step']:.1f} us/step, "
            f"{f['realtime_factor']:.1f}x | {f['whole_call_realtime_factor']:.1f}x "
            f"| {e['speedup']:.1f}x | {_timing_stop(p)} / {_timing_stop(f)} |"
        )
    return "\n".join(out)


def issue6_cases_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md, issue 6: the 12 paper cases (``results.json``, the Python loop)."""
    out = [
        "| trajectory | DOF | controller | wall [ms] | real-time factor | us/step |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for r in data["cases"]:
        out.append(
            f"| {r['trajectory']} | {r['dof']} | {r['controller']} | {1e3 * r['wall_s']:.1f} "
            f"| {r['rtf']:.0f} | {r['us_per_step']:.2f} |"
        )
    return "\n".join(out)


def issue6_scaling_dof_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md, issue 6: the scaling with the number of arm joints."""
    out = [
        "| n | controller | us/step | floor [us] | step / floor |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in data["scaling_dof"]:
        out.append(
            f"| {r['n_dof']} | {r['controller']} | {r['us_per_step']:.2f} | {r['floor_us']:.2f} "
            f"| {r['step_over_floor']:.1f} |"
        )
    return "\n".join(out)


def issue6_scaling_steps_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md, issue 6: the scaling with the number of steps."""
    out = ["| simulated [s] | steps | wall [ms] |", "| --- | --- | --- |"]
    for r in data["scaling_steps"]["rows"]:
        out.append(f"| {r['t_max_s']:.0f} | {r['steps']} | {1e3 * r['wall_s']:.1f} |")
    return "\n".join(out)


def issue6_targets_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md, issue 6: its four targets (``results.json``)."""
    (circle,) = [
        r
        for r in data["cases"]
        if (r["trajectory"], r["dof"], r["controller"]) == ("circle", 4, "nullspace")
    ]
    t, fit, ws = data["targets"], data["scaling_steps"], data["workspace"]
    floor = data["floor_us"]["4"]["floor"]

    def met(ok: bool, note: str = "") -> str:
        return "met" if ok else f"**not met**{note}"

    rows = [
        (
            "4-DOF null-space circle >= 100x real time (<= 150 ms for 15 s)",
            f"{t['rtf_4dof_nullspace_circle']:.0f}x ({1e3 * circle['wall_s']:.0f} ms)",
            met(t["rtf_met"]),
        ),
        (
            "a step <= 6x the bare-Pinocchio floor",
            f"{t['step_over_floor']:.1f}x ({circle['us_per_step']:.1f} us against {floor:.2f} us)",
            met(t["step_over_floor_met"], ", see below"),
        ),
        (
            "cost linear in the number of steps",
            f"{fit['us_per_step_fit']:.2f} us/step slope, intercept {fit['intercept_ms']:.2f} ms, "
            f"R² = {fit['r2']:.5f}",
            met(fit["r2"] > 0.999),
        ),
        (
            "720-ray workspace, 3 + 4 DOF, <= 60 s on 2 cores",
            f"{ws['all_cores_3_and_4dof_s']:.1f} s (1 core: {ws['1_core_3_and_4dof_s']:.1f} s)",
            met(t["workspace_met"]),
        ),
    ]
    out = ["| target | measured | |", "| --- | --- | --- |"]
    out += [f"| {a} | {b} | {c} |" for a, b, c in rows]
    return "\n".join(out)


def issue10_table(data: dict[str, Any]) -> str:
    """benchmarks/README.md, issue 10: before and after the refactor (``results_refactor.json``)."""

    def circle(cases: list[dict[str, Any]]) -> dict[str, Any]:
        (r,) = [
            c
            for c in cases
            if (c["trajectory"], c["dof"], c["controller"]) == ("circle", 4, "nullspace")
        ]
        return r

    b, a = circle(data["before_f34ab9c"]["cases"]), circle(data["after"]["cases"])
    full = data["after"]["full_plant_4dof_nullspace_circle"]
    change = 100 * (a["wall_s"] / b["wall_s"] - 1)
    return "\n".join(
        [
            "| run | before | after |",
            "| --- | --- | --- |",
            f"| 4-DOF null-space circle, paper plant, 15 s | {1e3 * b['wall_s']:.1f} ms "
            f"({b['rtf']:.0f}x real time, {b['us_per_step']:.2f} us/step) | "
            f"{1e3 * a['wall_s']:.1f} ms ({a['rtf']:.0f}x, {a['us_per_step']:.2f} us/step): "
            f"{change:+.1f} % |",
            "| 4-DOF null-space circle, full plant (1 kHz physics, 500 Hz control) | — | "
            f"{1e3 * full['wall_s']:.0f} ms ({full['rtf']:.0f}x real time, "
            f"{full['us_per_step']:.0f} us per control step) |",
        ]
    )


#: Every generated table: name → (JSON file in benchmarks/, renderer).
TABLES: dict[str, tuple[str, Callable[[Any], str]]] = {
    "real_plant:cases": ("real_plant", plant_comparison),
    "real_plant:robots": ("real_plant", lambda d: run_table(d["robots"])),
    "real_plant:disturbances": ("real_plant", lambda d: run_table(d["disturbances"])),
    "real_plant:rotor_tau": ("real_plant", lambda d: run_table(d["rotor_tau"])),
    "real_plant:convergence": ("real_plant", convergence_table),
    "real_plant:timing": ("real_plant", timing_table),
    "integrators:tumble": ("integrators", integrators_tumble_table),
    "integrators:open_loop": ("integrators", lambda d: _orders_table(d["open_loop_table"], "")),
    "integrators:closed_loop": (
        "integrators",
        lambda d: _orders_table(d["closed_loop_table"], " (vs RK4 at 2 ms / 128)"),
    ),
    "real_plant:warnings": ("real_plant", warnings_block),
    "real_plant:warnings_circle": ("real_plant", lambda d: warnings_block(d, CIRCLE_RUN)),
    "reproduction:tables": ("real_plant", paper_side_by_side),
    "reproduction:eq17": ("real_plant", eq17_table),
    "ee_error_dt": ("ee_error_dt", ee_error_dt_table),
    "realtime:cases": ("results_fast", fast_cases_table),
    "realtime:targets": ("results_fast", fast_targets_table),
    "realtime:scaling_dof": ("results_fast", fast_scaling_dof_table),
    "realtime:scaling_batch": ("results_fast", fast_scaling_batch_table),
    "realtime_issue10": ("results_refactor", issue10_table),
    "realtime_issue6:targets": ("results", issue6_targets_table),
    "realtime_issue6:cases": ("results", issue6_cases_table),
    "realtime_issue6:scaling_dof": ("results", issue6_scaling_dof_table),
    "realtime_issue6:scaling_steps": ("results", issue6_scaling_steps_table),
    "core_callbacks:user_ik": ("core_callbacks", callbacks_user_table),
    "core_callbacks:hextilt": ("core_callbacks", callbacks_hextilt_table),
    "core_callbacks:cost": ("core_callbacks", callbacks_cost_text),
    "workspace:scans": ("workspace", workspace_table),
    "workspace:sectors": ("workspace", workspace_sectors_table),
    "workspace:variants": ("workspace", workspace_variants_table),
    "optimal:methods": ("optimal_table", optimal_methods_table),
    "optimal:plan": ("optimal_table", optimal_plan_table),
    "optimal:whole_body": ("whole_body_table", optimal_whole_body_table),
    "optimal:mpc": ("mpc", mpc_table),
    "optimal:solvers": ("ocp_solvers", ocp_solvers_table),
    "controllers:paper_cases": ("controllers", lambda d: controllers_table(d["paper_cases"])),
    "controllers:robots": ("controllers", lambda d: controllers_table(d["robots"])),
    "controllers:robots_limits": ("controllers", lambda d: controllers_table(d["robots_limits"])),
}


# ---------------------------------------------------------------------- inline values
def _case(data: dict[str, Any], traj: str, dof: int, ctrl: str, plant: str = "paper") -> dict:
    """The ``real_plant.json`` row of a paper case."""
    return _case_rows(data["paper_cases"], plant)[(traj, dof, ctrl)]


def _ee_ratios(data: dict[str, Any]) -> list[float]:
    """The paper's Table 7 EE error over ours, per case (paper plant)."""
    pm = paper_metrics()
    rows = _case_rows(data["paper_cases"], "paper")
    return [1e3 * pm[k]["max_ee_error_m"] / r["ee_error_mm"] for k, r in rows.items()]


def _range(xs: list[float], fmt: str) -> str:
    return f"{min(xs):{fmt}}-{max(xs):{fmt}}"


def _ctl(data: dict[str, Any], section: str, case: str, ctrl: str) -> dict[str, Any]:
    """The ``controllers.json`` row of ``case`` under ``ctrl``."""
    (row,) = [r for r in data[section] if (r["case"], r["controller"]) == (case, ctrl)]
    return row


def _dt_row(data: dict[str, Any], ctrl: str, dt_ms: float) -> dict[str, Any]:
    """The ``ee_error_dt.json`` row of ``ctrl`` at ``dt_ms``."""
    (row,) = [r for r in data["rows"] if (r["controller"], r["dt_ms"]) == (ctrl, dt_ms)]
    return row


def _opt(rows: list[dict[str, Any]], traj: str, dof: int) -> dict[str, Any]:
    """The ``optimal_table.json`` row of a case."""
    (row,) = [r for r in rows if (r["trajectory"], r["dof"]) == (traj, dof)]
    return row


#: Every generated inline value: name → (JSON file in benchmarks/, renderer). A doc writes
#: ``<!-- value:NAME -->TEXT<!-- /value -->`` and this script rewrites ``TEXT`` (one line, no
#: ``<`` or backtick: a span quoted in code is left alone).
VALUES: dict[str, tuple[str, Callable[[Any], str]]] = {
    # docs/reproduction.md (real_plant.json, the paper plant; the paper's from pinuam.paper)
    "ee_ratio": ("real_plant", lambda d: _range(_ee_ratios(d), ".0f")),
    "ee_range": (
        "real_plant",
        lambda d: _range(
            [r["ee_error_mm"] for r in _case_rows(d["paper_cases"], "paper").values()], ".2f"
        ),
    ),
    "paper_ee_range": (
        "real_plant",
        lambda d: _range([1e3 * m["max_ee_error_m"] for m in paper_metrics().values()], ".1f"),
    ),
    "ee_reduction": (
        "real_plant",
        lambda d: "{:.0f}".format(100 * mean_reductions({
            k: _paper_metrics(r) for k, r in _case_rows(d["paper_cases"], "paper").items()
        })["mean_reduction_ee_error"]),
    ),
    "paper_ee_reduction": (
        "real_plant",
        lambda d: f"{100 * mean_reductions(paper_metrics())['mean_reduction_ee_error']:.0f}",
    ),
    "tilted3_opt_torque": (
        "real_plant", lambda d: sig(_case(d, "tilted-line", 3, "nullspace")["torque_Nm"])
    ),
    "lines4_rotation": (
        "real_plant",
        lambda d: " / ".join(
            f"{_case(d, t, 4, 'pseudoinverse')['rotation_mrad']:.1f}"
            for t in ("horizontal-line", "tilted-line")
        ),
    ),
    "circle4_right_left": (
        "real_plant",
        lambda d: "{:.3f} / {:.3f}".format(
            _case(d, "circle", 4, "pseudoinverse")["translation_right_m"],
            _case(d, "circle", 4, "pseudoinverse")["translation_left_m"],
        ),
    ),
    # README.md (real_plant.json, the paper plant)
    "base_reduction": (
        "real_plant",
        lambda d: "{:.0f}".format(100 * mean_reductions({
            k: _paper_metrics(r) for k, r in _case_rows(d["paper_cases"], "paper").items()
        })["mean_reduction_base_displacement"]),
    ),
    "lines_pinv_translation": (
        "real_plant",
        lambda d: _range([
            r[k] for (t, _, c), r in _case_rows(d["paper_cases"], "paper").items()
            if t != "circle" and c == "pseudoinverse"
            for k in ("translation_right_m", "translation_left_m")
        ], ".2f"),
    ),
    # docs/controllers.md and docs/generalized_jacobian.md (controllers.json, ee_error_dt.json)
    "gj_ratio": (
        "controllers",
        lambda d: _range(
            [
                _ctl(d, "paper_cases", r["case"], base)["max_ee_error_m"] / r["max_ee_error_m"]
                for base, gj in (
                    ("pseudoinverse", "generalized-jacobian"),
                    ("nullspace", "generalized-jacobian-nullspace"),
                )
                for r in d["paper_cases"]
                if r["controller"] == gj
            ],
            ".1f",
        ),
    ),
    "ik_ee_range": (
        "controllers",
        lambda d: _range([
            1e3 * r["max_ee_error_m"] for r in d["paper_cases"]
            if r["controller"] in ("pseudoinverse", "nullspace")
        ], ".3f"),
    ),
    "gj_ee_range": (
        "controllers",
        lambda d: _range([
            1e3 * r["max_ee_error_m"] for r in d["paper_cases"]
            if r["controller"].startswith("generalized-jacobian")
        ], ".3f"),
    ),
    "hextilt_gj_ratio": (
        "controllers",
        lambda d: "{:.1f}".format(
            _ctl(d, "robots", "hextilt horizontal-line", "pseudoinverse")["max_ee_error_m"]
            / _ctl(d, "robots", "hextilt horizontal-line", "generalized-jacobian")["max_ee_error_m"]
        ),
    ),
    "hextilt_pinv_gj_ee": (
        "controllers",
        lambda d: " → ".join(
            f"{1e3 * _ctl(d, 'robots', 'hextilt horizontal-line', c)['max_ee_error_m']:.3f}"
            for c in ("pseudoinverse", "generalized-jacobian")
        ),
    ),
    "borinot_gj_ratio": (
        "controllers",
        lambda d: _range([
            _ctl(d, "robots", f"borinot {t}", "pseudoinverse")["max_ee_error_m"]
            / _ctl(d, "robots", f"borinot {t}", "generalized-jacobian")["max_ee_error_m"]
            for t in ("horizontal-line", "tilted-line")
        ], ".1f"),
    ),
    "dt_gj_ratio": (
        "ee_error_dt",
        lambda d: _range([
            _dt_row(d, "pseudoinverse", r["dt_ms"])["max_ee_error_mm"] / r["max_ee_error_mm"]
            for r in d["rows"] if r["controller"] == "generalized-jacobian"
        ], ".1f"),
    ),
    "gj_ee_1_2ms": (
        "ee_error_dt",
        lambda d: " / ".join(
            f"{_dt_row(d, 'generalized-jacobian', dt)['max_ee_error_mm']:.3f}" for dt in (1.0, 2.0)
        ),
    ),
    "gjns_ee_05ms": (
        "ee_error_dt",
        lambda d: sig(_dt_row(d, "generalized-jacobian-nullspace", 0.5)["max_ee_error_mm"]),
    ),
    "gj_ee_05ms": (
        "ee_error_dt",
        lambda d: f"{_dt_row(d, 'generalized-jacobian', 0.5)['max_ee_error_mm']:.4f}",
    ),
    "pinv_ee_0125ms": (
        "ee_error_dt",
        lambda d: f"{_dt_row(d, 'pseudoinverse', 0.125)['max_ee_error_mm']:.4f}",
    ),
    "ns_ee_halvings": (
        "ee_error_dt",
        lambda d: " / ".join(
            f"{_dt_row(d, 'nullspace', dt)['max_ee_error_mm']:.3f}" for dt in (0.5, 0.25, 0.125)
        ),
    ),
    "gjns_ee_halvings": (
        "ee_error_dt",
        lambda d: " / ".join(
            f"{_dt_row(d, 'generalized-jacobian-nullspace', dt)['max_ee_error_mm']:.4f}"
            for dt in (0.5, 0.25, 0.125)
        ),
    ),
    "dt_ratio_range": (
        "ee_error_dt",
        lambda d: _range([x for v in d["halving_ratios"].values() for x in v], ".2f"),
    ),
    # docs/workspace.md (workspace.json)
    "ws_max_ee": (
        "workspace",
        lambda d: f"{1e3 * max(s['max_ee_error_m'] for s in d['scans'].values()):.2f}",
    ),
    "ws_ee_margin": (
        "workspace",
        lambda d: "{:.0f}".format(
            min(s["settings"]["max_ee_error"] / s["max_ee_error_m"] for s in d["scans"].values())
        ),
    ),
    "ws_capped3": ("workspace", lambda d: str(d["scans"]["3"]["stop_counts"]["time_cap"])),
    "ws_capped4": ("workspace", lambda d: str(d["scans"]["4"]["stop_counts"]["time_cap"])),
    "ws_farther": ("workspace", lambda d: f"{100 * d['compare']['farther_fraction']:.0f}"),
    "ws_area_ratio": ("workspace", lambda d: f"{d['compare']['area_ratio']:.2f}"),
    "ws_gain_180": ("workspace", lambda d: _ws_gain(d, "180")),
    "ws_gain_270": ("workspace", lambda d: _ws_gain(d, "270")),
    "ws_gain_0": ("workspace", lambda d: _ws_gain(d, "0")),
    "ws_x3": ("workspace", lambda d: _ws_x(d, "3")),
    "ws_x4": ("workspace", lambda d: _ws_x(d, "4")),
    "ws_x3_mirrored": ("workspace", lambda d: _ws_x(d, "3", "mirrored start posture")),
    "ws_x4_mirrored": ("workspace", lambda d: _ws_x(d, "4", "mirrored start posture")),
    "ws_x_min": (
        "workspace",
        lambda d: " → ".join(_minus(f"{d['scans'][n]['extent']['x_min_m']:.3f}") for n in "34"),
    ),
    "ws_x_max": (
        "workspace",
        lambda d: " → ".join(f"{d['scans'][n]['extent']['x_max_m']:.3f}" for n in "34"),
    ),
    "ws_x_max_mirrored": (
        "workspace",
        lambda d: " → ".join(
            f"{d['variants']['mirrored start posture'][n]['extent']['x_max_m']:.3f}" for n in "34"
        ),
    ),
    "ws_cap30_ratio": (
        "workspace",
        lambda d: "{:.1f}".format(
            d["variants"]["time cap 30 s"]["4"]["area_m2"]
            / d["variants"]["time cap 30 s"]["3"]["area_m2"]
        ),
    ),
    # docs/optimal.md (optimal_table.json, whole_body_table.json, mpc.json)
    "plan_ratio": (
        "optimal_table",
        lambda rows: f"{min(_plan_ratios(rows)):.0f}× to {max(_plan_ratios(rows)):.0f}×",
    ),
    "plan_max_ee": (
        "optimal_table",
        lambda rows: f"{max(_m(r, 'redundancy-plan', 'max_ee_error_m') for r in rows):.2f}",
    ),
    "plan_ee_range": (
        "optimal_table",
        lambda rows: _range([_m(r, "redundancy-plan", "max_ee_error_m") for r in rows], ".2f"),
    ),
    "nullspace_ee_range": (
        "optimal_table",
        lambda rows: _range([_m(r, "nullspace", "max_ee_error_m") for r in rows], ".2f"),
    ),
    "plan4_translation": (
        "optimal_table",
        lambda rows: _range(
            [_m(r, "redundancy-plan", "max_translation_m") for r in rows if r["dof"] == 4], ".2f"
        ),
    ),
    "plan3_lines_translation": (
        "optimal_table",
        lambda rows: " / ".join(
            f"{_m(_opt(rows, t, 3), 'redundancy-plan', 'max_translation_m'):.1f}"
            for t in ("horizontal-line", "tilted-line")
        ),
    ),
    "wb_circle4_ee": (
        "whole_body_table",
        lambda rows: "{:.1f}".format(
            1e3 * next(
                r["max_ee_error_m"] for r in rows
                if (r["robot"], r["trajectory"]) == ("planar 4 DOF", "circle")
            )
        ),
    ),
    "mpc_planar4_translation": (
        "mpc",
        lambda d: "{:.2f}".format(
            1e3 * next(c["max_translation_m"] for c in d["cases"] if c["case"] == "planar4")
        ),
    ),
}  # fmt: skip


for _n in "34":
    VALUES[f"ws_cap30_up{_n}"] = (
        "workspace",
        lambda d, n=_n: f"{d['variants']['time cap 30 s'][n]['extent']['z_max_m']:.2f}",
    )
    VALUES[f"ws_pinv_share{_n}"] = (
        "workspace",
        lambda d, n=_n: "{:.0f}".format(
            100 * d["variants"]["pseudoinverse (eq. 9)"][n]["area_m2"] / d["scans"][n]["area_m2"]
        ),
    )


def _ws_gain(d: dict[str, Any], deg: str) -> str:
    """How much farther the 4-DOF ray at ``deg`` reaches than the 3-DOF one, ``+36``."""
    reach = [d["scans"][n]["reach_m"][deg] for n in "34"]
    return f"+{100 * (reach[1] / reach[0] - 1):.0f}"


def _ws_x(d: dict[str, Any], n: str, variant: str | None = None) -> str:
    """A scan's x extent, ``−0.086 … +0.129``."""
    e = (d["scans"][n] if variant is None else d["variants"][variant][n])["extent"]
    return _minus(f"{e['x_min_m']:+.3f} … {e['x_max_m']:+.3f}")


def _fast_case(d: dict[str, Any], engine: str) -> dict[str, Any]:
    """``results_fast.json``: the 4-DOF null-space circle under ``engine``."""
    (row,) = [
        r
        for r in d["cases"]
        if (r["trajectory"], r["dof"], r["controller"], r["engine"])
        == ("circle", 4, "nullspace", engine)
    ]
    return row


def _fast_full(d: dict[str, Any], engine: str) -> dict[str, Any]:
    return d["full_plant_4dof_nullspace_circle"][engine]


def _batch(d: dict[str, Any], runs: int) -> dict[str, Any]:
    (row,) = [r for r in d["scaling_batch"] if r["batch"] == runs]
    return row


# benchmarks/README.md: the timing prose (results_fast.json, core_callbacks.json), not rerun
VALUES.update(
    {
        "py_circle_us": ("results_fast", lambda d: f"{_fast_case(d, 'python')['us_per_step']:.2f}"),
        "py_circle_rtf": ("results_fast", lambda d: f"{_fast_case(d, 'python')['rtf']:.0f}"),
        "py_full_us": ("results_fast", lambda d: f"{_fast_full(d, 'python')['us_per_step']:.1f}"),
        "py_full_rtf": ("results_fast", lambda d: f"{_fast_full(d, 'python')['rtf']:.0f}"),
        "compiled_circle_us": (
            "results_fast",
            lambda d: f"{_fast_case(d, 'compiled')['us_per_step']:.2f}",
        ),
        "compiled_circle_speedup": (
            "results_fast",
            lambda d: "{:.0f}".format(
                _fast_case(d, "python")["us_per_step"] / _fast_case(d, "compiled")["us_per_step"]
            ),
        ),
        "compiled_full_speedup": (
            "results_fast",
            lambda d: "{:.0f}".format(
                _fast_full(d, "python")["us_per_step"] / _fast_full(d, "compiled")["us_per_step"]
            ),
        ),
        "batch_256_us": ("results_fast", lambda d: f"{_batch(d, 256)['loop_us_per_step']:.2f}"),
        "batch_1_us": ("results_fast", lambda d: f"{_batch(d, 1)['loop_us_per_step']:.2f}"),
        "batch_overhead_us": (
            "results_fast",
            lambda d: _range(
                [r["call_us_per_step"] - r["loop_us_per_step"] for r in d["scaling_batch"]], ".1f"
            ),
        ),
        "hextilt_loop_rtf": (
            "core_callbacks",
            lambda d: _range(
                [v["compiled"]["realtime_factor"] for v in d["hextilt_full_plant"].values()], ".0f"
            ),
        ),
        "hextilt_call_rtf": (
            "core_callbacks",
            lambda d: _range(
                [
                    v["compiled"]["whole_call_realtime_factor"]
                    for v in d["hextilt_full_plant"].values()
                ],
                ".0f",
            ),
        ),
        "hextilt_setup_share": (
            "core_callbacks",
            lambda d: _range(
                [
                    100 * (1 - v["compiled"]["loop_s"] / v["compiled"]["whole_call_s"])
                    for v in d["hextilt_full_plant"].values()
                ],
                ".0f",
            ),
        ),
        "issue6_ws_1core_3": ("results", lambda d: f"{d['workspace']['1_core_3dof_s']:.1f}"),
        "issue6_ws_1core_4": ("results", lambda d: f"{d['workspace']['1_core_4dof_s']:.1f}"),
        "issue6_ws_2core_3": ("results", lambda d: f"{d['workspace']['all_cores_3dof_s']:.1f}"),
        "issue6_ws_2core_4": ("results", lambda d: f"{d['workspace']['all_cores_4dof_s']:.1f}"),
        "issue6_circle_s": (
            "results",
            lambda d: "{:.2f}".format(
                next(
                    r["wall_s"]
                    for r in d["cases"]
                    if (r["trajectory"], r["dof"], r["controller"]) == ("circle", 4, "nullspace")
                )
            ),
        ),
        "issue10_full_us": (
            "results_refactor",
            lambda d: f"{d['after']['full_plant_4dof_nullspace_circle']['us_per_step']:.0f}",
        ),
        "issue6_floor_us": ("results", lambda d: f"{d['floor_us']['4']['floor']:.2f}"),
        "issue6_jac_us": ("results", lambda d: f"{d['floor_us']['4']['computeFrameJacobian']:.2f}"),
        "issue6_com_us": (
            "results",
            lambda d: f"{d['floor_us']['4']['jacobianSubtreeCenterOfMass']:.2f}",
        ),
        "issue6_crba_us": ("results", lambda d: f"{d['floor_us']['4']['crba']:.2f}"),
        "issue6_rnea_us": ("results", lambda d: f"{d['floor_us']['4']['rnea']:.2f}"),
        "issue6_integrate_us": ("results", lambda d: f"{d['floor_us']['4']['integrate']:.2f}"),
        "issue6_quat_us": ("results", lambda d: f"{d['floor_us']['4']['XYZQUATToSE3']:.2f}"),
        "issue6_ycrb_us": ("results", lambda d: f"{d['floor_us']['4']['Ycrb.inverse']:.2f}"),
        "issue6_all_us": ("results", lambda d: f"{d['floor_us']['4']['all_pinocchio']:.2f}"),
        "issue6_rest_us": (
            "results",
            lambda d: f"{d['floor_us']['4']['all_pinocchio'] - d['floor_us']['4']['floor']:.2f}",
        ),
        "issue6_step_us": (
            "results",
            lambda d: "{:.1f}".format(
                next(
                    r["us_per_step"]
                    for r in d["cases"]
                    if (r["trajectory"], r["dof"], r["controller"]) == ("circle", 4, "nullspace")
                )
            ),
        ),
        "callback_zero_us": (
            "core_callbacks",
            lambda d: f"{d['user_ik']['user-zero']['compiled']['us_per_step']:.1f}",
        ),
    }
)


def _translation(r: dict[str, Any]) -> float:
    """A ``controllers.json`` row's largest base translation [m], either way."""
    return max(r["max_translation_right_m"], r["max_translation_left_m"])


def _gjns_changes(d: dict[str, Any], key: str) -> list[float]:
    """Per paper case, the generalized null space's ``key`` against eq. 10-11's, in %."""
    out = []
    for r in d["paper_cases"]:
        if r["controller"] != "generalized-jacobian-nullspace":
            continue
        ns = _ctl(d, "paper_cases", r["case"], "nullspace")
        get = _translation if key == "translation" else (lambda x: x[key])
        out.append(100 * (get(r) / get(ns) - 1))
    return out


def _hextilt_translation(d: dict[str, Any], traj: str, ctrl: str) -> float:
    return _translation(_ctl(d, "robots", f"hextilt {traj}", ctrl))


# docs/controllers.md: the bullets under the tables (controllers.json, ee_error_dt.json)
VALUES.update(
    {
        "gjns_translation_cut": (
            "controllers",
            lambda d: _range([-x for x in _gjns_changes(d, "translation")], ".0f"),
        ),
        "gjns_speed_up": (
            "controllers",
            lambda d: _range(_gjns_changes(d, "max_joint_speed_radps"), ".0f"),
        ),
        "gjns_4dof_line": (
            "controllers",
            lambda d: " → ".join(
                f"{_translation(_ctl(d, 'paper_cases', '4 DOF horizontal-line', c)):.3f}"
                for c in ("nullspace", "generalized-jacobian-nullspace")
            ),
        ),
        "hextilt_cog_line": (
            "controllers",
            lambda d: " → ".join(
                f"{_hextilt_translation(d, 'horizontal-line', c):.3f}"
                for c in ("pseudoinverse", "nullspace")
            ),
        ),
        "hextilt_gjns_line": (
            "controllers",
            lambda d: "{:.3f}".format(
                _hextilt_translation(d, "horizontal-line", "generalized-jacobian-nullspace")
            ),
        ),
        "hextilt_cog_tilted_cut": (
            "controllers",
            lambda d: "{:.0f}".format(
                100 * (1 - _hextilt_translation(d, "tilted-line", "nullspace")
                       / _hextilt_translation(d, "tilted-line", "pseudoinverse"))
            ),
        ),
        "limits_stops": (
            "controllers",
            lambda d: _range([
                r["sim_time_s"] for r in d["robots_limits"]
                if r["controller"] in ("pseudoinverse", "generalized-jacobian")
            ], ".1f"),
        ),
        "dt_ns_gj_ratio": (
            "ee_error_dt",
            lambda d: _range([
                _dt_row(d, "nullspace", r["dt_ms"])["max_ee_error_mm"] / r["max_ee_error_mm"]
                for r in d["rows"] if r["controller"] == "generalized-jacobian"
            ], ".0f"),
        ),
        "gj_halving_range": (
            "ee_error_dt",
            lambda d: _range(d["halving_ratios"]["generalized-jacobian"], ".2f"),
        ),
    }
)  # fmt: skip


def _solver_time(rows: list[dict[str, Any]], robot: str, case: str, solver: str) -> float:
    """``ocp_solvers.json``: a solve's median wall time [s]."""
    (row,) = [r for r in rows if (r["robot"], r["case"], r["solver"]) == (robot, case, solver)]
    return row["wall_time_median_s"]


def _mpc_case(d: dict[str, Any], case: str) -> dict[str, Any]:
    (row,) = [c for c in d["cases"] if c["case"] == case]
    return row


def _redundancy_real_time(d: dict[str, Any]) -> str:
    t = _mpc_case(d, "redundancy-planar4")["timing"]
    if t["real_time_max"]:
        return "the median and the worst case within it"
    return "the median within it, the worst case not" if t["real_time_median"] else "neither"


# docs/optimal.md (optimal_table.json, whole_body_table.json, mpc.json, ocp_solvers.json)
VALUES.update(
    {
        "plan_iterations_3dof_lines": (
            "optimal_table",
            lambda rows: " and ".join(
                str(_opt(rows, t, 3)["iterations"]) for t in ("horizontal-line", "tilted-line")
            ),
        ),
        "plan_iterations_others": (
            "optimal_table",
            lambda rows: str(max(
                r["iterations"] for r in rows
                if r["dof"] == 4 or r["trajectory"] == "circle"
            )),
        ),
        "plan4_nullspace_share": (
            "optimal_table",
            lambda rows: _range(
                [100 * r["nullspace_share_of_plan_reduction"] for r in rows if r["dof"] == 4],
                ".0f",
            ),
        ),
        "wb_planar_solve": (
            "whole_body_table",
            lambda rows: _range(
                [r["solve_time_s"] for r in rows if r["robot"].startswith("planar")], ".2g"
            ),
        ),
        "solvers_offline_ratio": (
            "ocp_solvers",
            lambda rows: _range([
                _solver_time(rows, robot, "offline", "csqp")
                / _solver_time(rows, robot, "offline", "box-fddp")
                for robot in ("planar4", "hextilt_flying_arm_5")
            ], ".2g"),
        ),
        "solvers_mpc_hextilt_ratio": (
            "ocp_solvers",
            lambda rows: "{:.1f}".format(
                _solver_time(rows, "hextilt_flying_arm_5", "mpc", "csqp")
                / _solver_time(rows, "hextilt_flying_arm_5", "mpc", "box-fddp")
            ),
        ),
        "redundancy_mpc_translation": (
            "mpc",
            lambda d: f"{1e3 * _mpc_case(d, 'redundancy-planar4')['max_translation_m']:.2f}",
        ),
        "redundancy_mpc_ee": (
            "mpc",
            lambda d: f"{1e3 * _mpc_case(d, 'redundancy-planar4')['max_ee_error_m']:.3f}",
        ),
        "redundancy_mpc_solves": (
            "mpc",
            lambda d: str(_mpc_case(d, "redundancy-planar4")["timing"]["solves"]),
        ),
        "redundancy_mpc_median": (
            "mpc",
            lambda d: "{:.1f}".format(
                1e3 * _mpc_case(d, "redundancy-planar4")["timing"]["solve_time_median_s"]
            ),
        ),
        "redundancy_mpc_max": (
            "mpc",
            lambda d: "{:.1f}".format(
                1e3 * _mpc_case(d, "redundancy-planar4")["timing"]["solve_time_max_s"]
            ),
        ),
        "redundancy_mpc_real_time": ("mpc", _redundancy_real_time),
        "nullspace_4h_translation": (
            "optimal_table",
            lambda rows: "{:.2f}".format(
                _m(_opt(rows, "horizontal-line", 4), "nullspace", "max_translation_m")
            ),
        ),
        "nullspace_4h_ee": (
            "optimal_table",
            lambda rows: "{:.3f}".format(
                _m(_opt(rows, "horizontal-line", 4), "nullspace", "max_ee_error_m")
            ),
        ),
    }
)  # fmt: skip


def _pinv_lines(d: dict[str, Any], *keys: str) -> list[float]:
    """``real_plant.json``: ``keys`` of the non-optimised lines, both arms (paper plant)."""
    rows = _case_rows(d["paper_cases"], "paper")
    return [
        r[k]
        for (t, _, c), r in rows.items()
        if t != "circle" and c == "pseudoinverse"
        for k in keys
    ]


# docs/reproduction.md: "What matches" (real_plant.json, the paper plant)
VALUES.update(
    {
        "lines_pinv_translation3": (
            "real_plant",
            lambda d: _range(_pinv_lines(d, "translation_right_m", "translation_left_m"), ".3f"),
        ),
        "lines_pinv_torque": ("real_plant", lambda d: _range(_pinv_lines(d, "torque_Nm"), ".2f")),
        "h3_opt_right_left": (
            "real_plant",
            lambda d: "{:.3f} / {:.3f}".format(
                _case(d, "horizontal-line", 3, "nullspace")["translation_right_m"],
                _case(d, "horizontal-line", 3, "nullspace")["translation_left_m"],
            ),
        ),
        "h3_opt_torque": (
            "real_plant",
            lambda d: sig(_case(d, "horizontal-line", 3, "nullspace")["torque_Nm"]),
        ),
        "h4_opt_torque": (
            "real_plant",
            lambda d: f"{_case(d, 'horizontal-line', 4, 'nullspace')['torque_Nm']:.3f}",
        ),
        "c3_opt_rotation": (
            "real_plant",
            lambda d: f"{_case(d, 'circle', 3, 'nullspace')['rotation_mrad']:.2f}",
        ),
        "c3_opt_torque": (
            "real_plant",
            lambda d: f"{_case(d, 'circle', 3, 'nullspace')['torque_Nm']:.3f}",
        ),
    }
)


def _m(row: dict[str, Any], method: str, key: str) -> float:
    """An ``optimal_table.json`` metric of ``method``, millimetres for the ``_m`` ones."""
    x = row["metrics"][method][key]
    return 1e3 * x if key.endswith("_m") else x


def _plan_ratios(rows: list[dict[str, Any]]) -> list[float]:
    """The null-space run's max base translation over the flown plan's, per case."""
    return [
        _m(r, "nullspace", "max_translation_m") / _m(r, "redundancy-plan", "max_translation_m")
        for r in rows
    ]


_VALUE = re.compile(r"(<!-- value:(?P<name>[\w:.-]+) -->)(?P<body>[^<`\n]*)(<!-- /value -->)")

_BLOCK = re.compile(
    r"(<!-- table:(?P<name>[\w:.-]+):begin -->\n)(?P<body>.*?)(<!-- table:(?P=name):end -->)",
    re.S,
)


def render(name: str, cache: dict[str, Any] | None = None) -> str:
    """The Markdown of table ``name`` (the JSON files read once per ``cache``)."""
    cache = {} if cache is None else cache
    source, fn = TABLES[name]
    if source not in cache:
        cache[source] = load(source)
    return fn(cache[source])


def rewrite(text: str, cache: dict[str, Any], seen: set[str]) -> str:
    """``text`` with every marked table regenerated."""

    def sub(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in TABLES:
            raise SystemExit(f"unknown table {name!r} (known: {', '.join(TABLES)})")
        seen.add(name)
        note = "<!-- generated by benchmarks/docs_tables.py: edit the JSON, not this -->\n"
        # blank lines around the content: the comments stay HTML blocks of their own
        return f"{m.group(1)}{note}\n{render(name, cache)}\n\n{m.group(4)}"

    def value(m: re.Match[str]) -> str:
        name = m.group("name")
        if name not in VALUES:
            raise SystemExit(f"unknown value {name!r} (known: {', '.join(VALUES)})")
        seen.add(f"value:{name}")
        source, fn = VALUES[name]
        if source not in cache:
            cache[source] = load(source)
        return f"{m.group(1)}{fn(cache[source])}{m.group(4)}"

    return _VALUE.sub(value, _BLOCK.sub(sub, text))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="exit 1 when a table is out of date")
    args = ap.parse_args(argv)
    cache: dict[str, Any] = {}
    seen: set[str] = set()
    stale = []
    for path in DOCS:
        old = path.read_text(encoding="utf-8")
        new = rewrite(old, cache, seen)
        if new == old:
            continue
        rel = path.relative_to(ROOT)
        if args.check:
            stale.append(str(rel))
            sys.stdout.writelines(
                difflib.unified_diff(
                    old.splitlines(True), new.splitlines(True), f"{rel} (now)", f"{rel} (JSON)"
                )
            )
        else:
            path.write_text(new, encoding="utf-8")
            print(f"rewrote {rel}")
    missing = sorted((set(TABLES) | {f"value:{v}" for v in VALUES}) - seen)
    if missing:
        print(f"tables or values no doc places: {', '.join(missing)}", file=sys.stderr)
        return 1
    if stale:
        print(f"out of date: {', '.join(stale)}; run python benchmarks/docs_tables.py")
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
