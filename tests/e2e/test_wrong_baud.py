"""A client at the wrong baud rate gets what a real UART gives it: garbage and no valid reply
(issue 10, "Wire fidelity"). The right rate still works, a USB CDC device ignores the rate, and
the in-process ``graspio://`` port follows its own ``baudrate`` the same way.
"""

from __future__ import annotations

import array
import fcntl
import os
import termios
import time
from collections.abc import Iterator

import pytest
import serial
from graspio.drivers.errors import DeviceTimeoutError
from graspio.drivers.proximity_board import ProximityBoard
from graspio.drivers.remodel import RemodelTactileFinger
from graspio.drivers.robotiq import RobotiqGripper
from graspio.emulators.firmware.i2c_bridges import bridge_with_sensors
from graspio.emulators.firmware.modbus_server import ModbusRtuServer
from graspio.emulators.firmware.proximity_board import proximity_board
from graspio.emulators.firmware.remodel_tactile import remodel_tactile
from graspio.emulators.firmware.robotiq import RobotiqFirmware, robotiq_bus
from graspio.emulators.hosts.inprocess import publishing, register_url_scheme
from graspio.emulators.hosts.pty_host import PtyHost
from graspio.emulators.hosts.uart_line import termios_speeds
from graspio.protocols import usb_iss
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.protocols.framed_messages import PROXIMITY_MAX_FINGERS

pytestmark = pytest.mark.slow

ANSWER_S = 5.0
# FC03 of the Robotiq status registers (2000, 3 registers) at slave 9, with its CRC.
STATUS_REQUEST = bytes.fromhex("090307d00003") + crc16_modbus_bytes(bytes.fromhex("090307d00003"))


def _robotiq() -> ModbusRtuServer[RobotiqFirmware]:
    return robotiq_bus("2F-85", timing="fast", start_s=time.monotonic())


def _valid_reply(reply: bytes) -> bool:
    return (
        len(reply) == 11
        and reply[:3] == b"\x09\x03\x06"
        and (crc16_modbus_bytes(reply[:9]) == reply[9:])
    )


def _split_speeds(fd: int, *, ispeed: int, ospeed: int) -> None:
    """Linux termios2: input and output rates set apart (BOTHER in CBAUD and in CIBAUD)."""
    cibaud, bother = 0o02003600000, 0o010000
    buf = array.array("i", [0] * 64)
    fcntl.ioctl(fd, 0x802C542A, buf)  # TCGETS2
    buf[2] = (buf[2] & ~(termios.CBAUD | cibaud)) | bother | (bother << 16)
    buf[9], buf[10] = ispeed, ospeed
    fcntl.ioctl(fd, 0x402C542B, buf)  # TCSETS2


@pytest.fixture
def robotiq_host() -> Iterator[tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]]]:
    device = _robotiq()
    with PtyHost(device, baud=115200).start() as host:
        yield host, device


def test_a_robotiq_driver_at_9600_gets_no_reply_and_at_115200_works(
    robotiq_host: tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]],
) -> None:
    host, _ = robotiq_host
    with (
        pytest.raises(DeviceTimeoutError),
        RobotiqGripper(host.path, baudrate=9600, response_timeout_s=0.2) as gripper,
    ):
        gripper.activate()
    assert host.line is not None and host.line.framing_errors > 0
    with RobotiqGripper(host.path, response_timeout_s=1.0) as gripper:
        assert gripper.activate().activated


@pytest.mark.parametrize("baud", [9600, 57600, 230400, 1_000_000])
def test_pyserial_at_another_rate_reads_garbage(
    robotiq_host: tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]], baud: int
) -> None:
    host, _ = robotiq_host
    with serial.Serial(host.path, baudrate=baud, timeout=0.3) as port:
        for _ in range(3):
            port.write(STATUS_REQUEST)
            assert not _valid_reply(port.read(64))
        assert termios_speeds(port.fileno()) == (baud, baud)  # what the host reads back
    with serial.Serial(host.path, baudrate=115200, timeout=ANSWER_S) as port:
        port.write(STATUS_REQUEST)
        assert _valid_reply(port.read(11))


def test_a_client_that_changes_rate_mid_session_loses_the_link(
    robotiq_host: tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]],
) -> None:
    host, _ = robotiq_host
    with serial.Serial(host.path, baudrate=115200, timeout=ANSWER_S) as port:
        port.write(STATUS_REQUEST)
        assert _valid_reply(port.read(11))
        port.baudrate = 19200
        port.timeout = 0.3
        port.write(STATUS_REQUEST)
        assert not _valid_reply(port.read(64))


def test_replies_to_a_client_receiving_at_the_wrong_rate_are_garbled(
    robotiq_host: tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]],
) -> None:
    """The request goes out at 115200 (the device answers), the client samples at 9600."""
    host, _ = robotiq_host
    fd = os.open(host.path, os.O_RDWR | os.O_NOCTTY)
    try:
        _split_speeds(fd, ispeed=9600, ospeed=115200)
        assert termios_speeds(fd) == (9600, 115200)
        termios.tcflush(fd, termios.TCIFLUSH)
        os.write(fd, STATUS_REQUEST)
        time.sleep(0.3)
        os.set_blocking(fd, False)
        try:
            reply = os.read(fd, 64)
        except BlockingIOError:
            reply = b""
    finally:
        os.close(fd)
    # A 9600 receiver spans twelve 115200 bits per bit: the 11-byte reply reads as a byte or two.
    assert not _valid_reply(reply) and 1 <= len(reply) < 11


def test_a_client_that_sets_no_rate_finds_the_devices(
    robotiq_host: tuple[PtyHost, ModbusRtuServer[RobotiqFirmware]],
) -> None:
    host, _ = robotiq_host
    fd = os.open(host.path, os.O_RDWR | os.O_NOCTTY)
    try:
        assert termios_speeds(fd) == (115200, 115200)
    finally:
        os.close(fd)


def test_a_custom_rate_is_read_through_termios2() -> None:
    """250000 has no B-constant: pyserial sets it with BOTHER through TCSETS2."""
    with PtyHost(_robotiq(), baud=250_000).start() as host:
        assert not hasattr(termios, "B250000")
        with serial.Serial(host.path, baudrate=250_000, timeout=ANSWER_S) as port:
            port.write(STATUS_REQUEST)
            assert _valid_reply(port.read(11))
        with serial.Serial(host.path, baudrate=230400, timeout=0.3) as port:
            port.write(STATUS_REQUEST)
            assert not _valid_reply(port.read(64))


def test_framed_boards_state_921600() -> None:
    board = proximity_board(timing="fast", start_s=time.monotonic())
    with PtyHost(board).start() as host:
        assert host.line is not None and host.line.device_baud == 921600
        with pytest.raises(DeviceTimeoutError), ProximityBoard(host.path, baudrate=115200):
            pass
        with ProximityBoard(host.path) as proximity:
            assert proximity.board.n_fingers == PROXIMITY_MAX_FINGERS


def test_remodel_states_one_megabaud() -> None:
    with PtyHost(remodel_tactile(start_s=time.monotonic())).start() as host:
        assert host.line is not None and host.line.device_baud == 1_000_000
        with pytest.raises(DeviceTimeoutError):
            RemodelTactileFinger(host.path, baudrate=921600, open_timeout_s=0.3).open()
        with RemodelTactileFinger(host.path, reply_timeout_s=0.5) as finger:
            assert finger.board_id == "F001"


@pytest.mark.parametrize("baud", [9600, 115200, 1_000_000])
def test_the_usb_iss_ignores_the_rate_as_usb_cdc_does(baud: int) -> None:
    bridge = bridge_with_sensors("usb-iss", [], timing="fast", start_s=time.monotonic())
    with PtyHost(bridge).start() as host:
        assert host.line is None
        with serial.Serial(host.path, baudrate=baud, timeout=ANSWER_S) as port:
            port.write(usb_iss.VERSION_REQUEST)
            reply = port.read(3)
    assert len(reply) == 3 and reply[0] == 7  # module id 7: the USB-ISS answered


@pytest.mark.parametrize(("baud", "works"), [(115200, True), (9600, False), (921600, False)])
def test_an_in_process_port_follows_its_baudrate(baud: int, works: bool) -> None:
    register_url_scheme()
    with (
        publishing("wrong-baud-robotiq", _robotiq(), baud=115200) as url,
        serial.serial_for_url(url, baudrate=baud, timeout=0.3) as port,
    ):
        port.write(STATUS_REQUEST)
        assert _valid_reply(port.read(64)) is works
