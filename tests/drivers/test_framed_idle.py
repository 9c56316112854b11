"""A partial frame on a line gone idle is abandoned after the idle rule's 5 ms, also on a
simulated clock far from zero (drivers/framed_link.py).

Found in lock-step: a port that had dropped bytes (its receive buffer full) left half a frame in
the decoder; the link then waited "until the line has been idle 5 ms", which at t = 1008 s came
to 1e-13 s, a wait the simulated clock could not add, so the read returned at the same instant
for ever and the re-grasp experiment stalled in `TactilePads.close`.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from types import FrameType

import pytest
from graspio.drivers.framed_link import IDLE_ABANDON_S, FramedLink
from graspio.emulators.clock import SimulatedClock
from graspio.emulators.hosts.inprocess import publishing, register_url_scheme, url_for
from graspio.protocols.framed_messages import MessageType
from graspio.protocols.framed_stream import encode_frame

FRAME = encode_frame(MessageType.TACTILE_FRAME, 7, bytes(190))


class HalfAFrame:
    """A device that sends the first half of a frame at ``at_s`` and then nothing."""

    def __init__(self, at_s: float) -> None:
        self.at_s = at_s
        self.sent = False

    def advance_to(self, now_s: float) -> None:
        pass

    def receive(self, data: bytes, now_s: float) -> None:
        pass

    def read_output(self, now_s: float) -> bytes:
        if self.sent or now_s < self.at_s:
            return b""
        self.sent = True
        return FRAME[: len(FRAME) // 2]

    def next_event_s(self) -> float | None:
        return None if self.sent else self.at_s


@pytest.fixture
def deadline() -> Iterator[None]:
    """Fail (rather than hang the suite) if the link spins."""

    def spun(_signum: int, _frame: FrameType | None) -> None:
        raise AssertionError("the link spun without the clock moving")

    previous = signal.signal(signal.SIGALRM, spun)
    signal.setitimer(signal.ITIMER_REAL, 20.0)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


@pytest.mark.parametrize("start_s", [0.0, 1000.0, 1008.5578103020833, 1e6])
def test_a_partial_frame_is_abandoned_after_the_idle_time(deadline: None, start_s: float) -> None:
    register_url_scheme()
    clock = SimulatedClock(start_s)
    name = f"half-a-frame-{start_s}"
    with publishing(name, HalfAFrame(start_s + 0.001), clock=clock):
        link = FramedLink(url_for(name), clock=clock)
        link.open()
        try:
            assert link.next_frame(0.1) is None  # the half frame is never a frame
            assert link.counts.abandoned_bytes == len(FRAME) // 2
            assert clock.now() >= start_s + 0.001 + IDLE_ABANDON_S
        finally:
            link.close()
