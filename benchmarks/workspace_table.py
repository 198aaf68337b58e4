#!/usr/bin/env python3
"""The scans behind the workspace tables of docs/workspace.md, written as JSON.

Usage::

    python benchmarks/workspace_table.py [--json FILE] [--workers N]

Runs ``pinuam.workspace.scan`` (720 rays, null-space controller, Section 5 thresholds) for
the 3- and 4-DOF planar UAMs, the runs of ``pinuam workspace --dof N``, and writes their
summaries (``WorkspaceScan.to_dict``), the reach of the rays the doc names, the largest EE
error on any ray and ``workspace.compare`` of the two, and the other scans of the doc's
"Other runs" table (:data:`VARIANTS`) to ``benchmarks/workspace.json`` (default).
``benchmarks/docs_tables.py`` writes the tables.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

import pinuam
from pinuam import workspace
from pinuam.fileio import write_text_atomic
from pinuam.posture import paper_posture

HERE = Path(__file__).resolve().parent
DEFAULT_JSON = HERE / "workspace.json"

RAYS = 720
#: The other scans of the doc's "Other runs" table: keywords of ``workspace.scan``
#: (``mirrored``: from ``q0 = -paper_posture(uam)``).
VARIANTS: dict[str, dict[str, Any]] = {
    "time cap 30 s": {"t_cap": 30.0},
    "mirrored start posture": {"mirrored": True},
    "pseudoinverse (eq. 9)": {"controller": "pseudoinverse"},
    "eq. 17 without omega x r": {"eq17": "no-omega"},
}

#: The ray directions the doc quotes the reach of [deg].
NAMED_RAYS_DEG = (0, 180, 270)


def summary(scan: workspace.WorkspaceScan) -> dict[str, Any]:
    out = scan.to_dict()
    out.pop("wall_time_s")  # machine-dependent; not a table entry
    per_deg = RAYS / 360
    out["reach_m"] = {str(d): scan.rays[round(d * per_deg)].distance_m for d in NAMED_RAYS_DEG}
    out["max_ee_error_m"] = max(r.max_ee_error_m for r in scan.rays)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--json", metavar="FILE", default=str(DEFAULT_JSON))
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default all)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    uams = {n: pinuam.UAM.planar(n) for n in (3, 4)}
    scans = {n: workspace.scan(uam, rays=RAYS, workers=args.workers) for n, uam in uams.items()}
    cmp = workspace.compare(scans[3], scans[4])
    variants: dict[str, dict[str, Any]] = {}
    for name, kw in VARIANTS.items():
        variants[name] = {}
        for n, uam in uams.items():
            opts = {k: v for k, v in kw.items() if k != "mirrored"}
            if kw.get("mirrored"):
                opts["q0"] = -paper_posture(uam)
            s = workspace.scan(uam, rays=RAYS, workers=args.workers, **opts)
            variants[name][str(n)] = {
                "options": kw,
                "stop_counts": s.stop_counts(),
                "area_m2": s.area_m2,
                "extent": s.extent(),
            }
            print(f"  {name}, {n} DOF: {s.stop_counts()}, {s.area_m2:.4f} m²", flush=True)
    out: dict[str, Any] = {
        "command": "python benchmarks/workspace_table.py",
        "pinuam_version": pinuam.__version__,
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "scans": {str(n): summary(s) for n, s in scans.items()},
        "compare": cmp,
        "variants": variants,
        "runtime_s": time.perf_counter() - t0,
    }
    write_text_atomic(args.json, json.dumps(out, indent=1, ensure_ascii=False) + "\n")
    print(f"wrote {args.json} in {out['runtime_s']:.0f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
