"""A REMODEL tactile or proximity finger on --port: identify, then a few polls."""

from __future__ import annotations

import pytest
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger

POLLS = 20


@pytest.mark.hardware("remodel-tactile")
def test_remodel_tactile_identifies_and_polls(port: str) -> None:
    with RemodelTactileFinger(port) as finger:
        assert finger.board_id is not None and finger.board_id.startswith("F")
        samples = [finger.poll() for _ in range(POLLS)]
        assert all(s.taxels.shape == (5, 5) for s in samples)
        stamps = [s.timestamp_s for s in samples]
        assert stamps == sorted(stamps)
        assert finger.timeouts == 0 and finger.frame_errors == 0


@pytest.mark.hardware("remodel-proximity")
def test_remodel_proximity_identifies_and_polls(port: str) -> None:
    with RemodelProximityFinger(port) as finger:
        assert finger.board_id is not None and finger.board_id.startswith("P")
        assert finger.sensor_count >= 1
        samples = [finger.poll() for _ in range(POLLS)]
        assert all(len(s.ranges) == finger.sensor_count for s in samples)
        assert finger.timeouts == 0 and finger.frame_errors == 0
