"""What the demo says happened agrees with itself and with world truth (tools/demo_verdict.py)."""

from __future__ import annotations

from graspio.control.regrasp.report import GraspReport, Outcome
from graspio.emulators.world.faults import WorldFault
from graspio.tools.demo_verdict import verdict


def report(outcome: Outcome) -> GraspReport:
    return GraspReport(
        reactive=True,
        outcome=outcome,
        analysis=None,
        stable=None,
        move=None,
        contact_maps=None,
        final_maps=None,
        forces_n=(20.0, 235.0),
        contact_force_n=None,
        contact_opening_mm=None,
        final_opening_mm=None,
        timeline=(),
    )


def said(v: object) -> str:
    return " ".join(getattr(v, "lines", ()))


def test_a_held_lift_is_a_success() -> None:
    v = verdict(report(Outcome.LIFTED), success=True, lift_mm=200.0, held=True, fault=None)
    assert v.success and v.cause == "held"
    assert "Lifted and held: the object is 200 mm above where it stood" in said(v)


def test_a_lift_that_left_the_object_behind_never_says_lifted_and_held() -> None:
    v = verdict(report(Outcome.LIFTED), success=False, lift_mm=-760.0, held=False, fault=None)
    text = said(v)
    assert not v.success and v.cause == "dropped"
    assert "Lifted and held" not in text
    assert "760 mm below where it stood and not between the pads" in text
    assert "-760" not in text


def test_a_world_fault_is_not_a_grasp_outcome() -> None:
    fault = WorldFault(12.5, "o0", "moved at 1.16 m/s sideways")
    v = verdict(report(Outcome.LIFTED), success=False, lift_mm=-760.0, held=False, fault=fault)
    text = said(v)
    assert v.cause == "world-fault" and not v.success
    assert "The simulation failed, not the grasp" in text and "1.16 m/s" in text
    assert "did not hold" not in text and "Lifted" not in text


def test_an_ended_controller_and_an_error_say_so() -> None:
    v = verdict(report(Outcome.NO_OBJECT), success=False, lift_mm=0.1, held=False, fault=None)
    assert v.cause == "no-contact" and "(no object)" in said(v) and "where it stood" in said(v)
    v = verdict(None, success=False, lift_mm=0.0, held=False, fault=None, error="Timeout: x")
    assert v.cause == "error" and "The controller stopped: Timeout: x" in said(v)
