"""The wrong-baud model (`uart_line.resample`) and reading a pty's rate back (`termios_speeds`)."""

from __future__ import annotations

import os
import tty

import pytest
from graspio.emulators.hosts.pty_os import set_speed
from graspio.emulators.hosts.uart_line import FramingError, line_baud_of, resample, termios_speeds
from graspio.protocols.crc import crc16_modbus_bytes
from hypothesis import given
from hypothesis import strategies as st

RATES = [9600, 19200, 38400, 57600, 115200, 230400, 460800, 921600, 1_000_000]
REQUESTS = [
    bytes.fromhex("090307d00003"),
    bytes.fromhex("091003e8000306090000000000"),
    bytes.fromhex("0904000000010000"),
]


@given(st.binary(max_size=64), st.sampled_from(RATES))
def test_the_same_rate_passes_every_byte(data: bytes, baud: int) -> None:
    assert resample(data, sent_baud=baud, read_baud=baud) == (data, 0)


@given(st.binary(max_size=64), st.sampled_from(RATES), st.floats(-0.03, 0.03))
def test_a_rate_within_three_percent_still_frames_every_byte(
    data: bytes, baud: int, off: float
) -> None:
    """A UART resynchronises on every start edge; 3 % drifts 0.3 bit by the stop bit."""
    assert resample(data, sent_baud=baud, read_baud=round(baud * (1 + off))) == (data, 0)


@pytest.mark.parametrize("sent", RATES)
@pytest.mark.parametrize("read", RATES)
@pytest.mark.parametrize("pdu", REQUESTS)
def test_a_modbus_frame_never_survives_another_standard_rate(
    sent: int, read: int, pdu: bytes
) -> None:
    if sent == read:
        return
    frame = pdu + crc16_modbus_bytes(pdu)
    for mode in (FramingError.DROP, FramingError.NUL):
        out, errors = resample(frame, sent_baud=sent, read_baud=read, framing_error=mode)
        assert out != frame
        if mode == FramingError.NUL:
            assert out.count(0) >= errors  # each framing error reads as 0x00
        # Deterministic: the same garbage every time.
        assert resample(frame, sent_baud=sent, read_baud=read, framing_error=mode) == (
            out,
            errors,
        )


def test_a_slow_sender_is_all_framing_errors_at_a_fast_receiver() -> None:
    out, errors = resample(b"\xff\x00\x55", sent_baud=9600, read_baud=115200)
    assert errors >= 3 and len(out) < 3


def test_a_hung_up_line_reads_nothing() -> None:
    assert resample(b"abc", sent_baud=0, read_baud=115200) == (b"", 0)
    assert resample(b"abc", sent_baud=115200, read_baud=0) == (b"", 0)


@pytest.mark.parametrize("baud", [9600, 115200, 921600, 1_000_000, 250_000, 123_457])
def test_a_rate_set_on_a_pty_is_read_back_as_a_number(baud: int) -> None:
    master, slave = os.openpty()
    try:
        tty.setraw(slave)
        set_speed(slave, baud)  # a B-constant where one exists, else termios2 BOTHER
        assert termios_speeds(slave) == (baud, baud)
        assert termios_speeds(master) == (baud, baud)  # the pair shares one termios
    finally:
        os.close(master)
        os.close(slave)


class _States:
    def __init__(self, baud: object) -> None:
        self.line_baud = baud


def test_a_device_states_its_rate_or_none() -> None:
    assert line_baud_of(_States(57600)) == 57600
    assert line_baud_of(_States(None)) is None
    assert line_baud_of(object()) is None
    for bad in (0, -1, 1.5, True, "115200"):
        with pytest.raises(ValueError, match="line_baud"):
            line_baud_of(_States(bad))


def test_each_serial_firmware_states_its_own_line_rate() -> None:
    from graspio.emulators.firmware.barrett_bus import barrett_bus  # noqa: PLC0415
    from graspio.emulators.firmware.i2c_bridges import bridge_with_sensors  # noqa: PLC0415
    from graspio.emulators.firmware.proximity_board import proximity_board  # noqa: PLC0415
    from graspio.emulators.firmware.remodel_proximity import remodel_proximity  # noqa: PLC0415
    from graspio.emulators.firmware.remodel_tactile import remodel_tactile  # noqa: PLC0415
    from graspio.emulators.firmware.robotiq import robotiq_bus  # noqa: PLC0415
    from graspio.emulators.firmware.tactile_pads import tactile_pads  # noqa: PLC0415
    from graspio.emulators.hosts.slcan_device import SlcanDevice  # noqa: PLC0415

    assert line_baud_of(robotiq_bus("2F-85")) == 115200  # the Robotiq's default
    assert line_baud_of(robotiq_bus("2F-85", baud=57600)) == 57600  # its configured rate
    assert line_baud_of(bridge_with_sensors("buspirate")) == 115200
    assert line_baud_of(bridge_with_sensors("buspirate", timing="fast")) == 115200
    assert line_baud_of(bridge_with_sensors("usb-iss")) is None  # USB CDC: the rate is ignored
    assert line_baud_of(proximity_board()) == 921600
    assert line_baud_of(tactile_pads()) == 921600
    assert line_baud_of(remodel_tactile()) == 1_000_000
    assert line_baud_of(remodel_proximity()) == 1_000_000
    assert line_baud_of(SlcanDevice(barrett_bus())) is None
