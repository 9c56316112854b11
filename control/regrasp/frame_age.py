"""How old a tactile frame is when the controller looks at it.

A frame's host timestamp says when the driver took it off the line, not when the pads sampled
it: a frame that waited in a busy port's buffer, or that a world running behind the host clock
produced late, still looks new by that stamp. The board's own cycle time (``t_us``, u32
microseconds, wrapping every 71.6 minutes) says when it was sampled. Their difference is the
delivery delay plus a constant clock offset; the smallest difference seen so far is the best
estimate of the offset (the fastest delivery), so a frame's age is its difference less that
minimum. The minimum is let rise by `DRIFT_ALLOWANCE` of the elapsed time, so that a board
clock slower than the host's (tens of ppm) never makes fresh frames look old.

The minimum means something only once a frame is known to be fresh: frames read out of a
backlog come in a burst, each with a smaller difference than the one before, and would all look
new. A frame the reader had to wait for (`FRESH_WAIT_S` or more: it was not yet there when the
read began) is fresh; until one has been seen, every frame's age is unknown (infinite).
"""

from __future__ import annotations

from graspio.drivers.interfaces import TactileSample

U32_US = 1 << 32
DRIFT_ALLOWANCE = 1e-3
"""How fast (s/s) the offset estimate may rise: 1000 ppm, well over any crystal's drift."""
FRESH_WAIT_S = 0.003
"""A read that waited this long for its frame got one that arrived while it waited (a frame
already queued is returned in microseconds)."""


class FrameAge:
    """The age (s) of each frame of one stream; feed every frame read, in order."""

    def __init__(self) -> None:
        self._last_us: int | None = None
        self._wraps = 0
        self._offset_s: float | None = None
        self._offset_at_s = 0.0

    def age_s(self, sample: TactileSample, waited_s: float) -> float:
        """The age of ``sample``, which a read returned after waiting ``waited_s``."""
        board_s = self._unwrap(sample.t_us) / 1e6
        offset = sample.timestamp_s - board_s
        if self._offset_s is None:
            if waited_s < FRESH_WAIT_S:
                return float("inf")
            self._offset_s, self._offset_at_s = offset, sample.timestamp_s
        else:
            allowed = self._offset_s + DRIFT_ALLOWANCE * (sample.timestamp_s - self._offset_at_s)
            if offset <= allowed:
                self._offset_s, self._offset_at_s = offset, sample.timestamp_s
        return max(offset - self._offset_s, 0.0)

    def _unwrap(self, t_us: int) -> int:
        last = self._last_us
        if last is not None and t_us < last and last - t_us > U32_US // 2:
            self._wraps += 1
        self._last_us = t_us
        return self._wraps * U32_US + t_us
