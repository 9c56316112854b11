"""A world stepped in real time beside its devices (daemons: ARCHITECTURE.md "Seams").

`RealtimeStepper.tick` is handed to `PtyGroup(..., tick=...)`: the pty loop calls it on its one
thread before serving the devices, so the world is at the host clock's time whenever a firmware
samples it, and every pybullet call happens on that thread. The world's time is the host clock's
(`time.monotonic` by default), the same clock the devices' `advance_to` receives.

Firmware and physics keep one order, in real time as in lock-step (`tools.lockstep`): a device
handed to `sync` is advanced to each physics step's time before that step, and its host's own
calls (`advance_to`, `receive`) never take it past the world's time. Without this, a loop thread
that was late (a busy machine) stepped the world to now first and then ran several firmware ticks
against the same, unstepped physics: the Robotiq firmware saw its commanded opening run ahead of
jaws that had not been given time to follow and took that lag for a stall on the object, and
its squeeze then drove the fingers into a box that one finger had only just touched, throwing it
off the table (the demo's failures under load).

Code on other threads (the simulated arm driven by a controller) reaches the world only through
`call`, which hands a function to the loop thread and waits for its result. How far the world
fell behind the host clock is kept (`lag`), for reports.
"""

from __future__ import annotations

import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass
from typing import Any, TypeVar

from graspio.emulators.device import ByteDevice
from graspio.emulators.world.engine import World

T = TypeVar("T")

MAX_CATCH_UP_STEPS = 240
"""The most steps the world may be behind: a loop that stalled longer (a debugger, a suspended
process) drops the rest of the backlog and resumes from the present instead of replaying it
while its clients time out."""
MAX_STEPS_PER_TICK = 6
"""Steps taken at most in one tick (25 ms of world time at 240 Hz). A world that fell behind
catches up over several turns of the loop, and the loop serves the ports between them, so a
request is never kept waiting for a whole catch-up."""

CALL_TIMEOUT_S = 5.0


class WorldThreadError(RuntimeError):
    """A call into the world that its loop thread did not run in time (the loop is gone)."""


@dataclass(frozen=True, slots=True)
class WorldLag:
    """How far the world fell behind the host clock while it was stepped in real time."""

    max_behind_s: float
    """The most the world's time was behind the host clock when a tick began (s)."""
    skipped_steps: int
    """Steps dropped (the world's time base moved on without physics) past `MAX_CATCH_UP_STEPS`."""
    ticks: int

    def as_dict(self) -> dict[str, float | int]:
        return {
            "world_max_behind_ms": round(self.max_behind_s * 1000.0, 1),
            "world_skipped_steps": self.skipped_steps,
        }


class WorldTimedDevice:
    """A `ByteDevice` held to the world's time: its host never runs it past the physics it
    reads (see the module docstring). Bytes that arrive while the world is behind are taken at
    the world's time and output falls due by the world's time, so the firmware sees and answers
    them in the same order against the physics as in lock-step."""

    def __init__(self, device: ByteDevice, world: World) -> None:
        self.device = device
        self._world = world

    def _now(self, now_s: float) -> float:
        return min(now_s, self._world.t_s)

    def advance_to(self, now_s: float) -> None:
        self.device.advance_to(self._now(now_s))

    def receive(self, data: bytes, now_s: float) -> None:
        self.device.receive(data, self._now(now_s))

    def read_output(self, now_s: float) -> bytes:
        # Some firmware advances itself to the time it is asked at (the SLCAN adapter, the
        # REMODEL boards): it is asked at the world's time too, so output falls due as the
        # world reaches it (within a step of the host's clock).
        return self.device.read_output(self._now(now_s))

    def next_event_s(self) -> float | None:
        return self.device.next_event_s()

    def __getattr__(self, name: str) -> Any:
        return getattr(self.device, name)  # counters and options of the wrapped firmware


class RealtimeStepper:
    def __init__(self, world: World, clock: Callable[[], float] = time.monotonic) -> None:
        self.world = world
        self.clock = clock
        self.skipped_steps = 0
        self.max_behind_s = 0.0
        self.ticks = 0
        self._synced: list[ByteDevice] = []
        self._hooked = False
        self._calls: queue.SimpleQueue[tuple[Callable[[], Any], Future[Any]]] = queue.SimpleQueue()
        self._thread_id: int | None = None
        self.wake: Callable[[], None] | None = None
        """Set to the loop's wake-up (PtyGroup.wake) so a `call` is served at once."""

    def sync(self, device: ByteDevice) -> WorldTimedDevice:
        """``device`` held to the world's time and advanced before every physics step; serve
        the returned device (call before the loop starts)."""
        if not self._hooked:
            self.world.add_step_hook(self._advance_devices, first=True)
            self._hooked = True
        self._synced.append(device)
        return WorldTimedDevice(device, self.world)

    @property
    def lag(self) -> WorldLag:
        return WorldLag(self.max_behind_s, self.skipped_steps, self.ticks)

    def _advance_devices(self, t_s: float, dt_s: float) -> None:
        for device in self._synced:
            device.advance_to(t_s)

    def tick(self) -> float:
        """Run queued calls, step the world to now; return the seconds until the next step."""
        self._thread_id = threading.get_ident()
        self._run_calls()
        world = self.world
        now = self.clock()
        if self.ticks == 0 and now > world.t_s:
            # The world was built and settled before real time began: start it at the present
            # (its time base moves; nothing is stepped, so nothing jumps).
            world.skip_steps(int((now - world.t_s) / world.dt_s))
        self.ticks += 1
        self.max_behind_s = max(self.max_behind_s, now - world.t_s - world.dt_s)
        behind = int((now - world.t_s) / world.dt_s)
        if behind > MAX_CATCH_UP_STEPS:
            # Drop the backlog: move the world's time base, not its state.
            skip = behind - MAX_CATCH_UP_STEPS
            world.skip_steps(skip)
            self.skipped_steps += skip
        world.advance_to(min(now, world.t_s + (MAX_STEPS_PER_TICK - 0.5) * world.dt_s))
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
