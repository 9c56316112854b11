"""The in-process endpoint core both schemes share: the registry of published endpoints and the
bounded wait on the wall clock or a simulated clock.

Simulated-time assertions are exact; wall-clock ones only bound a sleep from above, generously.
"""

from __future__ import annotations

import math
import threading
import time

import pytest
import serial
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.hosts import can_interface, inprocess
from graspio.emulators.hosts.endpoints import (
    MAX_WALL_WAIT_S,
    EndpointExistsError,
    EndpointRegistry,
    PublishedEndpoint,
    SimulatedDeadlockError,
    UnknownEndpointError,
)
from graspio.protocols.errors import GraspioError


class _Timed:
    """A device whose next event is whatever the test sets."""

    def __init__(self, event_s: float | None = None) -> None:
        self.event_s = event_s

    def next_event_s(self) -> float | None:
        return self.event_s


def _endpoint(
    event_s: float | None, clock: SimulatedClock | None = None
) -> PublishedEndpoint[_Timed]:
    return PublishedEndpoint("dev", _Timed(event_s), clock)


# -- the wait ------------------------------------------------------------------------------------


def test_a_simulated_wait_advances_to_the_next_event_before_the_deadline() -> None:
    clock = SimulatedClock(start_s=1.0)
    endpoint = _endpoint(1.25, clock)
    with endpoint.cond:
        endpoint.wait(1.0, 3.0, "test")
    assert clock.now() == 1.25


def test_a_simulated_wait_stops_at_the_deadline_before_a_later_event() -> None:
    clock = SimulatedClock(start_s=1.0)
    endpoint = _endpoint(9.0, clock)
    with endpoint.cond:
        endpoint.wait(1.0, 2.5, "test")
    assert clock.now() == 2.5


def test_a_simulated_wait_ignores_an_event_already_due() -> None:
    clock = SimulatedClock(start_s=1.0)
    endpoint = _endpoint(1.0, clock)  # collected at `now` already: waiting on it would spin
    with endpoint.cond:
        endpoint.wait(1.0, 1.5, "test")
    assert clock.now() == 1.5


def test_a_simulated_wait_nothing_could_end_is_a_deadlock_not_a_hang() -> None:
    clock = SimulatedClock(start_s=0.0)
    endpoint = _endpoint(None, clock)
    with endpoint.cond, pytest.raises(SimulatedDeadlockError, match=r"the-waiter.*timeout"):
        endpoint.wait(0.0, math.inf, "the-waiter")
    assert clock.now() == 0.0
    assert not isinstance(SimulatedDeadlockError("x"), (serial.SerialException, OSError))


def test_a_wall_clock_wait_without_deadline_or_event_is_bounded() -> None:
    endpoint = _endpoint(None)
    start = time.monotonic()
    with endpoint.cond:
        endpoint.wait(start, math.inf, "test")  # nobody notifies: only the bound ends it
    assert time.monotonic() - start < MAX_WALL_WAIT_S + 5.0


def test_a_wall_clock_wait_ends_at_a_notify() -> None:
    endpoint = _endpoint(None)
    woken = threading.Event()

    def waiter() -> None:
        with endpoint.cond:
            endpoint.wait(time.monotonic(), math.inf, "test")
        woken.set()

    thread = threading.Thread(target=waiter)
    thread.start()
    endpoint.withdraw()  # notifies every waiter
    thread.join(timeout=MAX_WALL_WAIT_S + 10.0)
    assert woken.is_set()
    assert not endpoint.published


def test_a_wall_clock_wait_past_its_deadline_returns_at_once() -> None:
    endpoint = _endpoint(None)
    now = time.monotonic()
    with endpoint.cond:
        endpoint.wait(now, now - 1.0, "test")  # a negative span must not raise or block


# -- the registry --------------------------------------------------------------------------------


def test_an_unknown_endpoint_names_the_known_ones() -> None:
    registry: EndpointRegistry[PublishedEndpoint[_Timed]] = EndpointRegistry("thing")
    for name in ("right", "left"):
        registry.publish(PublishedEndpoint(name, _Timed()))
    with pytest.raises(UnknownEndpointError, match=r"'middle'.*\['left', 'right'\]") as info:
        registry.lookup("middle")
    assert isinstance(info.value, LookupError)
    assert registry.lookup("left").name == "left"
    empty: EndpointRegistry[PublishedEndpoint[_Timed]] = EndpointRegistry("thing")
    with pytest.raises(UnknownEndpointError, match="none"):
        empty.lookup("middle")


def test_publishing_a_name_twice_is_refused_until_unpublished() -> None:
    registry: EndpointRegistry[PublishedEndpoint[_Timed]] = EndpointRegistry("thing")
    first = PublishedEndpoint("one", _Timed())
    registry.publish(first)
    with pytest.raises(EndpointExistsError, match="already published") as info:
        registry.publish(PublishedEndpoint("one", _Timed()))
    assert isinstance(info.value, ValueError)
    assert registry.lookup("one") is first
    assert registry.unpublish("one") is first
    assert not first.published
    assert registry.unpublish("one") is None
    registry.publish(PublishedEndpoint("one", _Timed()))
    assert registry.names() == ("one",)


def test_a_bad_name_is_refused() -> None:
    registry: EndpointRegistry[PublishedEndpoint[_Timed]] = EndpointRegistry("thing")
    with pytest.raises(ValueError, match="thing name"):
        registry.publish(PublishedEndpoint("-x", _Timed()))
    assert registry.names() == ()


def test_both_schemes_raise_the_core_errors_in_their_own_families() -> None:
    assert issubclass(inprocess.EndpointNotFoundError, UnknownEndpointError)
    assert issubclass(inprocess.EndpointNotFoundError, serial.SerialException)
    assert issubclass(can_interface.CanEndpointNotFoundError, UnknownEndpointError)
    assert issubclass(can_interface.CanEndpointNotFoundError, GraspioError)
    device = _Timed()
    with (
        inprocess.publishing("twice", device),  # type: ignore[arg-type]
        pytest.raises(EndpointExistsError),
    ):
        inprocess.publish("twice", device)  # type: ignore[arg-type]
    with (
        can_interface.publishing_can("twice", device),  # type: ignore[arg-type]
        pytest.raises(EndpointExistsError),
    ):
        can_interface.publish_can("twice", device)  # type: ignore[arg-type]
