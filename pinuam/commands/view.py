"""``pinuam view``: meshcat stroboscopic view or animation of runs, as a page or served live."""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

from ..control.registry import USES_OBJECTIVE
from ..errors import ControllerError, ParameterError
from ..fileio import check_output_path
from ..result import Result
from ..sim import simulate
from ..trajectories import TRAJECTORIES
from .common import add_robot_arguments, uam_from_args


def add_run_arguments(p) -> None:
    """Where the runs come from: a simulation (robot, trajectory) or saved ``.npz`` files."""
    add_robot_arguments(p)
    p.add_argument(
        "--trajectory",
        default=None,
        help=f"one of {', '.join(TRAJECTORIES)} (default horizontal-line)",
    )
    p.add_argument(
        "--result",
        nargs="+",
        metavar="NPZ",
        help="saved run(s) (pinuam simulate -o) instead of simulating; the robot "
        "comes from the file unless --robot/--urdf is given",
    )
    p.add_argument(
        "--controller",
        default="both",
        help="pseudoinverse | nullspace | both (default both, side by side)",
    )
    p.add_argument(
        "--dt",
        type=float,
        default=None,
        help="time step [s] (default: the robot's, 2e-3 for the paper's arms)",
    )
    p.add_argument(
        "--k0",
        type=float,
        default=None,
        help="null-space weight of the null-space controllers (default 2e3)",
    )
    p.add_argument("--t-max", type=float, default=None, help="simulated-time cap [s]")


def runs_from_args(args):
    """``(uam or None, {label: Result})`` selected by :func:`add_run_arguments`.

    Raises:
        ControllerError: unknown ``--controller``, or no saved run of that controller.
        FileNotFoundError: a ``--result`` file does not exist.
    """
    from ..viz.runs import controller_choice, run_controller

    wanted = controller_choice(args.controller)
    explicit_robot = bool(getattr(args, "robot", None) or getattr(args, "urdf", None))
    if args.result:
        sim = {"--trajectory": args.trajectory, "--dt": args.dt, "--k0": args.k0,
               "--t-max": args.t_max, "--dof": args.dof}  # fmt: skip
        given = [k for k, v in sim.items() if v is not None]
        if given:
            raise ParameterError(f"{', '.join(given)} do not apply with --result (a saved run)")
        runs = {}
        for f in args.result:
            r = Result.load(f)
            if args.controller != "both" and run_controller(r) not in wanted:
                continue
            label = run_controller(r, Path(f).stem)
            if label in runs:
                label = f"{label}-{Path(f).stem}"
            runs[label] = r
        if not runs:
            raise ControllerError(f"none of the --result files was run with {args.controller}")
        return (uam_from_args(args) if explicit_robot else None), runs
    uam = uam_from_args(args)
    runs = {
        c: simulate(
            uam,
            args.trajectory or "horizontal-line",
            c,
            dt=args.dt,
            t_max=args.t_max,
            k0=args.k0 if c in USES_OBJECTIVE else None,
        )
        for c in wanted
    }
    return uam, runs


def register(sub) -> None:
    """Add the ``view`` sub-command to the CLI's sub-parsers ``sub``."""
    p = sub.add_parser(
        "view",
        help="meshcat stroboscopic view / animation (static HTML or a live server)",
        description="Stroboscopic view (default) or animation of runs in meshcat. --html writes "
        "a self-contained page that works offline; --png renders it with headless Chromium; "
        "--open serves it on loopback until Ctrl+C.",
    )
    add_run_arguments(p)
    p.add_argument(
        "--strobe",
        type=int,
        default=None,
        metavar="N",
        help="ghosts per run (default 8; with --animate: ghosts behind the robot, default 0)",
    )
    p.add_argument(
        "--animate", action="store_true", help="animate the runs on their real time base instead"
    )
    p.add_argument("--fps", type=float, default=30.0, help="animation key frames per second")
    p.add_argument("--html", metavar="FILE", help="write a self-contained HTML page")
    p.add_argument(
        "--png",
        metavar="FILE",
        help="render the view to a PNG with headless Chromium (needs chromium on PATH)",
    )
    p.add_argument(
        "--view",
        default="auto",
        choices=("auto", "side", "oblique"),
        help="camera: side view (planar runs), oblique (3D robots); default auto",
    )
    p.add_argument(
        "--open",
        action="store_true",
        help="serve the scene live on 127.0.0.1 and print its URL (Ctrl+C stops)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="S",
        help="with --open: stop serving after S seconds (default: until Ctrl+C)",
    )
    p.set_defaults(func=run)


class _Stop(Exception):
    """SIGTERM/SIGHUP while serving."""


def _raise_stop(signum, frame):  # noqa: ARG001 - signal handler signature
    raise _Stop(signal.Signals(signum).name)


def run(args) -> int:
    """Run ``pinuam view``: write the page and/or serve it live; the exit code."""
    from ..viz import meshcat as mv
    from ..viz.runs import run_robot, run_trajectory

    if args.strobe is not None and args.strobe < 0:
        raise ParameterError(f"--strobe must be >= 0, got {args.strobe}")
    if args.timeout is not None and not args.timeout > 0:
        raise ParameterError(f"--timeout must be positive, got {args.timeout}")
    if args.html is not None:
        check_output_path(args.html, "--html", (".html", ".htm"))
    if args.png is not None:
        check_output_path(args.png, "--png", (".png",))
        if mv.find_chromium() is None:
            raise FileNotFoundError(
                "--png needs chromium on PATH (Debian: apt-get install chromium)"
            )
    uam, runs = runs_from_args(args)

    def draw(vis, aspect: float | None = 4.0 / 3.0):
        layout = mv.Layout(view=args.view, aspect=aspect)
        if args.animate:
            style = mv.AnimationStyle(fps=args.fps, n_ghosts=args.strobe or 0)
            return mv.draw_animation(vis, runs, uam, style, layout)
        n_ghosts = 8 if args.strobe is None else args.strobe
        return mv.draw_strobe(vis, runs, uam, mv.StrobeStyle(n_ghosts=n_ghosts), layout)

    if args.png:
        vis = mv.offline_visualizer()
        png = mv.write_png(vis, draw(vis, aspect=None), args.png)
        print(f"wrote {png} ({png.stat().st_size / 1e3:.0f} kB)", file=sys.stderr)
    html_path = args.html
    if not html_path and not args.open and not args.png:
        first = next(iter(runs.values()))
        kind = "animation" if args.animate else "strobe"
        html_path = f"{kind}_{run_trajectory(first, 'run')}_{run_robot(first, 'uam')}.html"
    if html_path:
        vis = mv.offline_visualizer()
        draw(vis)
        path = mv.write_html(vis.static_html(), html_path)
        size = path.stat().st_size / 1e6
        print(f"wrote {path} ({size:.2f} MB; self-contained, opens offline)", file=sys.stderr)
    if args.open:
        return _serve(draw, args.timeout)
    return 0


def _serve(draw, timeout: float | None) -> int:
    """Serve live until Ctrl+C, SIGTERM/SIGHUP or ``timeout``; always stop the server."""
    from ..viz.meshcat import LiveViewer

    previous = {s: signal.signal(s, _raise_stop) for s in (signal.SIGTERM, signal.SIGHUP)}
    viewer = None
    try:
        viewer = LiveViewer()
        draw(viewer.vis)
        print(viewer.url, flush=True)
        print(
            f"serving meshcat on {viewer.url} (server pid {viewer.pid}); "
            + ("Ctrl+C to stop" if timeout is None else f"for {timeout:g} s"),
            file=sys.stderr,
            flush=True,
        )
        deadline = None if timeout is None else time.monotonic() + timeout
        while viewer.running and (deadline is None or time.monotonic() < deadline):
            time.sleep(0.1)
        if not viewer.running:
            print("the meshcat server exited", file=sys.stderr)
            return 1
    except (KeyboardInterrupt, _Stop):
        pass
    finally:
        if viewer is not None:
            viewer.close()
            print("meshcat server stopped", file=sys.stderr, flush=True)
        for s, h in previous.items():
            signal.signal(s, h)
    return 0
