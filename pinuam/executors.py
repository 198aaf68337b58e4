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

Pinocchio objects don't pickle, so payloads carry :meth:`pinuam.UAM.spec`
dictionaries and workers rebuild the model with :func:`cached_uam`, once per
worker process and thread. Every executor runs the same function on the same
payloads, so the results are bit-for-bit identical.

:class:`ProgressBar` is the progress display every long command draws on stderr
(a ``tqdm`` bar; silent when stderr is not a terminal unless forced). The
executor chosen and its worker count are logged at INFO level on the
``pinuam.executors`` logger (``pinuam -v``).
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import signal
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import TYPE_CHECKING, Any, TextIO, TypeVar

from tqdm import tqdm

from .enums import ExecutorKind, parse_enum
from .errors import ParameterError, PinuamError

if TYPE_CHECKING:
    from .model import UAM, ModelSpec

__all__ = [
    "EXECUTORS",
    "UAM_CACHE_SIZE",
    "ExecutorKind",
    "ProgressBar",
    "batch_size",
    "batches",
    "cached_uam",
    "check_scheduler_address",
    "choose_executor",
    "parse_executor",
    "resolve_workers",
    "rows_by_batch",
    "run_tasks",
    "spec_key",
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


def cached_uam(spec: ModelSpec) -> UAM:
    """The :class:`~pinuam.UAM` of ``spec``, rebuilt at most once per process and thread.

    A UAM holds one Pinocchio ``data`` that is not thread-safe; Dask workers run
    tasks on several threads, so the cache is per thread (a process-pool worker
    has one thread, hence one cache per process).

    Args:
        spec: The model's :class:`~pinuam.model.ModelSpec` (:meth:`pinuam.UAM.spec`).
    """
    cache: OrderedDict[str, UAM] | None = getattr(_local, "uams", None)
    if cache is None:
        cache = _local.uams = OrderedDict()
    key = spec_key(spec)
    uam = cache.get(key)
    if uam is None:
        uam = spec.build()
        cache[key] = uam
        while len(cache) > UAM_CACHE_SIZE:
            cache.popitem(last=False)
    else:
        cache.move_to_end(key)
    return uam


def _init_process_worker() -> None:
    """Process-pool initializer: Ctrl-C is handled by the parent, which cancels the work."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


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
    """Run the tasks on ``n`` local worker processes started with ``method``."""
    ctx = multiprocessing.get_context(method)
    if method == "forkserver":
        # the server imports pinuam (and Pinocchio) once; forked workers start warm
        ctx.set_forkserver_preload(["__main__", "pinuam.sim"])
    pool = ProcessPoolExecutor(max_workers=n, mp_context=ctx, initializer=_init_process_worker)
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
    """Run the tasks on a Dask cluster (an address, or a ``distributed.Client``)."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise PinuamError('a Dask scheduler needs Dask: pip install "pinuam[dask]"') from None
    own = isinstance(scheduler, str)
    if own:
        try:
            client = Client(scheduler, timeout="10s", set_as_default=False)
        except (OSError, TimeoutError) as exc:
            raise PinuamError(
                f"cannot connect to the Dask scheduler at {scheduler}: {exc}"
            ) from None
    else:
        client = scheduler
    futures = []
    try:
        futures = client.map(fn, payloads, pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        for fut, res in as_completed(futures, loop=client.loop, with_results=True):
            yield index[fut.key], res
    finally:
        if futures:
            client.cancel(futures)
        if own:
            client.close()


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
