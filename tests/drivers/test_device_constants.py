"""Facts a driver and its firmware both state, held together (ARCHITECTURE.md "Device constants
on both sides of the bytes"): the BH8-280's gearing and joint ranges, which the emulator models
as mechanism, and the framed link's baud and idle rule."""

from __future__ import annotations

import pytest
from graspio.drivers import barrett_state as driver_hand
from graspio.drivers import framed_link as driver_link
from graspio.emulators.firmware import barrett_mechanism as firmware_hand
from graspio.emulators.firmware import framed_board as firmware_board


def test_the_bh8280_gearing_and_ranges_agree_on_both_sides() -> None:
    assert driver_hand.FINGER_RATIO == firmware_hand.J2_RATIO
    assert driver_hand.INNER_ENCODER_RATIO == firmware_hand.J2_ENCODER_RATIO
    assert driver_hand.OUTER_RATIO == firmware_hand.J3_RATIO
    assert driver_hand.SPREAD_RATIO == firmware_hand.SPREAD_RATIO
    assert pytest.approx(firmware_hand.INNER_MAX_RAD) == driver_hand.FINGER_MAX_RAD
    assert pytest.approx(firmware_hand.SPREAD_MAX_RAD) == driver_hand.SPREAD_MAX_RAD
    assert pytest.approx(firmware_hand.RAD_PER_COUNT) == driver_hand.RAD_PER_COUNT
    assert round(firmware_hand.SPREAD_FULL_COUNTS) == driver_hand.SPREAD_MAX_COUNT


def test_the_framed_link_baud_and_idle_rule_agree_on_both_sides() -> None:
    assert driver_link.DEFAULT_BAUD == firmware_board.DEFAULT_BAUD == 921_600
    assert driver_link.IDLE_ABANDON_S == firmware_board.IDLE_ABANDON_S
