"""In-process serial endpoints: the pyserial URL ``graspio://NAME`` reaches an emulator with no pty.

`publish` puts a `ByteDevice` (and, for lock-step runs, the `SteppableClock` it lives on) under a
name; ``serial.serial_for_url("graspio://NAME")`` then opens a port on it
(`graspio.emulators.hosts.protocol_graspio.Serial`), once `register_url_scheme` has told pyserial
where the handler lives. pymodbus and python-can's slcan open their ports through
``serial_for_url``, so they reach the same endpoints (ARCHITECTURE.md "Seams").

When no endpoint of that name is published, a factory registered with `register_factory` under
that name builds a fresh device from the URL's query, for example
``graspio://robotiq?model=Hand-E&slave_id=9``.

The registry is **process-global**, like python-can's virtual channels: every thread and every
test in the process sees the same names. Unpublish what you publish (or use `publishing`);
`published_names` and `factory_kinds` let a test fixture assert that nothing leaked. Nothing is
registered as an import side effect. The registry and the wait on the endpoint's clock are the
in-process core (`graspio.emulators.hosts.endpoints`), shared with the CAN interface.
"""

from __future__ import annotations

import threading
import urllib.parse
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import serial
from graspio.emulators.device import ByteDevice
from graspio.emulators.hosts.endpoints import (
    EndpointExistsError,
    EndpointRegistry,
    PublishedEndpoint,
    SimulatedDeadlockError,
    SteppableClock,
    UnknownEndpointError,
    check_name,
)
from graspio.emulators.hosts.uart_line import line_baud_of
from graspio.protocols.errors import GraspioError

__all__ = [
    "DEFAULT_POLL_STEP_S",
    "HANDLER_PACKAGE",
    "SCHEME",
    "DeviceFactory",
    "Endpoint",
    "EndpointBusyError",
    "EndpointExistsError",
    "EndpointNotFoundError",
    "EndpointUnpublishedError",
    "InProcessPortError",
    "InvalidPortUrlError",
    "SimulatedDeadlockError",
    "SteppableClock",
    "close_endpoint",
    "factory_kinds",
    "open_endpoint",
    "parse_url",
    "publish",
    "published_names",
    "publishing",
    "register_factory",
    "register_url_scheme",
    "unpublish",
    "unregister_factory",
    "unregister_url_scheme",
    "url_for",
]

SCHEME = "graspio"
HANDLER_PACKAGE = "graspio.emulators.hosts"
"""Where pyserial finds ``protocol_graspio`` (it imports ``<package>.protocol_<scheme>``)."""

DEFAULT_POLL_STEP_S = 0.001
"""Simulated time one ``in_waiting`` poll lets pass toward the device's next event (s)."""


DeviceFactory = Callable[[dict[str, list[str]]], tuple[ByteDevice, SteppableClock | None]]
"""Builds a fresh device (and its clock, or None for wall time) from a URL's parsed query."""


class InProcessPortError(GraspioError, serial.SerialException):  # type: ignore[misc]
    """An in-process port could not be opened or used (also a pyserial `SerialException`)."""


class EndpointNotFoundError(InProcessPortError, UnknownEndpointError):
    """No endpoint is published under the URL's name and no factory builds one."""


class EndpointBusyError(InProcessPortError):
    """An exclusive open of an endpoint that is already open exclusively."""


class EndpointUnpublishedError(InProcessPortError):
    """The endpoint was unpublished under an open port: the in-process form of a disconnect."""


class InvalidPortUrlError(InProcessPortError):
    """A malformed ``graspio://`` URL, a query a published endpoint cannot take, or a factory
    that rejected its query."""


@dataclass(eq=False)
class Endpoint(PublishedEndpoint[ByteDevice]):
    """A byte device published for serial ports, with its options.

    ``baud`` is the device's line rate (a port opened at another rate reads and sends garbage,
    as on a real UART); None: the device has no UART and ignores the rate (USB CDC).
    ``poll_step_s``: simulated time one ``in_waiting`` poll may let pass.
    """

    poll_step_s: float = DEFAULT_POLL_STEP_S
    exclusive_open: bool = False
    baud: int | None = None


_registry: EndpointRegistry[Endpoint] = EndpointRegistry("endpoint", EndpointNotFoundError)
_lock = threading.Lock()  # guards the factories and pyserial's handler list
_factories: dict[str, DeviceFactory] = {}


def url_for(name: str) -> str:
    """The port URL of a published name: ``graspio://NAME``."""
    return f"{SCHEME}://{name}"


def publish(
    name: str,
    device: ByteDevice,
    *,
    clock: SteppableClock | None = None,
    poll_step_s: float = DEFAULT_POLL_STEP_S,
    baud: int | None = None,
) -> None:
    """Serve ``device`` at ``graspio://NAME``.

    ``baud``: the device's line rate, by default the ``line_baud`` it states (none: a port's
    rate is ignored, as a USB CDC device ignores it).

    ``clock`` None: ports run on the wall clock (``time.monotonic``) and reads sleep. A
    `SteppableClock`: ports never sleep; a waiting read advances the clock to the device's next
    event or the read's deadline, and each ``in_waiting`` poll advances it by at most
    ``poll_step_s`` toward the next event (what a client polling a real line would have slept;
    0 makes ``in_waiting`` never move time).
    """
    check_name(name)
    if poll_step_s < 0:
        raise ValueError(f"poll_step_s {poll_step_s} must not be negative")
    if baud is None:
        baud = line_baud_of(device)
    elif baud <= 0:
        raise ValueError(f"baud {baud} must be positive")
    _registry.publish(Endpoint(name, device, clock, poll_step_s=poll_step_s, baud=baud))


def unpublish(name: str) -> None:
    """Withdraw ``name``; ports still open on it fail with `EndpointUnpublishedError`.

    Unpublishing a name that is not published does nothing.
    """
    _registry.unpublish(name)


@contextmanager
def publishing(
    name: str,
    device: ByteDevice,
    *,
    clock: SteppableClock | None = None,
    poll_step_s: float = DEFAULT_POLL_STEP_S,
    baud: int | None = None,
) -> Iterator[str]:
    """`publish` for the duration of a ``with`` block; yields the port URL."""
    publish(name, device, clock=clock, poll_step_s=poll_step_s, baud=baud)
    try:
        yield url_for(name)
    finally:
        unpublish(name)


def published_names() -> tuple[str, ...]:
    """Names published now, sorted (tests assert none leaked)."""
    return _registry.names()


def register_factory(kind: str, factory: DeviceFactory) -> None:
    """Let ``graspio://KIND?query`` build a fresh device when no endpoint KIND is published.

    Registering the same factory again does nothing; a different one under a taken kind is an
    error (unregister first).
    """
    check_name(kind, "factory kind")
    with _lock:
        current = _factories.get(kind)
        if current is not None and current is not factory:
            raise ValueError(f"a different factory is already registered for {kind!r}")
        _factories[kind] = factory


def unregister_factory(kind: str) -> None:
    """Forget the factory for ``kind``; does nothing if none is registered."""
    with _lock:
        _factories.pop(kind, None)


def factory_kinds() -> tuple[str, ...]:
    with _lock:
        return tuple(sorted(_factories))


def register_url_scheme() -> None:
    """Make ``serial.serial_for_url`` handle ``graspio://`` (idempotent)."""
    with _lock:
        if HANDLER_PACKAGE not in serial.protocol_handler_packages:
            serial.protocol_handler_packages.append(HANDLER_PACKAGE)


def unregister_url_scheme() -> None:
    """Undo `register_url_scheme` (idempotent); ports already open keep working."""
    with _lock:
        while HANDLER_PACKAGE in serial.protocol_handler_packages:
            serial.protocol_handler_packages.remove(HANDLER_PACKAGE)


def parse_url(url: str) -> tuple[str, dict[str, list[str]]]:
    """``graspio://NAME[/][?query]`` -> (NAME, parsed query). Raises `InvalidPortUrlError`."""
    scheme, sep, rest = url.partition("://")
    if not sep or scheme.lower() != SCHEME:
        raise InvalidPortUrlError(f"expected {SCHEME}://NAME[?query], got {url!r}")
    rest = rest.partition("#")[0]
    name, _, query_text = rest.partition("?")
    name = name.rstrip("/")
    try:
        check_name(name)
        query = urllib.parse.parse_qs(query_text, keep_blank_values=True, strict_parsing=True)
    except ValueError as err:
        raise InvalidPortUrlError(f"bad {SCHEME} URL {url!r}: {err}") from err
    return name, query


def open_endpoint(url: str, *, exclusive: bool = False) -> Endpoint:
    """Resolve ``url`` to the endpoint a port opens: the published one, else a fresh device from
    the factory of that name. An exclusive open holds the endpoint until `close_endpoint`."""
    name, query = parse_url(url)
    endpoint = _registry.get(name)
    with _lock:
        factory = _factories.get(name) if endpoint is None else None
        kinds = sorted(_factories)
    if endpoint is not None:
        if query:
            raise InvalidPortUrlError(
                f"{url!r}: endpoint {name!r} is published, so it takes no query; a query only"
                " configures devices that a factory builds"
            )
        with endpoint.cond:
            if not endpoint.published:
                raise EndpointNotFoundError(f"endpoint {name!r} was unpublished")
            if exclusive:
                if endpoint.exclusive_open:
                    raise EndpointBusyError(f"{url!r} is already open exclusively")
                endpoint.exclusive_open = True
        return endpoint
    if factory is None:
        raise EndpointNotFoundError(
            _registry.unknown_message(name, hint=f", factories are {kinds or 'none'}")
        )
    try:
        device, clock = factory(query)
    except serial.SerialException:
        raise
    except Exception as err:
        raise InvalidPortUrlError(f"{url!r}: the {name!r} factory refused: {err}") from err
    # A factory-built device belongs to the one port that opened it: never in the registry.
    return Endpoint(name, device, clock, exclusive_open=exclusive, baud=line_baud_of(device))


def close_endpoint(endpoint: Endpoint, *, exclusive: bool) -> None:
    """A port on ``endpoint`` closed: give up its exclusive hold, wake its waiting readers."""
    with endpoint.cond:
        if exclusive:
            endpoint.exclusive_open = False
        endpoint.cond.notify_all()
