"""One paper case, the horizontal line with the 4-DOF arm, beside the paper's Table 4/7.

Run: ``python examples/paper_case.py`` (``PINUAM_EXAMPLE_T_MAX=1`` for a quick run).
"""

from __future__ import annotations

from _cap import t_max

import pinuam
from pinuam.paper import Case, paper_value

METRICS = ("max_rotation_rad", "max_translation_right_m", "max_translation_left_m",
           "max_torque_Nm", "max_ee_error_m")  # fmt: skip


def main() -> None:
    """Simulate both controllers and print our numbers beside the paper's."""
    uam = pinuam.UAM.planar(4)  # Table 1
    print(f"{'case / metric':<48} {'ours':>10} {'paper':>10}")
    for controller in ("pseudoinverse", "nullspace"):
        case = Case("horizontal-line", 4, controller)
        res = pinuam.simulate(uam, case.trajectory, controller, t_max=t_max())
        metrics = res.metrics().as_dict()
        for key in METRICS:
            ref = paper_value(case, key)
            paper = "-" if ref is None else f"{ref:.4g}"
            print(f"{case.label() + ' ' + key:<48} {metrics[key]:>10.4g} {paper:>10}")
        print(f"{case.label()}: stop {res.stop_reason} at t = {res.t[-1]:.2f} s")


if __name__ == "__main__":
    main()
