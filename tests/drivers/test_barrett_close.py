"""BarrettHand lets go of everything it owns, also when the link died under it.

A real pty and python-can's own slcan adapter, because the leak is theirs together: python-can's
slcan shutdown writes "C" before closing its port, and once the daemon (the `PtyHost`) is gone
that write raises, leaving the pty's fd open. tests/conftest.py fails a test that leaks an fd.
"""

from __future__ import annotations

import time

import can
import pytest
from graspio.drivers.barrett_hand import BarrettHand, HandCensusError
from graspio.drivers.errors import DisconnectedError
from graspio.emulators.firmware.barrett_bus import barrett_bus
from graspio.emulators.hosts.pty_host import PtyHost
from graspio.emulators.hosts.slcan_device import SlcanDevice

pytestmark = pytest.mark.slow


def _slcan(host: PtyHost) -> can.BusABC:
    return can.Bus(interface="slcan", channel=host.path, bitrate=1_000_000, sleep_after_open=0)


def test_close_after_the_slcan_daemon_died_releases_the_port() -> None:
    host = PtyHost(SlcanDevice(barrett_bus(timing="fast", start_s=time.monotonic()))).start()
    try:
        hand = BarrettHand(_slcan(host), owns_bus=True, wake_settle_s=0.05)
        hand.open()
        hand.activate()
    finally:
        host.close()  # the daemon goes away with the hand active and the bus open
    with pytest.raises(DisconnectedError) as raised:
        hand.close()
    assert isinstance(raised.value.__cause__, can.CanError | OSError)  # wrapped, with from
    hand.close()  # a second close has nothing left to do, and does not raise
    # The fd check of tests/conftest.py proves python-can's port was closed after all.


def test_a_failed_open_in_a_with_block_releases_an_owned_bus() -> None:
    """A hand that mixes firmware: the census refuses it inside __enter__, which closes the bus."""
    mixed = barrett_bus(timing="fast", start_s=time.monotonic(), firmware_by_puck={12: 142})
    with PtyHost(SlcanDevice(mixed)).start() as host:
        bus = _slcan(host)
        with pytest.raises(HandCensusError), BarrettHand(bus, owns_bus=True):
            pytest.fail("open() should have refused a bus with no hand on it")
        assert bus._is_shutdown
