"""Reading both tactile pads for the re-grasp (003_13855e38aa0055aa.txt §III-A), bounded.

A `TactilePadSensor` delivers one frame at a time in order, pad 0 then pad 1 each cycle, and
``read(timeout)`` blocks for the next one. The sequence never wants a stale frame: before each
look it drops whatever has queued up (``read_all``) and then reads until it has a new frame of
both pads. Every read is bounded by ``frame_timeout_s`` and by the caller's deadline on the
injected clock; a pad that never shows up raises `RegraspTimeoutError`, and the driver's own
`DeviceTimeoutError` passes through.

A frame older than ``max_frame_age_s`` when it is read (`frame_age`: sampled long before it
reached the host, in a port's backlog or from a world behind the clock) is refused: counted in
`stale_refused`, logged, and never used; if only stale frames come before the deadline, the
timeout says so.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np
from graspio.control.regrasp.errors import RegraspTimeoutError
from graspio.control.regrasp.filters import (
    FilterConfig,
    FloatMap,
    filter_frame,
    in_contact,
    reference_offset,
)
from graspio.control.regrasp.frame_age import FrameAge
from graspio.control.regrasp.report import PadMaps
from graspio.drivers.interfaces import Clock, TactilePadSensor, TactileSample
from numpy.typing import NDArray

_log = logging.getLogger(__name__)

LEFT_PAD = 0
RIGHT_PAD = 1
PADS = (LEFT_PAD, RIGHT_PAD)


@dataclass(frozen=True, slots=True, eq=False)
class Reference:
    """The offset (pre-strain) reference of both pads: raw-count means, float64."""

    left: FloatMap
    right: FloatMap
    frames_per_pad: int
    timestamp_s: float


class PadReader:
    """Fresh frames of both pads, filtered against a reference taken before the grasp."""

    def __init__(
        self,
        pads: TactilePadSensor,
        clock: Clock,
        config: FilterConfig,
        frame_timeout_s: float,
        max_frame_age_s: float = float("inf"),
    ) -> None:
        self._pads = pads
        self._clock = clock
        self._config = config
        self._frame_timeout_s = frame_timeout_s
        self._max_age_s = max_frame_age_s
        self._ages = FrameAge()
        self._reference: Reference | None = None
        self.stale_refused = 0
        """Frames refused for being older than ``max_frame_age_s``."""
        self.oldest_refused_s = 0.0
        """The oldest known age among them (s); frames read before any fresh one have no
        known age (`frame_age`)."""

    @property
    def reference(self) -> Reference | None:
        return self._reference

    def take_reference(self, timeout_s: float) -> Reference:
        """Average ``reference_frames`` fresh frames of each pad into the offset reference."""
        wanted = self._config.reference_frames
        deadline = self._clock.now() + timeout_s
        frames: dict[int, list[NDArray[np.uint16]]] = {pad: [] for pad in PADS}
        self._pads.read_all()  # queued frames may predate the caller's setup
        while any(len(f) < wanted for f in frames.values()):
            sample = self._read(deadline, "the offset reference")
            if sample.pad_id in frames and len(frames[sample.pad_id]) < wanted:
                frames[sample.pad_id].append(sample.taxels)
        self._reference = Reference(
            left=reference_offset(frames[LEFT_PAD]),
            right=reference_offset(frames[RIGHT_PAD]),
            frames_per_pad=wanted,
            timestamp_s=self._clock.now(),
        )
        return self._reference

    def fresh_maps(self, deadline_s: float) -> PadMaps:
        """Drop queued frames, then read a new frame of each pad; both filtered."""
        reference = self._reference
        if reference is None:
            raise RuntimeError("take_reference() must come first")
        self._pads.read_all()
        latest: dict[int, TactileSample] = {}
        while len(latest) < len(PADS):
            sample = self._read(deadline_s, "a frame of both pads")
            if sample.pad_id in PADS:
                latest[sample.pad_id] = sample
        return PadMaps(
            left=filter_frame(latest[LEFT_PAD].taxels, reference.left, self._config),
            right=filter_frame(latest[RIGHT_PAD].taxels, reference.right, self._config),
            timestamp_s=self._clock.now(),
        )

    def both_in_contact(self, maps: PadMaps) -> bool:
        return in_contact(maps.left, self._config) and in_contact(maps.right, self._config)

    def _read(self, deadline_s: float, what: str) -> TactileSample:
        """The next frame no older than the bound; stale ones are refused and counted."""
        refused = 0
        oldest_s = 0.0
        try:
            while True:
                remaining = deadline_s - self._clock.now()
                if remaining <= 0.0:
                    stale = f" (refused {refused} stale frames)" if refused else ""
                    raise RegraspTimeoutError(
                        f"the tactile pads did not deliver {what} in time{stale}"
                    )
                began = self._clock.now()
                sample = self._pads.read(min(self._frame_timeout_s, remaining))
                age_s = self._ages.age_s(sample, self._clock.now() - began)
                if age_s <= self._max_age_s:
                    return sample
                refused += 1
                if age_s != float("inf"):  # unknown until a fresh frame was seen
                    oldest_s = max(oldest_s, age_s)
        finally:
            if refused:
                self.stale_refused += refused
                self.oldest_refused_s = max(self.oldest_refused_s, oldest_s)
                # Frames of unknown age only (the first reads after a backlog) are routine.
                _log.log(
                    logging.INFO if oldest_s > 0.0 else logging.DEBUG,
                    "refused %d tactile frames older than %s or of unknown age (the oldest "
                    "known %s) while reading %s",
                    refused,
                    _ms(self._max_age_s),
                    _ms(oldest_s),
                    what,
                )


def _ms(seconds: float) -> str:
    return f"{seconds * 1000:.0f} ms"
