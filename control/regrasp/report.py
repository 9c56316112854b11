"""What one grasp saw (003_13855e38aa0055aa.txt §IV-V): the outcome as the controller saw it,
the tactile maps for the report figure (Fig. 7), the correction, the forces and the timeline.

Success is judged elsewhere, on world truth after a hold; this only records the controller's view.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from graspio.control.regrasp.correction import Correction, CorrectionAnalysis
from graspio.control.regrasp.filters import FloatMap
from graspio.control.regrasp.tool_move import ToolMove


class Outcome(Enum):
    """How a grasp sequence ended."""

    LIFTED = "lifted"
    """The final close stopped on an object and the arm lifted."""
    NO_OBJECT = "no object"
    """The jaws closed fully (or to under ``closed_opening_mm``) with no contact on both pads."""
    ONE_SIDED_CONTACT = "contact on one pad only"
    """At the ramp's force cap the jaws rested on something only one pad felt (the paper's
    "contact in both fingers was not achievable"); nothing more was done."""
    LOST_AT_FINAL_CLOSE = "lost at the final close"
    """After the correction the full-force close found nothing; no lift."""


@dataclass(frozen=True, slots=True, eq=False)
class PadMaps:
    """Filtered maps of both pads (counts above the offset, read-only), taken together."""

    left: FloatMap
    """Pad 0."""
    right: FloatMap
    """Pad 1."""
    timestamp_s: float
    """Injected clock when the later of the two frames was read."""


@dataclass(frozen=True, slots=True)
class Stamp:
    """One step of the sequence and when it began, on the injected clock."""

    event: str
    t_s: float


@dataclass(frozen=True, slots=True, eq=False)
class GraspReport:
    """One grasp, reactive or the non-reactive baseline."""

    reactive: bool
    outcome: Outcome
    analysis: CorrectionAnalysis | None
    """The correction with its grids; None for the baseline or when no contact was made."""
    stable: bool | None
    """Whether the first contact met the stability assumption; None without an analysis."""
    move: ToolMove | None
    """The correction move sent to the arm (after limits); None when none was made."""
    contact_maps: PadMaps | None
    """The haptic glance: both pads once the jaws rested at first contact."""
    final_maps: PadMaps | None
    """Both pads after the final close."""
    forces_n: tuple[float, ...]
    """Every force limit sent while closing, in order (the ramp, then the final close)."""
    contact_force_n: float | None
    """The force limit when both pads reported contact."""
    contact_opening_mm: float | None
    """The opening (distance between the pads) at the glance: the d of beta."""
    final_opening_mm: float | None
    """The opening after the final close."""
    timeline: tuple[Stamp, ...]
    stale_frames_refused: int = 0
    """Tactile frames refused for being older than the configured bound."""
    oldest_refused_frame_s: float = 0.0
    """The age of the oldest refused frame (s); 0 when none was refused."""

    @property
    def correction(self) -> Correction | None:
        """The correction computed at first contact, or None."""
        return None if self.analysis is None else self.analysis.correction

    @property
    def corrected(self) -> bool:
        """Whether a correction move was made."""
        return self.move is not None

    def stamp(self, event: str) -> float | None:
        """When ``event`` first happened, or None."""
        return next((s.t_s for s in self.timeline if s.event == event), None)


class Timeline:
    """Collects `Stamp`s from the injected clock as a sequence runs."""

    def __init__(self, now: Callable[[], float]) -> None:
        self._now = now
        self._stamps: list[Stamp] = []

    def mark(self, event: str) -> float:
        t_s = self._now()
        self._stamps.append(Stamp(event, t_s))
        return t_s

    @property
    def stamps(self) -> tuple[Stamp, ...]:
        return tuple(self._stamps)
