"""Parameter sweeps: the cartesian product of parameter lists -> a tidy, resumable CSV.

Each point of the product (k0, arm DOF, trajectory, controller, time step,
link mass, link length) is one :func:`pinuam.simulate` run of a generated
planar UAM; it becomes one CSV row holding its parameters (:data:`PARAM_COLUMNS`)
and all the metrics of ``pinuam simulate --json``
(:data:`pinuam.result.METRIC_KEYS`).

* A run that fails is a row too: a simulation that stops early has its stop
  reason (``diverged``, ``singular``, ...); an exception becomes the stop reason
  ``"error: <Type>: <message>"`` with empty metrics. A sweep never loses rows.
* Rows are appended to the output file as batches of runs finish (one ``write``
  and a ``flush`` per batch: the runs of a batch advance together in one task
  and reach this process together). Rerunning the same sweep on the same file
  skips the points already there (rows are keyed by their parameters); a
  partially written last line (an interrupted write) is detected and dropped,
  and a row holding NaN is not trusted: its point runs again. When every point is
  done the file is rewritten atomically (temporary file + ``os.replace``) in the
  order of the product, so a resumed sweep gives the same file as an
  uninterrupted one (up to the ``wall_time_s`` column).
* Every value is validated, and every model built, before the first run.

Link scaling: ``link_length`` scales the link as a whole — the CoG distance
``a_link_cog`` keeps its Table 1 ratio to the length (0.117 / 0.13) — and the
link inertias scale with ``m l²`` from Table 1's.
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .control.registry import USES_OBJECTIVE, canonical_controller
from .enums import ExecutorKind
from .errors import ParameterError, PinuamError, require_nonnegative, require_positive
from .executors import (
    SchedulerError,
    batches,
    cached_uam,
    choose_executor,
    rows_by_batch,
    run_tasks,
)
from .fileio import read_complete_lines, write_text_atomic
from .model import UAM, ModelSpec
from .params import PAPER_DT, PAPER_K0, PaperParams
from .result import METRIC_KEYS
from .sim import RunSpec, SimOptions, simulate_runs
from .sim.setup import build_controller, check_redundancy, plan_run
from .trajectories import get_trajectory

__all__ = [
    "COLUMNS",
    "GRID_COLUMNS",
    "PARAM_COLUMNS",
    "SweepGrid",
    "SweepReport",
    "grid_from_strings",
    "link_params",
    "read_sweep",
    "row_key",
    "run_sweep",
]

#: Parameter columns of a sweep row, in order (SI units).
PARAM_COLUMNS = (
    "k0",
    "dof",
    "trajectory",
    "controller",
    "dt_s",
    "link_mass_kg",
    "link_length_m",
    "t_max_s",
)
#: The columns that come from the grid (``t_max_s`` is one setting for the whole sweep).
GRID_COLUMNS = PARAM_COLUMNS[:-1]
#: All columns of the sweep CSV.
COLUMNS = PARAM_COLUMNS + METRIC_KEYS
#: Metric columns that hold numbers.
_FLOAT_METRICS = tuple(k for k in METRIC_KEYS if k != "stop_reason")

_BASE = PaperParams()


def _dedupe(values: Iterable[Any]) -> tuple[Any, ...]:
    """``values`` without repeats, in first-seen order."""
    out: list[Any] = []
    for v in values:
        if v not in out:
            out.append(v)
    return tuple(out)


def _as_tuple(values: Any) -> tuple[Any, ...]:
    """``values`` as a tuple; a single value (or a string) becomes a 1-tuple."""
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        return (values,)
    return tuple(values)


@dataclass(frozen=True)
class SweepGrid:
    """The parameter lists of a sweep; their cartesian product is the set of runs.

    Values are validated and normalised on construction (controller and
    trajectory names to their canonical spelling, numbers to float / int;
    repeated values dropped).

    Attributes:
        k0: Null-space weights of eq. 11 (>= 0).
        dof: Arm joint counts (integers >= 2).
        trajectory: Trajectory names (``horizontal-line``, ``tilted-line``, ``circle``).
        controller: Controller names (``pseudoinverse``, ``nullspace``).
        dt: Time steps [s] (> 0).
        link_mass: Mass of one link with its actuator [kg] (> 0).
        link_length: Link length, joint to joint [m] (> 0).

    Raises:
        ParameterError, TrajectoryError, ControllerError: an invalid value (one line).
    """

    k0: Sequence[Any] = (PAPER_K0,)
    dof: Sequence[Any] = (4,)
    trajectory: Sequence[Any] = ("horizontal-line",)
    controller: Sequence[Any] = ("nullspace",)
    dt: Sequence[Any] = (PAPER_DT,)
    link_mass: Sequence[Any] = (_BASE.m_link,)
    link_length: Sequence[Any] = (_BASE.l_link,)

    def __post_init__(self) -> None:
        def norm(name: str, values: Any, fn: Callable[[Any], Any]) -> None:
            vals = _as_tuple(values)
            if not vals:
                raise ParameterError(f"sweep: empty list of {name} values")
            object.__setattr__(self, name, _dedupe(fn(v) for v in vals))

        norm("k0", self.k0, lambda v: require_nonnegative("k0", v))
        norm("dof", self.dof, _check_dof)
        norm("trajectory", self.trajectory, lambda v: get_trajectory(v).name)
        norm("controller", self.controller, canonical_controller)
        norm("dt", self.dt, lambda v: require_positive("dt", v, "s"))
        norm("link_mass", self.link_mass, lambda v: require_positive("link mass", v, "kg"))
        norm("link_length", self.link_length, lambda v: require_positive("link length", v, "m"))
        for dof, m, length in itertools.product(self.dof, self.link_mass, self.link_length):
            link_params(dof, m, length)  # physical validity of every arm

    def __len__(self) -> int:
        return math.prod(
            len(getattr(self, c))
            for c in ("k0", "dof", "trajectory", "controller", "dt", "link_mass", "link_length")
        )

    def points(self) -> list[dict[str, Any]]:
        """The runs in product order, each a dict keyed by :data:`GRID_COLUMNS`."""
        return [
            dict(zip(GRID_COLUMNS, combo, strict=True))
            for combo in itertools.product(
                self.k0,
                self.dof,
                self.trajectory,
                self.controller,
                self.dt,
                self.link_mass,
                self.link_length,
            )
        ]


def _check_dof(v: Any) -> int:
    """``v`` as an arm joint count (an integer >= 2)."""
    try:
        f = float(v)
    except (TypeError, ValueError):
        raise ParameterError(f"dof must be an integer >= 2, got {v!r}") from None
    if isinstance(v, bool) or not f.is_integer() or f < 2:
        raise ParameterError(f"dof must be an integer >= 2, got {v!r}")
    return int(f)


def link_params(dof: int, link_mass: float, link_length: float) -> PaperParams:
    """Table 1 with ``dof`` joints and the links scaled to ``link_mass`` [kg], ``link_length`` [m].

    ``a_link_cog`` keeps its ratio to the length; the three link inertias scale
    with ``(m / m_1) (l / l_1)²`` (Table 1 values ``m_1``, ``l_1``).

    Raises:
        ParameterError: a non-physical result.
    """
    b = _BASE
    if link_mass == b.m_link and link_length == b.l_link:
        return b.with_(n_dof=dof)
    s = (link_mass / b.m_link) * (link_length / b.l_link) ** 2
    return b.with_(
        n_dof=dof,
        m_link=link_mass,
        l_link=link_length,
        a_link_cog=b.a_link_cog * link_length / b.l_link,
        I_link_xx=b.I_link_xx * s,
        I_link_yy=b.I_link_yy * s,
        I_link_zz=b.I_link_zz * s,
    )


def row_key(row: dict[str, Any]) -> tuple[float, int, str, str, float, float, float, float]:
    """The identity of a run: its parameters, normalised (float/int/str)."""
    t_max = row.get("t_max_s")
    return (
        float(row["k0"]),
        int(row["dof"]),
        str(row["trajectory"]),
        str(row["controller"]),
        float(row["dt_s"]),
        float(row["link_mass_kg"]),
        float(row["link_length_m"]),
        math.inf if t_max in (None, "") else float(t_max),
    )


# ---------------------------------------------------------------------- worker
def _point_spec(point: dict[str, Any]) -> RunSpec:
    """The run of one sweep point (k0 only for a controller with a null-space term)."""
    name = canonical_controller(point["controller"])
    k0 = point["k0"] if name in USES_OBJECTIVE else None
    opts = SimOptions(dt=point["dt_s"], t_max=point["t_max_s"])
    return RunSpec(trajectory=point["trajectory"], controller=name, options=opts, k0=k0)


def _error_row(point: dict[str, Any], exc: Exception) -> dict[str, Any]:
    row: dict[str, Any] = dict(point)
    row.update(dict.fromkeys(METRIC_KEYS))
    row["stop_reason"] = f"error: {type(exc).__name__}: {' '.join(str(exc).split())}"
    return row


def _run_points(payload: dict[str, Any]) -> list[dict[str, Any]]:
    """A batch of sweep runs on one model in a worker, in lockstep; never raises.

    A batch that fails is run again point by point, so that a failure is one row.
    """
    points = payload["points"]

    def run(batch: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
        results = simulate_runs(cached_uam(payload["spec"]), [_point_spec(p) for p in batch])
        return [{**p, **r.metrics().as_dict()} for p, r in zip(batch, results, strict=True)]

    return rows_by_batch(points, run, _error_row)


def _batches(
    todo: list[dict[str, Any]], specs: dict[Any, ModelSpec], workers: int
) -> list[dict[str, Any]]:
    """The points grouped by model, cut into the executors' batches (:func:`batches`)."""
    by_model: dict[Any, list[dict[str, Any]]] = {}
    for p in todo:
        by_model.setdefault((p["dof"], p["link_mass_kg"], p["link_length_m"]), []).append(p)
    return [
        {"points": batch, "spec": specs[key]}
        for key, pts in by_model.items()
        for batch in batches(pts, workers)
    ]


# ---------------------------------------------------------------------- CSV
def _format(value: Any) -> str:
    """One CSV cell: ``""`` for ``None``, ``repr`` for floats (round trip)."""
    if value is None:
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def _format_row(row: dict[str, Any]) -> str:
    """One CSV line of ``row`` in :data:`COLUMNS` order, with its newline."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow([_format(row.get(c)) for c in COLUMNS])
    return buf.getvalue()


def _parse_row(fields: list[str]) -> dict[str, Any]:
    """A typed row from the fields of one CSV line.

    Raises:
        ValueError: wrong field count or an unparsable number.
    """
    if len(fields) != len(COLUMNS):
        raise ValueError(f"{len(fields)} fields, expected {len(COLUMNS)}")
    raw = dict(zip(COLUMNS, fields, strict=True))
    row: dict[str, Any] = {
        "k0": float(raw["k0"]),
        "dof": int(raw["dof"]),
        "trajectory": raw["trajectory"],
        "controller": raw["controller"],
        "dt_s": float(raw["dt_s"]),
        "link_mass_kg": float(raw["link_mass_kg"]),
        "link_length_m": float(raw["link_length_m"]),
        "t_max_s": float(raw["t_max_s"]) if raw["t_max_s"] else None,
    }
    for k in _FLOAT_METRICS:
        row[k] = float(raw[k]) if raw[k] != "" else None
    row["stop_reason"] = raw["stop_reason"]
    return row


def read_sweep(path: str | os.PathLike[str], *, repair: bool = False) -> list[dict[str, Any]]:
    """Rows of a sweep CSV (typed: floats, ints, ``None`` for empty metrics).

    A last line without its newline (an interrupted write) is dropped; with
    ``repair`` it is also cut from the file, so that appending can go on.

    Raises:
        FileNotFoundError: no such file.
        PinuamError: the file is not a pinuam sweep CSV (other columns, a bad row).
    """
    path = Path(path)
    lines = read_complete_lines(path, "sweep", repair)
    if not lines:
        return []
    header = next(csv.reader([lines[0]]))
    if tuple(header) != COLUMNS:
        raise PinuamError(
            f"{path} is not a pinuam sweep file of this version (columns {header[:4]}...); "
            "write to another file or restart the sweep"
        )
    rows: list[dict[str, Any]] = []
    for n, fields in enumerate(csv.reader(lines[1:]), start=2):
        try:
            rows.append(_parse_row(fields))
        except (ValueError, KeyError) as exc:
            raise PinuamError(f"{path}, line {n}: bad sweep row ({exc})") from None
    return rows


@dataclass
class SweepReport:
    """What :func:`run_sweep` did.

    Attributes:
        path: The CSV file.
        rows: All rows of the sweep's points, in product order (typed as :func:`read_sweep`).
        computed: Runs done now.
        resumed: Points found already done in the file.
        wall_time_s: Wall time of this call [s].
        executor: Executor used; workers: its worker count.
    """

    path: Path
    rows: list[dict[str, Any]]
    computed: int
    resumed: int
    wall_time_s: float
    executor: str
    workers: int

    def stop_counts(self) -> dict[str, int]:
        """Rows per stop reason (``"error: ..."`` folded into ``"error"``)."""
        out: dict[str, int] = {}
        for r in self.rows:
            key = "error" if str(r["stop_reason"]).startswith("error") else r["stop_reason"]
            out[key] = out.get(key, 0) + 1
        return out

    def to_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict (the output of ``pinuam sweep --json``)."""
        return {
            "output": str(self.path),
            "runs": len(self.rows),
            "computed": self.computed,
            "resumed": self.resumed,
            "stop_counts": self.stop_counts(),
            "wall_time_s": self.wall_time_s,
            "executor": self.executor,
            "workers": self.workers,
        }


def run_sweep(
    grid: SweepGrid,
    output: str | os.PathLike[str],
    *,
    t_max: float | None = None,
    restart: bool = False,
    executor: str | ExecutorKind = ExecutorKind.AUTO,
    workers: int | None = None,
    scheduler: Any = None,
    progress: Callable[[int, int], None] | None = None,
) -> SweepReport:
    """Run every point of ``grid`` not already in ``output``; append rows as batches finish.

    Args:
        grid: The parameter lists.
        output: CSV file; created (folder must exist) or resumed.
        t_max: Optional simulated-time cap of every run [s].
        restart: Discard an existing ``output`` and start over.
        executor: See :func:`pinuam.executors.run_tasks`.
        workers: See :func:`pinuam.executors.run_tasks`.
        scheduler: See :func:`pinuam.executors.run_tasks`.
        progress: Called as ``progress(done, total)`` after every finished run
            (``done`` counts the resumed rows too).

    Returns:
        The :class:`SweepReport`; the file then holds one row per point, in
        product order, plus any rows of other points it already had.

    Raises:
        ParameterError: bad ``t_max`` or executor options.
        FileNotFoundError: the output folder does not exist.
        PinuamError: ``output`` exists but is not a sweep file.
        SchedulerError: the Dask scheduler was lost or fell silent; the message says where
            the finished rows are and how to resume.
    """
    if not isinstance(grid, SweepGrid):
        raise ParameterError("run_sweep() takes a SweepGrid")
    if t_max is not None:
        t_max = require_positive("t_max", t_max, "s")
    path = _check_output(output)
    points = grid.points()
    for p in points:  # the time cap is part of a run's identity (resume must not mix caps)
        p["t_max_s"] = t_max
    specs = _grid_specs(grid)
    _validate_points(points, specs)

    existing: list[dict[str, Any]] = []
    if path.exists() and not restart:
        existing = read_sweep(path, repair=True)
    done_keys = {row_key(r) for r in existing if not _rerun(r)}  # errors, NaN: retried
    todo = [p for p in points if row_key(p) not in done_keys]
    resumed = len(points) - len(todo)
    kind, n = choose_executor(executor, workers=workers, scheduler=scheduler, n_tasks=len(todo))

    if restart or not path.exists() or path.stat().st_size == 0:
        write_text_atomic(path, _header_row())
    t0 = time.perf_counter()
    if progress is not None:
        progress(resumed, len(points))
    payloads = _batches(todo, specs, n)
    if payloads:
        _append_runs(path, payloads, kind, n, scheduler, resumed, len(points), progress)
    ordered = _rewrite_in_order(path, points)
    return SweepReport(
        path=path,
        rows=ordered,
        computed=len(todo),
        resumed=resumed,
        wall_time_s=time.perf_counter() - t0,
        executor=kind,
        workers=n,
    )


def _is_error(row: dict[str, Any]) -> bool:
    """The row records a run that failed with an exception (retried on resume)."""
    return str(row.get("stop_reason", "")).startswith("error:")


def _holds_nan(row: dict[str, Any]) -> bool:
    """A number of the row is NaN (a damaged row: never a finished run)."""
    return any(isinstance(v, float) and math.isnan(v) for v in row.values())


def _rerun(row: dict[str, Any]) -> bool:
    """The row's point runs again on resume: an error row, or one holding NaN."""
    return _is_error(row) or _holds_nan(row)


def _validate_points(points: list[dict[str, Any]], specs: dict[Any, ModelSpec]) -> None:
    """Every point's options against its model, before any run (cheap: no simulation).

    Raises:
        ParameterError: a time step longer than the run, or an open-ended trajectory.
        ControllerError: a controller the arm cannot serve (not redundant).
    """
    models = {key: spec.build() for key, spec in specs.items()}
    seen: set[tuple[Any, ...]] = set()
    for p in points:
        key = (p["dof"], p["link_mass_kg"], p["link_length_m"], p["controller"],
               p["trajectory"], p["dt_s"], p["t_max_s"])  # fmt: skip
        if key in seen:
            continue
        seen.add(key)
        uam = models[key[:3]]
        opts = SimOptions(dt=p["dt_s"], t_max=p["t_max_s"])
        plan = plan_run(uam, get_trajectory(p["trajectory"]), opts)
        ctrl = build_controller(uam, p["controller"], planar=plan.planar)
        check_redundancy(uam, ctrl, plan.task_axes)


def _check_output(output: str | os.PathLike[str]) -> Path:
    """``output`` as a path whose folder exists.

    Raises:
        FileNotFoundError: the output folder does not exist.
    """
    path = Path(output)
    folder = path.parent if str(path.parent) else Path(".")
    if not folder.is_dir():
        raise FileNotFoundError(f"output folder does not exist: {folder}")
    return path


def _grid_specs(grid: SweepGrid) -> dict[tuple[int, float, float], ModelSpec]:
    """The model spec of every (dof, link mass, link length) of ``grid`` (validates each)."""
    specs: dict[tuple[int, float, float], ModelSpec] = {}
    for dof, m, length in itertools.product(grid.dof, grid.link_mass, grid.link_length):
        specs[(dof, m, length)] = UAM.planar(dof, link_params(dof, m, length)).spec()
    return specs


def _header_row() -> str:
    """The CSV header line."""
    return _format_row(dict(zip(COLUMNS, COLUMNS, strict=True)))


def _append_runs(
    path: Path,
    payloads: list[dict[str, Any]],
    kind: ExecutorKind,
    n: int,
    scheduler: Any,
    done: int,
    total: int,
    progress: Callable[[int, int], None] | None,
) -> None:
    """Run the batches; append each batch's rows to ``path`` as it finishes (one flushed write).

    Raises:
        SchedulerError: the Dask scheduler was lost; the message tells how to resume.
    """
    with open(path, "a", newline="", encoding="utf-8") as f:
        try:
            for _, rows in run_tasks(
                _run_points, payloads, executor=kind, workers=n, scheduler=scheduler
            ):
                f.write("".join(_format_row(row) for row in rows))
                f.flush()
                for _row in rows:
                    done += 1
                    if progress is not None:
                        progress(done, total)
        except SchedulerError as exc:
            raise SchedulerError(
                f"{exc}; {done} of {total} runs are in {path}: run the same sweep (command) "
                "again to resume"
            ) from None


def _rewrite_in_order(path: Path, points: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Rewrite ``path`` atomically in the order of ``points``, keeping foreign rows last.

    Returns:
        The rows of ``points``, in order.
    """
    rows = read_sweep(path)
    by_key: dict[tuple[Any, ...], dict[str, Any]] = {}
    for r in rows:  # a retried point: its later row replaces an earlier error or NaN row
        if row_key(r) not in by_key or _rerun(by_key[row_key(r)]):
            by_key[row_key(r)] = r
    point_keys = [row_key(p) for p in points]
    ordered = [by_key[k] for k in point_keys]
    wanted = set(point_keys)
    others = [r for k, r in by_key.items() if k not in wanted]
    text = "".join([_header_row()] + [_format_row(r) for r in ordered + others])
    write_text_atomic(path, text)
    return ordered


def grid_from_strings(
    *,
    k0: str | None = None,
    dof: str | None = None,
    trajectory: str | None = None,
    controller: str | None = None,
    dt: str | None = None,
    link_mass: str | None = None,
    link_length: str | None = None,
) -> SweepGrid:
    """A :class:`SweepGrid` from comma-separated lists (the CLI flags); ``None`` = default.

    Raises:
        ParameterError: an unparsable or invalid value (one line).
    """

    def split(text: str, name: str, cast: Callable[[str], Any]) -> list[Any]:
        items = [s.strip() for s in str(text).split(",") if s.strip()]
        if not items:
            raise ParameterError(f"sweep: empty list of {name} values")
        out = []
        for s in items:
            try:
                out.append(cast(s))
            except ValueError:
                raise ParameterError(f"sweep: bad {name} value {s!r} in {text!r}") from None
        return out

    kwargs: dict[str, Sequence[Any]] = {}
    for name, text, cast in (
        ("k0", k0, float),
        ("dof", dof, float),
        ("trajectory", trajectory, str),
        ("controller", controller, str),
        ("dt", dt, float),
        ("link_mass", link_mass, float),
        ("link_length", link_length, float),
    ):
        if text is not None:
            kwargs[name] = split(text, name.replace("_", " "), cast)
    return SweepGrid(**kwargs)
