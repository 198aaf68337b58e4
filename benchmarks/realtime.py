#!/usr/bin/env python3
"""Real-time factor, per-step cost against the bare-Pinocchio floor, and scaling.

Usage::

    python benchmarks/realtime.py [--runs 5] [--json out.json] [--quick] [--no-workspace]

For each of the 12 paper cases and each engine (``python``, the reference loop, and
``compiled``, :mod:`pinuam.sim.fast`): the median wall time of the loop of a whole 15 s
simulation over ``--runs`` runs after one warm-up, the real-time factor (simulated /
wall time) and microseconds per step; the whole ``pinuam.simulate`` call too. In the
same run: the floor (the Pinocchio calls one step needs, timed in a tight loop from
Python), the ratio step / floor, the full plant, the scaling of the step cost with n_dof
(2-12) and with the number of runs advanced in lockstep (``pinuam.simulate_batch``), and
the 720-ray workspace scans on 1 core and on all cores. The paper's MATLAB timings are
printed for context only (other hardware, other language).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pinuam
from pinuam.paper import CASES, reference
from pinuam.posture import paper_posture

#: Targets of issue 14 (on the same 2-core machine as its figures).
TARGETS = {
    "rtf_full_plant_4dof_nullspace_circle": 150.0,
    "rtf_4dof_nullspace_circle": 300.0,
    "step_over_floor": 3.0,
    "workspace_3_and_4dof_s": 10.0,
}
ENGINES = ("python", "compiled")


def time_case(uam, trajectory, controller, runs: int, **kw) -> dict:
    """Median loop and whole-call wall times of ``runs`` runs after a warm-up."""
    pinuam.simulate(uam, trajectory, controller, **kw)  # warm-up
    walls, calls, res = [], [], None
    for _ in range(runs):
        t0 = time.perf_counter()
        res = pinuam.simulate(uam, trajectory, controller, **kw)
        calls.append(time.perf_counter() - t0)
        walls.append(res.wall_time_s)
    wall = statistics.median(walls)
    return {
        "wall_s": wall,
        "wall_min_s": min(walls),
        "call_s": statistics.median(calls),
        "rtf": res.t[-1] / wall,
        "rtf_call": res.t[-1] / statistics.median(calls),
        "us_per_step": wall / res.n_steps * 1e6,
        "steps": res.n_steps,
        "stop_reason": res.stop_reason,
        "engine": res.meta.engine,
    }


def _time_calls(calls: dict, repeats: int) -> dict:
    """Mean time of each call [us] over ``repeats`` calls after one warm-up."""
    out = {}
    for name, f in calls.items():
        f()
        t0 = time.perf_counter()
        for _ in range(repeats):
            f()
        out[name] = (time.perf_counter() - t0) / repeats * 1e6
    return out


def pinocchio_floor(uam, repeats: int = 20000) -> dict:
    """The bare Pinocchio calls of one loop step, in a tight loop [us]."""
    model, data = uam.model, uam.data
    q = uam.configuration(paper_posture(uam) if uam.params else np.zeros(uam.n_dof))
    q_body = q.copy()
    v = np.zeros(model.nv)
    v[6:] = 0.1
    a = np.zeros(model.nv)
    fid, root = uam.ee_frame_id, uam.arm_root_joint
    LWA = pin.LOCAL_WORLD_ALIGNED
    calls = {
        "computeFrameJacobian": lambda: pin.computeFrameJacobian(model, data, q_body, fid, LWA),
        "jacobianSubtreeCenterOfMass": lambda: pin.jacobianSubtreeCenterOfMass(
            model, data, q_body, root
        ),
        "crba": lambda: pin.crba(model, data, q),
        "rnea": lambda: pin.rnea(model, data, q, v, a),
    }
    out = _time_calls(calls, repeats)
    out["floor"] = sum(out.values())
    # the rest of the step's Pinocchio work (not in the issue's floor): integrate, pose
    extra = {
        "integrate": lambda: pin.integrate(model, q, v * 0.002),
        "XYZQUATToSE3": lambda: pin.XYZQUATToSE3(q[:7]).rotation,
        "Ycrb.inverse": lambda: data.Ycrb[1].inverse(),
    }
    out.update(_time_calls(extra, repeats))
    out["all_pinocchio"] = out["floor"] + sum(out[k] for k in extra)
    return out


def scaling_dof(runs: int, dofs=(2, 3, 4, 6, 8, 10, 12)) -> list[dict]:
    rows = []
    for n in dofs:
        uam = pinuam.UAM.planar(n)
        ctrl = "nullspace" if n > 2 else "pseudoinverse"
        fl = pinocchio_floor(uam, 5000)["floor"]
        for engine in ENGINES:
            r = time_case(uam, "horizontal-line", ctrl, runs, t_max=5.0, engine=engine)
            rows.append(
                {
                    "n_dof": n,
                    "controller": ctrl,
                    **r,
                    "floor_us": fl,
                    "step_over_floor": r["us_per_step"] / fl,
                }
            )
    return rows


def scaling_batch(sizes=(1, 4, 16, 64, 256)) -> list[dict]:
    """Rays of the workspace scan (4 DOF, Section 5 stops) run as one lockstep batch."""
    from pinuam.sim import SimOptions, StopCriteria
    from pinuam.trajectories import Ray

    uam = pinuam.UAM.planar(4)
    opts = SimOptions(t_max=10.0, stop=StopCriteria.workspace())
    rows = []
    for b in sizes:
        rays = [Ray(direction=a) for a in np.linspace(0, 2 * np.pi, b, endpoint=False)]
        pinuam.simulate_batch(uam, rays[:2], "nullspace", options=opts)  # warm-up
        t0 = time.perf_counter()
        res = pinuam.simulate_batch(uam, rays, "nullspace", options=opts)
        call = time.perf_counter() - t0
        loop = sum(r.wall_time_s for r in res)
        steps = sum(r.n_steps for r in res)
        rows.append(
            {
                "batch": b,
                "steps": steps,
                "loop_s": loop,
                "call_s": call,
                "loop_us_per_step": loop / steps * 1e6,
                "call_us_per_step": call / steps * 1e6,
                "call_ms_per_run": call / b * 1e3,
            }
        )
    return rows


def scaling_steps(runs: int, t_values=(1.0, 2.0, 4.0, 8.0, 15.0)) -> dict:
    uam = pinuam.UAM.planar(4)
    rows = [
        {
            "t_max_s": t,
            **time_case(uam, "horizontal-line", "nullspace", runs, t_max=t, engine="python"),
        }
        for t in t_values
    ]
    steps = np.array([r["steps"] for r in rows], float)
    wall = np.array([r["wall_s"] for r in rows])
    slope, intercept = np.polyfit(steps, wall, 1)
    pred = slope * steps + intercept
    r2 = 1 - np.sum((wall - pred) ** 2) / np.sum((wall - wall.mean()) ** 2)
    return {
        "rows": rows,
        "us_per_step_fit": slope * 1e6,
        "intercept_ms": intercept * 1e3,
        "r2": float(r2),
    }


def workspace_timing(rays: int) -> dict | None:
    try:
        from pinuam import workspace
    except ImportError:
        return None
    out = {}
    for label, workers in (("1_core", 1), ("all_cores", os.cpu_count() or 1)):
        total = 0.0
        for dof in (3, 4):
            uam = pinuam.UAM.planar(dof)
            t0 = time.perf_counter()
            workspace.scan(uam, rays=rays, workers=workers)
            dt = time.perf_counter() - t0
            out[f"{label}_{dof}dof_s"] = dt
            total += dt
        out[f"{label}_3_and_4dof_s"] = total
    out["rays"] = rays
    out["cores"] = os.cpu_count()
    return out


def _json_default(obj):
    """numpy scalars (np.bool_, np.float64) as plain JSON values."""
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


def _time_engines(models: dict, runs: int) -> list[dict]:
    cases = []
    print(f"\n{'case':<42s} {'engine':>8s} {'wall [ms]':>9s} {'RTF':>7s} {'us/step':>8s}")
    for c in CASES:
        for engine in ENGINES:
            r = time_case(models[c.dof], c.trajectory, c.controller, runs, engine=engine)
            cases.append(
                {"trajectory": c.trajectory, "dof": c.dof, "controller": c.controller, **r}
            )
            print(
                f"{c.label():<42s} {engine:>8s} {r['wall_s'] * 1e3:9.2f} {r['rtf']:7.0f} "
                f"{r['us_per_step']:8.2f}"
            )
    return cases


def _print_floors(floors: dict) -> None:
    print(
        "\nBare Pinocchio per step [us] (the floor: frame Jacobian, subtree CoM Jacobian, "
        "CRBA, RNEA, each called once from Python):"
    )
    for d, f in floors.items():
        parts = ", ".join(
            f"{k} {v:.2f}" for k, v in f.items() if k not in ("floor", "all_pinocchio")
        )
        total = f["all_pinocchio"]
        print(f"  {d} DOF: floor {f['floor']:.2f}  (all Pinocchio calls {total:.2f}; {parts})")


def _key(cases: list[dict], engine: str) -> dict:
    return next(
        c
        for c in cases
        if c["dof"] == 4
        and c["controller"] == "nullspace"
        and c["trajectory"] == "circle"
        and c["engine"] == engine
    )


def _env() -> dict:
    from pinuam.sim import fast

    return {
        "python": platform.python_version(),
        "pinocchio": pin.__version__,
        "numpy": np.__version__,
        "pinuam": pinuam.__version__,
        "machine": platform.machine(),
        "cpu_count": os.cpu_count(),
        "load_avg_1min": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "compiled_loop": fast.build_info(),
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5, help="timed runs per case (median)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    ap.add_argument("--quick", action="store_true", help="2 runs, fewer scaling points")
    ap.add_argument("--no-workspace", action="store_true", help="skip the 720-ray scans")
    ap.add_argument("--rays", type=int, default=720)
    args = ap.parse_args(argv)
    runs = 2 if args.quick else max(1, args.runs)
    env = _env()
    print(
        f"pinuam {env['pinuam']}, Pinocchio {env['pinocchio']}, numpy {env['numpy']}, "
        f"Python {env['python']}, {env['cpu_count']} cores, load {env['load_avg_1min']:.2f}, "
        f"compiled loop: {env['compiled_loop'].get('available')}"
    )
    models = {d: pinuam.UAM.planar(d) for d in (3, 4)}
    cases = _time_engines(models, runs)
    floors = {d: pinocchio_floor(models[d]) for d in (3, 4)}
    _print_floors(floors)
    key = {e: _key(cases, e) for e in ENGINES}
    for e in ENGINES:
        k = key[e]
        print(
            f"\n4-DOF null-space circle, {e}: loop {k['wall_s'] * 1e3:.2f} ms for 15 s -> "
            f"{k['rtf']:.0f}x real time, {k['us_per_step']:.2f} us/step = "
            f"{k['us_per_step'] / floors[4]['floor']:.2f}x the floor; whole simulate call "
            f"{k['call_s'] * 1e3:.1f} ms ({k['rtf_call']:.0f}x)"
        )
    ratio = key["compiled"]["us_per_step"] / floors[4]["floor"]
    full = {
        e: time_case(models[4], "circle", "nullspace", runs, plant="full", engine=e)
        for e in ENGINES
    }
    for e, f in full.items():
        print(
            f"4-DOF null-space circle, full plant (1 kHz physics, 500 Hz control), {e}: "
            f"{f['wall_s'] * 1e3:.1f} ms -> {f['rtf']:.0f}x real time, "
            f"{f['us_per_step']:.1f} us per control step; whole call {f['call_s'] * 1e3:.1f} ms"
        )

    steps = dof = batch = None
    if not args.quick:
        dof = scaling_dof(max(2, runs // 2))
        print("\nScaling with n_dof (horizontal line, 5 s):")
        for r in dof:
            print(
                f"  n = {r['n_dof']:2d} {r['engine']:>8s}: {r['us_per_step']:6.2f} us/step, floor "
                f"{r['floor_us']:5.2f} us, ratio {r['step_over_floor']:5.2f}"
            )
        batch = scaling_batch()
        print("Scaling with the batch (4-DOF workspace rays in lockstep, compiled):")
        for r in batch:
            print(
                f"  {r['batch']:4d} runs: loop {r['loop_us_per_step']:.2f} us/step, whole call "
                f"{r['call_us_per_step']:.2f} us/step ({r['call_ms_per_run']:.2f} ms per run)"
            )
        steps = scaling_steps(max(2, runs // 2))
        print(
            f"Scaling with steps (python loop): {steps['us_per_step_fit']:.2f} us/step slope, "
            f"intercept {steps['intercept_ms']:.2f} ms, R^2 = {steps['r2']:.5f}"
        )

    ws = None if args.no_workspace else workspace_timing(args.rays)
    if ws:
        print(
            f"\nWorkspace, {ws['rays']} rays, 3 + 4 DOF: 1 core "
            f"{ws['1_core_3_and_4dof_s']:.1f} s, {ws['cores']} cores "
            f"{ws['all_cores_3_and_4dof_s']:.1f} s"
        )

    paper = reference()["timing"]
    print(
        f"\nPaper (MATLAB 2022a, {paper['hardware']} — context, not a same-machine "
        "comparison): optimised 3 DOF "
        f"{paper['optimized_3dof_s_per_15s_trajectory']['mean']:.2f} s, 4 DOF "
        f"{paper['optimized_4dof_s_per_15s_trajectory']['mean']:.2f} s per 15 s trajectory."
    )
    verdict = {
        "rtf_4dof_nullspace_circle": key["compiled"]["rtf"],
        "rtf_target": TARGETS["rtf_4dof_nullspace_circle"],
        "rtf_met": key["compiled"]["rtf"] >= TARGETS["rtf_4dof_nullspace_circle"],
        "step_over_floor": ratio,
        "step_over_floor_target": TARGETS["step_over_floor"],
        "step_over_floor_met": ratio <= TARGETS["step_over_floor"],
        "rtf_full_plant": full["compiled"]["rtf"],
        "rtf_full_plant_target": TARGETS["rtf_full_plant_4dof_nullspace_circle"],
        "rtf_full_plant_met": full["compiled"]["rtf"]
        >= TARGETS["rtf_full_plant_4dof_nullspace_circle"],
    }
    if steps:
        verdict["linear_in_steps_r2"] = steps["r2"]
    if ws:
        verdict["workspace_all_cores_s"] = ws["all_cores_3_and_4dof_s"]
        verdict["workspace_target_s"] = TARGETS["workspace_3_and_4dof_s"]
        verdict["workspace_met"] = ws["all_cores_3_and_4dof_s"] <= TARGETS["workspace_3_and_4dof_s"]
    print(
        "\nTargets: "
        + ", ".join(
            f"{k} = {v:.3g}" if isinstance(v, float) else f"{k} = {v}" for k, v in verdict.items()
        )
    )
    if args.json:
        out = {
            "env": env,
            "cases": cases,
            "full_plant_4dof_nullspace_circle": full,
            "floor_us": floors,
            "scaling_dof": dof,
            "scaling_batch": batch,
            "scaling_steps": steps,
            "workspace": ws,
            "paper_timing": paper,
            "targets": verdict,
        }
        path = Path(args.json)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(out, indent=2, default=_json_default))
        tmp.replace(path)
        print(f"wrote {path}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
