"""``pinuam simulate``: one run of the Section 3.2 loop."""

from __future__ import annotations

import sys

from ..sim import EQ17_VARIANTS, simulate
from ..trajectories import TRAJECTORIES
from .common import add_robot_arguments, print_json, uam_from_args


def register(sub) -> None:
    p = sub.add_parser("simulate", help="simulate one trajectory")
    add_robot_arguments(p)
    p.add_argument(
        "--trajectory",
        default="horizontal-line",
        help=f"one of {', '.join(TRAJECTORIES)} (default horizontal-line)",
    )
    p.add_argument(
        "--controller", default="nullspace", help="pseudoinverse | nullspace (default nullspace)"
    )
    p.add_argument("--dt", type=float, default=2e-3, help="time step [s] (default 2e-3)")
    p.add_argument("--k0", type=float, default=2e3, help="null-space weight (default 2e3)")
    p.add_argument("--gradient", default="analytic", choices=("analytic", "finite-difference"))
    p.add_argument(
        "--eq17",
        default="full",
        choices=EQ17_VARIANTS,
        help="eq. 17 variant (reproduction study; default the paper's)",
    )
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--output", "-o", help="write the run to this .npz file")
    p.set_defaults(func=run)


def run(args) -> int:
    uam = uam_from_args(args)
    result = simulate(
        uam,
        args.trajectory,
        args.controller,
        dt=args.dt,
        k0=args.k0,
        gradient=args.gradient,
        eq17=args.eq17,
        t_max=args.t_max,
    )
    if args.output:
        path = result.save(args.output)
        print(f"wrote {path}", file=sys.stderr)
    if args.json:
        print_json(result.metrics())
    else:
        print(f"{uam.name} · {args.trajectory} · {result.meta['controller']}")
        print(result.summary())
    return 0
