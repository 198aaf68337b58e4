"""The paper's 12 cases and Tables 4-7 side by side.

3 trajectories x {3, 4} DOF x {pseudoinverse (non-optimised, eq. 9), nullspace
(optimised, eq. 10-14)}, each with the paper's settings (dt = 2 ms, k0 = 2e3,
Table 1 and Table 3). The paper's numbers ship with the package
(``pinuam/data/paper_reference.json``, a transcription of its tables).

Mean reductions (the paper's headline 56 % and 66 %): per trajectory and DOF,
the maximum horizontal base displacement is ``max(right, left)``; the reduction
is ``1 - optimised / non-optimised``; the mean is over the 6 pairs. Applied to
the paper's own tables this gives 56.5 % (base; printed rounded as 57 %) and 66 %
(EE error), the paper's "about 56 %" and "66 %".
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from .errors import RunInterrupted
from .model import UAM
from .result import Result, format_sig
from .sim import simulate

__all__ = [
    "CASES",
    "CONTROLLER_NAMES",
    "DOFS",
    "PAPER_METRICS",
    "TABLE_OF",
    "TRAJECTORY_NAMES",
    "Case",
    "CaseKey",
    "case_file",
    "case_spec_hash",
    "format_plant_comparison",
    "format_tables",
    "mean_reductions",
    "paper_metrics",
    "paper_value",
    "reference",
    "report",
    "run_cases",
    "stop_cell",
]

#: A case's key: ``(trajectory, dof, controller)``.
CaseKey = tuple[str, int, str]

TRAJECTORY_NAMES = ("horizontal-line", "tilted-line", "circle")
DOFS = (3, 4)
CONTROLLER_NAMES = ("pseudoinverse", "nullspace")
#: Our controller name -> the reference file's key.
_REF_KEY = {"pseudoinverse": "non_optimized", "nullspace": "optimized"}
#: Table number of each trajectory (Table 7 holds the EE errors of all).
TABLE_OF = {"horizontal-line": 4, "tilted-line": 5, "circle": 6}


@dataclass(frozen=True)
class Case:
    """One of the 12 paper runs.

    Attributes:
        trajectory: Trajectory name (:data:`TRAJECTORY_NAMES`).
        dof: Arm joints (3 or 4).
        controller: ``"pseudoinverse"`` (non-optimised) or ``"nullspace"`` (optimised).
    """

    trajectory: str
    dof: int
    controller: str

    @property
    def key(self) -> CaseKey:
        """``(trajectory, dof, controller)``, the key of :func:`run_cases`' result."""
        return (self.trajectory, self.dof, self.controller)

    def label(self) -> str:
        """A one-line label, e.g. ``"circle 4dof nullspace"``."""
        return f"{self.trajectory} {self.dof}dof {self.controller}"


CASES = tuple(Case(t, d, c) for t in TRAJECTORY_NAMES for d in DOFS for c in CONTROLLER_NAMES)


def reference() -> dict[str, Any]:
    """The paper's transcribed numbers (Tables 1, 3-7, timing, workspace)."""
    text = resources.files("pinuam").joinpath("data/paper_reference.json").read_text()
    return json.loads(text)


def paper_value(case: Case, metric: str) -> float | None:
    """The paper's value of ``metric`` (a :data:`METRIC_KEYS` name) for ``case``, if it has one."""
    ref = reference()["results"][case.trajectory.replace("-", "_")][f"{case.dof}dof"]
    return ref[_REF_KEY[case.controller]].get(metric)


def run_cases(
    cases: Iterable[Case] = CASES,
    progress: Callable[[int, int, Case, Result], None] | None = None,
    save_dir: str | os.PathLike[str] | None = None,
    **sim_kwargs: Any,
) -> dict[CaseKey, Result]:
    """Simulate the cases (serially, in order) and return ``{case.key: Result}``.

    With ``save_dir``, each case's ``.npz`` and its manifest are written there as the
    case finishes (:mod:`pinuam.run_store`), and a case whose ``.npz`` is
    complete and current (same case, ``sim_kwargs`` and pinuam version:
    :func:`case_spec_hash`) is read back instead of run again.

    Args:
        cases: Which cases (default all 12).
        progress: Called as ``progress(i, total, case, result)`` after each run.
        save_dir: Folder of the per-case ``.npz`` files (created), or ``None``.
        **sim_kwargs: Passed to :func:`pinuam.simulate` (e.g. ``eq17=``, ``k0=``).

    Raises:
        RunInterrupted: Ctrl-C; ``results`` are the cases done, then (when Ctrl-C came
            inside a run's loop) that case's rows, written without a manifest.
    """
    models: dict[int, UAM] = {}
    out: dict[CaseKey, Result] = {}
    cases = tuple(cases)
    folder = None if save_dir is None else Path(save_dir)
    if folder is not None:
        folder.mkdir(parents=True, exist_ok=True)
    try:
        for i, case in enumerate(cases, 1):
            uam = models.setdefault(case.dof, UAM.planar(case.dof))
            out[case.key] = res = _run_case(uam, case, folder, out, sim_kwargs)
            if progress:
                progress(i, len(cases), case, res)
    except RunInterrupted:
        raise
    except KeyboardInterrupt:  # between two cases
        raise RunInterrupted(list(out.values())) from None
    return out


def case_file(case: Case, folder: Path, **sim_kwargs: Any) -> Path:
    """The ``.npz`` of ``case`` in ``folder``: ``circle_4dof_nullspace[_full].npz``."""
    plant = sim_kwargs.get("plant", "paper")
    tail = "" if str(plant) == "paper" else f"_{plant if isinstance(plant, str) else 'plant'}"
    return folder / f"{case.trajectory}_{case.dof}dof_{case.controller}{tail}.npz"


def case_spec_hash(case: Case, **sim_kwargs: Any) -> str:
    """The spec hash of one case's run (:func:`~pinuam.run_store.spec_hash`).

    The case, the keyword arguments of :func:`pinuam.simulate` but ``engine`` (both
    engines give the same rows to 1e-12) and the pinuam version.
    """
    from . import __version__
    from .run_store import spec_hash

    kw = {k: repr(v) for k, v in sorted(sim_kwargs.items()) if k != "engine"}
    return spec_hash({"case": list(case.key), "simulate": kw, "pinuam": __version__})


def _run_case(
    uam: UAM, case: Case, folder: Path | None, done: dict[CaseKey, Result], kw: dict[str, Any]
) -> Result:
    """One case: kept from ``folder`` when current, else run (and saved there)."""
    from .run_store import kept_run, manifest_path, save_run

    if folder is None:
        return _simulate_case(uam, case, None, done, kw)
    npz, spec = case_file(case, folder, **kw), case_spec_hash(case, **kw)
    res = kept_run(npz, spec)
    if res is not None:
        return res
    manifest_path(npz).unlink(missing_ok=True)  # stale until this case is written whole
    res = _simulate_case(uam, case, npz, done, kw)
    save_run(res, npz, spec)
    return res


def _simulate_case(
    uam: UAM, case: Case, npz: Path | None, done: dict[CaseKey, Result], kw: dict[str, Any]
) -> Result:
    """:func:`pinuam.simulate` of ``case``; on Ctrl-C its rows go to ``npz`` (no manifest)."""
    try:
        return simulate(uam, case.trajectory, case.controller, **kw)
    except RunInterrupted as stop:
        if npz is not None:
            stop.result.save(npz)
        raise RunInterrupted([*done.values(), stop.result]) from None


def mean_reductions(metrics: dict[CaseKey, dict[str, Any]]) -> dict[str, float]:
    """Mean relative reductions, optimised vs non-optimised, over the (trajectory, DOF) pairs.

    Args:
        metrics: ``{(trajectory, dof, controller): metrics dict}`` with at least the
            translation and EE error keys.

    Returns:
        ``mean_reduction_base_displacement`` (of ``max(right, left)``) and
        ``mean_reduction_ee_error``, as fractions (0.56 = 56 %).
    """
    base: list[float] = []
    ee: list[float] = []
    for t in TRAJECTORY_NAMES:
        for d in DOFS:
            try:
                non = metrics[(t, d, "pseudoinverse")]
                opt = metrics[(t, d, "nullspace")]
            except KeyError:
                continue
            disp = [
                max(m["max_translation_right_m"], m["max_translation_left_m"]) for m in (non, opt)
            ]
            base.append(1.0 - disp[1] / disp[0])
            ee.append(1.0 - opt["max_ee_error_m"] / non["max_ee_error_m"])
    mean = lambda xs: float(sum(xs) / len(xs)) if xs else float("nan")  # noqa: E731
    return {"mean_reduction_base_displacement": mean(base), "mean_reduction_ee_error": mean(ee)}


#: The metrics the paper's Tables 4-7 report.
PAPER_METRICS = (
    "max_rotation_rad",
    "max_translation_right_m",
    "max_translation_left_m",
    "max_torque_Nm",
    "max_ee_error_m",
)


def paper_metrics() -> dict[CaseKey, dict[str, Any]]:
    """The paper's tables in the shape of :func:`mean_reductions`' input."""
    return {c.key: {k: paper_value(c, k) for k in PAPER_METRICS} for c in CASES}


def report(results: dict[CaseKey, Result]) -> dict[str, Any]:
    """The ``pinuam paper --json`` object: every case's metrics and the mean reductions.

    Each case also says whether it ended where it should (``ok``, :attr:`Result.ok`)
    and, when not, why and when it stopped (``failure``, :meth:`Result.failure`).
    """
    metrics = {key: r.metrics().as_dict() for key, r in results.items()}
    cases = [
        {"trajectory": t, "dof": d, "controller": c, **metrics[(t, d, c)],
         "ok": results[(t, d, c)].ok, "failure": results[(t, d, c)].failure()}
        for (t, d, c) in metrics
    ]  # fmt: skip
    out: dict[str, Any] = {"cases": cases, **mean_reductions(metrics)}
    paper = mean_reductions(paper_metrics())
    out["paper"] = {
        "mean_reduction_base_displacement": paper["mean_reduction_base_displacement"],
        "mean_reduction_ee_error": paper["mean_reduction_ee_error"],
    }
    return out


_ROWS = (
    ("max_rotation_rad", "Maximum rotation", "mrad", 1e3),
    ("max_translation_right_m", "Max translation right", "m", 1.0),
    ("max_translation_left_m", "Max translation left", "m", 1.0),
    ("max_torque_Nm", "Max arm torque on UAV", "N·m", 1.0),
)


def _fmt(x: float | None, scale: float) -> str:
    """``x * scale`` to 3 significant digits (``"—"`` for no value)."""
    if x is None:
        return "—"
    v = x * scale
    return f"{v:.3g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.2e}"


def stop_cell(result: Result | None) -> str:
    """The ``Stop`` cell of a case: ``completed``, or the reason and time of a failure.

    Example: ``singular @ 2.70 s`` (a run that did not reach the end of its trajectory).
    """
    if result is None:
        return "—"
    reason = str(result.stop_reason)
    return reason if result.ok else f"{reason} @ {format_sig(float(result.t[-1]))} s"


def _stop_row(results: dict[CaseKey, Result], traj: str, cols: list[tuple[int, str]]) -> list[str]:
    """The ``Stop`` row of a trajectory's table: how each case ended."""
    return ["Stop", *(stop_cell(results.get((traj, d, c))) for d, c in cols)]


def format_tables(results: dict[CaseKey, Result], markdown: bool = False) -> str:
    """Tables 4-7 as text: each cell ``ours (paper)``; a ``Stop`` row says how each ended.

    The ``Stop`` row (ours only: the paper's runs all completed) shows ``completed``, or
    for a run that did not end where it should the reason and time (:func:`stop_cell`).
    """
    metrics = {key: r.metrics().as_dict() for key, r in results.items()}
    cols = [(d, c) for d in DOFS for c in CONTROLLER_NAMES]
    head = ["", *(f"{d} DOF {'opt.' if c == 'nullspace' else 'non-opt.'}" for d, c in cols)]
    lines: list[str] = []
    for traj in TRAJECTORY_NAMES:
        title = f"Table {TABLE_OF[traj]} — {traj}: ours (paper)"
        rows = [*_trajectory_rows(metrics, traj, cols), _stop_row(results, traj, cols)]
        lines += _table(title, head, rows, markdown)
    title = "Table 7 — maximum EE position error: ours (paper)"
    lines += _table(title, head, _ee_error_rows(metrics, cols), markdown)
    lines += _reduction_lines(metrics)
    return "\n".join(lines).lstrip("\n")


def format_plant_comparison(
    paper_plant: dict[CaseKey, Result], full_plant: dict[CaseKey, Result], markdown: bool = False
) -> str:
    """Tables 4-7 under the full plant beside the paper plant: each cell ``paper → full``.

    A ``Stop`` row says how each run ended (:func:`stop_cell`).

    Args:
        paper_plant: The 12 cases under the paper's plant (:func:`run_cases`).
        full_plant: The same cases under the full plant (``run_cases(plant="full")``).
        markdown: Markdown tables.
    """
    pm = {k: r.metrics().as_dict() for k, r in paper_plant.items()}
    fm = {k: r.metrics().as_dict() for k, r in full_plant.items()}
    cols = [(d, c) for d in DOFS for c in CONTROLLER_NAMES]
    head = ["", *(f"{d} DOF {'opt.' if c == 'nullspace' else 'non-opt.'}" for d, c in cols)]
    rows_of = (*_ROWS, ("max_ee_error_m", "Max EE error", "mm", 1e3))
    lines: list[str] = []
    for traj in TRAJECTORY_NAMES:
        rows = []
        for key, label, unit, scale in rows_of:
            row = [f"{label} [{unit}]"]
            for d, c in cols:
                a, b = pm.get((traj, d, c)), fm.get((traj, d, c))
                cell = f"{_fmt(a[key], scale) if a else '—'} → {_fmt(b[key], scale) if b else '—'}"
                row.append(cell)
            rows.append(row)
        rows.append(
            ["Stop", *(f"{stop_cell(paper_plant.get((traj, d, c)))} → "
                       f"{stop_cell(full_plant.get((traj, d, c)))}" for d, c in cols)]
        )  # fmt: skip
        title = f"Table {TABLE_OF[traj]} — {traj}: paper plant → full plant"
        lines += _table(title, head, rows, markdown)
    for name, m in (("paper plant", pm), ("full plant", fm)):
        red = mean_reductions(m)
        lines.append(
            f"Mean reduction of max horizontal base displacement, {name}: "
            f"{red['mean_reduction_base_displacement']:.0%}"
        )
    return "\n".join(lines).lstrip("\n")


def _table(title: str, head: list[str], rows: list[list[str]], markdown: bool) -> list[str]:
    """The lines of one table (a blank line first): Markdown, or columns padded with spaces."""
    lines = ["", f"### {title}" if markdown else title]
    if markdown:
        lines.append("| " + " | ".join(head) + " |")
        lines.append("|" + "---|" * len(head))
        lines.extend("| " + " | ".join(r) + " |" for r in rows)
    else:
        widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
        for r in [head, *rows]:
            lines.append("  ".join(x.ljust(w) for x, w in zip(r, widths, strict=True)))
    return lines


def _trajectory_rows(
    metrics: dict[CaseKey, dict[str, Any]], traj: str, cols: list[tuple[int, str]]
) -> list[list[str]]:
    """The rows of Table 4, 5 or 6 (one per :data:`_ROWS` metric) for ``traj``."""
    rows = []
    for key, label, unit, scale in _ROWS:
        row = [f"{label} [{unit}]"]
        for d, c in cols:
            m = metrics.get((traj, d, c))
            ours = _fmt(m[key], scale) if m else "—"
            row.append(f"{ours} ({_fmt(paper_value(Case(traj, d, c), key), scale)})")
        rows.append(row)
    return rows


def _ee_error_rows(
    metrics: dict[CaseKey, dict[str, Any]], cols: list[tuple[int, str]]
) -> list[list[str]]:
    """The rows of Table 7 (maximum EE position error [mm]), one per trajectory."""
    rows = []
    for traj in TRAJECTORY_NAMES:
        row = [f"{traj} [mm]"]
        for d, c in cols:
            m = metrics.get((traj, d, c))
            ours = _fmt(m["max_ee_error_m"], 1e3) if m else "—"
            row.append(f"{ours} ({_fmt(paper_value(Case(traj, d, c), 'max_ee_error_m'), 1e3)})")
        rows.append(row)
    return rows


def _reduction_lines(metrics: dict[CaseKey, dict[str, Any]]) -> list[str]:
    """A blank line and the two mean reductions, ours and the paper's."""
    ours = mean_reductions(metrics)
    paper = mean_reductions(paper_metrics())
    return [
        "",
        "Mean reduction of max horizontal base displacement: "
        f"{ours['mean_reduction_base_displacement']:.0%} "
        f"(paper {paper['mean_reduction_base_displacement']:.0%})",
        "Mean reduction of max EE position error:            "
        f"{ours['mean_reduction_ee_error']:.0%} (paper {paper['mean_reduction_ee_error']:.0%})",
    ]
