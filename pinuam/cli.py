"""The ``pinuam`` command: parses arguments, calls the library, prints. No logic of its own.

Each subcommand lives in ``pinuam/commands/<name>.py`` and exposes
``register(subparsers)``, which adds its parser and sets ``func``.

``-v`` / ``-vv`` (before the subcommand) set the level of the ``pinuam`` logger
to INFO / DEBUG (default WARNING); log records go to stderr as
``pinuam: LEVEL: message`` lines, written through ``tqdm`` so that they don't
break a progress bar.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import signal
import sys
import threading
from types import FrameType
from typing import Any, NoReturn

from . import __version__
from .errors import PinuamError

__all__ = ["COMMANDS", "Terminated", "build_parser", "configure_logging", "main"]

#: Subcommand modules, in help order.
COMMANDS = (
    "info", "urdf", "robots", "simulate", "run", "paper", "workspace", "sweep", "view", "plot",
    "optimal",
)  # fmt: skip


def build_parser() -> argparse.ArgumentParser:
    """The ``pinuam`` argument parser with every available subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="pinuam",
        description="Redundant aerial manipulators on Pinocchio: null-space CoG minimisation.",
    )
    parser.add_argument("--version", action="version", version=f"pinuam {__version__}")
    parser.add_argument(
        "-v",
        "--verbose",
        action="count",
        default=0,
        help="report what happens on stderr: -v INFO, -vv DEBUG (default: warnings only)",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"pinuam.commands.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"pinuam.commands.{name}":
                continue  # command not built yet
            raise
        module.register(sub)
    for command in sub.choices.values():  # -v after the subcommand too
        command.add_argument(
            "-v",
            "--verbose",
            action="count",
            default=argparse.SUPPRESS,
            help="report what happens on stderr: -v INFO, -vv DEBUG",
        )
    return parser


class _TqdmHandler(logging.Handler):
    """A logging handler that writes through ``tqdm.write`` (keeps progress bars intact)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            from tqdm import tqdm

            tqdm.write(self.format(record), file=sys.stderr)
        except Exception:  # noqa: BLE001 - logging must never raise
            self.handleError(record)


def configure_logging(verbosity: int) -> logging.Handler:
    """Send the ``pinuam`` logger to stderr at WARNING (0), INFO (1) or DEBUG (2+).

    Returns:
        The handler added (remove it with ``logging.getLogger("pinuam").removeHandler``).
    """
    level = logging.WARNING if verbosity <= 0 else logging.INFO if verbosity == 1 else logging.DEBUG
    handler = _TqdmHandler()
    handler.setFormatter(logging.Formatter("pinuam: %(levelname)s: %(message)s"))
    logger = logging.getLogger("pinuam")
    logger.addHandler(handler)
    logger.setLevel(level)
    logger.propagate = False
    return handler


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


def _asks_version(argv: list[str]) -> bool:
    """Whether ``argv`` is ``--version`` before any subcommand (``pinuam -v --version``).

    Answered before :func:`build_parser`, which imports every subcommand (and with them
    Pinocchio): ``pinuam --version`` then imports nothing but this module. Abbreviations
    argparse accepts (``--vers``) count; an argument after the subcommand does not.
    """
    for token in argv:
        if not token.startswith("-") or token == "--":
            return False  # the subcommand (or the end of the options) comes first
        if len(token) > len("--ver") and "--version".startswith(token):
            return True
    return False


def main(argv: list[str] | None = None) -> int:
    """Run the ``pinuam`` command on ``argv`` (default ``sys.argv[1:]``); the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if _asks_version(argv):
        print(f"pinuam {__version__}")
        return 0
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    logger = logging.getLogger("pinuam")
    saved = (logger.level, logger.propagate)
    log_handler = configure_logging(getattr(args, "verbose", 0))
    previous: dict[signal.Signals, Any] = {}
    if threading.current_thread() is threading.main_thread():
        for s in (signal.SIGTERM, signal.SIGHUP):
            previous[s] = signal.signal(s, _raise_terminated)
    try:
        return _run(args)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        logger.removeHandler(log_handler)
        logger.setLevel(saved[0])
        logger.propagate = saved[1]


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
