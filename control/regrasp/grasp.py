"""One grasp, reactive (003_13855e38aa0055aa.txt Fig. 3) or the paper's non-reactive baseline
(§IV: "grasping the object with the maximum possible force of the gripper"), written only
against the `Gripper`, `TactilePadSensor`, `Arm` and `Clock` Protocols.

The caller has opened the jaws to the pre-grasp opening and placed the arm at the initial grasp
pose. `ReactiveGrasp.run`:

a. reads the opening (the pre-grasp opening, unless configured) and takes the offset reference
   of both pads (`PadReader.take_reference`);
b. closes with a rising force until both pads report contact (`closing.ForceRamp`), or ends with
   "no object" / "contact on one pad only";
c. computes the correction from the glance (`correction.analyse`, d = the reported opening) and
   checks it against the stability tolerances;
d. if unstable, makes ONE correction: opens the jaws back to the pre-grasp opening (releasing the
   object), then moves the arm relatively in the tool frame (`tool_move`, limited);
e. closes at ``max_force_n`` "regardless if the re-grasp led to an optimal grasp or not" (§III);
f. lifts ``lift_height_m`` (200 mm) along the BASE frame +z.

The offset reference of (a) also serves the final maps: the pads are unloaded again during the
correction, and the pre-strain of a taxel is its own, so no second reference is taken (one taken
after the arm moved could include a touch of the object). `NonReactiveGrasp.run` takes the
reference (for the report's maps only), closes at ``max_force_n`` and lifts.
"""

from __future__ import annotations

from graspio.control.regrasp.closing import ContactResult, ForceRamp
from graspio.control.regrasp.config import GraspConfig
from graspio.control.regrasp.correction import CorrectionAnalysis, analyse, is_stable
from graspio.control.regrasp.jaws import closed_empty, finish_move
from graspio.control.regrasp.pad_reader import PadReader
from graspio.control.regrasp.report import GraspReport, Outcome, PadMaps, Timeline
from graspio.control.regrasp.tool_move import ToolMove, tool_move
from graspio.drivers.interfaces import Arm, Clock, Frame, Gripper, TactilePadSensor


class _Grasp:
    """What both sequences share: the devices, the reference, the final close and the lift."""

    reactive = False

    def __init__(
        self,
        gripper: Gripper,
        pads: TactilePadSensor,
        arm: Arm,
        clock: Clock,
        config: GraspConfig | None = None,
    ) -> None:
        self.gripper = gripper
        self.pads = pads
        self.arm = arm
        self.clock = clock
        self.config = config or GraspConfig()
        self._reader = PadReader(
            pads,
            clock,
            self.config.filters,
            frame_timeout_s=self.config.frame_timeout_s,
            max_frame_age_s=self.config.max_frame_age_s,
        )
        self._timeline = Timeline(clock.now)
        self._forces: list[float] = []

    def _start(self) -> float:
        """Mark the start, read the pre-grasp opening, take the offset reference."""
        self._timeline = Timeline(self.clock.now)
        self._forces = []
        self._timeline.mark("start")
        opening_mm = self.gripper.update().position_mm
        if self.config.pregrasp_opening_mm is not None:
            opening_mm = self.config.pregrasp_opening_mm
        self._timeline.mark("reference")
        self._reader.take_reference(self.config.reference_timeout_s)
        return min(max(opening_mm, 0.0), self.gripper.stroke_mm)

    def _final_close_and_lift(self, outcome_if_empty: Outcome) -> tuple[Outcome, PadMaps, float]:
        """Close at the maximum force; lift when the jaws stopped on something."""
        cfg = self.config
        self._timeline.mark("final_close")
        self._forces.append(cfg.max_force_n)
        result = finish_move(
            self.gripper,
            0.0,
            speed_mm_s=cfg.final_speed_mm_s,
            force_n=cfg.max_force_n,
            timeout_s=cfg.gripper_move_timeout_s,
            doing="closing at full force",
        )
        deadline = self.clock.now() + cfg.settle_timeout_s
        maps = self._reader.fresh_maps(deadline)
        # "Object detected" comes as the jaws stall; a frame sampled just before may show no
        # pressure yet: read on (bounded) until both pads feel the grip it reports.
        while (
            result.object_detected
            and not self._reader.both_in_contact(maps)
            and self.clock.now() + 2 * cfg.frame_timeout_s < deadline
        ):
            maps = self._reader.fresh_maps(deadline)
        opening_mm = result.position_mm
        if not result.object_detected or closed_empty(opening_mm, cfg.closed_opening_mm):
            self._timeline.mark("done")
            return outcome_if_empty, maps, opening_mm
        self._timeline.mark("lift")
        self.arm.move_relative(
            (0.0, 0.0, cfg.lift_height_m),
            frame=Frame.BASE,
            speed_m_s=cfg.lift_speed_m_s,
            timeout_s=cfg.arm_timeout_s,
        )
        self._timeline.mark("done")
        return Outcome.LIFTED, maps, opening_mm

    def _report(
        self,
        outcome: Outcome,
        *,
        contact: ContactResult | None = None,
        analysis: CorrectionAnalysis | None = None,
        move: ToolMove | None = None,
        final_maps: PadMaps | None = None,
        final_opening_mm: float | None = None,
    ) -> GraspReport:
        in_contact = contact is not None and contact.glance is not None
        tolerances = self.config.tolerances
        return GraspReport(
            reactive=self.reactive,
            outcome=outcome,
            analysis=analysis,
            stable=None if analysis is None else is_stable(analysis.correction, tolerances),
            move=move,
            contact_maps=contact.glance if contact else None,
            final_maps=final_maps,
            forces_n=tuple(self._forces),
            contact_force_n=contact.force_n if contact and in_contact else None,
            contact_opening_mm=contact.state.position_mm if contact and in_contact else None,
            final_opening_mm=final_opening_mm,
            timeline=self._timeline.stamps,
            stale_frames_refused=self._reader.stale_refused,
            oldest_refused_frame_s=self._reader.oldest_refused_s,
        )


class ReactiveGrasp(_Grasp):
    """Paper 003's reactive grasp: one tactile correction move, then a full-force close."""

    reactive = True

    def run(self) -> GraspReport:
        cfg = self.config
        pregrasp_mm = self._start()
        contact = ForceRamp(self.gripper, self._reader, self.clock, cfg, self._timeline).run()
        self._forces.extend(contact.forces_n)
        if contact.outcome is not None or contact.glance is None:
            self._timeline.mark("done")
            return self._report(contact.outcome or Outcome.NO_OBJECT, contact=contact)
        glance = contact.glance
        analysis = analyse(
            glance.left, glance.right, contact.state.position_mm, cfg.pitch_mm, cfg.active_rtol
        )
        self._timeline.mark("stability_check")
        move: ToolMove | None = None
        if not is_stable(analysis.correction, cfg.tolerances):
            self._timeline.mark("release")
            finish_move(
                self.gripper,
                pregrasp_mm,
                speed_mm_s=cfg.open_speed_mm_s,
                force_n=cfg.min_force_n,
                timeout_s=cfg.gripper_move_timeout_s,
                doing="releasing for the correction",
            )
            move = tool_move(analysis.correction, cfg.limits)
            self._timeline.mark("correction")
            self.arm.move_relative(
                move.translation_m,
                move.rotation_rpy_rad,
                frame=move.frame,
                speed_m_s=cfg.correction_speed_m_s,
                angular_speed_rad_s=cfg.correction_angular_speed_rad_s,
                timeout_s=cfg.arm_timeout_s,
            )
        outcome, final_maps, opening_mm = self._final_close_and_lift(Outcome.LOST_AT_FINAL_CLOSE)
        return self._report(
            outcome,
            contact=contact,
            analysis=analysis,
            move=move,
            final_maps=final_maps,
            final_opening_mm=opening_mm,
        )


class NonReactiveGrasp(_Grasp):
    """The paper's baseline: close at the maximum force and lift, no correction."""

    reactive = False

    def run(self) -> GraspReport:
        self._start()
        outcome, final_maps, opening_mm = self._final_close_and_lift(Outcome.NO_OBJECT)
        return self._report(outcome, final_maps=final_maps, final_opening_mm=opening_mm)
