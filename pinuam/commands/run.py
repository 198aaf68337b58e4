"""``pinuam run FILE.toml``: an experiment file (robot, trajectory, controllers, plant, outputs).

The format is in ``docs/experiments.md``; the library side is :mod:`pinuam.experiment`.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from ..experiment import load_experiment, prepare, run_experiment, write_outputs
from .common import print_json, report_run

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
    """Run the experiment; 0, or 3 when a run diverged."""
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

    def progress(label: str, result: object) -> None:
        print(f"  {label}: {getattr(result, 'stop_reason', '')}", file=sys.stderr)

    print(f"{exp.name}: {n_runs} run(s) of {prepared.uam.name}", file=sys.stderr)
    done = run_experiment(prepared, progress=progress)
    for path in write_outputs(done):
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(done.metrics())
    else:
        print(f"{exp.name} · {prepared.uam.name} · {prepared.trajectory.name} · {exp.plant.kind}")
        print(done.table())
    status = 0
    for label, result in done.results.items():
        if result.violations or str(result.stop_reason) == "diverged":
            print(f"[{label}]", file=sys.stderr)
        status = max(status, report_run(result, prepared.trajectory))
    return status
