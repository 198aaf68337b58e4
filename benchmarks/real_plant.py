#!/usr/bin/env python3
"""The tables of docs/real_plant.md: the paper's conclusions under the full plant.

Usage::

    python benchmarks/real_plant.py [--json FILE] [--quick]

Prints Markdown: (1) the 12 paper cases under both plants, (2) the example-robot-data
robots under both plants, (3) disturbances, (4) the rotor time constant the hextilt
tolerates, (5) the physics integrator's convergence, (6) real-time factors.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time

import numpy as np

import pinuam
from pinuam.actuation.rotors import RotorSet, for_robot
from pinuam.paper import CASES, format_plant_comparison, run_cases
from pinuam.sim.disturbances import ModelMismatch, SensorNoise, Wind
from pinuam.sim.full_plant import FullPlant
from pinuam.trajectories import Waypoints

ROBOTS = ("hextilt_flying_arm_5", "borinot_flying_arm_2")


def row(r: pinuam.Result) -> dict:
    m = r.metrics()
    kinds = sorted({str(v.kind) for v in r.violations})
    return {
        "stop": str(r.stop_reason),
        "t_end_s": float(r.t[-1]),
        "translation_mm": 1e3 * m.max_translation_m,
        "rotation_mrad": 1e3 * m.max_rotation_rad,
        "ee_error_mm": 1e3 * m.max_ee_error_m,
        "violations": kinds,
    }


def md_rows(rows: list[tuple[str, dict]]) -> str:
    head = (
        "| run | stop | max translation [mm] | max rotation [mrad] | max EE error [mm] "
        "| limits crossed |"
    )
    out = [head, "|---|---|---|---|---|---|"]
    for label, d in rows:
        stop = (
            d["stop"]
            if d["stop"] in ("completed", "time_cap")
            else f"**{d['stop']}** at {d['t_end_s']:.2f} s"
        )
        out.append(
            f"| {label} | {stop} | {d['translation_mm']:.3g} | {d['rotation_mrad']:.3g} | "
            f"{d['ee_error_mm']:.3g} | {', '.join(d['violations']) or '—'} |"
        )
    return "\n".join(out)


def robots_table(quick: bool) -> tuple[str, list]:
    rows = []
    ctrls = ("pseudoinverse", "nullspace", "generalized-jacobian")
    for name in ROBOTS:
        uam = pinuam.UAM.from_example_robot_data(name)
        for c in ctrls:
            if name.startswith("borinot") and c == "nullspace":
                continue  # 2 joints for the 2-D task: not redundant
            for plant in ("paper", "full"):
                r = pinuam.simulate(
                    uam, "horizontal-line", c, plant=plant, t_max=5.0 if quick else None
                )
                rows.append((f"{name} · {c} · {plant}", row(r)))
    return md_rows(rows), rows


def disturbance_table(quick: bool) -> tuple[str, list]:
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    cases = [("calm", FullPlant())]
    cases += [(f"wind {w}", FullPlant(wind=Wind.preset(w, seed=1))) for w in ("breeze", "gusty")]
    cases += [
        (f"noise {n}", FullPlant(noise=SensorNoise.preset(n, seed=1))) for n in ("low", "high")
    ]
    cases += [
        ("mass +10 %", FullPlant(mismatch=ModelMismatch(mass=1.1))),
        ("inertia -20 %, CoG +20 %", FullPlant(mismatch=ModelMismatch(inertia=0.8, cog=1.2))),
    ]
    rows = []
    for label, plant in cases:
        r = pinuam.simulate(
            uam,
            "horizontal-line",
            "generalized-jacobian",
            plant=plant,
            t_max=5.0 if quick else None,
        )
        rows.append((f"hextilt · generalized-jacobian · {label}", row(r)))
    planar = pinuam.UAM.planar(4)
    for label, plant in (
        ("calm", FullPlant()),
        ("wind breeze", FullPlant(wind=Wind.preset("breeze"))),
    ):
        r = pinuam.simulate(
            planar, "horizontal-line", "nullspace", plant=plant, t_max=5.0 if quick else None
        )
        rows.append((f"planar 4-DOF · nullspace · {label}", row(r)))
    return md_rows(rows), rows


def tau_table(quick: bool) -> tuple[str, list]:
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    base = for_robot("hextilt_flying_arm_5")
    rows = []
    for up, down in (
        (0.005, 0.005),
        (0.0075, 0.0075),
        (0.01, 0.01),
        (1 / 80, 1 / 80),
        (1 / 80, 1 / 40),
    ):
        rs = RotorSet(tuple(dataclasses.replace(r, tau_up=up, tau_down=down) for r in base.rotors))
        for c in ("pseudoinverse", "nullspace", "generalized-jacobian"):
            r = pinuam.simulate(
                uam, "horizontal-line", c, plant=FullPlant(rotors=rs), t_max=5.0 if quick else None
            )
            rows.append((f"tau_up {1e3 * up:.1f} ms, tau_down {1e3 * down:.1f} ms · {c}", row(r)))
    return md_rows(rows), rows


def convergence_table() -> tuple[str, list]:
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    traj = Waypoints([[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]], durations=(1.5,), ta=0.5)

    def final(h: float) -> np.ndarray:
        plant = FullPlant(physics_dt=h, control_dt=2e-3)  # the physics step under 500 Hz
        r = pinuam.simulate(uam, traj, "pseudoinverse", plant=plant)
        return np.concatenate([r.W_p_B[-1], r.q[-1]])

    ref = final(2.5e-5)
    rows, prev = [], None
    out = [
        "| physics step h [ms] | error of the final state vs h = 0.025 ms "
        "| ratio to the next coarser |",
        "|---|---|---|",
    ]
    for h in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4):
        e = float(np.linalg.norm(final(h) - ref))
        ratio = "" if prev is None else f"{prev / e:.2f}"
        out.append(f"| {1e3 * h:g} | {e:.3e} | {ratio} |")
        rows.append({"h_s": h, "error": e})
        prev = e
    return "\n".join(out), rows


def timing() -> tuple[str, dict]:
    uam = pinuam.UAM.planar(4)
    out = {}
    for plant in ("paper", "full"):
        pinuam.simulate(uam, "circle", "nullspace", plant=plant, t_max=1.0)
        walls = [
            pinuam.simulate(uam, "circle", "nullspace", plant=plant).wall_time_s for _ in range(3)
        ]
        out[plant] = {"wall_s": min(walls), "rtf": 15.0 / min(walls)}
    text = (
        f"4-DOF null-space circle, 15 s: paper plant {out['paper']['wall_s']:.3f} s "
        f"({out['paper']['rtf']:.0f}x real time); full plant (1 kHz physics, 500 Hz control) "
        f"{out['full']['wall_s']:.3f} s ({out['full']['rtf']:.0f}x real time)"
    )
    return text, out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", metavar="FILE")
    ap.add_argument("--quick", action="store_true", help="5 s runs, for a smoke test")
    args = ap.parse_args()
    t0 = time.perf_counter()
    out: dict = {}
    cases = CASES[:2] if args.quick else CASES
    paper, full = run_cases(cases), run_cases(cases, plant="full")
    print("## 1. The paper's 12 cases\n")
    print(format_plant_comparison(paper, full, markdown=True))
    for title, fn in (
        ("2. The example-robot-data robots (horizontal line)", robots_table),
        ("3. Disturbances and model errors", disturbance_table),
        ("4. The rotor time constant the hextilt tolerates (horizontal line)", tau_table),
    ):
        text, rows = fn(args.quick)
        print(f"\n## {title}\n\n{text}")
        out[title] = rows
    text, rows = convergence_table()
    print(f"\n## 5. Convergence of the physics integrator\n\n{text}")
    out["convergence"] = rows
    text, tim = timing()
    print(f"\n## 6. Speed\n\n{text}")
    out["timing"] = tim
    print(f"\n(benchmarks/real_plant.py in {time.perf_counter() - t0:.0f} s)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
