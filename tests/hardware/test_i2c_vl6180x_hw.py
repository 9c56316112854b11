"""A VL6180X at 0x29 behind a Bus Pirate or a USB-ISS on --port: init and one single-shot range."""

from __future__ import annotations

import pytest
from graspio.drivers.i2c_buspirate import BusPirateI2C
from graspio.drivers.i2c_usbiss import UsbIssI2C
from graspio.drivers.vl6180x import VL6180X

MODEL_ID = 0xB4  # IDENTIFICATION__MODEL_ID of every VL6180X


def _range_once(bus: BusPirateI2C | UsbIssI2C) -> None:
    sensor = VL6180X(bus)
    assert sensor.model_id() == MODEL_ID
    sensor.init()
    assert not sensor.fresh_out_of_reset()  # init took it out of its reset state
    reading = sensor.range_single_shot(timeout_s=1.0)
    assert 0 <= reading.raw_range_mm <= 255
    assert reading.range_mm is None or reading.range_mm == reading.raw_range_mm


@pytest.mark.hardware("buspirate")
def test_bus_pirate_vl6180x_init_and_single_shot(port: str) -> None:
    with BusPirateI2C(port) as bus:
        _range_once(bus)


@pytest.mark.hardware("usb-iss")
def test_usb_iss_vl6180x_init_and_single_shot(port: str) -> None:
    with UsbIssI2C(port) as bus:
        assert bus.firmware is not None  # opened by `with`: the version was read
        _range_once(bus)
