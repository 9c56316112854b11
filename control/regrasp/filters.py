"""Pre-filtering of the tactile pads and contact detection (003_13855e38aa0055aa.txt §III-A).

Two filters run on every raw frame before anything else looks at it:

1. The offset (pre-strain) filter: before each grasp a reference reading is taken (here the mean
   of N frames per pad) and subtracted from every later frame; what falls below the reference is
   clipped to 0, so a map holds counts *above* the pre-strain, as float.
2. The isolated-taxel filter, the paper's 3 x 3 box: the objects are larger than the 2 mm pitch,
   so a taxel reading above a small level while all of its 8 neighbours read at or below it is a
   single faulty taxel and is set to 0. Neighbours outside the pad count as "at or below".

Contact ("a predefined threshold ... low enough to detect first contact with minimum possible
grasp force and high enough to overcome possible sensor noise", §III): a pad is in contact when
the MAXIMUM of its filtered map reaches ``contact_threshold_counts``. The default, 30 counts
(3 kPa on the emulated front end's 10 counts/kPa), is about 14 sigma of the offset-subtracted
noise (sigma 2 counts a reading, plus sigma 2 / sqrt(N) from the reference), so noise never
crosses it, and a single spike cannot either: it is removed by the isolated-taxel filter first.
The minimum force of a 2F-85, 20 N, spread even over the whole 22 x 22 mm pad is about 41 kPa
(~410 counts) on the loaded taxels, far above it, so first contact is seen early in the ramp.
The maximum, not the sum, is used because the sum of a clipped noise floor grows with the pad's
taxel count (about 0.8 counts a taxel) while the maximum of a real patch does not depend on
its size.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatMap = NDArray[np.float64]
"""A pad map in counts above the pre-strain offset, float64, shape (rows, cols)."""


@dataclass(frozen=True, slots=True)
class FilterConfig:
    """Levels of the pre-filters, in ADC counts above the offset (see the module docstring)."""

    reference_frames: int = 10
    """Frames per pad averaged into the offset reference."""
    isolated_level_counts: float = 10.0
    """The isolated-taxel filter's "small level" (1 kPa on the emulated pads, ~5 sigma)."""
    contact_threshold_counts: float = 30.0
    """A pad is in contact when its filtered map's maximum reaches this."""

    def __post_init__(self) -> None:
        if self.reference_frames < 1:
            raise ValueError(f"reference_frames must be >= 1, got {self.reference_frames}")
        if not 0.0 <= self.isolated_level_counts < self.contact_threshold_counts:
            raise ValueError("need 0 <= isolated_level_counts < contact_threshold_counts")


def reference_offset(frames: Iterable[NDArray[np.generic]]) -> FloatMap:
    """The offset (pre-strain) reference: the per-taxel mean of ``frames`` (raw counts)."""
    stack = [np.asarray(frame, dtype=np.float64) for frame in frames]
    if not stack:
        raise ValueError("the offset reference needs at least one frame")
    shapes = {frame.shape for frame in stack}
    if len(shapes) != 1:
        raise ValueError(f"reference frames of different shapes: {sorted(shapes)}")
    offset: FloatMap = np.mean(np.stack(stack), axis=0)
    return offset


def subtract_offset(raw: NDArray[np.generic], offset: FloatMap) -> FloatMap:
    """Counts above the reference: ``raw - offset``, clipped at 0, as float64."""
    values = np.asarray(raw, dtype=np.float64)
    if values.shape != offset.shape:
        raise ValueError(f"a frame of shape {values.shape} for an offset of shape {offset.shape}")
    above: FloatMap = np.clip(values - offset, 0.0, None)
    return above


def neighbour_max(values: FloatMap) -> FloatMap:
    """For each taxel, the largest of its (up to) 8 neighbours; outside the pad counts as -inf."""
    padded = np.pad(values, 1, mode="constant", constant_values=-np.inf)
    rows, cols = values.shape
    best = np.full(values.shape, -np.inf)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == 0 and dc == 0:
                continue
            window = padded[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]
            best = np.maximum(best, window)
    return best


def remove_isolated_taxels(values: FloatMap, level_counts: float) -> FloatMap:
    """The paper's 3 x 3 box filter: zero every taxel above ``level_counts`` whose 8
    neighbours are all at or below it (a single faulty taxel). Returns a new array."""
    isolated = (values > level_counts) & (neighbour_max(values) <= level_counts)
    cleaned: FloatMap = np.where(isolated, 0.0, values)
    return cleaned


def filter_frame(raw: NDArray[np.generic], offset: FloatMap, config: FilterConfig) -> FloatMap:
    """Both pre-filters in the paper's order: offset, then isolated taxels. Read-only result."""
    cleaned = remove_isolated_taxels(subtract_offset(raw, offset), config.isolated_level_counts)
    cleaned.setflags(write=False)
    return cleaned


def in_contact(filtered: FloatMap, config: FilterConfig) -> bool:
    """Whether a filtered pad map reports contact (its maximum reaches the threshold)."""
    return bool(filtered.size) and float(np.max(filtered)) >= config.contact_threshold_counts
