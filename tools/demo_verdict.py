"""What `graspio demo` says happened, in words that agree with each other and with world truth.

One `Verdict` is made from the controller's report and the world's truth after the hold (the
success rule of the trials, `regrasp_trials.judge`; the lift; whether the object still touches
both pads; a world fault if the physics blew up), and
every sentence the demo prints and writes comes from it: the demo never says "lifted and held"
of an object that is below where it stood, and never reports a simulation fault as a grasp
outcome.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from graspio.control.regrasp.report import GraspReport, Outcome
from graspio.emulators.world.faults import WorldFault


@dataclass(frozen=True, slots=True)
class Verdict:
    success: bool
    cause: str
    """One word for tallies: "held", "dropped", "not-lifted", "no-contact", "world-fault",
    "error" (the controller raised)."""
    lines: tuple[str, ...]
    """What happened, in order, one sentence a line."""


def verdict(
    report: GraspReport | None,
    *,
    success: bool,
    lift_mm: float,
    held: bool,
    fault: WorldFault | None,
    error: str | None = None,
) -> Verdict:
    lines = list(_story(report)) if report is not None else []
    if fault is not None:
        lines.append(
            f"The simulation failed, not the grasp: {fault}. No grasp outcome is reported for "
            "this run."
        )
        return Verdict(False, "world-fault", tuple(lines))
    if error is not None:
        lines.append(f"The controller stopped: {error}")
        return Verdict(False, "error", tuple(lines))
    assert report is not None
    where = _where(lift_mm, held)
    if report.outcome is Outcome.LIFTED:
        if success:
            lines.append(f"Lifted and held: {where}.")
            lines.append("Success: the re-grasp held.")
            return Verdict(True, "held", tuple(lines))
        lines.append(f"The arm lifted, but the object did not stay in the grasp: {where}.")
        lines.append("The grasp did not hold.")
        return Verdict(False, "dropped", tuple(lines))
    lines.append(
        f"The controller ended without lifting ({_outcome_words(report.outcome)}): {where}."
    )
    lines.append("The grasp did not hold.")
    cause = "no-contact" if report.outcome is Outcome.NO_OBJECT else "not-lifted"
    return Verdict(False, cause, tuple(lines))


def _where(lift_mm: float, held: bool) -> str:
    if lift_mm >= 0.5:
        height = f"the object is {lift_mm:.0f} mm above where it stood"
    elif lift_mm <= -0.5:
        height = f"the object is {-lift_mm:.0f} mm below where it stood"
    else:
        height = "the object is where it stood"
    pads = "still between the pads" if held else "not between the pads"
    return f"{height} and {pads}"


def _outcome_words(outcome: Outcome) -> str:
    return str(outcome.value)


def _story(report: GraspReport) -> list[str]:
    lines: list[str] = []
    if report.contact_force_n is not None:
        lines.append(
            f"First contact on both pads at {report.contact_force_n:.0f} N, jaws "
            f"{report.contact_opening_mm or 0:.1f} mm apart (forces commanded, in order: "
            f"{', '.join(f'{f:.0f}' for f in report.forces_n)} N)."
        )
    c = report.correction
    if c is not None and report.move is not None:
        lines.append(
            f"The pads said the grasp was off: correction dy {c.dy_mm:+.1f} mm, dz "
            f"{c.dz_mm:+.1f} mm, beta {np.degrees(c.beta_rad):+.1f} degrees. The jaws opened, "
            "the arm made that one move, and the jaws closed again at full force."
        )
    elif c is not None:
        lines.append("The pads said the grasp was already centred: no correction move.")
    if report.stale_frames_refused:
        lines.append(
            f"The controller refused {report.stale_frames_refused} tactile frames that were "
            f"older than its bound or of unknown age (the oldest known "
            f"{report.oldest_refused_frame_s * 1000:.0f} ms old)."
        )
    return lines
