"""Bounded gripper moves for the re-grasp sequence (003_13855e38aa0055aa.txt §III, Fig. 3).

Written against the `Gripper` Protocol only. A move is sent with ``wait=False`` and then waited
for with the configured bound, so no wait is the driver's default; a move that ends in a fault,
or a status that carries a major fault, raises `DeviceFaultError` with the device's code.
"""

from __future__ import annotations

from graspio.drivers.errors import DeviceFaultError
from graspio.drivers.interfaces import Gripper, GripperState, MoveOutcome, MoveResult


def raise_on_fault(state: GripperState, doing: str) -> None:
    """Raise `DeviceFaultError` when ``state`` carries a major fault."""
    fault = state.fault
    if fault is not None and fault.major:
        raise DeviceFaultError(
            f"the gripper faulted while {doing}: 0x{fault.code:02X} {fault.name}, {fault.meaning}",
            fault.code,
            fault.name,
        )


def finish_move(
    gripper: Gripper,
    opening_mm: float,
    *,
    speed_mm_s: float,
    force_n: float,
    timeout_s: float,
    doing: str,
) -> MoveResult:
    """Move the jaws to ``opening_mm`` and wait (at most ``timeout_s``) for the move to end."""
    gripper.move_mm(opening_mm, speed_mm_s, force_n, wait=False)
    result = gripper.wait_for_motion(timeout_s)
    raise_on_fault(result.state, doing)
    if result.outcome is MoveOutcome.FAULT:
        fault = result.state.fault
        code, name = (fault.code, fault.name) if fault else (-1, "FAULT")
        raise DeviceFaultError(f"the gripper's move ended in a fault while {doing}", code, name)
    return result


def closed_empty(opening_mm: float, closed_opening_mm: float) -> bool:
    """Whether a resting opening says nothing is between the pads (they may touch each other,
    which both pads feel as contact)."""
    return opening_mm <= closed_opening_mm
