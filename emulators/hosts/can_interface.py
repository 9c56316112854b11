"""In-process CAN: ``can.Bus(interface="graspio", channel=NAME)`` reaches an emulated bus, no pty.

`publish_can` puts a `CanDevice` (and, for lock-step runs, the `SteppableClock` it lives on)
under a name; python-can finds `GraspioCanBus` through the ``can.interface`` entry point
``graspio`` in pyproject.toml, so driver code that takes a ``can.BusABC`` runs unchanged on it
(ARCHITECTURE.md "Seams").

Every device call happens on the caller's thread, under the endpoint's lock: ``send`` hands the
frame to ``device.receive(frame, now)`` at once; ``recv`` collects what ``device.read_output``
releases. Every bus open on an endpoint sees every frame the nodes put on the bus, and the frames
the other buses send (as every node on a CAN bus does; a bus sees its own only with
``receive_own_messages=True``). How ``recv(timeout)`` waits depends on the endpoint's clock:

- wall clock (no clock published): ``time.monotonic``; the reader sleeps until the device's next
  event, the deadline or a send from another thread (each sleep at most `MAX_WAIT_S`);
- a `SteppableClock` (a `SimulatedClock`): nothing sleeps; the reader calls
  ``clock.advance_to(min(next event, deadline))``, so a frame is received exactly at its due
  time, and a recv that times out has moved time to its deadline. A recv that could only end by
  itself (``timeout=None``, no event pending) raises `SimulatedDeadlockError` instead of hanging.

The registry and both waits are the in-process endpoint core's
(`graspio.emulators.hosts.endpoints`), the same as the serial scheme's.

Message timestamps are the endpoint's clock at collection (monotonic seconds, or simulated time),
not ``time.time()``. The registry is process-global like the serial one (`inprocess`): unpublish
what you publish, or use `publishing_can`; `published_can` lets a fixture check for leaks.
"""

from __future__ import annotations

import logging
import math
import threading
import weakref
from collections import deque
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import can
from graspio.emulators.can_device import CanDevice
from graspio.emulators.hosts.endpoints import (
    MAX_WALL_WAIT_S,
    EndpointExistsError,
    EndpointRegistry,
    PublishedEndpoint,
    SimulatedDeadlockError,
    SteppableClock,
    UnknownEndpointError,
)
from graspio.protocols.can_frame import CanFrame
from graspio.protocols.errors import GraspioError

__all__ = [
    "INTERFACE",
    "MAX_WAIT_S",
    "CanEndpoint",
    "CanEndpointNotFoundError",
    "CanEndpointUnpublishedError",
    "EndpointExistsError",
    "GraspioCanBus",
    "InProcessCanError",
    "SimulatedDeadlockError",
    "open_can_buses",
    "publish_can",
    "published_can",
    "publishing_can",
    "unpublish_can",
]

INTERFACE = "graspio"
"""The python-can interface name (the entry point's key)."""

MAX_WAIT_S = MAX_WALL_WAIT_S
"""Longest single wall-clock sleep inside ``recv`` (the core's bound, kept under its old name)."""

_log = logging.getLogger(__name__)


class InProcessCanError(GraspioError, can.CanError):
    """An in-process CAN bus could not be opened or used (also a python-can `CanError`)."""


class CanEndpointNotFoundError(InProcessCanError, can.CanInitializationError, UnknownEndpointError):
    """No CAN endpoint is published under the channel's name."""


class CanEndpointUnpublishedError(InProcessCanError, can.CanOperationError):
    """The endpoint was unpublished under an open bus: the in-process form of a disconnect."""


@dataclass(eq=False)
class CanEndpoint(PublishedEndpoint[CanDevice]):
    """An emulated bus published for python-can, with the buses open on it."""

    buses: list[GraspioCanBus] = field(default_factory=list)

    def collect(self, now: float) -> None:
        """Bring the device to ``now`` and hand the frames due to every open bus."""
        self.device.advance_to(now)
        for frame in self.device.read_output(now):
            for bus in self.buses:
                bus._deliver(frame, now)


_registry: EndpointRegistry[CanEndpoint] = EndpointRegistry(
    "CAN endpoint", CanEndpointNotFoundError
)
_lock = threading.Lock()  # guards the open buses
_open_buses: weakref.WeakSet[GraspioCanBus] = weakref.WeakSet()


def publish_can(name: str, device: CanDevice, *, clock: SteppableClock | None = None) -> None:
    """Serve ``device`` at ``can.Bus(interface="graspio", channel=NAME)``.

    ``clock`` None: buses run on the wall clock and ``recv`` sleeps. A `SteppableClock`: buses
    never sleep; a waiting ``recv`` advances it to the device's next event or its deadline.
    """
    _registry.publish(CanEndpoint(name, device, clock))


def unpublish_can(name: str) -> None:
    """Withdraw ``name``; buses still open on it fail with `CanEndpointUnpublishedError`.

    Unpublishing a name that is not published does nothing.
    """
    _registry.unpublish(name)


@contextmanager
def publishing_can(
    name: str, device: CanDevice, *, clock: SteppableClock | None = None
) -> Iterator[str]:
    """`publish_can` for the duration of a ``with`` block; yields the channel name."""
    publish_can(name, device, clock=clock)
    try:
        yield name
    finally:
        unpublish_can(name)


def published_can() -> tuple[str, ...]:
    """Names published now, sorted (tests assert none leaked)."""
    return _registry.names()


def open_can_buses() -> tuple[GraspioCanBus, ...]:
    """Buses constructed and not yet shut down (tests assert none leaked)."""
    with _lock:
        return tuple(_open_buses)


def _to_frame(msg: can.Message) -> CanFrame:
    if msg.is_fd or msg.is_error_frame:
        raise can.CanOperationError("the graspio bus carries classic CAN data and remote frames")
    try:
        if msg.is_remote_frame:
            return CanFrame(
                msg.arbitration_id,
                is_extended_id=msg.is_extended_id,
                is_remote_frame=True,
                remote_dlc=msg.dlc,
            )
        return CanFrame(msg.arbitration_id, bytes(msg.data), is_extended_id=msg.is_extended_id)
    except GraspioError as err:
        raise can.CanOperationError(f"cannot send {msg}: {err}") from err


def _to_message(frame: CanFrame, timestamp: float, channel: str) -> can.Message:
    return can.Message(
        timestamp=timestamp,
        arbitration_id=frame.arbitration_id,
        is_extended_id=frame.is_extended_id,
        is_remote_frame=frame.is_remote_frame,
        dlc=frame.dlc,
        data=None if frame.is_remote_frame else frame.data,
        channel=channel,
        is_rx=True,
    )


class GraspioCanBus(can.BusABC):
    """A python-can bus on a published in-process CAN endpoint.

    ``channel`` is the published name. Other keyword arguments python-can's configuration
    passes (``bitrate`` and the like) are accepted and ignored. ``max_queue`` bounds frames
    received but not yet read; past it the oldest are dropped (counted in `dropped_frames`).
    """

    def __init__(
        self,
        channel: Any,
        can_filters: can.typechecking.CanFilters | None = None,
        *,
        receive_own_messages: bool = False,
        max_queue: int = 4096,
        **kwargs: object,
    ) -> None:
        name = str(channel)
        endpoint = _registry.lookup(name)
        if max_queue <= 0:
            raise ValueError(f"max_queue {max_queue} must be positive")
        self._endpoint = endpoint
        self._name = name
        self._rx: deque[can.Message] = deque()
        self._max_queue = max_queue
        self._own = receive_own_messages
        self.dropped_frames = 0
        self.channel_info = f"graspio in-process CAN {name!r}"
        with endpoint.cond:
            if not endpoint.published:
                raise CanEndpointNotFoundError(f"CAN endpoint {name!r} was unpublished")
            endpoint.collect(endpoint.now())  # frames due before the open are not ours
            endpoint.buses.append(self)
        try:
            super().__init__(channel=name, can_filters=can_filters, **kwargs)
        except BaseException:
            self._detach()
            raise
        with _lock:
            _open_buses.add(self)

    # -- the endpoint's side ------------------------------------------------------------------

    def _deliver(self, frame: CanFrame, now: float) -> None:
        if len(self._rx) >= self._max_queue:
            self._rx.popleft()
            self.dropped_frames += 1
        self._rx.append(_to_message(frame, now, self._name))

    def _detach(self) -> None:
        endpoint = self._endpoint
        with endpoint.cond:
            if self in endpoint.buses:
                endpoint.buses.remove(self)
            endpoint.cond.notify_all()
        self._rx.clear()

    def _live(self) -> CanEndpoint:
        if self._is_shutdown:
            raise can.CanOperationError(f"{self.channel_info} is shut down")
        endpoint = self._endpoint
        if not endpoint.published:
            raise CanEndpointUnpublishedError(f"CAN endpoint {self._name!r} was unpublished")
        return endpoint

    # -- python-can -----------------------------------------------------------------------------

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        frame = _to_frame(msg)
        endpoint = self._live()
        with endpoint.cond:
            now = endpoint.now()
            endpoint.collect(now)  # what the bus carried before this frame comes first
            endpoint.device.receive(frame, now)
            for bus in endpoint.buses:
                if bus is not self or self._own:
                    bus._deliver(frame, now)
            endpoint.cond.notify_all()

    def recv(self, timeout: float | None = None) -> can.Message | None:
        """The next frame that passes the filters, or None once ``timeout`` seconds of the
        endpoint's clock have passed (BusABC's own loop would count wall time, and re-wait on
        simulated time)."""
        endpoint = self._live()
        start = endpoint.now()
        time_left = timeout
        while True:
            msg, already_filtered = self._recv_internal(time_left)
            if msg is not None and (already_filtered or self._matches_filters(msg)):
                _log.log(self.RECV_LOGGING_LEVEL, "Received: %s", msg)
                return msg
            if timeout is not None:
                time_left = timeout - (endpoint.now() - start)
                if time_left <= 0:
                    return None

    def _recv_internal(self, timeout: float | None) -> tuple[can.Message | None, bool]:
        endpoint = self._live()
        with endpoint.cond:
            now = endpoint.now()
            deadline = math.inf if timeout is None else now + max(timeout, 0.0)
            while True:
                endpoint.collect(now)
                if self._rx:
                    return self._rx.popleft(), False
                if now >= deadline:
                    return None, False
                endpoint.wait(now, deadline, self.channel_info)
                self._live()
                now = endpoint.now()

    def flush_tx_buffer(self) -> None:
        """Nothing to flush: a send reaches the device at once."""

    def shutdown(self) -> None:
        """Leave the endpoint (idempotent); the emulated bus itself lives on."""
        if self._is_shutdown:
            return
        super().shutdown()
        self._detach()
        with _lock:
            _open_buses.discard(self)

    @staticmethod
    def _detect_available_configs() -> Sequence[can.typechecking.AutoDetectedConfig]:
        return [{"interface": INTERFACE, "channel": name} for name in published_can()]
