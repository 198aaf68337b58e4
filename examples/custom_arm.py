"""Your own arm (Table 1 parameters changed) on your own waypoints, both controllers.

Run: ``python examples/custom_arm.py`` (``PINUAM_EXAMPLE_T_MAX=1`` for a quick run).
"""

from __future__ import annotations

from _cap import t_max

import pinuam
from pinuam import PaperParams
from pinuam.trajectories import Waypoints


def main() -> None:
    """A 5-link arm of lighter, shorter links through three stages of a square path."""
    params = PaperParams(n_dof=5, l_link=0.10, a_link_cog=0.09, m_link=0.4)
    arm = pinuam.UAM.planar(params=params)
    path = Waypoints([[0.05, 0.0], [0.05, 0.05], [0.0, 0.0]], durations=(3.0, 3.0, 4.0), ta=0.5)
    print(arm)
    for controller in ("pseudoinverse", "nullspace"):
        res = pinuam.simulate(arm, path, controller, k0=1e3 if controller == "nullspace" else None,
                              t_max=t_max())  # fmt: skip
        m = res.metrics()
        print(f"{controller:>14}: max UAV translation {1e3 * m.max_translation_m:6.2f} mm, "
              f"EE error {1e3 * m.max_ee_error_m:.3f} mm, stop {m.stop_reason}")  # fmt: skip


if __name__ == "__main__":
    main()
