"""``pinuam paper``: the 12 cases of the paper, Tables 4-7 with our value beside the paper's."""

from __future__ import annotations

import argparse
import sys
import time

from ..enums import PlantKind
from ..errors import RunInterrupted
from ..fileio import check_output_folder
from ..paper import (
    CASES,
    Case,
    CaseKey,
    format_plant_comparison,
    format_tables,
    report,
    run_cases,
)
from ..result import Result
from .common import (
    EXIT_INTERRUPTED,
    add_loop_arguments,
    add_progress_arguments,
    print_json,
    progress_bar,
    report_run,
)

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``paper`` subcommand."""
    p = sub.add_parser("paper", help="reproduce Tables 4-7 (12 simulations)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--markdown", action="store_true", help="print the tables as Markdown")
    p.add_argument("--figures", metavar="DIR", help="also write the paper's figures into DIR")
    p.add_argument(
        "--save",
        metavar="DIR",
        help="write each case's .npz (and a manifest) into DIR as it finishes; a rerun "
        "keeps the cases whose .npz is complete and current (resume after Ctrl-C)",
    )
    add_progress_arguments(p)
    p.add_argument(
        "--plant",
        default="paper",
        choices=PlantKind.values(),
        help="full: also run the 12 cases under the full plant (rotors, servos, "
        "forward dynamics) and print Tables 4-7 side by side",
    )
    add_loop_arguments(
        p, "eq. 17 variant for every case (reproduction study, docs/reproduction.md)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the 12 paper cases and print Tables 4-7 (and write the figures); the exit status.

    0, or 3 when a case did not end where it should (one ``error:`` line each), or 130
    on Ctrl-C (the cases done so far kept in ``--save DIR``, when given).
    """
    if args.figures:
        check_output_folder(args.figures, "--figures")  # before the 12 runs
    if args.save:
        check_output_folder(args.save, "--save")
    t0 = time.perf_counter()
    n_sets = 2 if args.plant == PlantKind.FULL else 1
    bar = progress_bar(args, n_sets * len(CASES), "paper", unit="run")
    offset = 0

    def progress(i: int, n: int, case: Case, res: Result) -> None:
        bar(offset + i, note=f"{case.label()} {res.wall_time_s:.2f} s")

    kw = {"eq17": args.eq17, "engine": args.engine, "save_dir": args.save}
    done = 0
    try:
        with bar:
            results = run_cases(CASES, progress=progress, **kw)
            done = len(results)
            full = None
            if args.plant == PlantKind.FULL:
                offset = len(CASES)
                full = run_cases(CASES, progress=progress, plant="full", **kw)
    except RunInterrupted as stop:
        return _interrupted(args, done, stop, n_sets * len(CASES))
    _print(args, results, full, t0)
    if args.figures:
        from ..viz.plots import write_paper_figures

        paths = write_paper_figures(args.figures, results)
        print(f"wrote {len(paths)} figures to {args.figures}", file=sys.stderr)
    status = 0
    sets = [("", results), *([("full plant ", full)] if full else [])]
    for prefix, rs in sets:
        for case in CASES:
            status = max(status, report_run(rs[case.key], label=f"{prefix}{case.label()}"))
    return status


def _print(
    args: argparse.Namespace,
    results: dict[CaseKey, Result],
    full: dict[CaseKey, Result] | None,
    t0: float,
) -> None:
    """The tables (or the JSON object) on stdout."""
    if args.json:
        out = report(results)
        if full is not None:
            out["full_plant"] = report(full)
        print_json(out)
        return
    print(format_tables(results, markdown=args.markdown))
    if full is not None:
        print()
        print(format_plant_comparison(results, full, markdown=args.markdown))
    n = len(results) + (len(full) if full else 0)
    print(f"\n{n} runs of 15 s simulated time in {time.perf_counter() - t0:.1f} s wall time.")


def _interrupted(args: argparse.Namespace, before: int, stop: RunInterrupted, total: int) -> int:
    """Ctrl-C: one line saying how many cases are done and where they are; 130."""
    runs = stop.results
    partial = runs[-1] if runs and str(runs[-1].stop_reason) == "interrupted" else None
    n_done = before + len(runs) - (partial is not None)
    if args.save:
        rows = "" if partial is None else f", the interrupted case's {len(partial.t)} rows too"
        where = f", kept in {args.save}{rows}: rerun to resume"
    else:
        where = ", not written (--save DIR keeps them and resumes)"
    print(f"interrupted: {n_done} of {total} cases done{where}", file=sys.stderr)
    return EXIT_INTERRUPTED
