"""Robotiq status registers read as graspio's typed gripper state (robotiq-modbus.md §2.4-2.5)."""

from __future__ import annotations

from graspio.drivers import checks
from graspio.drivers.errors import DeviceFaultError
from graspio.drivers.interfaces import FaultInfo, GripperMotion, GripperState, MoveOutcome
from graspio.protocols.robotiq import (
    ActivationStatus,
    FaultCode,
    ModelSpec,
    ObjectStatus,
    RobotiqStatus,
)

_MOTION = {
    ObjectStatus.MOVING: GripperMotion.MOVING,
    ObjectStatus.CONTACT_OPENING: GripperMotion.OBJECT_OPENING,
    ObjectStatus.CONTACT_CLOSING: GripperMotion.OBJECT_CLOSING,
    ObjectStatus.AT_TARGET: GripperMotion.AT_TARGET,
}
_OUTCOME = {
    ObjectStatus.CONTACT_OPENING: MoveOutcome.OBJECT_OPENING,
    ObjectStatus.CONTACT_CLOSING: MoveOutcome.OBJECT_CLOSING,
    ObjectStatus.AT_TARGET: MoveOutcome.AT_TARGET,
}


def fault_info(code: int) -> FaultInfo | None:
    """The manual's reading of a gFLT value (None for 0x00)."""
    if code == 0:
        return None
    known = FaultCode.from_nibble(code)
    if isinstance(known, FaultCode):
        return FaultInfo(code, known.name, known.meaning, known.major)
    return FaultInfo(code, f"FAULT_0x{code:02X}", "fault code not in the manual", code >= 0x0A)


def move_outcome(status: RobotiqStatus) -> MoveOutcome | None:
    """How a move ended by gOBJ, or None while it goes on (read only with gGTO set)."""
    return _OUTCOME.get(ObjectStatus(status.gOBJ))


def gripper_state(status: RobotiqStatus, model: ModelSpec, timestamp_s: float) -> GripperState:
    """The snapshot for one status block; gOBJ is ignored while gGTO is clear (manual §4.4)."""
    if status.gSTA == ActivationStatus.COMPLETED and status.gGTO:
        motion = _MOTION[ObjectStatus(status.gOBJ)]
    else:
        motion = GripperMotion.STOPPED
    return GripperState(
        timestamp_s=timestamp_s,
        activated=status.gSTA == ActivationStatus.COMPLETED,
        activating=status.gSTA == ActivationStatus.IN_PROGRESS,
        motion=motion,
        requested_count=status.gPR,
        position_count=status.gPO,
        position_mm=model.count_to_mm(status.gPO),
        current_ma=10.0 * status.gCU,
        fault=fault_info(status.gFLT),
    )


def fault_error(slave_id: int, code: int, context: str) -> DeviceFaultError:
    """The error for gripper ``slave_id`` reporting fault ``code`` (not 0) in ``context``."""
    fault = fault_info(code)
    assert fault is not None
    return DeviceFaultError(
        f"gripper {slave_id} {context}: fault 0x{code:02X} {fault.name}, {fault.meaning}",
        code,
        fault.name,
    )


def checked_speed_mm_s(model: ModelSpec, value: object, default: float) -> float:
    """A jaw speed (mm/s) checked finite and within the model's range; None: ``default``."""
    if value is None:
        return default
    low, high = model.speed_mm_s
    return checks.finite_in_range(f"speed ({model.name})", value, low, high, unit="mm/s")


def checked_force_n(model: ModelSpec, value: object, default: float | None) -> float:
    """A force limit (N) checked finite and within the model's range; None: ``default``, or
    refused where there is no default (``default=None``: a force the caller must name)."""
    if value is None and default is not None:
        return default
    low, high = model.force_n
    return checks.finite_in_range(f"force ({model.name})", value, low, high, unit="N")
