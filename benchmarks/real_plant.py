#!/usr/bin/env python3
"""The runs behind docs/real_plant.md and docs/reproduction.md, written as JSON.

Usage::

    python benchmarks/real_plant.py [--json FILE] [--quick] [--no-perturb]

Runs (1) the paper's 12 cases under both plants, (2) the example-robot-data robots under
both plants, (3) disturbances, (4) the rotor time constant the hextilt tolerates, (5) the
physics integrator's convergence, (6) the full plant's speed, (7) the runs whose warnings
the docs quote, (8) the paper's cases under other readings of eq. 17, and writes them to
``benchmarks/real_plant.json`` (default). ``benchmarks/docs_tables.py`` turns that file into
the tables of the docs; nothing here formats a table.

Every run row holds its ``spec``: the arguments that rebuild it (:func:`run_spec`), so a
test can rerun any row and compare it with what the docs print. Each full-plant row is run a
second time with the plant's masses off the controllers' model by a factor of ``1 + 1e-9``
(``perturbed``): the docs call a run *chaotic* when that changes a metric by more than 1 %
(``benchmarks/docs_tables.py``, :func:`chaotic_reasons` there).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import numpy as np

import pinuam
from pinuam.actuation.rotors import RotorSet, for_robot
from pinuam.fileio import write_text_atomic
from pinuam.paper import CASES
from pinuam.sim.disturbances import ModelMismatch, SensorNoise, Wind
from pinuam.sim.full_plant import FullPlant
from pinuam.trajectories import Waypoints

HERE = Path(__file__).resolve().parent
DEFAULT_JSON = HERE / "real_plant.json"

ROBOTS = ("hextilt_flying_arm_5", "borinot_flying_arm_2")
CONTROLLERS = ("pseudoinverse", "nullspace", "generalized-jacobian")

#: The relative mass perturbation of the chaos check.
PERTURBATION = 1e-9

#: Metrics a row records (key, ``Metrics`` attribute, scale to the unit in the key).
METRICS = (
    ("translation_mm", "max_translation_m", 1e3),
    ("translation_right_m", "max_translation_right_m", 1.0),
    ("translation_left_m", "max_translation_left_m", 1.0),
    ("rotation_mrad", "max_rotation_rad", 1e3),
    ("torque_Nm", "max_torque_Nm", 1.0),
    ("ee_error_mm", "max_ee_error_m", 1e3),
)


def spec(
    robot: str,
    controller: str,
    plant: str = "full",
    trajectory: str = "horizontal-line",
    options: dict[str, Any] | None = None,
    **full: Any,
) -> dict[str, Any]:
    """A run's arguments as JSON: ``robot`` an example-robot-data name or ``planar:N``;
    ``full`` (full plant only): ``wind`` / ``noise`` ``[preset, seed]`` (seed ``None``:
    the preset's default), ``mismatch`` ``{factor: value}``, ``tau`` ``[up, down]`` [s],
    ``joint_friction`` / ``servo_friction_ff`` ``false`` (the :class:`FullPlant` switches);
    ``options``: further keywords of :func:`pinuam.simulate` (``eq17``, ``t_max``)."""
    out: dict[str, Any] = {
        "robot": robot,
        "trajectory": trajectory,
        "controller": controller,
        "plant": plant,
    }
    if full:
        out["full_plant"] = full
    if options:
        out["options"] = options
    return out


def _uam(robot: str) -> pinuam.UAM:
    if robot.startswith("planar:"):
        return pinuam.UAM.planar(int(robot.split(":")[1]))
    return pinuam.UAM.from_example_robot_data(robot)


def _preset(cls: Any, arg: list) -> Any:
    name, seed = arg
    return cls.preset(name) if seed is None else cls.preset(name, seed=seed)


def plant_of(s: dict[str, Any], mass_factor: float = 1.0) -> FullPlant | str:
    """The plant of spec ``s``; ``mass_factor`` multiplies the mismatch's mass factor."""
    if s["plant"] == "paper":
        if mass_factor != 1.0:
            raise ValueError("the mass perturbation applies to the full plant only")
        return "paper"
    f = s.get("full_plant", {})
    kw: dict[str, Any] = {}
    if "wind" in f:
        kw["wind"] = _preset(Wind, f["wind"])
    if "noise" in f:
        kw["noise"] = _preset(SensorNoise, f["noise"])
    mm = dict(f.get("mismatch", {}))
    if mass_factor != 1.0:
        mm["mass"] = mm.get("mass", 1.0) * mass_factor
    if mm:
        kw["mismatch"] = ModelMismatch(**mm)
    for key in ("joint_friction", "servo_friction_ff"):
        if key in f:
            kw[key] = bool(f[key])
    if "tau" in f:
        up, down = f["tau"]
        base = for_robot(s["robot"])
        kw["rotors"] = RotorSet(
            tuple(dataclasses.replace(r, tau_up=up, tau_down=down) for r in base.rotors)
        )
    return FullPlant(**kw) if kw else "full"


def call_text(s: dict[str, Any]) -> str:
    """Spec ``s`` as the Python call :func:`run_spec` makes (for a reader of the JSON)."""
    r = s["robot"]
    uam = (
        f"UAM.planar({r.split(':')[1]})"
        if r.startswith("planar:")
        else f"UAM.from_example_robot_data({r!r})"
    )
    f = s.get("full_plant", {})
    parts = []
    for key, cls in (("wind", "Wind"), ("noise", "SensorNoise")):
        if key in f:
            name, seed = f[key]
            parts.append(
                f"{key}={cls}.preset({name!r}" + ("" if seed is None else f", seed={seed}") + ")"
            )
    if "mismatch" in f:
        args = ", ".join(f"{k}={v!r}" for k, v in f["mismatch"].items())
        parts.append(f"mismatch=ModelMismatch({args})")
    for key in ("joint_friction", "servo_friction_ff"):
        if key in f:
            parts.append(f"{key}={bool(f[key])!r}")
    if "tau" in f:
        up, down = f["tau"]
        parts.append(f"rotors=<for_robot({r!r}) with tau_up={up!r}, tau_down={down!r}>")
    if s["plant"] == "paper":
        plant = "'paper'"
    else:
        plant = f"FullPlant({', '.join(parts)})" if parts else "'full'"
    opts = "".join(f", {k}={v!r}" for k, v in s.get("options", {}).items())
    return f"pinuam.simulate({uam}, {s['trajectory']!r}, {s['controller']!r}, plant={plant}{opts})"


def run_spec(s: dict[str, Any], mass_factor: float = 1.0) -> pinuam.Result:
    """Simulate spec ``s``."""
    kw = dict(s.get("options", {}))
    return pinuam.simulate(
        _uam(s["robot"]), s["trajectory"], s["controller"], plant=plant_of(s, mass_factor), **kw
    )


def metrics_of(r: pinuam.Result) -> dict[str, float]:
    m = r.metrics()
    return {key: scale * float(getattr(m, attr)) for key, attr, scale in METRICS}


def row_of(r: pinuam.Result) -> dict[str, Any]:
    """What the docs need of a run: how it ended, its metrics, every violation."""
    return {
        "stop": str(r.stop_reason),
        "ok": bool(r.ok),
        "engine": str(r.meta.engine),
        "failure": r.failure(),
        "t_end_s": float(r.t[-1]),
        **metrics_of(r),
        "violation_kinds": sorted({str(v.kind) for v in r.violations}),
        "violations": [v.to_dict() for v in r.violations],
        "warnings": [v.describe() for v in r.violations],
    }


def measure(label: str, s: dict[str, Any], perturb: bool) -> dict[str, Any]:
    """One row: label, spec, the run's row and (full plant) the perturbed run's metrics."""
    r = run_spec(s)
    out = {"label": label, "spec": s, "call": call_text(s), **row_of(r)}
    out["wall_s"] = float(r.wall_time_s)
    if perturb and s["plant"] == "full":
        p = run_spec(s, mass_factor=1.0 + PERTURBATION)
        out["perturbed"] = {"stop": str(p.stop_reason), "t_end_s": float(p.t[-1]), **metrics_of(p)}
    print(f"  {label}: {out['stop']} at {out['t_end_s']:.2f} s", flush=True)
    return out


def paper_cases(quick: bool) -> list[tuple[str, dict]]:
    cases = CASES[:2] if quick else CASES
    return [
        (f"{c.trajectory} · {c.dof} DOF · {c.controller} · {plant}",
         spec(f"planar:{c.dof}", c.controller, plant, c.trajectory))
        for plant in ("paper", "full") for c in cases
    ]  # fmt: skip


#: The readings of eq. 17 docs/reproduction.md compares (``pinuam simulate --eq17``).
EQ17_VARIANTS = ("no-rotation", "no-omega")


def eq17_specs(quick: bool) -> list[tuple[str, dict]]:
    cases = CASES[:2] if quick else CASES
    return [
        (f"{c.trajectory} · {c.dof} DOF · {c.controller} · eq17 {v}",
         spec(f"planar:{c.dof}", c.controller, "paper", c.trajectory, options={"eq17": v}))
        for v in EQ17_VARIANTS for c in cases
    ]  # fmt: skip


def robot_specs() -> list[tuple[str, dict]]:
    out = []
    for name in ROBOTS:
        for c in CONTROLLERS:
            if name.startswith("borinot") and c == "nullspace":
                continue  # 2 joints for the 2-D task: not redundant
            for plant in ("paper", "full"):
                out.append((f"{name} · {c} · {plant}", spec(name, c, plant)))
    # the hextilt's URDF friction (0.1 N·m, 0.1 N·m·s/rad): without the servos' friction
    # feed-forward, and without the friction (the frictionless arm)
    for c in ("pseudoinverse", "generalized-jacobian"):
        for label, f in (("no servo friction ff", {"servo_friction_ff": False}),
                         ("no joint friction", {"joint_friction": False})):  # fmt: skip
            out.append((f"hextilt_flying_arm_5 · {c} · full, {label}",
                        spec("hextilt_flying_arm_5", c, **f)))  # fmt: skip
    return out


def disturbance_specs() -> list[tuple[str, dict]]:
    hx, gj = "hextilt_flying_arm_5", "generalized-jacobian"
    cases: list[tuple[str, dict]] = [("calm", {})]
    cases += [(f"wind {w}", {"wind": [w, 1]}) for w in ("breeze", "gusty")]
    cases += [(f"noise {n}", {"noise": [n, 1]}) for n in ("low", "high")]
    cases += [
        ("mass +10 %", {"mismatch": {"mass": 1.1}}),
        ("inertia -20 %, CoG +20 %", {"mismatch": {"inertia": 0.8, "cog": 1.2}}),
    ]
    out = [(f"hextilt · {gj} · {label}", spec(hx, gj, **f)) for label, f in cases]
    for label, f in (("calm", {}), ("wind breeze", {"wind": ["breeze", None]})):
        out.append((f"planar 4-DOF · nullspace · {label}", spec("planar:4", "nullspace", **f)))
    return out


def tau_specs() -> list[tuple[str, dict]]:
    out = []
    for up, down in ((0.005, 0.005), (0.0075, 0.0075), (0.01, 0.01), (1 / 80, 1 / 80),
                     (1 / 80, 1 / 40)):  # fmt: skip
        for c in CONTROLLERS:
            label = f"tau_up {1e3 * up:.1f} ms, tau_down {1e3 * down:.1f} ms · {c}"
            out.append((label, spec("hextilt_flying_arm_5", c, tau=[up, down])))
    return out


def convergence() -> list[dict]:
    uam = pinuam.UAM.from_example_robot_data("hextilt_flying_arm_5")
    traj = Waypoints([[0.0, 0.0, 0.0], [0.03, 0.0, 0.02]], durations=(1.5,), ta=0.5)

    def final(h: float) -> np.ndarray:
        plant = FullPlant(physics_dt=h, control_dt=2e-3)  # the physics step under 500 Hz
        r = pinuam.simulate(uam, traj, "pseudoinverse", plant=plant)
        return np.concatenate([r.W_p_B[-1], r.q[-1]])

    ref = final(2.5e-5)
    return [
        {"h_s": h, "error": float(np.linalg.norm(final(h) - ref))}
        for h in (2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4)
    ]


def timing() -> dict:
    uam = pinuam.UAM.planar(4)
    out = {}
    for plant in ("paper", "full"):
        pinuam.simulate(uam, "circle", "nullspace", plant=plant, t_max=1.0)
        walls = [
            pinuam.simulate(uam, "circle", "nullspace", plant=plant).wall_time_s for _ in range(3)
        ]
        out[plant] = {"wall_s": min(walls), "rtf": 15.0 / min(walls)}
    return out


def limit_specs() -> list[tuple[str, dict]]:
    """The runs docs/real_plant.md quotes the warnings of (besides the robots' rows)."""
    return [(f"{CIRCLE_RUN}", spec("hextilt_flying_arm_5", "nullspace", "paper", "circle"))]


#: The label of the hextilt's circle under the paper plant (the CLI's defaults).
CIRCLE_RUN = "hextilt_flying_arm_5 · nullspace · paper · circle"

SECTIONS = (
    ("paper_cases", paper_cases),
    ("robots", lambda quick: robot_specs()),
    ("disturbances", lambda quick: disturbance_specs()),
    ("rotor_tau", lambda quick: tau_specs()),
    ("limits", lambda quick: limit_specs()),
    ("eq17_variants", eq17_specs),
)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", metavar="FILE", default=str(DEFAULT_JSON))
    ap.add_argument("--quick", action="store_true", help="two paper cases only, for a smoke test")
    ap.add_argument(
        "--no-perturb", action="store_true", help="skip the 1e-9 mass perturbation runs"
    )
    args = ap.parse_args()
    t0 = time.perf_counter()
    out: dict[str, Any] = {
        "command": "python benchmarks/real_plant.py" + (" --quick" if args.quick else ""),
        "pinuam_version": pinuam.__version__,
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "perturbation": PERTURBATION,
    }
    for key, fn in SECTIONS:
        print(f"{key}:", flush=True)
        out[key] = [measure(label, s, not args.no_perturb) for label, s in fn(args.quick)]
    print("convergence, timing", flush=True)
    out["convergence"] = convergence()
    out["timing"] = timing()
    out["runtime_s"] = time.perf_counter() - t0
    write_text_atomic(args.json, json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {args.json} in {out['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
