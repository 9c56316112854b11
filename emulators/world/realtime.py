"""A world stepped in real time beside its devices (daemons: ARCHITECTURE.md "Seams").

`RealtimeStepper.tick` is handed to `PtyGroup(..., tick=...)`: the pty loop calls it on its one
thread before serving the devices, so the world is at the host clock's time whenever a firmware
samples it, and every pybullet call happens on that thread. The world's time is the host clock's
(`time.monotonic` by default), the same clock the devices' `advance_to` receives.

Code on other threads (the simulated arm driven by a controller) reaches the world only through
`call`, which hands a function to the loop thread and waits for its result.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any, TypeVar

from graspio.emulators.world.engine import World

T = TypeVar("T")

MAX_CATCH_UP_STEPS = 240
"""Steps taken at most in one tick: a loop that stalled (a slow machine, a debugger) resumes
from the present instead of replaying a backlog while its clients time out."""

CALL_TIMEOUT_S = 5.0


class WorldThreadError(RuntimeError):
    """A call into the world that its loop thread did not run in time (the loop is gone)."""


class RealtimeStepper:
    def __init__(self, world: World, clock: Callable[[], float] = time.monotonic) -> None:
        self.world = world
        self.clock = clock
        self.skipped_steps = 0
        self._calls: queue.SimpleQueue[tuple[Callable[[], Any], Future[Any]]] = queue.SimpleQueue()
        self._thread_id: int | None = None
        self.wake: Callable[[], None] | None = None
        """Set to the loop's wake-up (PtyGroup.wake) so a `call` is served at once."""

    def tick(self) -> float:
        """Run queued calls, step the world to now; return the seconds until the next step."""
        self._thread_id = threading.get_ident()
        self._run_calls()
        world = self.world
        now = self.clock()
        behind = int((now - world.t_s) / world.dt_s)
        if behind > MAX_CATCH_UP_STEPS:
            # Drop the backlog: move the world's time base, not its state.
            skip = behind - MAX_CATCH_UP_STEPS
            world.skip_steps(skip)
            self.skipped_steps += skip
        world.advance_to(now)
        return max(world.t_s + world.dt_s - self.clock(), 0.0)

    def call(self, fn: Callable[[], T], timeout_s: float = CALL_TIMEOUT_S) -> T:
        """Run ``fn`` on the world's thread (at once when already on it) and return its result."""
        if self._thread_id == threading.get_ident():
            return fn()
        future: Future[T] = Future()
        self._calls.put((fn, future))
        if self.wake is not None:
            self.wake()
        try:
            return future.result(timeout_s)
        except TimeoutError as err:
            raise WorldThreadError("the world's loop did not run the call in time") from err

    def _run_calls(self) -> None:
        while True:
            try:
                fn, future = self._calls.get_nowait()
            except queue.Empty:
                return
            if not future.set_running_or_notify_cancel():
                continue
            try:
                future.set_result(fn())
            except BaseException as err:  # handed to the caller's thread
                future.set_exception(err)
