"""A composed UAM (an SO-101 under a generated box base) flying the full plant in a breeze.

example-robot-data ships no rotor layout for a composed UAM, so the rotors are given: a
quadrotor in X, 10 N per rotor (40 N for a 2.13 kg UAM: thrust-to-weight 1.9, checked
by the mass budget). The Iris base (``"iris"``) composes and flies the same way; the
heavier arms (Panda, UR5, ...) do not fit this budget (``pinuam robots`` lists the masses).
``"gusty"`` wind (2 N mean) makes this 2 kg UAM diverge; a ``"breeze"`` (1 N) it rides.

Run: ``python examples/composed_full_plant_wind.py`` (``PINUAM_EXAMPLE_T_MAX=1`` for a
quick run).
"""

from __future__ import annotations

import math

from _cap import t_max

import pinuam
from pinuam.actuation.rotors import quad_x
from pinuam.sim.disturbances import Wind
from pinuam.sim.full_plant import FullPlant

MOUNT = ((0.0, 0.0, -0.1), (math.pi, 0.0, 0.0))  # 0.1 m below the base, z down


def main() -> None:
    """Compose, check the mass budget, fly both controllers in a breeze."""
    rotors = quad_x(0.25, thrust_max=10.0)
    uam = pinuam.UAM.compose("box", "so101", MOUNT, max_thrust_N=rotors.max_vertical_thrust())
    print(uam)
    for controller in ("pseudoinverse", "nullspace"):
        plant = FullPlant(rotors, wind=Wind.preset("breeze", seed=0))
        res = pinuam.simulate(uam, "horizontal-line", controller, plant=plant,
                              task_axes=(0, 1, 2), t_max=t_max(8.0))  # fmt: skip
        m = res.metrics()
        print(f"{controller:>14}: stop {m.stop_reason} at {m.sim_time_s:.2f} s, max tilt "
              f"{m.max_rotation_rad:.3f} rad, EE error {1e3 * m.max_ee_error_m:.2f} mm, "
              f"{len(res.violations)} kind(s) of limit crossed")  # fmt: skip


if __name__ == "__main__":
    main()
