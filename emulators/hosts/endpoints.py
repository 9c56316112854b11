"""The in-process endpoint core: what ``graspio://NAME`` (serial) and ``interface="graspio"``
(python-can) share.

An endpoint is a device, the time it lives on and its options, published under a name. Both
schemes keep one `EndpointRegistry` of them (process-global, like python-can's virtual
channels) and wait for a device the same way, with `PublishedEndpoint.wait`:

- wall clock (no clock published): ``time.monotonic``; the waiter sleeps on the endpoint's
  condition until the device's next event, the deadline, or a notify from another thread, each
  sleep at most `MAX_WALL_WAIT_S`, so a missed wake-up (a device whose next event moved earlier
  without a notify) is noticed within that bound rather than never;
- a `SteppableClock` (a `SimulatedClock`): nothing sleeps; the waiter advances the clock to the
  device's next event or the deadline, whichever is first (lock-step), so output is collected
  exactly when it falls due and a wait that times out has moved time to its deadline. A wait
  that only the waiter itself could end (no deadline, no event) raises `SimulatedDeadlockError`.

The scheme modules add what only they have: the serial side's URL factories and ``in_waiting``
poll step (`inprocess`, `protocol_graspio`), the CAN side's bus fan-out (`can_interface`).
"""

from __future__ import annotations

import math
import re
import threading
import time
from dataclasses import dataclass, field
from typing import Generic, Protocol, TypeVar

from graspio.protocols.errors import GraspioError

__all__ = [
    "MAX_WALL_WAIT_S",
    "EndpointExistsError",
    "EndpointRegistry",
    "PublishedEndpoint",
    "SimulatedDeadlockError",
    "SteppableClock",
    "TimedDevice",
    "UnknownEndpointError",
    "check_name",
]

MAX_WALL_WAIT_S = 0.5
"""Longest single wall-clock sleep of a wait: bounds how late a missed wake-up is noticed (s)."""

_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")


class SteppableClock(Protocol):
    """Simulated time an in-process endpoint advances while a reader waits (a `SimulatedClock`)."""

    def now(self) -> float: ...

    def advance_to(self, t_s: float) -> None: ...


class TimedDevice(Protocol):
    """What the wait needs of a device, byte or CAN: when it next acts on its own."""

    def next_event_s(self) -> float | None: ...


class SimulatedDeadlockError(GraspioError, RuntimeError):
    """A wait on simulated time that nothing could ever end: no timeout and no device event.

    Not a transport error (not a `SerialException` nor a `CanError`): it is a bug in the caller
    (a blocking read in a lock-step run), and transport-error handling must not retry it.
    """


class UnknownEndpointError(GraspioError, LookupError):
    """No endpoint is published under a name; the message lists the names that are."""


class EndpointExistsError(GraspioError, ValueError):
    """A name is already published: unpublish it first (publishing twice is refused)."""


def check_name(name: str, what: str = "endpoint") -> None:
    """Names are URL hosts and python-can channels: `ValueError` unless letters, digits, '_',
    '.', '-', not starting with a punctuation mark."""
    if not _NAME.fullmatch(name):
        raise ValueError(
            f"{what} name {name!r} must be letters, digits, '_', '.', '-' (not starting with"
            " a punctuation mark)"
        )


DeviceT = TypeVar("DeviceT", bound=TimedDevice)


@dataclass(eq=False)
class PublishedEndpoint(Generic[DeviceT]):
    """A device and the time it lives on, as ports and buses see it. ``cond`` guards every
    device call; ``published`` turns False when the name is withdrawn under open users."""

    name: str
    device: DeviceT
    clock: SteppableClock | None = None
    published: bool = True
    cond: threading.Condition = field(
        default_factory=lambda: threading.Condition(threading.RLock())
    )

    def now(self) -> float:
        """The endpoint's time: its clock's, else ``time.monotonic``."""
        return self.clock.now() if self.clock is not None else time.monotonic()

    def wait(self, now: float, deadline: float, what: str) -> None:
        """Let time pass from ``now`` towards the device's next event or ``deadline`` (math.inf:
        none), whichever is first, then return so the caller re-collects. Call with ``cond``
        held. On the wall clock one call sleeps at most `MAX_WALL_WAIT_S`; on simulated time it
        advances the clock (`SimulatedDeadlockError` when nothing could end the wait). ``what``
        names the waiter in that error."""
        event = self.device.next_event_s()
        if event is not None and event <= now:
            event = None  # already collected at `now`: waiting on it again would spin
        until = deadline if event is None else min(event, deadline)
        clock = self.clock
        if clock is None:
            self.cond.wait(max(0.0, min(until - now, MAX_WALL_WAIT_S)))
            return
        if until == math.inf:
            raise SimulatedDeadlockError(
                f"{what}: a wait without timeout on simulated time, with no device event pending,"
                " would never return; give it a timeout"
            )
        clock.advance_to(until)
        if clock.now() < until:
            raise SimulatedDeadlockError(f"{what}: the clock would not advance to {until}")

    def withdraw(self) -> None:
        """Mark unpublished and wake every waiter, so open users fail instead of waiting on."""
        with self.cond:
            self.published = False
            self.cond.notify_all()


EndpointT = TypeVar("EndpointT", bound=PublishedEndpoint)  # type: ignore[type-arg]


class EndpointRegistry(Generic[EndpointT]):
    """Published endpoints by name. ``what`` names them in errors ("endpoint", "CAN endpoint");
    ``not_found`` is the error `lookup` raises, so each scheme raises its own family (a
    `SerialException`, a `CanInitializationError`) as well as `UnknownEndpointError`."""

    def __init__(
        self, what: str, not_found: type[UnknownEndpointError] = UnknownEndpointError
    ) -> None:
        self.what = what
        self._not_found = not_found
        self.lock = threading.Lock()
        """Guards the name table; never held while a device runs."""
        self._endpoints: dict[str, EndpointT] = {}

    def publish(self, endpoint: EndpointT) -> None:
        """Put ``endpoint`` under its name; `EndpointExistsError` if the name is taken."""
        check_name(endpoint.name, self.what)
        with self.lock:
            if endpoint.name in self._endpoints:
                raise EndpointExistsError(
                    f"a {self.what} named {endpoint.name!r} is already published"
                )
            self._endpoints[endpoint.name] = endpoint

    def unpublish(self, name: str) -> EndpointT | None:
        """Withdraw ``name`` (its open users then fail); the endpoint, or None if there was
        none (unpublishing twice does nothing)."""
        with self.lock:
            endpoint = self._endpoints.pop(name, None)
        if endpoint is not None:
            endpoint.withdraw()
        return endpoint

    def get(self, name: str) -> EndpointT | None:
        with self.lock:
            return self._endpoints.get(name)

    def lookup(self, name: str, hint: str = "") -> EndpointT:
        """The endpoint published as ``name``, else the registry's ``not_found`` error naming
        the published ones (``hint`` is appended, e.g. the factories that could build one)."""
        with self.lock:
            endpoint = self._endpoints.get(name)
            known = sorted(self._endpoints)
        if endpoint is None:
            raise self._not_found(self.unknown_message(name, known, hint))
        return endpoint

    def unknown_message(self, name: str, known: list[str] | None = None, hint: str = "") -> str:
        if known is None:
            known = list(self.names())
        return f"no in-process {self.what} {name!r}: published are {known or 'none'}{hint}"

    def names(self) -> tuple[str, ...]:
        """Names published now, sorted (tests assert none leaked)."""
        with self.lock:
            return tuple(sorted(self._endpoints))
