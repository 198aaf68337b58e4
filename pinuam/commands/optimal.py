"""``pinuam optimal``: the best plan FDDP finds for one run (the ``ocp`` extra).

The redundancy problem's result is a local optimum (when FDDP converged) or the last
iterate at the cap ("not converged"), never a bound; the figures printed are the flown
plan's (the paper loop at 2 ms), not the knots'.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from ..errors import ParameterError
from ..extras import require
from ..fileio import check_output_path
from ..model import UAM
from ..trajectories import TRAJECTORIES
from .common import print_json, report_run

__all__ = ["register", "run"]

PROBLEMS = ("redundancy", "whole-body")


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``optimal`` subcommand."""
    p = sub.add_parser(
        "optimal",
        help="the best plan FDDP finds (a local optimum) for a UAM (Crocoddyl: pinuam[ocp])",
    )
    p.add_argument("--dof", type=int, default=4, help="arm joints of the planar UAM (default 4)")
    p.add_argument(
        "--robot",
        default=None,
        help="whole-body only: an example-robot-data robot with rotors "
        "(hextilt_flying_arm_5, borinot_flying_arm_2) instead of the planar UAM",
    )
    p.add_argument(
        "--trajectory",
        default="horizontal-line",
        help=f"one of {', '.join(TRAJECTORIES)} (default horizontal-line)",
    )
    p.add_argument(
        "--problem",
        default="redundancy",
        choices=PROBLEMS,
        help="redundancy: the UAV keeps its hover PID, only the arm's motion is optimised; "
        "whole-body: rotor thrusts and joint torques decided within their limits (Box-FDDP)",
    )
    p.add_argument(
        "--max-iter",
        type=int,
        default=None,
        help="FDDP iteration cap (default 250, which converges on every paper case; "
        "whole-body 100)",
    )
    p.add_argument("--knot-dt", type=float, default=None, help="time between knots [s] (0.02)")
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")
    p.add_argument("--json", action="store_true", help="print metrics and solve as JSON")
    p.add_argument("--output", "-o", help="write the flown plan to this .npz file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Solve, fly and report; 0, or 3 when the flown run diverged."""
    require("crocoddyl")
    from ..ocp import SolverSettings, redundancy_plan

    if args.output:
        check_output_path(args.output, "--output", (".npz",))
    if args.dof < 3:
        raise ParameterError(f"--dof must be at least 3 (a redundant planar arm), got {args.dof}")
    if args.robot is not None and args.problem != "whole-body":
        raise ParameterError("--robot needs --problem whole-body (the redundancy plan is planar)")
    if args.problem == "whole-body":
        return _whole_body(args)
    ocp = redundancy_plan(
        UAM.planar(args.dof),
        args.trajectory,
        t_max=args.t_max,
        settings=SolverSettings(**_settings(args)),
    )
    if args.output:
        ocp.result.save(args.output)
    if args.json:
        print_json({"problem": args.problem, **ocp.describe()})
    else:
        m, w = ocp.result.metrics(), ocp.warm.metrics()
        what = "a local optimum" if ocp.converged else "NOT CONVERGED: the last iterate"
        print(
            f"redundancy plan, {args.dof} DOF, {args.trajectory}: the best plan FDDP found "
            f"({what}), flown"
        )
        print(
            f"  FDDP: {ocp.iterations} iterations (cap {ocp.settings.max_iter}), {ocp.status}, "
            f"cost {ocp.cost0:.4g} -> {ocp.cost:.4g}, {ocp.solve_time_s:.2f} s"
        )
        for label, x in (("plan", m), ("null space", w)):
            print(
                f"  {label:>10}: max translation {1e3 * x.max_translation_m:.2f} mm, rotation "
                f"{1e3 * x.max_rotation_rad:.3f} mrad, arm torque {x.max_torque_Nm:.4f} N·m, "
                f"EE error {1e3 * x.max_ee_error_m:.3f} mm"
            )
    return report_run(ocp.result, stream=sys.stderr)


def _settings(args: argparse.Namespace) -> dict[str, Any]:
    """The solver settings given on the command line (``--max-iter``, ``--knot-dt``)."""
    given = {"max_iter": args.max_iter, "knot_dt": args.knot_dt}
    return {k: v for k, v in given.items() if v is not None}


def _whole_body(args: argparse.Namespace) -> int:
    """``--problem whole-body``: solve and report (the result at the knot rate)."""
    from ..ocp import WholeBodySettings, whole_body_optimum

    uam = UAM.from_example_robot_data(args.robot) if args.robot else UAM.planar(args.dof)
    wb = whole_body_optimum(
        uam,
        args.trajectory,
        t_max=args.t_max,
        settings=WholeBodySettings(**_settings(args)),
    )
    if args.output:
        wb.result.save(args.output)
    if args.json:
        print_json({"problem": args.problem, **wb.describe()})
    else:
        m, d = wb.result.metrics(), wb.describe()
        print(f"whole-body optimum, {uam.name}, {args.trajectory}:")
        print(
            f"  Box-FDDP: {wb.iterations} iterations, "
            f"{'converged' if wb.converged else 'not converged'}, "
            f"cost {wb.cost0:.4g} -> {wb.cost:.4g}, {wb.solve_time_s:.2f} s"
        )
        lo, hi = d["rotor_thrust_range_N"]
        print(
            f"  max translation {1e3 * m.max_translation_m:.2f} mm, rotation "
            f"{1e3 * m.max_rotation_rad:.3f} mrad, arm torque {m.max_torque_Nm:.4f} N·m, "
            f"EE error {1e3 * m.max_ee_error_m:.3f} mm; thrusts {lo:.2f}-{hi:.2f} N, "
            f"max |joint torque| {d['max_abs_joint_torque_Nm']:.3f} N·m"
        )
    return report_run(wb.result, stream=sys.stderr)
