"""Whole-body MPC at 100 Hz on the full plant, and the redundancy MPC (docs/optimal.md).

Usage:
    python benchmarks/mpc.py [--json benchmarks/mpc.json] [--t-max T] [--cases a,b]
        [--horizon 0.15] [--knot-dt 0.01] [--rate 100] [--max-iter 3] [--redundancy]
    python benchmarks/mpc.py --plot docs/img/mpc_solve_times.png --from benchmarks/mpc.json

Cases (``--cases``, default all): ``hextilt`` (hextilt_flying_arm_5, horizontal line,
full plant with rotor lag), ``hextilt-wind`` (the same in the ``breeze`` wind: 1 N mean
along +x_W, 0.3 N gusts), ``borinot`` (borinot_flying_arm_2, horizontal line: on the
circle its elbow must pass its 1.67 rad limit, as the pseudoinverse's run shows),
``planar4`` (the paper's 4-DOF UAM on the full plant). Each flies
:class:`pinuam.ocp.WholeBodyMPC` through
``pinuam.simulate(..., plant=FullPlant(...), uav=mpc.uav)`` and reports the solve-time
percentiles (wall clock of Box-FDDP and its set-up, per solve), the EE error and base
motion of the flown run, whether any solve planned a thrust or torque at its limit and
whether the plant's rotors saturated. The raw solve times are kept in the JSON for
``--plot``. ``--redundancy`` adds the planar redundancy MPC (``MPCController``, 20 Hz).

Timing is wall clock on whatever machine runs it; the JSON records the machine's load
average at the start and end so a noisy measurement shows as one.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import re
import time

import numpy as np

import pinuam
from pinuam.sim.disturbances import Wind
from pinuam.sim.full_plant import FullPlant

CASES = {
    "hextilt": ("hextilt_flying_arm_5", "horizontal-line", None),
    "hextilt-wind": ("hextilt_flying_arm_5", "horizontal-line", "breeze"),
    "borinot": ("borinot_flying_arm_2", "horizontal-line", None),
    "planar4": ("planar4", "horizontal-line", None),
}


def _uam(name: str) -> pinuam.UAM:
    if name.startswith("planar"):
        return pinuam.UAM.planar(int(name[len("planar") :]))
    return pinuam.UAM.from_example_robot_data(name)


def whole_body_case(name: str, args: argparse.Namespace) -> dict:
    """Fly one case (module docstring) and report it."""
    from pinuam.ocp import WholeBodyMPC

    robot, traj, wind = CASES[name]
    uam = _uam(robot)
    mpc = WholeBodyMPC(
        traj, horizon=args.horizon, knot_dt=args.knot_dt, fine=args.fine,
        coarse_dt=args.coarse_dt, rate=args.rate, max_iter=args.max_iter,
    )  # fmt: skip
    plant = FullPlant(wind=Wind.preset(wind) if wind else None)
    wall = time.perf_counter()
    res = pinuam.simulate(uam, traj, mpc, plant=plant, uav=mpc.uav, t_max=args.t_max)
    wall = time.perf_counter() - wall
    m = res.metrics()
    T = res.extras["rotor_thrust"]
    rs = plant.rotor_set
    tol = 1e-6
    rotor_sat = bool(np.any(T <= rs.thrust_min + tol) or np.any(T >= rs.thrust_max - tol))
    t = mpc.timing()
    return {
        "case": name,
        "robot": robot,
        "trajectory": traj,
        "wind": wind,
        "controller": mpc.describe(),
        "loop_dt_s": res.meta.dt,
        "t_end_s": float(res.t[-1]),
        "stop_reason": str(res.stop_reason),
        "wall_time_s": wall,
        "timing": t,
        "solve_times_s": [round(float(x), 7) for x in mpc.solve_times],
        "cpu_times_s": [round(float(x), 7) for x in mpc.cpu_times],
        "max_ee_error_m": m.max_ee_error_m,
        "max_translation_m": m.max_translation_m,
        "max_rotation_rad": m.max_rotation_rad,
        "rotor_thrust_range_N": [float(T.min()), float(T.max())],
        "rotors_saturated": rotor_sat,
        "planned_at_a_limit_solves": t.get("saturated_solves", 0),
        "violations": [v.kind.value for v in res.violations],
    }


def redundancy_case(args: argparse.Namespace) -> dict:
    """The planar redundancy MPC (MPCController, 20 Hz, 2 FDDP iterations)."""
    from pinuam.ocp import MPCController

    uam = pinuam.UAM.planar(4)
    mpc = MPCController("horizontal-line", horizon=0.5, knot_dt=0.05, rate=20.0, max_iter=2)
    res = pinuam.simulate(uam, "horizontal-line", mpc, t_max=args.t_max)
    m = res.metrics()
    return {
        "case": "redundancy-planar4",
        "controller": mpc.describe(),
        "timing": mpc.timing(),
        "max_ee_error_m": m.max_ee_error_m,
        "max_translation_m": m.max_translation_m,
    }


def plot(src: str, out: str) -> None:
    """A histogram of the solve times of every whole-body case in ``src`` (JSON) to ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    with open(src) as f:
        d = json.load(f)
    cases = [c for c in d["cases"] if "solve_times_s" in c]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), sharey=True)
    top = max(max(c["solve_times_s"]) for c in cases) * 1e3
    bins = np.linspace(0, min(max(top, 12.0), 60.0), 90)
    for ax, key, what in ((axes[0], "solve", "wall clock"), (axes[1], "cpu", "thread CPU")):
        for c in cases:
            st = 1e3 * np.asarray(c[f"{key}_times_s"])
            t = c["timing"]
            ax.hist(
                np.minimum(st, bins[-1]), bins=bins, histtype="step", lw=1.3,
                label=f"{c['case']}: median {1e3 * t[f'{key}_time_median_s']:.2f} ms, "
                f"p99 {1e3 * t[f'{key}_time_p99_s']:.2f} ms",
            )  # fmt: skip
        ax.axvline(5.0, color="k", ls="--", lw=0.8)
        ax.axvline(10.0, color="k", ls=":", lw=0.8)
        ax.set_xlabel(f"solve time, {what} [ms] (5: median target; 10: p99 target)")
        ax.set_yscale("log")
        ax.legend(fontsize=7)
    axes[0].set_ylabel("solves")
    load = d.get("machine", {}).get("loadavg_start")
    fig.suptitle(
        f"WholeBodyMPC at 100 Hz, solve times (2-core machine, load average {load})", fontsize=9
    )
    fig.tight_layout()
    fig.savefig(out, dpi=110)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--json", help="also write the report to this JSON file")
    ap.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")
    ap.add_argument("--cases", default=",".join(CASES), help=f"of {', '.join(CASES)}")
    ap.add_argument("--horizon", type=float, default=0.5)
    ap.add_argument("--knot-dt", type=float, default=0.01)
    ap.add_argument("--fine", type=float, default=0.1)
    ap.add_argument("--coarse-dt", type=float, default=0.04)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--max-iter", type=int, default=3)
    ap.add_argument("--redundancy", action="store_true", help="add the planar redundancy MPC")
    ap.add_argument("--plot", help="write the solve-time histogram (PNG) of --from")
    ap.add_argument("--from", dest="src", help="the JSON to plot")
    args = ap.parse_args()
    if args.plot:
        plot(args.src or "benchmarks/mpc.json", args.plot)
        return
    names = [c for c in args.cases.split(",") if c]
    unknown = [c for c in names if c not in CASES]
    if unknown:
        ap.error(f"unknown case(s) {unknown}; choose from {', '.join(CASES)}")
    report = {
        "command": "python benchmarks/mpc.py "
        + " ".join(
            f"--{k.replace('_', '-')} {v}"
            for k, v in vars(args).items()
            if v is not None and k not in ("json", "plot", "src", "redundancy")
        ),  # fmt: skip
        "machine": {
            "cpus": os.cpu_count(),
            "python": platform.python_version(),
            "loadavg_start": [round(x, 2) for x in os.getloadavg()],
        },
        "cases": [],
    }
    for name in names:
        c = whole_body_case(name, args)
        report["cases"].append(c)
        t = c["timing"]
        print(
            f"{name}: {t['solves']} solves, median {1e3 * t['solve_time_median_s']:.2f} ms, "
            f"p99 {1e3 * t['solve_time_p99_s']:.2f} ms, max {1e3 * t['solve_time_max_s']:.2f} ms "
            f"(budget {1e3 * t['budget_s']:.0f} ms, {t['over_budget']} over); CPU median "
            f"{1e3 * t['cpu_time_median_s']:.2f} ms, p99 {1e3 * t['cpu_time_p99_s']:.2f} ms; "
            f"iterations {t['iterations_mean']:.2f}; EE error "
            f"{1e3 * c['max_ee_error_m']:.3f} mm, base {1e3 * c['max_translation_m']:.2f} mm / "
            f"{1e3 * c['max_rotation_rad']:.2f} mrad, "
            f"thrusts {c['rotor_thrust_range_N'][0]:.2f}-{c['rotor_thrust_range_N'][1]:.2f} N, "
            f"rotors saturated {c['rotors_saturated']}, {c['stop_reason']}",
            flush=True,
        )
    if args.redundancy:
        r = redundancy_case(args)
        report["cases"].append(r)
        t = r["timing"]
        print(
            f"redundancy MPC: median {1e3 * t['solve_time_median_s']:.1f} ms, max "
            f"{1e3 * t['solve_time_max_s']:.1f} ms; EE error {1e3 * r['max_ee_error_m']:.3f} mm"
        )
    report["machine"]["loadavg_end"] = [round(x, 2) for x in os.getloadavg()]
    if args.json:
        with open(args.json, "w") as f:
            f.write(compact_json(report))


def compact_json(d: dict) -> str:
    """``d`` as indented JSON with each list of numbers on one line (the raw solve times)."""
    text = json.dumps(d, indent=1)
    return re.sub(
        r"\[\s*([-+0-9.eE,\s]+?)\s*\]",
        lambda m: "[" + ", ".join(x.strip() for x in m.group(1).split(",")) + "]",
        text,
    )


if __name__ == "__main__":
    main()
