"""Closing with a gradually rising force until both pads feel the object (003_13855e38aa0055aa.txt
§III, Fig. 3: "It then increases the grasping force gradually, closing the gripper, while
checking for tactile sensor readings until contact on both fingers is detected").

The ramp: close toward 0 mm at ``min_force_n`` and ``close_speed_mm_s``; poll both pads (a fresh
frame each) and the gripper. When the jaws rest on the object (the gripper reports an object
while closing) but not both pads report contact, raise the force limit by ``force_step_n``
(re-sending the close, ``wait=False``: the firmware pushes on under the new limit), at most every
``force_step_interval_s``, up to ``contact_force_cap_n``. It ends when

- both pads report contact: the jaws are let come to rest, and one more fresh frame of each pad
  is the "haptic glance" the correction is computed from;
- the jaws rest fully closed (at or under ``closed_opening_mm``): no object;
- at the cap, the jaws have rested on the object ``cap_hold_s`` with one pad still silent;
- or ``contact_timeout_s`` passes: `RegraspTimeoutError`.
"""

from __future__ import annotations

from dataclasses import dataclass

from graspio.control.regrasp.config import GraspConfig
from graspio.control.regrasp.errors import RegraspTimeoutError
from graspio.control.regrasp.jaws import closed_empty, raise_on_fault
from graspio.control.regrasp.pad_reader import PadReader
from graspio.control.regrasp.report import Outcome, PadMaps, Timeline
from graspio.drivers.interfaces import Clock, Gripper, GripperMotion, GripperState


@dataclass(frozen=True, slots=True, eq=False)
class ContactResult:
    """How the ramp ended: ``outcome`` None means both pads in contact, ``glance`` set."""

    outcome: Outcome | None
    state: GripperState
    """The gripper at the end (at rest when in contact: its opening is the d of beta)."""
    glance: PadMaps | None
    force_n: float
    """The force limit at the end."""
    forces_n: tuple[float, ...]
    """Every force limit sent, in order."""


class ForceRamp:
    """One closing ramp (see the module docstring)."""

    def __init__(
        self,
        gripper: Gripper,
        reader: PadReader,
        clock: Clock,
        config: GraspConfig,
        timeline: Timeline,
    ) -> None:
        self._gripper = gripper
        self._reader = reader
        self._clock = clock
        self._config = config
        self._timeline = timeline
        self._forces: list[float] = []

    def run(self) -> ContactResult:
        cfg = self._config
        force = cfg.min_force_n
        self._send(force, "close")
        last_step_s = self._clock.now()
        deadline_s = last_step_s + cfg.contact_timeout_s
        while True:
            maps = self._reader.fresh_maps(deadline_s)
            state = self._gripper.update()
            raise_on_fault(state, "closing on the object")
            if self._reader.both_in_contact(maps):
                self._timeline.mark("contact")
                return self._settle(force)
            resting = state.motion is not GripperMotion.MOVING
            if resting and closed_empty(state.position_mm, cfg.closed_opening_mm):
                return self._end(Outcome.NO_OBJECT, state, None, force)
            now_s = self._clock.now()
            if state.motion is GripperMotion.OBJECT_CLOSING:
                if force < cfg.contact_force_cap_n:
                    if now_s - last_step_s >= cfg.force_step_interval_s:
                        force = min(force + cfg.force_step_n, cfg.contact_force_cap_n)
                        self._send(force, "force_step")
                        last_step_s = self._clock.now()
                elif now_s - last_step_s >= cfg.cap_hold_s:
                    return self._end(Outcome.ONE_SIDED_CONTACT, state, None, force)
            if now_s >= deadline_s:
                raise RegraspTimeoutError(
                    f"no contact on both pads within {cfg.contact_timeout_s:.3g} s of closing "
                    f"(force {force:.0f} N, opening {state.position_mm:.1f} mm, "
                    f"{state.motion.value})"
                )

    def _send(self, force_n: float, event: str) -> None:
        self._timeline.mark(event)
        self._forces.append(force_n)
        self._gripper.move_mm(0.0, self._config.close_speed_mm_s, force_n, wait=False)

    def _settle(self, force_n: float) -> ContactResult:
        """Both pads feel the object: wait for the jaws to rest, then take the glance."""
        cfg = self._config
        deadline_s = self._clock.now() + cfg.settle_timeout_s
        state = self._gripper.update()
        while state.motion is GripperMotion.MOVING:
            if self._clock.now() >= deadline_s:
                raise RegraspTimeoutError(
                    f"the jaws did not come to rest within {cfg.settle_timeout_s:.3g} s of contact"
                )
            self._clock.sleep(cfg.poll_interval_s)
            state = self._gripper.update()
        raise_on_fault(state, "settling on the object")
        if closed_empty(state.position_mm, cfg.closed_opening_mm):
            return self._end(Outcome.NO_OBJECT, state, None, force_n)
        glance = self._reader.fresh_maps(self._clock.now() + cfg.settle_timeout_s)
        self._timeline.mark("glance")
        return self._end(None, state, glance, force_n)

    def _end(
        self, outcome: Outcome | None, state: GripperState, glance: PadMaps | None, force_n: float
    ) -> ContactResult:
        return ContactResult(outcome, state, glance, force_n, tuple(self._forces))
