"""``pinuam urdf --dof N -o FILE``: write the generated planar UAM URDF."""

from __future__ import annotations

import argparse
import sys

from ..params import PaperParams
from ..urdf import planar_uam_urdf, write_planar_uam_urdf

__all__ = ["register", "run"]


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``urdf`` subcommand."""
    p = sub.add_parser("urdf", help="write the planar UAM URDF of Table 1")
    p.add_argument("--dof", type=int, default=4, help="number of arm joints (>= 2)")
    p.add_argument("-o", "--output", help="output file (default: standard output)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Write the generated URDF to ``--output`` or standard output; 0 on success."""
    params = PaperParams(n_dof=args.dof)
    if args.output:
        path = write_planar_uam_urdf(args.output, params)
        print(f"wrote {path}", file=sys.stderr)
    else:
        sys.stdout.write(planar_uam_urdf(params))
    return 0
