"""``pinuam info``: print a UAM model, with H_b and H_bm at the neutral posture."""

from __future__ import annotations

import argparse

import numpy as np

from ..dynamics import partition
from ..extras import crocoddyl_status
from ..sim import fast
from .common import add_robot_arguments, print_json, uam_from_args

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``info`` subcommand."""
    p = sub.add_parser("info", help="print the model: bodies, masses, H_b and H_bm at q = 0")
    add_robot_arguments(p)
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the model from the parsed arguments (text or ``--json``); 0 on success."""
    uam = uam_from_args(args)
    q = uam.configuration(np.zeros(uam.n_dof))
    part = partition(uam, q, np.zeros(uam.model.nv))
    if args.json:
        print_json(
            {
                "name": uam.name,
                "source": uam.source,
                "n_dof": uam.n_dof,
                "planar": uam.is_planar,
                "nq": uam.model.nq,
                "nv": uam.model.nv,
                "ee_frame": uam.ee_frame,
                "base_link": uam.base_link,
                "arm_joints": [uam.model.names[j] for j in uam.arm_joint_ids],
                "m_base_kg": uam.m_base,
                "m_man_kg": uam.m_man,
                "m_total_kg": uam.m_total,
                "H_b": part.H_b.tolist(),
                "H_bm": part.H_bm.tolist(),
                "compiled_loop": fast.build_info(),
                "crocoddyl": crocoddyl_status(),
            }
        )
        return 0
    print(uam.summary())
    with np.printoptions(precision=4, suppress=True, linewidth=120):
        print("\nAt the neutral posture q_arm = 0 (base twist in the LOCAL frame B):")
        print("H_b (6x6) [kg | kg·m | kg·m²]:")
        print(part.H_b)
        print(f"H_bm (6x{uam.n_dof}):")
        print(part.H_bm)
    info = fast.build_info()
    if info["available"]:
        print(f"\nCompiled loop: built (Pinocchio {info['pinocchio_headers']} headers, "
              f"Eigen {info['eigen']})")  # fmt: skip
    else:
        print(f"\nCompiled loop: not available: {info['reason']}; runs use the Python loop")
    print(_crocoddyl_line(crocoddyl_status()))
    return 0


def _crocoddyl_line(st: dict) -> str:
    """One line on the optimal-control extra: absent, or whether it agrees with pin.aba."""
    if not st["available"]:
        return 'Crocoddyl: not installed (pip install "pinuam[ocp]" for optimal control)'
    head = f"Crocoddyl {st['crocoddyl']} on Pinocchio {st['pinocchio']}"
    if st["ok"]:
        return f"{head}: its forward dynamics match pin.aba ({st['aba_error']:.1e})"
    return (f"{head}: WRONG, its forward dynamics differ from pin.aba by {st['aba_error']:.3g}; "
            'reinstall with pip install "pinuam[ocp]" (pin 4.0.x)')  # fmt: skip
