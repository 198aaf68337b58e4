"""Running many independent simulations: in-process, on local worker processes, or on Dask.

The workspace scan (:mod:`pinuam.workspace`) and the parameter sweep
(:mod:`pinuam.sweep`) both reduce to "apply one module-level function to a
list of small picklable payloads". :func:`run_tasks` does that on one of three
executors and yields ``(index, result)`` pairs as tasks finish:

* ``"serial"``: in this process, in order;
* ``"process"`` (the default for more than one task): a
  :class:`concurrent.futures.ProcessPoolExecutor` over ``workers`` local
  processes (default: all cores), started with ``forkserver`` where available
  (``spawn`` elsewhere) so that it is safe next to threads;
* ``"dask"``: an existing Dask distributed cluster, by scheduler address
  (``tcp://HOST:PORT``) or by a ``distributed.Client``. Dask is imported only
  on this path (``pip install "pinuam[dask]"``); pinuam must be importable on
  the workers.

Local workers never run the caller's ``__main__``: multiprocessing's ``spawn`` and
``forkserver`` children normally re-run the parent's script (the preparation data's
``init_main_from_path``) so that functions defined there can be unpickled; pinuam's
task functions live in pinuam, so the pool's processes are launched without it (see
:func:`worker_context`). A scan started from a script therefore needs no
``if __name__ == "__main__":`` guard and does not repeat the script's top-level work
in every worker. (A task function defined in ``__main__`` still gets the standard
behaviour: the workers need the script to find it.)

Local workers die with the process that started them: each holds the read end of a
pipe (a *lifeline*) whose write end only that process holds; when it dies, even by
``SIGKILL``, the pipe reads end-of-file and the worker exits at once; on Linux the
workers also get ``PR_SET_PDEATHSIG`` for their direct parent. With no worker left,
multiprocessing's forkserver and resource tracker end by themselves.

A Dask scheduler that is lost (killed, unreachable) or silent (stopped, or a port
that accepts connections and never answers) ends the run with a one-line
:class:`SchedulerError` within :data:`DASK_TIMEOUT_S`: the client's connection is
bounded, and while no task finishes the scheduler is asked for its identity every
half timeout.

A :class:`~pinuam.UAM` does not pickle, so payloads carry its
:meth:`pinuam.UAM.spec` and workers rebuild the model with :func:`cached_uam`, once
per worker process and thread; a Pinocchio model edited after building (which the
spec does not describe) travels along and replaces the rebuilt one. Every executor
runs the same function on the same payloads, so the results are bit-for-bit identical.

:class:`ProgressBar` is the progress display every long command draws on stderr
(a ``tqdm`` bar; silent when stderr is not a terminal unless forced). The
executor chosen and its worker count are logged at INFO level on the
``pinuam.executors`` logger (``pinuam -v``).
"""

from __future__ import annotations

import hashlib
import logging
import multiprocessing
import multiprocessing.context as mp_context
import os
import signal
import sys
import threading
import time
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, CancelledError, ProcessPoolExecutor, wait
from typing import TYPE_CHECKING, Any, TextIO, TypeVar

from tqdm import tqdm

from .enums import ExecutorKind, parse_enum
from .errors import ParameterError, PinuamError

if TYPE_CHECKING:
    import pinocchio as pin

    from .model import UAM, ModelSpec

__all__ = [
    "DASK_TIMEOUT_S",
    "EXECUTORS",
    "SchedulerError",
    "UAM_CACHE_SIZE",
    "ExecutorKind",
    "ProgressBar",
    "batch_size",
    "batches",
    "cached_uam",
    "check_scheduler_address",
    "choose_executor",
    "model_key",
    "parse_executor",
    "resolve_workers",
    "rows_by_batch",
    "run_tasks",
    "spec_key",
    "worker_context",
]

#: Executor names accepted by :func:`run_tasks` (``"auto"`` picks one).
EXECUTORS: tuple[str, ...] = ExecutorKind.values()

#: Rebuilt UAMs kept per worker process and thread.
UAM_CACHE_SIZE = 8

_local = threading.local()
_log = logging.getLogger(__name__)


T = TypeVar("T")
R = TypeVar("R")

#: Largest batch of runs one task advances in lockstep.
MAX_BATCH = 64

#: Longest wait for a Dask scheduler's answer [s] (connection, liveness probe, results).
DASK_TIMEOUT_S = 10.0


class SchedulerError(PinuamError):
    """The Dask scheduler was lost or stopped answering during a run."""


# ---------------------------------------------------------------------- batches of runs
def batch_size(n_items: int, workers: int) -> int:
    """Runs per task: about four tasks per worker (load balance), 1 to :data:`MAX_BATCH`."""
    return max(1, min(MAX_BATCH, -(-n_items // (4 * max(1, workers)))))


def batches(items: Sequence[T], workers: int) -> list[list[T]]:
    """``items`` cut into the tasks of :func:`batch_size` (in order)."""
    size = batch_size(len(items), workers)
    return [list(items[i : i + size]) for i in range(0, len(items), size)]


def rows_by_batch(
    items: Sequence[T],
    run: Callable[[Sequence[T]], list[R]],
    on_error: Callable[[T, Exception], R],
) -> list[R]:
    """``run(items)`` (one lockstep batch), or, if that raises, item by item.

    A batch that fails is run again one item at a time, so that a bad run becomes one
    ``on_error(item, exc)`` row, not a lost batch (the workspace scan and the sweep).
    """
    try:
        return run(items)
    except Exception:
        rows = []
        for item in items:
            try:
                rows.extend(run([item]))
            except Exception as exc:  # a failed run is data, not a lost scan
                rows.append(on_error(item, exc))
        return rows


# ---------------------------------------------------------------------- worker side
def spec_key(spec: ModelSpec) -> str:
    """A stable digest of a :class:`~pinuam.model.ModelSpec` (the cache key)."""
    return spec.key()


def cached_uam(spec: ModelSpec, model: pin.Model | None = None) -> UAM:
    """The :class:`~pinuam.UAM` of ``spec``, rebuilt at most once per process and thread.

    A UAM holds one Pinocchio ``data`` that is not thread-safe; Dask workers run
    tasks on several threads, so the cache is per thread (a process-pool worker
    has one thread, hence one cache per process).

    Args:
        spec: The model's :class:`~pinuam.model.ModelSpec` (:meth:`pinuam.UAM.spec`).
        model: A Pinocchio model that replaces the one ``spec`` builds (a model edited
            after building, e.g. its inertias: the spec alone would lose the edit).
    """
    cache: OrderedDict[str, UAM] | None = getattr(_local, "uams", None)
    if cache is None:
        cache = _local.uams = OrderedDict()
    key = spec_key(spec) if model is None else f"{spec_key(spec)}:{model_key(model)}"
    uam = cache.get(key)
    if uam is None:
        uam = spec.build() if model is None else _with_model(spec.build(), model)
        cache[key] = uam
        while len(cache) > UAM_CACHE_SIZE:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return uam


def model_key(model: pin.Model) -> str:
    """A stable digest of a Pinocchio model's content (its serialised text)."""
    return hashlib.sha256(model.saveToString().encode()).hexdigest()[:16]


def _with_model(base: UAM, model: pin.Model) -> UAM:
    """``base`` (built from its spec) with its Pinocchio model replaced by ``model``."""
    return type(base)(
        model,
        base.urdf_text,
        base.ee_frame,
        name=base.name,
        params=base.params,
        planar=base.is_planar,
        package_dirs=base.package_dirs,
        source=base.source,
    )


def _init_process_worker(lifeline: Any = None) -> None:
    """Process-pool initializer: Ctrl-C is left to the parent; the worker dies with it.

    Args:
        lifeline: The read end of the parent's lifeline pipe (a
            ``multiprocessing.connection.Connection``); ``None`` for none.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _set_parent_death_signal()
    if lifeline is not None:
        threading.Thread(
            target=_exit_with_parent, args=(lifeline,), name="pinuam-lifeline", daemon=True
        ).start()


def _exit_with_parent(lifeline: Any) -> None:
    """Block on the lifeline; when the parent's end closes (it died), end this worker now."""
    try:
        while True:
            lifeline.recv_bytes()  # the parent never writes: this returns only at EOF
    except (EOFError, OSError):
        pass
    os._exit(1)


def _set_parent_death_signal() -> None:
    """Linux: ask the kernel for ``SIGKILL`` when this process's parent dies (no-op elsewhere)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # no libc prctl: the lifeline still ends the worker
        pass


#: ``prctl`` option of ``<linux/prctl.h>``: the signal sent at the parent's death.
_PR_SET_PDEATHSIG = 1


# ---------------------------------------------------------------------- parent side
def resolve_workers(workers: int | None) -> int:
    """Number of worker processes: ``workers``, or all cores when ``None``.

    Raises:
        ParameterError: ``workers`` is not a positive integer.
    """
    if workers is None:
        return max(1, os.cpu_count() or 1)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ParameterError(f"workers must be a positive integer, got {workers!r}")
    return workers


def parse_executor(executor: str | ExecutorKind) -> ExecutorKind:
    """``executor`` as an :class:`~pinuam.enums.ExecutorKind` (the one place names are checked).

    Raises:
        ParameterError: not one of ``"auto"``, ``"serial"``, ``"process"``, ``"dask"``.
    """
    return parse_enum(ExecutorKind, executor, "executor", ParameterError)


def choose_executor(
    executor: str | ExecutorKind = ExecutorKind.AUTO,
    *,
    workers: int | None = None,
    scheduler: Any = None,
    n_tasks: int = 2,
) -> tuple[ExecutorKind, int]:
    """Resolve ``executor`` to ``(SERIAL | PROCESS | DASK, workers)``.

    ``"auto"``: Dask when a ``scheduler`` is given, else local processes on
    ``workers`` cores, or in-process when one worker (or one task) suffices.

    Raises:
        ParameterError: unknown executor, bad ``workers``, ``"dask"`` without a scheduler,
            or a scheduler given with a local executor.
    """
    kind = parse_executor(executor)
    n = resolve_workers(workers)
    if scheduler is not None:
        if kind not in (ExecutorKind.AUTO, ExecutorKind.DASK):
            raise ParameterError(f"a Dask scheduler was given but executor={kind.value!r}")
        if isinstance(scheduler, str):
            check_scheduler_address(scheduler)
        return ExecutorKind.DASK, n
    if kind is ExecutorKind.DASK:
        raise ParameterError("executor='dask' needs a scheduler address (tcp://HOST:PORT)")
    if kind is ExecutorKind.AUTO:
        kind = ExecutorKind.SERIAL if n == 1 or n_tasks <= 1 else ExecutorKind.PROCESS
    if kind is ExecutorKind.PROCESS:
        n = max(1, min(n, n_tasks))
    return kind, (1 if kind is ExecutorKind.SERIAL else n)


def check_scheduler_address(address: str) -> str:
    """Validate a Dask scheduler address such as ``tcp://127.0.0.1:8786``.

    Raises:
        ParameterError: not ``PROTOCOL://HOST:PORT`` (or ``HOST:PORT``).
    """
    text = str(address).strip()
    rest = text.split("://", 1)[1] if "://" in text else text
    host, _, port = rest.rpartition(":")
    if not host or not port.isdigit() or not 0 < int(port) < 65536:
        raise ParameterError(f"bad Dask scheduler address {address!r}; expected tcp://HOST:PORT")
    return text


def _start_method() -> str:
    """``"forkserver"`` where available, else ``"spawn"``."""
    methods = multiprocessing.get_all_start_methods()
    return "forkserver" if "forkserver" in methods else "spawn"


_launch = threading.local()
_patch_lock = threading.Lock()


def _preparation_data_patched() -> None:
    """Wrap ``multiprocessing.spawn.get_preparation_data`` once (idempotent).

    The wrapper is the original function, except in a thread that is launching a
    process of :func:`worker_context` (``_launch.clean``): there it leaves out the
    ``init_main_from_path`` / ``init_main_from_name`` entries, so that the child does
    not import the parent's ``__main__``.
    """
    from multiprocessing import spawn

    with _patch_lock:
        if getattr(spawn.get_preparation_data, "_pinuam", False):
            return
        original = spawn.get_preparation_data

        def get_preparation_data(name: str) -> dict[str, Any]:
            data: dict[str, Any] = original(name)
            if getattr(_launch, "clean", False):
                data.pop("init_main_from_path", None)
                data.pop("init_main_from_name", None)
            return data

        get_preparation_data._pinuam = True  # type: ignore[attr-defined]
        spawn.get_preparation_data = get_preparation_data


def worker_context(method: str | None = None) -> multiprocessing.context.BaseContext:
    """A multiprocessing context whose processes do not import the parent's ``__main__``.

    ``spawn`` and ``forkserver`` children re-run the parent's main script (or module)
    before they unpickle their task, because the task might be a function defined
    there. pinuam's task functions are not, so the processes of this context are
    launched without that step: a script that runs a scan needs no
    ``if __name__ == "__main__":`` guard, and its top-level code runs once, in the
    parent. ``fork`` copies the parent instead and is returned unchanged.

    Args:
        method: ``"forkserver"``, ``"spawn"`` or ``"fork"`` (default: forkserver where
            available, else spawn).

    Raises:
        ParameterError: an unknown start method.
    """
    method = method or _start_method()
    if method not in multiprocessing.get_all_start_methods():
        allowed = ", ".join(multiprocessing.get_all_start_methods())
        raise ParameterError(f"unknown start method {method!r}; expected one of {allowed}")
    if method == "fork":
        return multiprocessing.get_context(method)
    _preparation_data_patched()
    return _CleanForkServerContext() if method == "forkserver" else _CleanSpawnContext()


def _launch_clean(process_cls: Any, process_obj: Any) -> Any:
    """``process_cls._Popen(process_obj)`` with the parent's ``__main__`` left out."""
    _launch.clean = True
    try:
        return process_cls._Popen(process_obj)
    finally:
        _launch.clean = False


class _CleanSpawnProcess(mp_context.SpawnProcess):
    """A spawned process that does not import the parent's ``__main__``."""

    @staticmethod
    def _Popen(process_obj: Any) -> Any:
        return _launch_clean(mp_context.SpawnProcess, process_obj)


class _CleanSpawnContext(mp_context.SpawnContext):
    """The ``spawn`` context of :func:`worker_context`."""

    Process = _CleanSpawnProcess


if sys.platform != "win32":

    class _CleanForkServerProcess(mp_context.ForkServerProcess):
        """A forkserver process that does not import the parent's ``__main__``."""

        @staticmethod
        def _Popen(process_obj: Any) -> Any:
            return _launch_clean(mp_context.ForkServerProcess, process_obj)

    class _CleanForkServerContext(mp_context.ForkServerContext):
        """The ``forkserver`` context of :func:`worker_context`."""

        Process = _CleanForkServerProcess


def run_tasks(
    fn: Callable[[Any], Any],
    payloads: Sequence[Any],
    *,
    executor: str | ExecutorKind = ExecutorKind.AUTO,
    workers: int | None = None,
    scheduler: Any = None,
    start_method: str | None = None,
) -> Iterator[tuple[int, Any]]:
    """Apply ``fn`` to every payload; yield ``(index, result)`` as tasks finish.

    Args:
        fn: A module-level (picklable) function of one payload. It should catch
            its own failures and return them as data: an exception it raises ends
            the run (pending tasks are cancelled) and propagates.
        payloads: Picklable task inputs.
        executor: ``"auto"``, ``"serial"``, ``"process"`` or ``"dask"`` (see
            :func:`choose_executor`).
        workers: Local worker processes (default: all cores).
        scheduler: Dask scheduler address ``tcp://HOST:PORT`` or a
            ``distributed.Client``; selects the Dask executor.
        start_method: Multiprocessing start method of the process pool (default
            ``forkserver`` where available, else ``spawn``).

    Raises:
        ParameterError: bad executor options.
        PinuamError: Dask not installed or the scheduler unreachable.
        SchedulerError: the Dask scheduler was lost or fell silent during the run
            (raised within :data:`DASK_TIMEOUT_S`).
    """
    payloads = list(payloads)
    kind, n = choose_executor(executor, workers=workers, scheduler=scheduler, n_tasks=len(payloads))
    where = f"the Dask cluster {scheduler}" if kind is ExecutorKind.DASK else f"{n} worker(s)"
    _log.info("running %d task(s) on the %s executor, %s", len(payloads), kind.value, where)
    if kind is ExecutorKind.SERIAL:
        return _serial(fn, payloads)
    if kind is ExecutorKind.PROCESS:
        return _process(fn, payloads, n, start_method or _start_method())
    return _dask(fn, payloads, scheduler)


def _serial(fn: Callable[[Any], Any], payloads: list[Any]) -> Iterator[tuple[int, Any]]:
    """Run the tasks in this process, in order."""
    for i, p in enumerate(payloads):
        yield i, fn(p)


def _process(
    fn: Callable[[Any], Any], payloads: list[Any], n: int, method: str
) -> Iterator[tuple[int, Any]]:
    """Run the tasks on ``n`` local worker processes started with ``method``.

    The workers hold the read end of a lifeline pipe whose write end only this
    process holds: they exit as soon as it dies (see :func:`_exit_with_parent`).
    """
    if getattr(fn, "__module__", None) == "__main__":  # the workers need the script
        ctx = multiprocessing.get_context(method)
    else:
        ctx = worker_context(method)
    if method == "forkserver":
        # the server imports pinuam (and Pinocchio) once; forked workers start warm
        ctx.set_forkserver_preload(["pinuam.sim"])
    lifeline, keep = ctx.Pipe(duplex=False)
    pool = ProcessPoolExecutor(
        max_workers=n, mp_context=ctx, initializer=_init_process_worker, initargs=(lifeline,)
    )
    finished = False
    try:
        index = {pool.submit(fn, p): i for i, p in enumerate(payloads)}
        pending = set(index)
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=index.__getitem__):
                yield index[fut], fut.result()
        finished = True
    finally:
        if not finished:  # interrupted, failed or abandoned: don't wait for running tasks
            _terminate_workers(pool)
        pool.shutdown(wait=True, cancel_futures=True)
        lifeline.close()
        keep.close()


def _terminate_workers(pool: ProcessPoolExecutor) -> None:
    """Terminate a pool's worker processes (no orphan may outlive an interrupted run)."""
    terminate = getattr(pool, "terminate_workers", None)  # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    for proc in list((getattr(pool, "_processes", None) or {}).values()):
        if proc.is_alive():
            proc.terminate()


def _dask(
    fn: Callable[[Any], Any], payloads: list[Any], scheduler: Any
) -> Iterator[tuple[int, Any]]:
    """Run the tasks on a Dask cluster (an address, or a ``distributed.Client``).

    Raises:
        PinuamError: Dask missing, or no scheduler answers at the address.
        SchedulerError: the scheduler was lost or fell silent during the run.
    """
    try:
        import distributed
    except ImportError:
        raise PinuamError('a Dask scheduler needs Dask: pip install "pinuam[dask]"') from None
    own = isinstance(scheduler, str)
    if own:  # our client's log lines (a lost scheduler's tracebacks): SchedulerError says it
        _quiet_distributed(True)
    client = _dask_connect(distributed, scheduler) if own else scheduler
    address = scheduler if own else getattr(client.scheduler, "address", "?")
    futures: list[Any] = []
    healthy = True
    try:
        futures = client.map(fn, payloads, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        finished = distributed.as_completed(futures, loop=client.loop)
        remaining = len(futures)
        while remaining:
            done = _dask_wait(client, finished, address)
            remaining -= len(done)
            for fut in sorted(done, key=lambda f: index[f.key]):
                yield index[fut.key], _dask_result(fut, address)
    except SchedulerError:
        healthy = False
        raise
    finally:
        _dask_release(client, futures, own, healthy)


def _dask_connect(distributed: Any, address: str) -> Any:
    """A ``distributed.Client`` of ``address``, connected within :data:`DASK_TIMEOUT_S`.

    The client's own ``timeout`` does not bound a scheduler that accepts the connection
    and never answers; the start is bounded here as a whole.

    Raises:
        PinuamError: no scheduler answered in time.
    """

    class BoundedClient(distributed.Client):
        def start(self, **kwargs: Any) -> None:
            if not self.asynchronous:
                kwargs.setdefault("callback_timeout", DASK_TIMEOUT_S)
            super().start(**kwargs)

    try:
        return BoundedClient(address, timeout=f"{DASK_TIMEOUT_S}s", set_as_default=False)
    except (OSError, TimeoutError) as exc:
        reason = f"no answer within {DASK_TIMEOUT_S:g} s" if isinstance(exc, TimeoutError) else exc
        raise PinuamError(f"cannot connect to the Dask scheduler at {address}: {reason}") from None


def _dask_wait(client: Any, finished: Any, address: str) -> list[Any]:
    """The next futures ``finished`` (an ``as_completed``) yields; probes a silent scheduler.

    While no task finishes, the scheduler is asked for its identity every half
    :data:`DASK_TIMEOUT_S`, with half of it to answer.

    Raises:
        SchedulerError: the scheduler did not answer in time, or the client lost it.
    """
    half = DASK_TIMEOUT_S / 2
    idle_since = time.monotonic()
    while True:
        done = finished.next_batch(block=False)
        if done:
            return list(done)
        if time.monotonic() - idle_since < half:
            time.sleep(_POLL_S)
            continue
        if client.status not in ("running", "connecting"):
            raise SchedulerError(f"lost the Dask scheduler at {address} (client {client.status})")
        try:
            client.sync(client.scheduler.identity, callback_timeout=half)
        except TimeoutError:
            raise SchedulerError(
                f"the Dask scheduler at {address} stopped answering (no reply in {half:g} s)"
            ) from None
        except OSError as exc:
            why = " ".join(str(exc).split())
            raise SchedulerError(f"lost the Dask scheduler at {address}: {why}") from None
        idle_since = time.monotonic()


#: How often :func:`_dask_wait` looks for finished futures [s].
_POLL_S = 0.05


def _dask_result(fut: Any, address: str) -> Any:
    """The result of a finished Dask future; a task's own exception propagates.

    Raises:
        SchedulerError: the future was cancelled or lost (the scheduler went away), or its
            result did not arrive within :data:`DASK_TIMEOUT_S`.
    """
    if fut.status == "error":
        return fut.result()  # raises the task's exception, as the process pool does
    if fut.status != "finished":
        raise SchedulerError(f"lost the Dask scheduler at {address} (a task was {fut.status})")
    try:
        return fut.result(timeout=DASK_TIMEOUT_S)
    except TimeoutError:
        raise SchedulerError(
            f"the Dask scheduler at {address} stopped answering (no result in {DASK_TIMEOUT_S:g} s)"
        ) from None
    except (OSError, CancelledError) as exc:  # distributed's cancellation subclasses it
        why = " ".join(str(exc).split())  # distributed's text spans lines
        raise SchedulerError(f"lost the Dask scheduler at {address}: {why}") from None


def _dask_release(client: Any, futures: list[Any], own: bool, healthy: bool) -> None:
    """Cancel the run's futures and close an own client, never waiting past the timeout.

    With a lost or silent scheduler (``healthy`` false) nothing is asked of it: the
    futures are released and an own client closed with a bounded wait.
    """
    unfinished = [f for f in futures if not f.done()]
    if unfinished and healthy and client.status == "running":
        try:
            client.sync(client._cancel, unfinished, callback_timeout=DASK_TIMEOUT_S)
        except Exception:  # cancelling is a courtesy; the scheduler may be gone
            _log.debug("could not cancel the Dask futures", exc_info=True)
    for fut in futures:
        fut.release()
    if own:
        _close_client(client, healthy)


def _close_client(client: Any, healthy: bool) -> None:
    """Close an own Dask client within :data:`DASK_TIMEOUT_S`, whatever the scheduler does.

    After a lost scheduler (not ``healthy``) Dask's log handlers stay quiet: the client
    logs its failed reconnection as a traceback, asynchronously, even after the close.
    """
    try:
        client.close(timeout=DASK_TIMEOUT_S / 2)
    except Exception:
        _log.debug("the Dask client did not close cleanly", exc_info=True)
    if healthy:
        _quiet_distributed(False)


class _DropRecords(logging.Filter):
    """A log filter that lets nothing through."""

    def filter(self, record: logging.LogRecord) -> bool:  # noqa: ARG002
        return False


_DROP = _DropRecords()


def _quiet_distributed(quiet: bool) -> None:
    """Mute (or unmute) the log handlers of Dask's ``distributed`` loggers.

    A scheduler that dies makes the client log tracebacks on stderr (``distributed``
    installs its own handlers); with an own client, the one-line :class:`SchedulerError`
    is what the user gets instead.
    """
    names = [n for n in logging.root.manager.loggerDict if n.split(".")[0] == "distributed"]
    for name in names:
        for handler in logging.getLogger(name).handlers:
            if quiet:
                handler.addFilter(_DROP)
            else:
                handler.removeFilter(_DROP)


# ---------------------------------------------------------------------- progress
class ProgressBar:
    """The progress display of the long commands: a ``tqdm`` bar on stderr.

    ``label [####......] 360/720 [00:12<00:12, 30.0 it/s]`` redrawn in place. It is
    silent when ``stream`` is not a terminal (a log file, a pipe, CI) unless
    ``enabled=True`` (``--progress``); ``enabled=False`` (``--quiet``) always silences it.

    Args:
        total: Number of tasks.
        label: Text before the bar.
        stream: Where to draw (default ``sys.stderr``).
        enabled: ``None``: only on a terminal; ``True``: always; ``False``: never.
        unit: What a task is called (``"ray"``, ``"run"``).
    """

    def __init__(
        self,
        total: int,
        label: str = "",
        stream: TextIO | None = None,
        enabled: bool | None = None,
        unit: str = "it",
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        if enabled is None:
            enabled = bool(getattr(self.stream, "isatty", lambda: False)())
        self.enabled = enabled
        self.total = max(0, int(total))
        self.done = 0
        self._bar: tqdm[Any] | None = None
        if enabled:
            self._bar = tqdm(
                total=self.total,
                desc=label or None,
                file=self.stream,
                unit=unit,
                dynamic_ncols=True,
                leave=True,
                mininterval=0.1,
            )

    def __call__(self, done: int, total: int | None = None, note: str | None = None) -> None:
        """Report ``done`` finished tasks (the signature of the ``progress`` callbacks).

        Args:
            done: Tasks finished so far (resumed ones included).
            total: A new total, if it changed.
            note: Text shown after the bar (e.g. the task just finished).
        """
        if total is not None:
            self.total = max(0, int(total))
        self.done = done
        if self._bar is None:
            return
        if total is not None and self._bar.total != self.total:
            self._bar.total = self.total
        if note is not None:
            self._bar.set_postfix_str(note, refresh=False)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        """Finish the bar (its last state stays on the terminal)."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None

    def __enter__(self) -> ProgressBar:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
