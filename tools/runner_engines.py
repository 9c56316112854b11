"""Where the experiment runner's trials run: ``local`` (a process pool) or ``ray``.

An engine takes a trial function and ``(key, trial)`` pairs and yields ``(key, record, run)``
as each trial finishes, in any order; the function must be importable by name (a module-level
function: the pool forks, Ray pickles it by reference), and the runner asks nothing else of it.
Closing the generator (or an exception in it, such as the KeyboardInterrupt of Ctrl-C or
SIGTERM) ends every trial under way at once and every process the engine started:

- ``local`` terminates its pool (workers ignore SIGINT, so only the parent acts on Ctrl-C, and
  get SIGTERM from the kernel if the parent dies without doing so);
- ``ray`` cancels its tasks (``force=True`` kills the workers running them), then shuts down the
  local Ray it started; a cluster it joined (``--address``) is only disconnected from, never
  stopped, and a Ray session this process already had is left as it was.

``ray`` is imported only when that engine is chosen; it comes with ``pip install "graspio[ray]"``.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import importlib
import multiprocessing
import os
import signal
import sys
import time
from collections.abc import Callable, Generator, Iterator, Sequence
from contextlib import contextmanager
from typing import Any

PR_SET_PDEATHSIG = 1
ENGINES = ("local", "ray")
RAY_MISSING = 'the ray engine needs Ray: pip install "graspio[ray]"'
WAIT_SLICE_S = 0.2
"""How long one ``ray.wait`` may block: the bound on noticing Ctrl-C or SIGTERM while waiting."""

TrialFn = Callable[[Any], dict[str, Any]]
Done = tuple[str, dict[str, Any], dict[str, Any]]
"""(trial key, the trial's record, how this run made it: pid, wall start, wall seconds)."""


class EngineUnavailableError(RuntimeError):
    """The chosen engine cannot run here (Ray not installed); the message says how to fix it."""


def timed_call(fn: TrialFn, key: str, trial: Any) -> Done:
    """Run one trial in a worker; the run facts go beside the record, never into it."""
    started_unix = time.time()
    started = time.perf_counter()
    record = fn(trial)
    run = {
        "pid": os.getpid(),
        "started_unix": round(started_unix, 6),
        "wall_s": round(time.perf_counter() - started, 6),
    }
    return key, record, run


def _timed_pair(job: tuple[TrialFn, str, Any]) -> Done:
    return timed_call(*job)


def _worker_init() -> None:
    """In each pool worker: Ctrl-C at the terminal reaches the whole process group, but only the
    parent acts on it (it terminates the pool), so workers ignore SIGINT and print no
    traceback; SIGTERM (the parent's terminate) kills them at once; and a worker whose parent
    dies without terminating it (SIGKILL) is sent SIGTERM by the kernel (Linux)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        libc = ctypes.CDLL(ctypes.util.find_library("c"), use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)


class LocalEngine:
    """Trials in ``workers`` forked processes (in this process when 1)."""

    name = "local"

    def __init__(self, workers: int = 1) -> None:
        self.workers = workers

    def describe(self) -> str:
        return f"local engine, {self.workers} worker(s)"

    def results(self, fn: TrialFn, items: Sequence[tuple[str, Any]]) -> Generator[Done, None, None]:
        if self.workers <= 1:
            for key, trial in items:
                yield timed_call(fn, key, trial)
            return
        # fork: the parent holds no pybullet connection and runs no other thread (tqdm's
        # monitor is off), and unlike spawn it leaves no resource-tracker process behind.
        # multiprocessing.Pool, not ProcessPoolExecutor: its terminate() ends the workers at
        # once on an interrupt, where the executor would wait for the trials under way.
        context = multiprocessing.get_context("fork")
        pool = context.Pool(min(self.workers, len(items)) or 1, initializer=_worker_init)
        try:
            jobs = [(fn, key, trial) for key, trial in items]
            yield from pool.imap_unordered(_timed_pair, jobs, chunksize=1)
            pool.close()
        except BaseException:
            pool.terminate()
            raise
        finally:
            pool.join()


def import_ray() -> Any:
    """The ray module, or `EngineUnavailableError` saying how to install it."""
    try:
        return importlib.import_module("ray")
    except ImportError:
        raise EngineUnavailableError(RAY_MISSING) from None


@contextmanager
def _signals_kept() -> Iterator[None]:
    """ray.init may install handlers of its own in the driver; graspio's (SIGTERM raising
    KeyboardInterrupt, so the run ends as a Ctrl-C does) come back after it."""
    kept = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for sig, handler in kept.items():
            if handler is not None:
                signal.signal(sig, handler)


class RayEngine:
    """Trials as Ray tasks: on the cluster at ``address``, or on a local Ray started here with
    ``workers`` CPUs (the machine's when None) and shut down when the run ends."""

    name = "ray"

    def __init__(self, workers: int | None = None, address: str | None = None) -> None:
        self.workers = workers
        self.address = address
        self.startup_s: float | None = None
        """How long ray.init took (start-up of a local Ray, or joining a cluster)."""
        self.shutdown_s: float | None = None

    def describe(self) -> str:
        where = f"cluster {self.address}" if self.address else "a local Ray"
        cpus = "" if self.workers is None else f", {self.workers} worker(s)"
        return f"ray engine on {where}{cpus}"

    def _init(self, ray: Any) -> bool:
        """Start or join Ray; True when this engine owns the session (it must shut it down).
        A Ray this process already runs (a notebook's, a test module's) is joined, not owned."""
        if ray.is_initialized():
            self.startup_s = 0.0
            return False
        started = time.perf_counter()
        with _signals_kept():
            if self.address is not None:
                ray.init(address=self.address, log_to_driver=False, configure_logging=False)
            else:
                # "local": always a Ray of our own, never one found through RAY_ADDRESS.
                ray.init(
                    address="local",
                    num_cpus=self.workers or os.cpu_count() or 1,
                    include_dashboard=False,
                    log_to_driver=False,
                    configure_logging=False,
                )
        self.startup_s = time.perf_counter() - started
        return True

    def _in_flight(self, ray: Any) -> int:
        """Tasks kept submitted: twice the CPUs, so every CPU has the next trial queued, while
        what a cancel has to undo stays small."""
        cpus = self.workers or int(ray.cluster_resources().get("CPU", 1))
        return max(1, 2 * cpus)

    def results(self, fn: TrialFn, items: Sequence[tuple[str, Any]]) -> Generator[Done, None, None]:
        ray = import_ray()
        pending: dict[Any, str] = {}
        todo = iter(items)
        owned = not ray.is_initialized()
        try:
            # Inside the try: a Ctrl-C while Ray starts still shuts down what it started.
            owned = self._init(ray)
            remote = ray.remote(num_cpus=1, max_retries=0)(timed_call)
            limit = self._in_flight(ray)
            while True:
                for key, trial in todo:
                    pending[remote.remote(fn, key, trial)] = key
                    if len(pending) >= limit:
                        break
                if not pending:
                    break
                ready, _ = ray.wait(list(pending), num_returns=1, timeout=WAIT_SLICE_S)
                for ref in ready:
                    del pending[ref]
                    done: Done = ray.get(ref)
                    yield done
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
            if owned:
                started = time.perf_counter()
                # A local Ray of our own is stopped with its processes; from a cluster joined
                # by address the driver only disconnects, and it stays up.
                ray.shutdown()
                self.shutdown_s = time.perf_counter() - started


Engine = LocalEngine | RayEngine


def make_engine(name: str, *, workers: int | None, address: str | None) -> Engine:
    """The engine named on the command line; ``workers`` None means the engine's default
    (local: 1; ray: the machine's CPUs, or the cluster's)."""
    if name == "local":
        return LocalEngine(workers or 1)
    if name == "ray":
        return RayEngine(workers, address)
    raise ValueError(f"unknown engine {name!r}; known: {', '.join(ENGINES)}")
