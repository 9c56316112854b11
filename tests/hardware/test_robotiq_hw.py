"""A Robotiq 2F-85/2F-140/Hand-E on --port: open, activate, open and close the jaws at a safe
speed and force, read the status. The jaws move: keep the fingers clear."""

from __future__ import annotations

import pytest
from graspio.drivers.interfaces import LifecycleState, MoveOutcome
from graspio.drivers.robotiq import RobotiqGripper

pytestmark = pytest.mark.hardware("robotiq")

SAFE_SPEED_MM_S = 30.0
SAFE_FORCE_N = 30.0


def test_open_activate_open_close_update(port: str) -> None:
    with RobotiqGripper(port) as gripper:
        assert gripper.lifecycle_state is LifecycleState.OPEN
        state = gripper.activate(timeout_s=15.0)
        assert state.activated and state.fault is None
        opened = gripper.open_jaws(SAFE_SPEED_MM_S, SAFE_FORCE_N)
        assert opened is not None and opened.outcome is MoveOutcome.AT_TARGET
        assert opened.position_mm == pytest.approx(gripper.stroke_mm, abs=3.0)
        closed = gripper.close_jaws(SAFE_SPEED_MM_S, SAFE_FORCE_N)
        assert closed is not None and closed.outcome is not MoveOutcome.FAULT
        assert closed.position_mm < opened.position_mm
        now = gripper.update()
        assert now.fault is None and now.timestamp_s >= closed.state.timestamp_s
        assert now.position_mm == pytest.approx(closed.position_mm, abs=1.0)
        gripper.open_jaws(SAFE_SPEED_MM_S, SAFE_FORCE_N)  # leave it open, as found on a bench
    assert gripper.lifecycle_state in {LifecycleState.CLOSED}  # `with` closed it
