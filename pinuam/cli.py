"""The ``pinuam`` command: parses arguments, calls the library, prints. No logic of its own.

Each subcommand lives in ``pinuam/commands/<name>.py`` and exposes
``register(subparsers)``, which adds its parser and sets ``func``.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import PinuamError

#: Subcommand modules, in help order.
COMMANDS = ("info", "urdf", "simulate", "paper", "workspace", "sweep", "view", "plot")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="pinuam",
        description="Redundant aerial manipulators on Pinocchio: null-space CoG minimisation.",
    )
    parser.add_argument("--version", action="version", version=f"pinuam {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"pinuam.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"pinuam.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except (PinuamError, FileNotFoundError, ValueError) as exc:
        print(f"pinuam {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"pinuam {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
