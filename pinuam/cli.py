"""The ``pinuam`` command: parses arguments, calls the library, prints. No logic of its own.

Each subcommand lives in ``pinuam/commands/<name>.py`` and exposes
``register(subparsers)``, which adds its parser and sets ``func``.

``-v`` / ``-vv`` (before or after the subcommand) set the level of the ``pinuam``
logger to INFO / DEBUG (default WARNING); log records go to stderr as
``pinuam: LEVEL: message`` lines, written through ``tqdm`` so that they don't
break a progress bar. At INFO the command says what it runs (the robot, the
controller, plant, engine and trajectory, how many rays or workers, where its
output goes), which files it wrote and how long it took; the library adds its own
records (the executor and its task count, a resumed scan). DEBUG adds every
argument, the versions of Python, pinuam, Pinocchio and NumPy, whether the
compiled loop is built, and the start-up time.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import os
import signal
import sys
import threading
import time
from types import FrameType
from typing import Any, NoReturn

from . import __version__
from .errors import PinuamError

__all__ = ["COMMANDS", "Terminated", "build_parser", "configure_logging", "main"]

_log = logging.getLogger("pinuam.cli")

#: Arguments that name a file or folder the command writes, with their option.
_OUTPUTS = {"output": "--output", "out": "--out", "figures": "--figures", "plot": "--plot",
            "html": "--html", "png": "--png"}  # fmt: skip

#: Arguments reported as they are (dest: label), when the command has them.
_CHOICES = {"controller": "controller", "plant": "plant", "engine": "engine",
            "trajectory": "trajectory", "rays": "rays", "workers": "workers",
            "scheduler": "scheduler"}  # fmt: skip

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


def _robot(args: argparse.Namespace) -> str | None:
    """The robot the arguments select, in words (``None``: the command takes none)."""
    if getattr(args, "file", None):
        return f"the experiment file {args.file}"
    if getattr(args, "result", None):
        return f"the saved run(s) {args.result}"
    if getattr(args, "urdf", None):
        return f"the URDF {args.urdf} (end effector {args.ee})"
    if getattr(args, "robot", None):
        return f"example-robot-data's {args.robot}"
    if not hasattr(args, "dof"):
        return None
    dof = args.dof if args.dof is not None else getattr(args, "default_dof", 4)
    return f"the generated planar UAM (Table 1) with {dof} arm joint(s)"


def _describe(args: argparse.Namespace) -> list[str]:
    """What the command runs and where its output goes, one INFO line each."""
    lines = [f"{args.command}: pinuam {__version__}"]
    robot = _robot(args)
    if robot:
        lines.append(f"robot: {robot}")
    setup = [f"{label} {getattr(args, k)}" for k, label in _CHOICES.items()
             if getattr(args, k, None) is not None]  # fmt: skip
    if setup:
        lines.append(", ".join(setup))
    for dest, option in _OUTPUTS.items():
        if getattr(args, dest, None):
            lines.append(f"output ({option}): {os.path.abspath(getattr(args, dest))}")
    return lines


def _debug_environment(args: argparse.Namespace, startup_s: float) -> None:
    """DEBUG records: every argument, the versions, the compiled loop, the start-up time."""
    if not _log.isEnabledFor(logging.DEBUG):
        return
    shown = {k: v for k, v in sorted(vars(args).items()) if k != "func"}
    _log.debug("arguments: %s", ", ".join(f"{k}={v!r}" for k, v in shown.items()))
    versions = [f"Python {sys.version.split()[0]}", f"pinuam {__version__}"]
    for name in ("pinocchio", "numpy"):  # only those the command has imported
        mod = sys.modules.get(name)
        if mod is not None:
            versions.append(f"{name} {getattr(mod, '__version__', '?')}")
    _log.debug("versions: %s", ", ".join(versions))
    if getattr(args, "engine", None) is not None:
        from .sim import fast

        why = fast.unavailable_reason()
        _log.debug("compiled loop: %s", "built" if why is None else f"not available ({why})")
    _log.debug("start-up (imports and argument parsing): %.3f s", startup_s)


def _report_outputs(args: argparse.Namespace, status: int, elapsed_s: float) -> None:
    """INFO records after the command: the files it wrote and how long it took."""
    for dest in _OUTPUTS:
        path = getattr(args, dest, None)
        if path and os.path.isfile(path):
            _log.info("wrote %s (%d bytes)", os.path.abspath(path), os.path.getsize(path))
        elif path and os.path.isdir(path):
            _log.info("wrote into %s (%d entries)", os.path.abspath(path), len(os.listdir(path)))
    _log.info("%s: exit status %d after %.2f s", args.command, status, elapsed_s)


def main(argv: list[str] | None = None) -> int:
    """Run the ``pinuam`` command on ``argv`` (default ``sys.argv[1:]``); the exit status."""
    t0 = time.perf_counter()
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
        for line in _describe(args):
            _log.info("%s", line)
        _debug_environment(args, time.perf_counter() - t0)
        t_run = time.perf_counter()
        status = _run(args)
        _report_outputs(args, status, time.perf_counter() - t_run)
        return status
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
        # one line, whatever the message quotes (a library's exception text may span lines)
        print(f"pinuam {args.command}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"pinuam {args.command}: interrupted", file=sys.stderr)
        return 130
    except Terminated as exc:
        print(f"pinuam {args.command}: terminated ({exc})", file=sys.stderr)
        return 128 + exc.signum


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
