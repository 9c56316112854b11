"""Settings of one reactive (or baseline) grasp (003_13855e38aa0055aa.txt §III, Fig. 3; §IV).

Forces and speeds default to a Robotiq 2F-85 (force 20..235 N, speed 20..150 mm/s): the ramp
starts at the minimum force and rises in 10 N steps, at most every 0.1 s, up to 80 N, a cap well
under the maximum so the "haptic glance" does not push the object away; the final close uses the
maximum, 235 N, "regardless if the re-grasp led to an optimal grasp or not" (§III). The lift is
200 mm straight up in the base frame (§IV). Every wait has its bound here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from graspio.control.regrasp.correction import ACTIVE_RTOL, PITCH_MM, Tolerances
from graspio.control.regrasp.filters import FilterConfig
from graspio.control.regrasp.tool_move import CorrectionLimits


@dataclass(frozen=True, slots=True)
class GraspConfig:
    """One grasp's settings; units in the names."""

    filters: FilterConfig = field(default_factory=FilterConfig)
    tolerances: Tolerances = field(default_factory=Tolerances)
    limits: CorrectionLimits = field(default_factory=CorrectionLimits)
    pitch_mm: float = PITCH_MM
    active_rtol: float = ACTIVE_RTOL
    """A grid cell is active at >= (1 - this) x the mean (`correction`; 1e-9: the paper's >= 1)."""

    # -- gripper -------------------------------------------------------------------------------
    min_force_n: float = 20.0
    """Where the ramp starts (the 2F-85's minimum); also the force of the release opening."""
    force_step_n: float = 10.0
    contact_force_cap_n: float = 80.0
    """The ramp stops rising here."""
    force_step_interval_s: float = 0.1
    """At least this long between two force steps, so the jaws can push on first."""
    max_force_n: float = 235.0
    """The final close (the 2F-85's maximum); also the baseline's only close."""
    close_speed_mm_s: float = 50.0
    """The ramp's closing speed (moderate)."""
    final_speed_mm_s: float = 50.0
    open_speed_mm_s: float = 100.0
    pregrasp_opening_mm: float | None = None
    """Where the release opens to; None: the opening read before the grasp starts."""
    closed_opening_mm: float = 2.0
    """An opening at or under this with the jaws at rest means nothing is between the pads."""

    # -- arm -----------------------------------------------------------------------------------
    correction_speed_m_s: float = 0.05
    correction_angular_speed_rad_s: float = 0.5
    lift_height_m: float = 0.2
    lift_speed_m_s: float = 0.1

    # -- bounds (s) ----------------------------------------------------------------------------
    frame_timeout_s: float = 0.5
    """One tactile read (the pads stream at 50 Hz, a frame each 20 ms)."""
    max_frame_age_s: float = 0.1
    """A frame sampled longer ago than this when read is refused (`frame_age`): five frame
    periods at 50 Hz, so the controller never decides on what the pads felt a while ago."""
    reference_timeout_s: float = 2.0
    contact_timeout_s: float = 10.0
    """The whole ramp: from the first close command to both pads in contact."""
    cap_hold_s: float = 1.0
    """At the cap with the jaws resting on the object, wait this long for the second pad."""
    settle_timeout_s: float = 2.0
    """After both contacts, for the jaws to come to rest."""
    poll_interval_s: float = 0.02
    """Between gripper status reads while waiting for the jaws to come to rest."""
    gripper_move_timeout_s: float = 5.0
    arm_timeout_s: float = 20.0

    def __post_init__(self) -> None:
        if not 0.0 < self.min_force_n <= self.contact_force_cap_n <= self.max_force_n:
            raise ValueError("need 0 < min_force_n <= contact_force_cap_n <= max_force_n")
        if not self.force_step_n > 0.0:
            raise ValueError(f"force_step_n must be > 0, got {self.force_step_n}")
        for name in (
            "frame_timeout_s",
            "max_frame_age_s",
            "reference_timeout_s",
            "contact_timeout_s",
            "settle_timeout_s",
            "poll_interval_s",
            "gripper_move_timeout_s",
            "arm_timeout_s",
        ):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0")
