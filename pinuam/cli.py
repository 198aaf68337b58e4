"""The ``pinuam`` command: parses arguments, calls the library, prints. No logic of its own.

Each subcommand lives in ``pinuam/commands/<name>.py`` and exposes
``register(subparsers)``, which adds its parser and sets ``func``.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import threading
from types import FrameType
from typing import Any, NoReturn

from . import __version__
from .errors import PinuamError

__all__ = ["COMMANDS", "Terminated", "build_parser", "main"]

#: Subcommand modules, in help order.
COMMANDS = ("info", "urdf", "simulate", "paper", "workspace", "sweep", "view", "plot")


def build_parser() -> argparse.ArgumentParser:
    """The ``pinuam`` argument parser with every available subcommand registered."""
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


class Terminated(BaseException):
    """SIGTERM or SIGHUP, raised in the main thread so that every ``finally`` runs.

    (Python turns only SIGINT into an exception; without this a terminated
    ``pinuam workspace`` would leave its worker processes behind.)

    Args:
        signum: The signal number.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _raise_terminated(signum: int, frame: FrameType | None) -> NoReturn:  # noqa: ARG001
    """Signal handler: raise :class:`Terminated` in the main thread."""
    raise Terminated(signum)


def main(argv: list[str] | None = None) -> int:
    """Run the ``pinuam`` command on ``argv`` (default ``sys.argv[1:]``); the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    previous: dict[signal.Signals, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGTERM, signal.SIGHUP):
            previous[s] = signal.signal(s, _raise_terminated)
    try:
        return _run(args)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def _run(args: argparse.Namespace) -> int:
    """Call the subcommand; turn expected errors and signals into a message and exit status."""
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return 0
    except (PinuamError, OSError, ValueError) as exc:  # bad input, missing or bad files
        print(f"pinuam {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pinuam {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"pinuam {args.command}: terminated ({exc})", file=sys.stderr)
        return 128 + exc.signum


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
