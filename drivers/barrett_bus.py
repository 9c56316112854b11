"""The host side of a Barrett puck bus: requests out, replies demultiplexed by CAN id.

As libbarrett's BusManager does, every reply id the driver expects (a puck's position group 3,
property group 6, tactile group 9, the F/T groups 10-12) gets its own bounded queue: a frame for
a full queue drops the oldest one and is counted, never blocks. Frames of any other id (the
safety puck's 0x540 broadcast, pucks the driver does not use, our own echo), error frames,
remote and extended frames are counted and dropped (barrett-can.md §1.3, §8.4, §9.1).

Every wait is ``bus.recv(timeout)`` against a deadline on the injected clock: on a real bus that
blocks in the driver, on the in-process bus it advances simulated time to the next frame. There
are no fixed sleeps. python-can and OS errors become graspio transport errors, with ``from``.
"""

from __future__ import annotations

import contextlib
import errno
from collections import deque
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import can
from graspio.drivers import checks
from graspio.drivers.errors import DeviceTimeoutError, DisconnectedError, FrameError, TransportError
from graspio.drivers.interfaces import Clock
from graspio.protocols.barrett_puck import (
    Group,
    PropertySet,
    decode_property,
    encode_get,
    encode_set,
    reply_id,
)

__all__ = [
    "BusStats",
    "PropertyRequest",
    "PuckLink",
    "property_reply_id",
    "property_value",
    "shut_down",
]

DEFAULT_QUEUE_LEN = 16
MAX_QUEUE_LEN = 4096
"""Frames kept per reply id: three tactile sets, or sixteen property replies (libbarrett: 10)."""

_RETRY_ERRNOS = frozenset({errno.ENOBUFS, errno.EAGAIN})
_SEND_RETRY_S = 0.001


@dataclass(frozen=True, slots=True)
class BusStats:
    """What the demultiplexer has seen since the link was made."""

    sent: int
    received: int
    strays: int
    """Frames of an id nobody expects (the safety puck's 0x540, other nodes, echoes)."""
    error_frames: int
    overflows: int
    """Frames dropped, oldest first, from a full per-id queue."""
    stale: int
    """Frames on an expected id that answered no outstanding request (late or repeated)."""
    malformed: int
    """Frames on an expected id with a wrong length, ignored because nothing awaited them."""
    send_retries: int
    """Sends repeated after a full transmit queue (ENOBUFS)."""


@dataclass(frozen=True, slots=True)
class PropertyRequest:
    """A GET of property ``prop`` (``name`` for messages) from puck ``puck``."""

    puck: int
    prop: int
    name: str


def property_reply_id(puck: int) -> int:
    """Where puck ``puck`` sends standard replies: group 6, G bit set (§2.2)."""
    return reply_id(puck, Group.PROPERTY)


class PuckLink:
    """A python-can bus with the driver's reply queues and counters (it never shuts it down)."""

    def __init__(
        self,
        bus: can.BusABC,
        clock: Clock,
        *,
        queue_len: int = DEFAULT_QUEUE_LEN,
        send_timeout_s: float = 0.05,
        name: str = "barrett",
    ) -> None:
        queue_len = checks.integral_in_range("queue_len", queue_len, 1, MAX_QUEUE_LEN)
        send_timeout_s = checks.timeout_s("send_timeout_s", send_timeout_s)
        self.bus: can.BusABC = bus
        self.name = name
        self.clock = clock
        self._queue_len = queue_len
        self._send_timeout_s = send_timeout_s
        self._queues: dict[int, deque[bytes]] = {}
        self.sent = self.received = self.strays = self.error_frames = 0
        self.overflows = self.stale = self.malformed = self.send_retries = 0

    # -- queues ------------------------------------------------------------------------------

    def expect(self, can_id: int) -> deque[bytes]:
        """The queue for reply id ``can_id``, made on first use; frames of it are kept from now."""
        queue = self._queues.get(can_id)
        if queue is None:
            queue = self._queues[can_id] = deque(maxlen=self._queue_len)
        return queue

    def clear(self, queues: Iterable[deque[bytes]]) -> None:
        """Forget what waits in ``queues`` (replies to earlier requests), counting it stale."""
        for queue in queues:
            if queue:
                self.stale += len(queue)
                queue.clear()

    def stats(self) -> BusStats:
        return BusStats(
            self.sent,
            self.received,
            self.strays,
            self.error_frames,
            self.overflows,
            self.stale,
            self.malformed,
            self.send_retries,
        )

    # -- sending -----------------------------------------------------------------------------

    @staticmethod
    def message(can_id: int, data: bytes) -> can.Message:
        """A standard-id data frame (build once, send many: the hot path reuses these)."""
        return can.Message(arbitration_id=can_id, data=data, is_extended_id=False)

    def send(self, msg: can.Message) -> None:
        """Send one frame; a full transmit queue is retried until ``send_timeout_s``."""
        deadline = -1.0
        while True:
            try:
                self.bus.send(msg, self._send_timeout_s)
            except can.CanOperationError as exc:
                if exc.error_code not in _RETRY_ERRNOS:
                    raise _bus_error(self.name, "send", exc) from exc
                now = self.clock.now()
                if deadline < 0:
                    deadline = now + self._send_timeout_s
                elif now >= deadline:
                    raise TransportError(
                        f"CAN bus {self.name}: transmit queue still full after "
                        f"{self._send_timeout_s:.3g} s ({exc})"
                    ) from exc
                self.send_retries += 1
                self.pump(min(deadline, now + _SEND_RETRY_S))  # back off, keep reading
                continue
            except (can.CanError, OSError) as exc:
                raise _bus_error(self.name, "send", exc) from exc
            self.sent += 1
            return

    def send_frame(self, can_id: int, data: bytes) -> None:
        self.send(self.message(can_id, data))

    def send_get(self, to: int, prop: int) -> None:
        self.send(self.message(to, encode_get(prop)))

    def send_set(self, to: int, prop: int, value: int, *, wide: bool) -> None:
        self.send(self.message(to, encode_set(prop, value, wide=wide)))

    # -- receiving ---------------------------------------------------------------------------

    def pump(self, deadline: float) -> bool:
        """Take one frame off the bus into its queue, waiting until ``deadline`` at most.

        True while waiting may go on: a frame came before the deadline. False once the wait
        timed out or the deadline had passed (a frame already there is still taken), so a bus
        that never stops babbling cannot hold a caller past its deadline.
        """
        timeout = deadline - self.clock.now()
        got = self._receive(timeout if timeout > 0.0 else 0.0)
        return got and timeout > 0.0

    def _receive(self, timeout: float) -> bool:
        try:
            msg = self.bus.recv(timeout)
        except (can.CanError, OSError) as exc:
            raise _bus_error(self.name, "receive", exc) from exc
        if msg is None:
            return False
        self.received += 1
        if msg.is_error_frame:
            self.error_frames += 1
            return True
        queue = self._queues.get(msg.arbitration_id)
        if queue is None or msg.is_extended_id or msg.is_remote_frame:
            self.strays += 1
            return True
        if len(queue) == self._queue_len:
            self.overflows += 1
        queue.append(bytes(msg.data))
        return True

    def drain(self, limit: int = 256) -> None:
        """Queue every frame already received (no waiting), so a frame that came before a
        request is never taken as its answer; at most ``limit`` frames."""
        for _ in range(limit):
            if not self._receive(0.0):
                return

    def pump_until(self, deadline: float) -> None:
        """Keep reading (and queueing) until ``deadline``: a wait that still drains the bus."""
        while self.pump(deadline):
            pass

    def take(self, queue: deque[bytes], deadline: float) -> bytes | None:
        """The oldest frame of ``queue``, reading the bus until one comes or ``deadline``."""
        while not queue:
            if not self.pump(deadline):
                break
        return queue.popleft() if queue else None

    def take_property(
        self, queue: deque[bytes], puck: int, prop: int, name: str, deadline: float
    ) -> int | None:
        """The value of puck ``puck``'s next standard reply for ``prop``; None at the deadline.

        Replies for other properties are stale and dropped; a reply for ``prop`` with the wrong
        length is the awaited reply gone wrong: `FrameError`.
        """
        marker = 0x80 | prop
        while True:
            data = self.take(queue, deadline)
            if data is None:
                return None
            if data and data[0] == marker:
                return property_value(data, puck, name)
            self.stale += 1

    def get_properties(
        self, requests: Sequence[PropertyRequest], timeout_s: float
    ) -> dict[tuple[int, int], int]:
        """GET every request at once (pipelined), collect the replies in any order, bounded.

        Raises `DeviceTimeoutError` naming the first puck and property still unanswered.
        """
        pending: dict[tuple[int, int], PropertyRequest] = {}
        queues: dict[int, deque[bytes]] = {}
        for request in requests:
            queues[request.puck] = self.expect(property_reply_id(request.puck))
        self.drain()
        self.clear(queues.values())
        for request in requests:
            pending[(request.puck, request.prop)] = request
            self.send_get(request.puck, request.prop)
        results: dict[tuple[int, int], int] = {}
        deadline = self.clock.now() + timeout_s
        waiting = True
        while True:
            for puck, queue in queues.items():
                while queue:
                    data = queue.popleft()
                    key = (puck, data[0] & 0x7F) if data and data[0] & 0x80 else None
                    answered = pending.pop(key, None) if key else None
                    if answered is None:
                        self.stale += 1
                        continue
                    results[(puck, answered.prop)] = property_value(data, puck, answered.name)
            if not pending:
                return results
            if not waiting:
                first = next(iter(pending.values()))
                raise DeviceTimeoutError(
                    f"puck {first.puck} did not answer GET {first.name} within "
                    f"{timeout_s * 1e3:.3g} ms on CAN bus {self.name}"
                    + (f" ({len(pending)} replies missing)" if len(pending) > 1 else "")
                )
            waiting = self.pump(deadline)


def property_value(data: bytes, puck: int, name: str) -> int:
    if len(data) not in (4, 6):
        raise FrameError(
            f"puck {puck} answered {name} with a DLC-{len(data)} frame {data.hex(' ')}; "
            "standard replies are DLC 4 or 6"
        )
    reply = decode_property(data)
    if not isinstance(reply, PropertySet):
        raise FrameError(f"puck {puck} answered {name} with a GET frame {data.hex(' ')}")
    return reply.value


def _bus_error(name: str, action: str, exc: BaseException) -> TransportError:
    if isinstance(exc, can.CanTimeoutError):
        return TransportError(f"CAN bus {name}: {action} timed out ({exc})")
    return DisconnectedError(f"CAN bus {name}: {action} failed, the bus went away ({exc})")


def shut_down(bus: can.BusABC, name: str) -> None:
    """Shut ``bus`` down, releasing its port even when the link is already dead.

    python-can's slcan adapter writes "C" (close the channel) before it closes its serial
    port, and marks itself shut down first: when the adapter or its daemon is gone, that write
    raises and the port's file descriptor is never closed, nor can a second shutdown close it.
    So on failure the underlying port is closed here, and the error re-raised as graspio's.
    """
    try:
        bus.shutdown()
    except (can.CanError, OSError, ValueError) as exc:
        port = getattr(bus, "serialPortOrig", None)  # python-can's slcan: its pyserial port
        close = getattr(port, "close", None)
        if callable(close):
            with contextlib.suppress(OSError, ValueError):  # already closed: nothing to release
                close()
        raise DisconnectedError(f"CAN bus {name} went away while shutting down: {exc}") from exc
