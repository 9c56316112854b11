"""`graspio emulate` for the sensor boards, REMODEL fingers and I2C bridges, read by the real
drivers through the daemon's pty; and `graspio bench sensors --json`."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Callable

import pytest
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.interfaces import I2CBus
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelProximityFinger, RemodelTactileFinger
from graspio.drivers.tactile_pads import TactilePads
from graspio.drivers.vl6180x import VL6180X
from graspio.tools.daemons import EmulatorDaemon

pytestmark = pytest.mark.slow

GRASPIO = [sys.executable, "-m", "graspio.tools"]


def test_proximity_board_streams_through_the_daemon() -> None:
    daemon = EmulatorDaemon(["proximity", "--timing", "fast", "--surface-mm", "8"])
    with daemon, ProximityBoard(daemon.port) as board:
        board.activate(200)
        sample = board.read(1.0)
        assert [f.finger for f in sample.fingers] == [1, 2, 3]
        assert sample.lost_frames == 0


def test_tactile_pads_stream_two_pads() -> None:
    daemon = EmulatorDaemon(["tactile-pads", "--timing", "fast", "--press-kpa", "80"])
    with daemon, TactilePads(daemon.port) as pads:
        pads.activate(50)
        seen = {pads.read(1.0).pad_id for _ in range(4)}
        assert seen == {0, 1}


def test_remodel_fingers_answer_their_polls() -> None:
    tactile = EmulatorDaemon(["remodel-tactile", "--timing", "fast", "--press-kpa", "20"])
    with tactile, RemodelTactileFinger(tactile.port) as pad:
        assert pad.poll().taxels.shape == (5, 5)
    args = ["remodel-proximity", "--timing", "fast", "--sensors", "2", "--target-mm", "40"]
    with EmulatorDaemon(args) as daemon, RemodelProximityFinger(daemon.port) as finger:
        assert finger.sensor_count == 2
        ranges = finger.poll().ranges_mm
        assert len(ranges) == 2
        assert all(r is not None and 30 <= r <= 50 for r in ranges)


@pytest.mark.parametrize(("kind", "make"), [("buspirate", BusPirateI2C), ("usb-iss", UsbIssI2C)])
def test_bridges_reach_a_vl6180x(kind: str, make: Callable[[str], I2CBus]) -> None:
    with EmulatorDaemon([kind, "--timing", "fast", "--target-mm", "60"]) as daemon:
        bus = make(daemon.port)
        try:
            sensor = VL6180X(bus)
            assert sensor.model_id() == 0xB4
            sensor.init()
            reading = sensor.range_single_shot()
            assert reading.range_mm is not None and 50 <= reading.range_mm <= 70
        finally:
            bus.close()


def test_bench_sensors_json_is_one_object() -> None:
    done = subprocess.run(
        [*GRASPIO, "bench", "sensors", "--json", "--stream-seconds", "1", "--seconds", "0.3"],
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    result = json.loads(done.stdout)
    met = all(t["met"] for t in result["targets"].values())
    assert done.returncode == (0 if met else 3), done.stderr  # a missed target exits 3
    assert result["decode_ratio_to_1mbaud"] > 0
    assert isinstance(result["proximity_frames_lost_10s"], int)
    assert result["proximity_frames_received"] > 0
    assert set(result["vl6180x_ranges_per_s"]) == {"buspirate", "usb-iss"}
    assert all(rate > 0 for rate in result["vl6180x_ranges_per_s"].values())
