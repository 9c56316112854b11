"""A tactile frame's age from the board's cycle time against the host's (control/regrasp
frame_age.py), and the pad reader refusing frames older than its bound."""

from __future__ import annotations

import math

import numpy as np
import pytest
from graspio.control.regrasp.errors import RegraspTimeoutError
from graspio.control.regrasp.filters import FilterConfig
from graspio.control.regrasp.frame_age import FRESH_WAIT_S, U32_US, FrameAge
from graspio.control.regrasp.pad_reader import PadReader
from graspio.drivers.interfaces import TactileSample
from hypothesis import given
from hypothesis import strategies as st

TAXELS = np.zeros((11, 11), dtype=np.uint16)


def sample(board_s: float, host_s: float, pad: int = 0) -> TactileSample:
    t_us = round(board_s * 1e6) % U32_US
    return TactileSample(pad, TAXELS, t_us, host_s, 0, 0, False)


def test_frames_are_of_unknown_age_until_one_was_waited_for() -> None:
    ages = FrameAge()
    # A backlog read in a burst: each frame later on the board, all at the same host time.
    burst = [ages.age_s(sample(10.0 + 0.02 * i, 20.0), waited_s=0.0) for i in range(5)]
    assert all(math.isinf(a) for a in burst)
    assert ages.age_s(sample(10.2, 20.001), waited_s=FRESH_WAIT_S) == 0.0
    # Now a frame delivered 150 ms after it was sampled is 150 ms old.
    assert ages.age_s(sample(10.3, 20.251), waited_s=0.0) == pytest.approx(0.15, abs=1e-6)


@given(
    offset_s=st.floats(-1e6, 1e6),
    delays_ms=st.lists(st.floats(0.0, 500.0), min_size=1, max_size=50),
)
def test_the_age_is_the_delay_past_the_fastest_delivery(
    offset_s: float, delays_ms: list[float]
) -> None:
    ages = FrameAge()
    assert ages.age_s(sample(1.0, 1.0 + offset_s), waited_s=1.0) == 0.0  # the fastest: 0 delay
    for i, delay_ms in enumerate(delays_ms, start=1):
        board_s = 1.0 + 0.02 * i
        age = ages.age_s(sample(board_s, board_s + offset_s + delay_ms / 1000), waited_s=0.0)
        # Within the drift allowance (1000 ppm of at most a second) and float rounding.
        assert age == pytest.approx(delay_ms / 1000, abs=2e-3)


def test_the_board_clock_wrapping_does_not_age_a_frame() -> None:
    ages = FrameAge()
    wrap_s = U32_US / 1e6
    assert ages.age_s(sample(wrap_s - 0.01, 100.0), waited_s=1.0) == 0.0
    assert ages.age_s(sample(wrap_s + 0.01, 100.02), waited_s=0.0) == pytest.approx(0, abs=1e-6)


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += max(seconds, 0.0)


class BacklogPads:
    """Pads whose first ``stale`` frames were sampled ``delay_s`` before they are read (a
    backlog in the port), then fresh ones every 20 ms (a read waits for each)."""

    def __init__(self, clock: Clock, *, stale: int, delay_s: float) -> None:
        self.clock = clock
        self.stale = stale
        self.delay_s = delay_s
        self.n = 0

    def read(self, timeout_s: float | None = None) -> TactileSample:
        assert timeout_s is not None
        self.n += 1
        if self.n <= self.stale:
            return sample(self.clock.t - self.delay_s, self.clock.t, pad=self.n % 2)
        self.clock.t += 0.01
        return sample(self.clock.t, self.clock.t, pad=self.n % 2)

    def read_all(self) -> list[TactileSample]:
        return []


def test_the_reader_refuses_a_backlog_and_uses_the_fresh_frames() -> None:
    clock = Clock()
    pads = BacklogPads(clock, stale=30, delay_s=1.0)
    reader = PadReader(pads, clock, FilterConfig(reference_frames=2), 0.5, max_frame_age_s=0.1)  # type: ignore[arg-type]
    reference = reader.take_reference(2.0)
    assert reference.frames_per_pad == 2
    assert reader.stale_refused == 30  # every backlog frame, none used


def test_the_reader_says_when_only_stale_frames_came() -> None:
    clock = Clock()

    class LatePads(BacklogPads):
        def read(self, timeout_s: float | None = None) -> TactileSample:
            self.clock.t += 0.01
            self.n += 1
            return sample(self.clock.t - (0.0 if self.n == 1 else 0.5), self.clock.t, self.n % 2)

    reader = PadReader(LatePads(clock, stale=0, delay_s=0), clock, FilterConfig(), 0.5, 0.1)  # type: ignore[arg-type]
    with pytest.raises(RegraspTimeoutError, match="stale frames"):
        reader.take_reference(0.5)
    assert reader.stale_refused > 0
    assert reader.oldest_refused_s == pytest.approx(0.5, abs=0.01)
