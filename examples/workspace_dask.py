"""A small Section 5 workspace scan on a local Dask cluster (two worker processes).

Run: ``python examples/workspace_dask.py [RAYS]`` (needs ``pip install 'pinuam[dask]'``;
``PINUAM_EXAMPLE_T_MAX`` caps each ray's simulated time).
"""

from __future__ import annotations

import sys

from _cap import t_max

import pinuam
from pinuam import workspace


def main(rays: int = 12) -> None:
    """Scan ``rays`` directions of the 3-DOF arm on the cluster, then shut it down."""
    from distributed import LocalCluster

    uam = pinuam.UAM.planar(3)
    cap = t_max()
    kw = {} if cap is None else {"t_cap": cap}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:  # fmt: skip
        scan = workspace.scan(uam, rays=rays, scheduler=cluster.scheduler_address, **kw)
    print(f"{rays} rays: stops {scan.stop_counts()}, area {scan.area_m2 * 1e4:.1f} cm²")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 12)
