"""A BarrettHand BH8-280 on the CAN channel --port (--can-interface: socketcan, slcan, ...):
census, activate (HI only if the pucks slept), read, and a small spread-free finger move."""

from __future__ import annotations

import math

import can
import pytest
from graspio.drivers.barrett_hand import BarrettHand
from graspio.drivers.interfaces import LifecycleState

pytestmark = pytest.mark.hardware("barrett")


def test_census_activate_and_read(port: str, can_interface: str) -> None:
    bus = can.Bus(interface=can_interface, channel=port, bitrate=1_000_000)
    with BarrettHand(bus, owns_bus=True) as hand:
        assert sorted(hand.pucks) == [11, 12, 13, 14]
        hand.activate()
        assert hand.lifecycle_state is LifecycleState.ACTIVE
        state = hand.update()
        assert len(state.positions_rad) == 4
        assert all(math.isfinite(p) for p in state.positions_rad)
        hand.open_digits()
        opened = hand.update()
        # every finger opened (or stayed open): none ends more closed than it was
        assert all(
            after <= before + 0.05
            for before, after in zip(state.positions_rad[:3], opened.positions_rad[:3], strict=True)
        )
    assert hand.lifecycle_state in {LifecycleState.CLOSED}  # `with` closed it
