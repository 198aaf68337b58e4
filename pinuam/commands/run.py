"""``pinuam run FILE.toml``: an experiment file (robot, trajectory, controllers, plant, outputs).

The format is in ``docs/experiments.md``; the library side is :mod:`pinuam.experiment`.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError, RunInterrupted
from ..experiment import Experiment, load_experiment, prepare, run_experiment, write_outputs
from .common import EXIT_INTERRUPTED, print_json, report_run

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``run`` subcommand."""
    p = sub.add_parser(
        "run",
        help="run an experiment file (TOML: robot, trajectory, controllers, plant, outputs)",
        description="Run every controller (and seed) of an experiment file, print the metrics "
        "and write the outputs it asks for. Everything is validated before the first run. "
        "Format: docs/experiments.md; examples: examples/*.toml.",
    )
    p.add_argument("file", metavar="FILE.toml", help="the experiment file")
    p.add_argument(
        "--out", metavar="DIR", default=None, help="output folder (overrides output.dir)"
    )
    p.add_argument(
        "--t-max", type=float, default=None, help="simulated-time cap [s] (overrides options.t_max)"
    )
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument(
        "--check", action="store_true", help="validate the file and load the robot; run nothing"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the experiment; 0, 3 when a run is not ok, 130 on Ctrl-C.

    Each run's ``.npz`` (and its manifest) is written as the run finishes; a rerun keeps
    the runs whose ``.npz`` is complete and current (:func:`~pinuam.experiment.run_experiment`).
    """
    exp = load_experiment(args.file)
    if args.t_max is not None:
        if not args.t_max > 0:
            raise ParameterError(f"--t-max must be positive, got {args.t_max}")
        exp = exp.with_options(t_max=args.t_max)
    if args.out is not None:
        exp = exp.with_output(dir=args.out)
    prepared = prepare(exp)
    n_runs = len(exp.run_labels())
    if args.check:
        print(f"{exp.name}: {prepared.uam.name} · {prepared.trajectory.name} · {n_runs} run(s) OK")
        return 0
    print(f"{exp.name}: {n_runs} run(s) of {prepared.uam.name}", file=sys.stderr)
    try:
        done = run_experiment(prepared, progress=_progress, save=True)
    except RunInterrupted as stop:
        return _interrupted(exp, stop, n_runs)
    for label in done.kept:
        print(f"  {label}: kept {done.saved[label]} (complete and current)", file=sys.stderr)
    for path in write_outputs(done):
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(done.metrics())
    else:
        print(f"{exp.name} · {prepared.uam.name} · {prepared.trajectory.name} · {exp.plant.kind}")
        print(done.table())
    status = 0
    for label, result in done.results.items():
        if result.violations or not result.ok:
            print(f"[{label}]", file=sys.stderr)
        status = max(status, report_run(result, prepared.trajectory, label=label))
    return status


def _progress(label: str, result: object) -> None:
    """One stderr line per run as it ends."""
    print(f"  {label}: {getattr(result, 'stop_reason', '')}", file=sys.stderr)


def _interrupted(exp: Experiment, stop: RunInterrupted, n_runs: int) -> int:
    """Ctrl-C: one line saying what was written (finished runs, the interrupted one's rows)."""
    runs = stop.results
    partial = runs[-1] if runs and str(runs[-1].stop_reason) == "interrupted" else None
    n_done = len(runs) - (partial is not None)
    where = f" written to {exp.output.dir}" if exp.output.npz else " (output.npz off: not written)"
    text = f"interrupted: {n_done} of {n_runs} run(s) complete{where}"
    if partial is not None:
        rows = f"{len(partial.t)} rows (t = 0 to {partial.t[-1]:.4g} s)"
        text += f"; the interrupted run's {rows} " + (
            "written without a manifest: rerun to resume" if exp.output.npz else "not written"
        )
    elif exp.output.npz:
        text += ": rerun to resume"
    print(text, file=sys.stderr)
    return EXIT_INTERRUPTED
