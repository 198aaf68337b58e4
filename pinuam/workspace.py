"""Workspace scan of Section 5: straight EE rays in every direction until a stop criterion.

From the initial hover posture, the EE is driven along a straight
:class:`~pinuam.trajectories.Ray` (constant acceleration for ``ta``, then
constant speed without end) in each of ``rays`` equally spaced directions of
the inertial xz plane (angle measured from +x toward +z), with the Section 3.2
loop (:func:`pinuam.simulate`). A ray ends when a joint speed exceeds
2 rad/s (``joint_speed``), the UAV's horizontal translation exceeds 0.02 m
(``uav_translation``), the EE position error exceeds 5 mm (``ee_error``) or
the simulated time reaches the cap (``time_cap``, default 10 s); the
simulation's own ``singular`` / ``diverged`` stops are kept as such. The stop
points, ordered by ray angle, bound the reachable region, whose area is the
shoelace formula over them.

Rays are independent: :func:`scan` spreads them over local worker processes
by default, or over a Dask cluster (see :mod:`pinuam.executors`); every
executor gives identical results.

With ``output=path``, :func:`scan` appends the rays of each finished batch to the
CSV (one ``write`` and a ``flush`` per batch). A batch (1 to 64 rays, about four
per worker) is the unit of work: its rays advance together in one task and reach
this process together, so a ray is on disk as soon as its batch is; an
interrupted scan (Ctrl-C, a lost Dask scheduler) loses only the batches still
running. Every row carries the scan's ``scan_key`` (a digest of the model, the
settings and the ray directions) and a second scan with the same settings skips
the rays already in the file; a row holding NaN is not trusted and its ray runs
again, and a file whose header was cut short gets it back. A file written with
other settings is refused unless ``restart=True``. When every ray is done the
file is rewritten atomically in ray order: a resumed scan leaves the same file,
and returns the same result, as an uninterrupted one.

The workers rebuild the model from :meth:`pinuam.UAM.spec`; a model whose
Pinocchio ``model`` was edited after building (inertias, placements, limits) no
longer matches its spec, so its edited ``pin.Model`` is shipped to the workers
with the tasks, and its digest joins the ``scan_key``.

All positions are in the inertial frame W [m], times in [s].
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import logging
import math
import os
import time
from collections.abc import Callable, Sequence
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .control.registry import USES_OBJECTIVE, canonical_controller
from .enums import Engine, Eq17Variant, ExecutorKind, parse_enum
from .errors import (
    ControllerError,
    ParameterError,
    PinuamError,
    require_nonnegative,
    require_positive,
)
from .executors import (
    SchedulerError,
    batches,
    cached_uam,
    choose_executor,
    model_key,
    rows_by_batch,
    run_tasks,
)
from .fileio import (  # noqa: F401 (output_mode, write_text_atomic re-exported)
    check_output_path,
    output_mode,
    read_complete_lines,
    write_text_atomic,
)
from .model import UAM, ModelSpec
from .params import PAPER_K0, check_rays
from .result import STOP_REASONS, Result
from .sim import SimOptions, StopCriteria, default_dt, simulate, simulate_batch
from .sim.setup import check_run_size
from .trajectories import PAPER_TA, Ray

if TYPE_CHECKING:
    import pinocchio as pin

__all__ = [
    "CSV_COLUMNS",
    "DEFAULT_T_CAP",
    "PAPER_RAYS",
    "REQUIRED_REASONS",
    "SECTION5_EE_ERROR",
    "SECTION5_JOINT_SPEED",
    "SECTION5_UAV_TRANSLATION",
    "SECTORS",
    "RayResult",
    "ScanSettings",
    "WorkspaceScan",
    "compare",
    "polygon_area",
    "ray_angles",
    "read_scan_csv",
    "scan",
    "scan_key",
]

_log = logging.getLogger(__name__)

#: Section 5 thresholds: joint speed [rad/s], UAV horizontal translation [m], EE error [m].
SECTION5_JOINT_SPEED = 2.0
SECTION5_UAV_TRANSLATION = 0.02
SECTION5_EE_ERROR = 0.005
#: Default simulated-time cap of one ray [s].
DEFAULT_T_CAP = 10.0
#: Rays of the paper's scan.
PAPER_RAYS = 720
#: Stop reasons always present in :meth:`WorkspaceScan.stop_counts` (the Figure 19 colours).
REQUIRED_REASONS = ("joint_speed", "uav_translation", "ee_error", "time_cap")
#: Direction sectors of :meth:`WorkspaceScan.sectors`: name -> [start, end) ray angle [deg].
SECTORS = {
    "right": (-45.0, 45.0),
    "up": (45.0, 135.0),
    "left": (135.0, 225.0),
    "down": (225.0, 315.0),
}

#: Columns of :meth:`WorkspaceScan.write_csv`.
CSV_COLUMNS = (
    "index",
    "angle_rad",
    "angle_deg",
    "dir_x",
    "dir_y",
    "dir_z",
    "stop_x_m",
    "stop_y_m",
    "stop_z_m",
    "stop_reason",
    "stop_time_s",
    "distance_m",
    "uav_translation_m",
    "max_joint_speed_radps",
    "max_ee_error_m",
    "scan_key",
)


@dataclass(frozen=True)
class ScanSettings:
    """Everything that defines one ray's simulation (shipped to the workers).

    Attributes:
        controller: IK controller name (``"nullspace"``, ``"pseudoinverse"``).
        dt: Time step [s].
        k0: Null-space weight of eq. 11.
        t_cap: Simulated-time cap of a ray [s].
        max_joint_speed: Joint speed threshold [rad/s] (``inf`` disables).
        max_uav_translation: UAV horizontal translation threshold [m] (``inf`` disables).
        max_ee_error: EE position error threshold [m] (``inf`` disables).
        ta: Acceleration time of the ray [s].
        speed: Speed after the acceleration phase [m/s] (acceleration ``speed / ta``).
        q0: Initial joint angles [rad].
        eq17: Reading of eq. 17 (``"full"``, as printed; the variants of
            :data:`pinuam.sim.EQ17_VARIANTS`).
    """

    controller: str
    dt: float
    k0: float
    t_cap: float
    max_joint_speed: float
    max_uav_translation: float
    max_ee_error: float
    ta: float
    speed: float
    q0: tuple[float, ...]
    eq17: str = "full"

    @property
    def acceleration(self) -> float:
        """Acceleration of the first phase [m/s²]."""
        return self.speed / self.ta

    def to_dict(self) -> dict[str, Any]:
        """The settings as a JSON-ready dict, with the derived ``acceleration`` [m/s²]."""
        d = asdict(self)
        d["q0"] = list(self.q0)
        d["acceleration"] = self.acceleration
        return d


@dataclass(frozen=True)
class RayResult:
    """Where and why one ray stopped (plain floats: results compare exactly with ``==``).

    Attributes:
        index: Ray number, 0-based.
        angle_rad: Direction in the W xz plane, from +x toward +z [rad].
        direction: Unit direction in W.
        stop_point: EE position at the stop, in W [m].
        stop_reason: One of :data:`pinuam.result.STOP_REASONS`, or ``"error: ..."``.
        stop_time_s: Simulated time of the stop [s].
        distance_m: Distance of the stop point from the EE start [m].
        uav_translation_m: Horizontal UAV translation at the stop [m].
        max_joint_speed_radps: Largest joint speed along the ray [rad/s].
        max_ee_error_m: Largest EE position error along the ray [m].
    """

    index: int
    angle_rad: float
    direction: tuple[float, float, float]
    stop_point: tuple[float, float, float]
    stop_reason: str
    stop_time_s: float
    distance_m: float
    uav_translation_m: float
    max_joint_speed_radps: float
    max_ee_error_m: float

    @property
    def reason_group(self) -> str:
        """The stop reason, with every ``"error: ..."`` folded into ``"error"``."""
        return "error" if self.stop_reason.startswith("error") else self.stop_reason

    def csv_row(self, key: str = "") -> dict[str, Any]:
        """The ray as one row of :data:`CSV_COLUMNS` (floats as ``repr``, exact round trip).

        Args:
            key: The :func:`scan_key` of the scan the ray belongs to.
        """
        return {
            "index": self.index,
            "angle_rad": repr(self.angle_rad),
            "angle_deg": repr(math.degrees(self.angle_rad)),
            "dir_x": repr(self.direction[0]),
            "dir_y": repr(self.direction[1]),
            "dir_z": repr(self.direction[2]),
            "stop_x_m": repr(self.stop_point[0]),
            "stop_y_m": repr(self.stop_point[1]),
            "stop_z_m": repr(self.stop_point[2]),
            "stop_reason": self.stop_reason,
            "stop_time_s": repr(self.stop_time_s),
            "distance_m": repr(self.distance_m),
            "uav_translation_m": repr(self.uav_translation_m),
            "max_joint_speed_radps": repr(self.max_joint_speed_radps),
            "max_ee_error_m": repr(self.max_ee_error_m),
            "scan_key": key,
        }

    @classmethod
    def from_csv_row(cls, row: dict[str, str]) -> RayResult:
        """Read :meth:`csv_row` back (exactly).

        Raises:
            ValueError, KeyError: a missing column or an unparsable number.
        """

        def xyz(prefix: str, suffix: str = "") -> tuple[float, float, float]:
            return (
                float(row[f"{prefix}x{suffix}"]),
                float(row[f"{prefix}y{suffix}"]),
                float(row[f"{prefix}z{suffix}"]),
            )

        return cls(
            index=int(row["index"]),
            angle_rad=float(row["angle_rad"]),
            direction=xyz("dir_"),
            stop_point=xyz("stop_", "_m"),
            stop_reason=row["stop_reason"],
            stop_time_s=float(row["stop_time_s"]),
            distance_m=float(row["distance_m"]),
            uav_translation_m=float(row["uav_translation_m"]),
            max_joint_speed_radps=float(row["max_joint_speed_radps"]),
            max_ee_error_m=float(row["max_ee_error_m"]),
        )


@dataclass
class WorkspaceScan:
    """The rays of one scan and their summary (Section 5, Figure 19).

    Attributes:
        robot: UAM name.
        n_dof: Arm joints.
        settings: The :class:`ScanSettings` of every ray.
        W_p_EE0: EE start in W [m].
        rays: One :class:`RayResult` per direction, in ray order.
        wall_time_s: Wall time of the whole scan [s].
        executor: ``"serial"``, ``"process"`` or ``"dask"``.
        workers: Worker processes used (1 for serial; requested count for Dask).
        spec: The model's :class:`~pinuam.model.ModelSpec` (to redraw it).
        scan_key: The :func:`scan_key` of the model, settings and directions.
        resumed: Rays read back from the output file instead of simulated.
    """

    robot: str
    n_dof: int
    settings: ScanSettings
    W_p_EE0: tuple[float, float, float]
    rays: tuple[RayResult, ...]
    wall_time_s: float = float("nan")
    executor: str = "serial"
    workers: int = 1
    spec: ModelSpec | None = field(default=None, repr=False, compare=False)
    scan_key: str = field(default="", repr=False)
    resumed: int = field(default=0, compare=False)

    # ------------------------------------------------------------------ arrays
    @property
    def angles(self) -> np.ndarray:
        """Ray directions [rad] (R,)."""
        return np.array([r.angle_rad for r in self.rays])

    @property
    def stop_points(self) -> np.ndarray:
        """EE stop positions in W [m] (R, 3)."""
        return np.array([r.stop_point for r in self.rays], dtype=float).reshape(-1, 3)

    @property
    def distances(self) -> np.ndarray:
        """Distance of each stop point from the EE start [m] (R,)."""
        return np.array([r.distance_m for r in self.rays])

    @property
    def reasons(self) -> list[str]:
        """Stop reason of each ray."""
        return [r.stop_reason for r in self.rays]

    # ------------------------------------------------------------------ summary
    def stop_counts(self) -> dict[str, int]:
        """Rays per stop reason: the four Figure 19 reasons always, then any other that occurs.

        ``"error: ..."`` reasons are counted together under ``"error"``.
        """
        counts = dict.fromkeys(REQUIRED_REASONS, 0)
        for r in self.rays:
            counts[r.reason_group] = counts.get(r.reason_group, 0) + 1
        order = list(REQUIRED_REASONS) + [s for s in STOP_REASONS if s not in REQUIRED_REASONS]
        return dict(
            sorted(
                counts.items(),
                key=lambda kv: (order.index(kv[0]) if kv[0] in order else len(order), kv[0]),
            )
        )

    def polygon(self) -> np.ndarray:
        """Reachable-region boundary: stop points ``(x, z)`` in W [m], by increasing ray angle."""
        order = np.argsort(np.mod(self.angles, 2 * math.pi), kind="stable")
        return self.stop_points[order][:, [0, 2]]

    @property
    def area_m2(self) -> float:
        """Area of :meth:`polygon` by the shoelace formula [m²] (0 for fewer than 3 rays)."""
        return polygon_area(self.polygon())

    def extent(self) -> dict[str, float]:
        """Reach of the region from the EE start along ±x and ±z in W [m]."""
        p = self.polygon() - np.asarray(self.W_p_EE0)[[0, 2]]
        if not len(p):
            return {"x_min_m": 0.0, "x_max_m": 0.0, "z_min_m": 0.0, "z_max_m": 0.0}
        return {
            "x_min_m": float(p[:, 0].min()),
            "x_max_m": float(p[:, 0].max()),
            "z_min_m": float(p[:, 1].min()),
            "z_max_m": float(p[:, 1].max()),
        }

    def sectors(self) -> dict[str, dict[str, Any]]:
        """Per direction sector (:data:`SECTORS`): ray count, stop counts, distances [m]."""
        deg = np.mod(np.degrees(self.angles) + 45.0, 360.0) - 45.0  # in [-45, 315)
        out: dict[str, dict[str, Any]] = {}
        for name, (lo, hi) in SECTORS.items():
            sel = [r for r, a in zip(self.rays, deg, strict=True) if lo <= a < hi]
            d = np.array([r.distance_m for r in sel])
            counts: dict[str, int] = {}
            for r in sel:
                counts[r.reason_group] = counts.get(r.reason_group, 0) + 1
            out[name] = {
                "rays": len(sel),
                "stop_counts": counts,
                "mean_distance_m": float(d.mean()) if d.size else float("nan"),
                "min_distance_m": float(d.min()) if d.size else float("nan"),
                "max_distance_m": float(d.max()) if d.size else float("nan"),
            }
        return out

    def to_dict(self, include_rays: bool = False) -> dict[str, Any]:
        """The JSON summary of ``pinuam workspace --json`` (SI units)."""
        d = self.distances
        out: dict[str, Any] = {
            "robot": self.robot,
            "n_dof": self.n_dof,
            "rays": len(self.rays),
            "stop_counts": self.stop_counts(),
            "area_m2": self.area_m2,
            "wall_time_s": self.wall_time_s,
            "executor": self.executor,
            "workers": self.workers,
            "resumed": self.resumed,
            "ee_start_m": list(self.W_p_EE0),
            "mean_distance_m": float(d.mean()) if d.size else float("nan"),
            "min_distance_m": float(d.min()) if d.size else float("nan"),
            "max_distance_m": float(d.max()) if d.size else float("nan"),
            "extent": self.extent(),
            "sectors": self.sectors(),
            "settings": self.settings.to_dict(),
        }
        if include_rays:
            out["ray_results"] = [asdict(r) for r in self.rays]
        return out

    def write_csv(self, path: str | os.PathLike[str]) -> Path:
        """Write one row per ray (:data:`CSV_COLUMNS`) atomically (temporary file renamed).

        Raises:
            FileNotFoundError: the output folder does not exist.
        """
        text = _csv_header() + "".join(_csv_line(r, self.scan_key) for r in self.rays)
        return write_text_atomic(path, text)


def _csv_header() -> str:
    """The header line of the workspace CSV."""
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(CSV_COLUMNS)
    return buf.getvalue()


def _csv_line(ray: RayResult, key: str) -> str:
    """One CSV line of ``ray``, with its newline."""
    buf = io.StringIO()
    csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n").writerow(ray.csv_row(key))
    return buf.getvalue()


def scan_key(
    spec: ModelSpec | None,
    settings: ScanSettings,
    ee_start: Sequence[float],
    angles: Sequence[float],
    model_edit: str | None = None,
) -> str:
    """A digest of everything that defines a scan's rays: model, settings, start, directions.

    Args:
        spec: The model's spec.
        settings: The rays' settings.
        ee_start: The EE start in W [m].
        angles: The ray directions [rad].
        model_edit: :func:`pinuam.executors.model_key` of a Pinocchio model edited after
            building (``None``: the model is the one ``spec`` builds).
    """
    data: dict[str, Any] = {
        "model": spec.key() if spec is not None else None,
        "settings": {k: repr(v) for k, v in asdict(settings).items()},
        "ee_start": [repr(float(x)) for x in ee_start],
        "angles": [repr(float(a)) for a in angles],
    }
    if model_edit is not None:
        data["model_edit"] = model_edit
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def read_scan_csv(
    path: str | os.PathLike[str], *, repair: bool = False
) -> list[tuple[str, RayResult]]:
    """The rows of a workspace CSV as ``(scan_key, RayResult)`` pairs, in file order.

    A last line without its newline (an interrupted write) is dropped; with
    ``repair`` it is also cut from the file, so that appending can go on.

    Raises:
        FileNotFoundError: no such file.
        PinuamError: not a workspace CSV of this version, or a bad row.
    """
    path = Path(path)
    lines = read_complete_lines(path, "workspace", repair)
    if not lines:
        return []
    header = next(csv.reader([lines[0]]))
    if tuple(header) != CSV_COLUMNS:
        raise PinuamError(
            f"{path} is not a pinuam workspace file of this version (columns "
            f"{', '.join(header[:3])}, ...); write to another file or restart the scan"
        )
    out: list[tuple[str, RayResult]] = []
    for n, row in enumerate(csv.DictReader(lines), start=2):
        try:
            out.append((row["scan_key"], RayResult.from_csv_row(row)))
        except (ValueError, KeyError, TypeError) as exc:
            raise PinuamError(f"{path}, line {n}: bad workspace row ({exc})") from None
    return out


def polygon_area(points: np.ndarray) -> float:
    """Shoelace area of a closed polygon given by its (N, 2) vertices in order [m²]."""
    p = np.asarray(points, dtype=float)
    if len(p) < 3:
        return 0.0
    x, y = p[:, 0], p[:, 1]
    return float(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def ray_angles(rays: int) -> np.ndarray:
    """``rays`` equally spaced directions ``2 pi i / rays`` [rad], starting along +x."""
    return 2.0 * math.pi * np.arange(rays) / rays


# ---------------------------------------------------------------------- worker
def _ray_options(settings: ScanSettings, engine: str = "auto") -> tuple[SimOptions, float | None]:
    """The run options and ``k0`` every ray of a scan shares."""
    stop = StopCriteria(
        settings.max_joint_speed, settings.max_uav_translation, settings.max_ee_error
    )
    k0 = settings.k0 if settings.controller in USES_OBJECTIVE else None
    opts = SimOptions(
        dt=settings.dt,
        t_max=settings.t_cap,
        stop=stop,
        eq17=parse_enum(Eq17Variant, settings.eq17, "eq17 variant"),
        engine=parse_enum(Engine, engine, "engine"),
    )
    return opts, k0


def _simulate_rays(
    uam: UAM, settings: ScanSettings, angles: Sequence[float], engine: str = "auto"
) -> list[Result]:
    """The rays of ``angles`` on ``uam``, advanced together (:func:`pinuam.simulate_batch`)."""
    opts, k0 = _ray_options(settings, engine)
    rays = [Ray(direction=a, ta=settings.ta, speed=settings.speed) for a in angles]
    return simulate_batch(
        uam, rays, settings.controller, options=opts, k0=k0, q0=np.array(settings.q0)
    )


def _ray_row(index: int, angle: float, res: Result, settings: ScanSettings) -> dict[str, Any]:
    """The :class:`RayResult` fields of one finished ray."""
    unit = Ray(direction=angle, ta=settings.ta, speed=settings.speed).unit
    p = res.W_p_EE[-1]
    m = res.metrics().as_dict()
    return {
        "index": index,
        "angle_rad": angle,
        "direction": tuple(float(x) for x in unit),
        "stop_point": tuple(float(x) for x in p),
        "stop_reason": str(res.stop_reason),
        "stop_time_s": float(res.t[-1]),
        "distance_m": float(np.linalg.norm(p - res.W_p_EE[0])),
        "uav_translation_m": float(res.horizontal_translation[-1]),
        "max_joint_speed_radps": m["max_joint_speed_radps"],
        "max_ee_error_m": m["max_ee_error_m"],
    }


def _error_row(index: int, angle: float, start: tuple, exc: Exception) -> dict[str, Any]:
    """A ray that failed: data, not a lost scan."""
    msg = " ".join(str(exc).split())
    return {
        "index": index,
        "angle_rad": angle,
        "direction": (math.cos(angle), 0.0, math.sin(angle)),
        "stop_point": start,
        "stop_reason": f"error: {type(exc).__name__}: {msg}",
        "stop_time_s": 0.0,
        "distance_m": 0.0,
        "uav_translation_m": 0.0,
        "max_joint_speed_radps": 0.0,
        "max_ee_error_m": 0.0,
    }


def _ray_task(payload: dict[str, Any]) -> list[dict[str, Any]]:
    """One batch of rays in a worker: rebuild (or reuse) the UAM, run the batch in lockstep.

    A batch that fails is run again ray by ray, so that one bad ray becomes one error row.
    """
    settings = ScanSettings(**payload["settings"])
    rays = [(int(i), float(a)) for i, a in payload["rays"]]
    start = tuple(payload["ee_start"])
    engine = payload.get("engine", "auto")

    def run(batch: Sequence[tuple[int, float]]) -> list[dict[str, Any]]:
        uam = cached_uam(payload["spec"], payload.get("model"))
        results = _simulate_rays(uam, settings, [a for _, a in batch], engine)
        return [_ray_row(i, a, r, settings) for (i, a), r in zip(batch, results, strict=True)]

    return rows_by_batch(rays, run, lambda ray, exc: _error_row(*ray, start, exc))


# ---------------------------------------------------------------------- driver
def scan(
    uam: UAM,
    rays: int = PAPER_RAYS,
    controller: str = "nullspace",
    *,
    angles: Sequence[float] | None = None,
    dt: float | None = None,
    k0: float = PAPER_K0,
    t_cap: float = DEFAULT_T_CAP,
    max_joint_speed: float = SECTION5_JOINT_SPEED,
    max_uav_translation: float = SECTION5_UAV_TRANSLATION,
    max_ee_error: float = SECTION5_EE_ERROR,
    ta: float = PAPER_TA,
    speed: float | None = None,
    acceleration: float | None = None,
    q0: np.ndarray | None = None,
    eq17: str = "full",
    engine: str | Engine = Engine.AUTO,
    executor: str | ExecutorKind = ExecutorKind.AUTO,
    workers: int | None = None,
    scheduler: Any = None,
    progress: Callable[[int, int], None] | None = None,
    output: str | os.PathLike[str] | None = None,
    restart: bool = False,
) -> WorkspaceScan:
    """Scan the workspace with straight EE rays (Section 5), in lockstep batches.

    Every ray runs on the model rebuilt from ``uam.spec()`` (or on an edited ``uam.model``),
    from the posture ``q0`` with the UAV hovering at the origin.

    Args:
        uam: The aerial manipulator.
        rays: Number of equally spaced directions (paper: 720); ignored with ``angles``.
        controller: IK controller name (``"nullspace"`` or ``"pseudoinverse"``).
        angles: Explicit ray directions [rad] in the W xz plane, from +x toward +z.
        dt: Time step [s]; default the robot's (:func:`pinuam.sim.default_dt`).
        k0: Null-space weight of eq. 11.
        t_cap: Simulated-time cap of each ray [s].
        max_joint_speed: Joint speed threshold [rad/s]; ``math.inf`` disables it.
        max_uav_translation: UAV horizontal translation threshold [m]; ``math.inf`` disables.
        max_ee_error: EE position error threshold [m]; ``math.inf`` disables.
        ta: Duration of the constant-acceleration phase [s] (paper lines: 0.79).
        speed: Speed of the constant-speed phase [m/s] (default the paper's, 0.0316 m/s).
        acceleration: Alternatively, the acceleration of the first phase [m/s²]
            (``speed = acceleration * ta``); give ``speed`` or ``acceleration``, not both.
        q0: Initial joint angles [rad]; default the posture of :func:`pinuam.simulate`.
        eq17: Reading of eq. 17 (default ``"full"``, as printed; see :func:`pinuam.simulate`).
        engine: What runs the rays (:class:`~pinuam.enums.Engine`); not in the resume key.
        executor: ``"auto"`` (local processes, or Dask with ``scheduler``), ``"serial"``,
            ``"process"`` or ``"dask"``.
        workers: Local worker processes (default: all cores; 1 runs in-process).
        scheduler: Dask scheduler address ``tcp://HOST:PORT`` or a ``distributed.Client``.
        progress: ``progress(done, total)`` after every ray (``done`` counts resumed ones).
        output: A ``.csv`` that gets each batch's rays as it finishes; a rerun resumes.
        restart: Discard an existing ``output`` instead of resuming it.

    Returns:
        The :class:`WorkspaceScan`, rays in the order of ``angles``.

    Raises:
        ParameterError: bad ``rays``, angles, thresholds, ``t_cap``, ``ta``, speed; no .csv.
        ControllerError: unknown controller, or one that needs a redundant arm.
        FileNotFoundError: the folder of ``output`` does not exist.
        PinuamError: Dask missing, unreachable or lost (``SchedulerError``); bad ``output``.
    """
    out_path = None if output is None else check_output_path(output, "output", (".csv",))
    angle_list = _scan_angles(rays, angles)
    controller = _scan_controller(controller)
    k0 = require_nonnegative("k0", k0)
    t_cap = require_positive("t_cap", t_cap, "s")
    ray0 = _first_ray(ta, speed, acceleration)
    stop = StopCriteria(max_joint_speed, max_uav_translation, max_ee_error)
    kind, n = choose_executor(
        executor, workers=workers, scheduler=scheduler, n_tasks=len(angle_list)
    )
    where = (kind, n, scheduler, parse_enum(Engine, engine, "engine"))
    settings, ee_start = _probe_settings(
        uam, ray0, controller, dt=dt, k0=k0, t_cap=t_cap, stop=stop, q0=q0, eq17=eq17
    )
    return _run_scan(uam, settings, ee_start, angle_list, where, progress, out_path, restart)


def _run_scan(
    uam: UAM,
    settings: ScanSettings,
    ee_start: tuple[float, float, float],
    angle_list: list[float],
    where: tuple[ExecutorKind, int, Any, Engine],
    progress: Callable[[int, int], None] | None,
    out_path: Path | None,
    restart: bool,
) -> WorkspaceScan:
    """Resume from ``out_path``, run the missing rays and collect the :class:`WorkspaceScan`."""
    spec = uam.spec()
    edited = edited_model(uam)
    edit_key = None if edited is None else model_key(edited)
    key = scan_key(spec, settings, ee_start, angle_list, edit_key)
    done = _resume(out_path, key, len(angle_list), restart)
    base = {"spec": spec, "settings": asdict(settings), "ee_start": ee_start}
    if edited is not None:
        base["model"] = edited
    ray_results, wall = _run_rays(base, angle_list, where, done, progress, out_path, key)
    return WorkspaceScan(
        robot=uam.name,
        n_dof=uam.n_dof,
        settings=settings,
        W_p_EE0=ee_start,
        rays=ray_results,
        wall_time_s=wall,
        executor=where[0],
        workers=where[1],
        spec=spec,
        scan_key=key,
        resumed=len(done),
    )


def edited_model(uam: UAM) -> pin.Model | None:
    """``uam.model`` if it differs from the model ``uam.spec()`` builds (edited), else ``None``.

    Workers rebuild the model from the spec; an edit of the Pinocchio model after
    building (inertias, placements, limits, gravity) would be lost on the way.
    """
    try:
        rebuilt = uam.spec().build().model
    except PinuamError:
        return uam.model
    return None if rebuilt == uam.model else uam.model


def _scan_angles(rays: int, angles: Sequence[float] | None) -> list[float]:
    """The ray directions [rad]: ``angles``, else ``rays`` equally spaced ones.

    Raises:
        ParameterError: ``rays`` not a positive integer, or ``angles`` empty or not finite.
    """
    if angles is None:
        if isinstance(rays, np.integer):
            rays = int(rays)
        return [float(a) for a in ray_angles(check_rays(rays))]  # at most params.MAX_RAYS
    angle_list = [float(a) for a in np.atleast_1d(np.asarray(angles, dtype=float))]
    if not angle_list or not all(math.isfinite(a) for a in angle_list):
        raise ParameterError(f"angles must be a non-empty list of finite radians, got {angles!r}")
    return angle_list


def _scan_controller(controller: str) -> str:
    """The canonical name of the scan's controller.

    Raises:
        ControllerError: not a name (workers need a picklable controller), or unknown.
    """
    if not isinstance(controller, str):
        raise ControllerError("scan() takes a controller name (it is shipped to worker processes)")
    return canonical_controller(controller)


def _first_ray(ta: float, speed: float | None, acceleration: float | None) -> Ray:
    """The ray along +x with the scan's ``ta`` [s] and ``speed`` [m/s] (or ``acceleration``).

    Raises:
        ParameterError: bad ``ta``, ``speed`` or ``acceleration``, or both of the last two.
    """
    ta = require_positive("ta", ta, "s")
    if speed is not None and acceleration is not None:
        raise ParameterError("give the ray's speed or its acceleration, not both")
    if acceleration is not None:
        speed = require_positive("acceleration", acceleration, "m/s²") * ta
    return Ray(0.0, ta=ta) if speed is None else Ray(0.0, ta=ta, speed=speed)


def _probe_settings(
    uam: UAM,
    ray0: Ray,
    controller: str,
    *,
    dt: float | None,
    k0: float,
    t_cap: float,
    stop: StopCriteria,
    q0: np.ndarray | None,
    eq17: str,
) -> tuple[ScanSettings, tuple[float, float, float]]:
    """The :class:`ScanSettings` and the EE start in W [m], from one step on ``uam``.

    The step on the caller's model validates the rest (controller vs DOF, ``dt``, ``k0``,
    ``q0``) and resolves the defaults (``dt``, ``q0``).
    """
    if dt is None:
        dt = default_dt(uam)
    dt = require_positive("dt", dt, "s")
    check_run_size(uam, t_cap, dt)  # every ray may run to t_cap: bounded before any
    probe = simulate(
        uam,
        ray0,
        controller,
        dt=dt,
        k0=k0 if controller in USES_OBJECTIVE else None,
        q0=q0,
        t_max=dt,
        stop=stop,
        eq17=eq17,
    )
    settings = ScanSettings(
        controller=controller,
        dt=float(dt),
        k0=float(k0),
        t_cap=t_cap,
        max_joint_speed=float(stop.max_joint_speed),
        max_uav_translation=float(stop.max_uav_translation),
        max_ee_error=float(stop.max_ee_error),
        ta=float(ray0.ta),
        speed=float(ray0.speed),
        q0=probe.meta.q0,
        eq17=probe.meta.eq17,
    )
    x, y, z = (float(v) for v in probe.W_p_EE[0])
    return settings, (x, y, z)


def _resume(path: Path | None, key: str, n_rays: int, restart: bool) -> dict[int, RayResult]:
    """The rays of ``path`` already done for the scan ``key``; starts the file when needed.

    Raises:
        PinuamError: ``path`` holds rows of another scan (and not ``restart``), or is
            not a workspace file.
    """
    if path is None:
        return {}
    done: dict[int, RayResult] = {}
    if path.exists() and path.stat().st_size > 0 and not restart:
        for row_key, ray in read_scan_csv(path, repair=True):
            if row_key != key:
                raise PinuamError(
                    f"{path} holds a scan with other settings (model, controller, thresholds, "
                    "ray speed or directions); restart it (--restart, restart=True) or write "
                    "to another file"
                )
            if 0 <= ray.index < n_rays and not _holds_nan(ray):  # a NaN row runs again
                done.setdefault(ray.index, ray)
        _log.info("%s: %d of %d rays already done, resuming", path, len(done), n_rays)
    if restart or not path.exists() or path.stat().st_size == 0:  # e.g. a header cut short
        write_text_atomic(path, _csv_header())
    return done


def _holds_nan(ray: RayResult) -> bool:
    """A number of the ray is NaN (a damaged row: never a finished ray)."""
    values = (ray.angle_rad, *ray.direction, *ray.stop_point, ray.stop_time_s, ray.distance_m,
              ray.uav_translation_m, ray.max_joint_speed_radps, ray.max_ee_error_m)  # fmt: skip
    return any(math.isnan(v) for v in values)


def _run_rays(
    base: dict[str, Any],
    angle_list: list[float],
    where: tuple[ExecutorKind, int, Any, Engine],
    done: dict[int, RayResult],
    progress: Callable[[int, int], None] | None,
    path: Path | None,
    key: str,
) -> tuple[tuple[RayResult, ...], float]:
    """Run the rays not in ``done`` on ``where = (executor, workers, scheduler, engine)``.

    ``base`` is the payload every batch shares (spec, settings, EE start, edited model).
    Each finished batch is appended to ``path`` (one write, flushed) before ``progress``
    hears of its rays; when all are done, ``path`` is rewritten in ray order.

    Returns:
        Every ray in order, and the wall time of this call [s].

    Raises:
        SchedulerError: the Dask scheduler was lost; the message tells how to resume.
    """
    kind, n, scheduler, engine = where
    base = dict(base, engine=str(engine))
    todo = [(i, a) for i, a in enumerate(angle_list) if i not in done]
    payloads = [dict(base, rays=batch) for batch in batches(todo, n)]
    results: dict[int, RayResult] = dict(done)
    total = len(angle_list)
    t0 = time.perf_counter()
    if progress is not None and done:
        progress(len(results), total)
    sink = open(path, "a", newline="", encoding="utf-8") if path is not None else nullcontext()
    with sink as f:
        try:
            for _, rows in run_tasks(
                _ray_task, payloads, executor=kind, workers=n, scheduler=scheduler
            ):
                batch = [RayResult(**row) for row in rows]
                if f is not None:  # the batch's rays, kept before progress hears of them
                    f.write("".join(_csv_line(ray, key) for ray in batch))
                    f.flush()
                for ray in batch:
                    results[ray.index] = ray
                    if progress is not None:
                        progress(len(results), total)
        except SchedulerError as exc:
            raise SchedulerError(_resume_hint(exc, path, len(results), total)) from None
    rays = tuple(results[i] for i in range(total))
    if path is not None:
        write_text_atomic(path, _csv_header() + "".join(_csv_line(r, key) for r in rays))
    return rays, time.perf_counter() - t0


def _resume_hint(exc: Exception, path: Path | None, done: int, total: int) -> str:
    """The message of a lost scheduler, with where the finished rays are and how to resume."""
    if path is None:
        return f"{exc}; no ray was kept (an output .csv, --output, makes a scan resumable)"
    return (
        f"{exc}; {done} of {total} rays are in {path}: run the same scan (command) again to resume"
    )


def compare(a: WorkspaceScan, b: WorkspaceScan) -> dict[str, Any]:
    """Compare two scans over the same directions (e.g. 3 vs 4 DOF).

    Returns:
        A dict: both areas [m²] and their ratio ``b / a``, both stop counts, per
        sector the mean distances [m] of both, and the fraction of directions in
        which ``b`` reaches farther than ``a``.

    Raises:
        ParameterError: the scans do not use the same ray directions.
    """
    if not np.array_equal(a.angles, b.angles):
        raise ParameterError("compare() needs two scans over the same ray directions")
    da, db = a.distances, b.distances
    sa, sb = a.sectors(), b.sectors()
    return {
        "robots": [a.robot, b.robot],
        "area_m2": [a.area_m2, b.area_m2],
        "area_ratio": b.area_m2 / a.area_m2 if a.area_m2 > 0 else float("inf"),
        "stop_counts": [a.stop_counts(), b.stop_counts()],
        "farther_fraction": float(np.mean(db > da)) if da.size else float("nan"),
        "mean_distance_m": [float(da.mean()), float(db.mean())] if da.size else [],
        "sector_mean_distance_m": {
            name: [sa[name]["mean_distance_m"], sb[name]["mean_distance_m"]] for name in SECTORS
        },
        "extent": [a.extent(), b.extent()],
    }
