"""The Bus Pirate and USB-ISS emulators as byte state machines: golden exchanges, chip enables,
timing, the factory, and hypothesis robustness (arbitrary bytes never raise, and the documented
recovery always works)."""

from __future__ import annotations

import pytest
import serial
from graspio.emulators.firmware import buspirate, usb_iss
from graspio.emulators.firmware.buspirate import BusPirateBridge, Mode
from graspio.emulators.firmware.i2c_bridges import (
    Bridge,
    bridge_from_query,
    bridge_with_sensors,
    parse_sensor_option,
    sensor_chips,
)
from graspio.emulators.firmware.usb_iss import UsbIssBridge
from graspio.emulators.hosts.inprocess import (
    register_factory,
    register_url_scheme,
    unregister_factory,
)
from graspio.emulators.range_plant import WHITE, FixedTargetPlant
from graspio.protocols import buspirate as bp
from graspio.protocols import vl6180x as reg
from graspio.protocols.errors import CommandRangeError
from hypothesis import given, settings
from hypothesis import strategies as st

BYTE_S = 10 / 115200


def h(text: str) -> bytes:
    return bytes.fromhex(text)


class Host:
    """Sends bytes at a time of its choosing; collects what the bridge has sent by then."""

    def __init__(self, bridge: Bridge) -> None:
        self.bridge = bridge
        self.now = 0.0

    def send(self, data: bytes, wait_s: float = 0.05) -> bytes:
        self.bridge.advance_to(self.now)
        self.bridge.receive(data, self.now)
        self.now += wait_s
        self.bridge.advance_to(self.now)
        return self.bridge.read_output(self.now)


def pirate(*sensors: tuple[int, str | None], timing: str = "reference") -> Host:
    plant = FixedTargetPlant(50.0, WHITE)
    return Host(bridge_with_sensors("buspirate", sensors or ((0x29, None),), plant=plant,
                                    timing=timing))  # fmt: skip


def iss_host(*sensors: tuple[int, str | None], timing: str = "reference") -> Host:
    plant = FixedTargetPlant(50.0, WHITE)
    return Host(bridge_with_sensors("usb-iss", sensors or ((0x29, None),), plant=plant,
                                    timing=timing))  # fmt: skip


def i2c_mode(host: Host) -> Host:
    assert host.send(bytes(20)) == b"BBIO1"
    assert host.send(h("02")) == b"I2C1"
    return host


# -- Bus Pirate: golden exchanges ---------------------------------------------------------------


def test_bbio1_and_i2c1_handshake() -> None:
    host = pirate()
    assert host.send(bytes(19)) == b""  # the terminal needs 20 in a row
    assert host.send(h("00")) == b"BBIO1"
    assert host.send(h("00 00")) == b"BBIO1BBIO1"  # in BBIO every 0x00 answers
    assert host.send(h("02")) == b"I2C1"
    assert host.send(h("01")) == b"I2C1"  # the version, in I2C mode
    assert host.send(h("4F 62")) == h("01 01")  # power, pull-ups, AUX, CS; 100 kHz
    assert host.send(h("00")) == b"BBIO1"  # I2C mode exits to BBIO
    reply = host.send(h("0F"))
    assert reply[:1] == h("01") and reply.endswith(b"HiZ>")  # reset, back to the terminal
    assert host.bridge.mode is Mode.TERMINAL


def test_a_broken_run_of_zeros_does_not_enter_bbio() -> None:
    host = pirate()
    assert host.send(bytes(10) + b"x" + bytes(10)) == b"x"  # the terminal echoes
    assert host.send(h("0D")) == b"\r\nHiZ>"
    assert host.send(bytes(19)) == b""
    assert host.send(bytes(1)) == b"BBIO1"


def test_vl6180x_model_id_by_two_write_then_reads() -> None:
    host = i2c_mode(pirate())
    # §2.4: [0x52, idxH, idxL]/0 then [0x53]/1, a STOP in between
    assert host.send(h("08 00 03 00 00 52 00 00")) == h("01")
    assert host.send(h("08 00 01 00 01 53")) == h("01 B4")


def test_vl6180x_read_with_a_manual_repeated_start() -> None:
    host = i2c_mode(pirate())
    # START, bulk write 52 00 16 (FRESH_OUT_OF_RESET), START, bulk write 53, read, NACK, STOP
    reply = host.send(h("02 12 52 00 16 02 10 53 04 07 03"))
    assert reply == h("01 01 00 00 00 01 01 00 01 01 01")


def test_a_single_shot_as_bytes() -> None:
    host = i2c_mode(pirate())
    assert host.send(h("08 00 04 00 00 52 00 18 01")) == h("01")  # SYSRANGE__START = 1
    assert host.send(h("08 00 03 00 00 52 00 4F 08 00 01 00 01 53")) == h("01 01 04")  # ready
    host.send(h("08 00 03 00 00 52 00 62"))
    (range_mm,) = host.send(h("08 00 01 00 01 53"))[1:]
    assert 48 <= range_mm <= 54  # 50 mm white: r = d + 4 (1 - q)


def test_nack_for_an_absent_address() -> None:
    host = i2c_mode(pirate())
    assert host.send(h("08 00 01 00 01 55")) == h("00")  # 0x2A: nobody; the bus stays taken
    assert host.send(h("03")) == h("01")
    assert host.send(h("02 11 54 00 03")) == h("01 01 01 01 01")  # bulk: NACK per byte
    assert host.send(h("08 10 01 00 00")) == h("00")  # 4097 bytes: refused at once


def test_other_i2c_commands() -> None:
    host = i2c_mode(pirate())
    assert host.send(h("0F")) == b""  # the sniffer: silent until any byte
    assert host.send(h("55")) == h("01")
    assert host.send(h("63")) == h("01") and host.bridge.speed_khz == 400
    assert host.send(h("05 0A 50 70")) == h("00 00 00 00")  # unknown commands
    assert host.send(h("09 03")) == h("01 01")  # extended AUX: read AUX (floats high)


def test_aux_and_cs_drive_chip_enables() -> None:
    host = i2c_mode(pirate((0x30, "AUX"), (0x31, "CS")))
    chips = sensor_chips(host.bridge)
    assert host.send(h("4C")) == h("01")  # AUX and CS low
    assert enabled(host) == [False, False]
    assert host.send(h("4E")) == h("01")  # AUX high: chip 0 boots at 0x29
    assert enabled(host) == [True, False]
    assert host.send(h("08 00 04 00 00 52 02 12 30")) == h("01")  # 0x212 = 0x30
    assert host.send(h("4F")) == h("01")
    assert [c.address for c in chips] == [0x30, 0x29]
    assert host.send(h("09 00")) == h("01 01")  # extended AUX low
    assert enabled(host) == [False, True]
    assert host.send(h("00")) == b"BBIO1"  # BBIO entry: pins to inputs, the board pulls up
    assert enabled(host) == [True, True]
    assert [c.address for c in chips] == [0x29, 0x29]


def enabled(host: Host) -> list[bool]:
    return [c.enabled for c in sensor_chips(host.bridge)]


def test_bbio_pin_commands() -> None:
    host = pirate((0x29, "CS"))
    host.send(bytes(20))
    assert host.send(h("57")) == h("17")  # CS an output (latch low): CS reads low
    assert enabled(host) == [False]
    assert host.send(h("88")) == h("1F")  # CS high
    assert enabled(host) == [True]


def test_bus_pirate_reply_timing() -> None:
    bridge = pirate().bridge
    bridge.receive(bytes(20), 1.0)
    assert bridge.next_event_s() == pytest.approx(1.0 + 25 * BYTE_S)  # 20 in, BBIO1 out
    bridge.read_output(2.0)
    bridge.receive(h("02 62"), 2.0)  # I2C1, then 01 for the speed
    assert bridge.read_output(2.0 + 5 * BYTE_S) == b"I2C1"
    assert bridge.read_output(2.5) == h("01")
    bridge.receive(h("08 00 03 00 00 52 00 00"), 3.0)
    # 8 bytes in, then START + 3 bytes + STOP at 100 kHz (29 clocks), then 01 out
    assert bridge.next_event_s() == pytest.approx(3.0 + 9 * BYTE_S + 29e-5)


def test_fast_timing_divides_by_ten() -> None:
    bridge = pirate(timing="fast").bridge
    bridge.receive(bytes(20), 1.0)
    assert bridge.next_event_s() == pytest.approx(1.0 + 2.5 * BYTE_S)


# -- USB-ISS: golden exchanges ------------------------------------------------------------------


def iss_i2c(host: Host, io: str = "05") -> Host:
    assert host.send(h("5A 02 60") + h(io)) == h("FF 00")
    return host


def test_usb_iss_identity_and_mode() -> None:
    host = iss_host()
    assert host.send(h("5A 01")) == h("07 07 00")  # module 7, firmware 7, I/O mode
    assert host.send(h("5A 03")) == b"00000001"
    assert host.send(h("56 53 00 00 01")) == h("FF")  # I2C before I2C mode: nobody answers
    assert host.send(h("5A 02 60 05")) == h("FF 00")
    assert host.send(h("5A 01")) == h("07 07 60")
    assert host.send(h("5A 02 F0")) == h("00 05")  # an unknown mode


def test_i2c_ad2_write_and_read_as_bytes() -> None:
    host = iss_i2c(iss_host())
    chip = sensor_chips(host.bridge)[0]
    assert host.send(h("56 53 00 00 01")) == h("B4")  # IDENTIFICATION__MODEL_ID
    assert host.send(h("56 53 00 16 01")) == h("01")  # FRESH_OUT_OF_RESET
    assert host.send(h("56 52 00 16 01 00")) == h("01")  # write 0: acknowledged
    assert chip.register(reg.SYSTEM__FRESH_OUT_OF_RESET) == 0
    assert host.send(h("56 52 00 18 01 01")) == h("01")  # SYSRANGE__START = 1
    assert host.send(h("56 53 00 4F 01")) == h("04")  # new sample ready after 50 ms
    assert 48 <= host.send(h("56 53 00 62 01"))[0] <= 54
    assert host.send(h("56 55 00 00 02")) == h("FF FF")  # 0x2A: nobody; SDA floats high
    assert host.send(h("56 54 00 00 01 00")) == h("00")  # a write NACK


def test_usb_iss_other_i2c_commands() -> None:
    host = iss_i2c(iss_host())
    assert host.send(h("58 52")) == h("01") and host.send(h("58 54")) == h("00")  # I2C_TEST
    assert host.send(h("54 52 02 00 00")) == h("01")  # AD0: the index alone
    assert host.send(h("54 53 02")) == h("B4 01")  # AD0 read continues from it
    # AD1's one register byte is half a VL6180X index: the read continues at 0x002, then 0x003
    assert host.send(h("55 53 00 01")) == h("03")
    assert host.send(h("53 53")) == h("01")
    assert host.send(h("57 01 32 52 00 00 02 30 53 04 20 03")) == h("FF 01 B4")
    assert host.send(h("57 01 30 55 03")) == h("00 01")  # DIRECT: a NACK
    assert host.send(h("57 01 30 53 2F 2F 2F 2F 03")) == h("00 02")  # 64 bytes: overflow
    # an unknown primitive: 00 04, then deaf until a 10 ms gap
    assert host.send(h("57 01 55"), wait_s=0.002) == h("00 04")
    assert host.send(h("5A 01"), wait_s=0.002) == b""
    assert host.send(b"", wait_s=0.02) == b"" and host.send(h("5A 01")) == h("07 07 60")


def test_usb_iss_direct_without_stop_runs_at_the_gap() -> None:
    host = iss_i2c(iss_host())
    assert host.send(h("57 01 30 52"), wait_s=0.005) == b""
    assert host.send(b"", wait_s=0.01) == h("FF 00")  # 10 ms quiet: it runs, the bus stays taken
    assert host.send(h("57 02 30 53 04 20 03")) == h("FF 01 B4")  # RESTART continues


def test_a_partial_command_is_dropped_at_a_gap() -> None:
    host = iss_i2c(iss_host())
    assert host.send(h("56 53 00"), wait_s=0.02) == b""
    assert host.send(h("5A 01")) == h("07 07 60")


def test_usb_iss_pins_drive_chip_enables() -> None:
    host = iss_host((0x30, "IO1"), (0x31, "IO2"))
    chips = sensor_chips(host.bridge)
    assert enabled(host) == [True, True]  # inputs at power-up: CE pulled high
    iss_i2c(host, io="00")  # I/O1 and I/O2 outputs, low
    assert enabled(host) == [False, False]
    assert host.send(h("63 01")) == h("FF")
    assert enabled(host) == [True, False]
    assert host.send(h("56 52 02 12 01 30")) == h("01")
    assert host.send(h("63 03")) == h("FF") and host.send(h("64")) == h("0F")
    assert [c.address for c in chips] == [0x30, 0x29]
    assert host.send(h("5A 02 10 0A")) == h("FF 00")  # I/O change: inputs
    assert host.bridge.pin_level("IO1") and host.bridge.pin_level("IO2")


def test_usb_iss_reply_timing() -> None:
    bridge = iss_host().bridge
    bridge.receive(h("5A 01"), 1.0)
    assert bridge.next_event_s() == pytest.approx(1.001)  # one USB turnaround, no baud rate
    bridge.read_output(2.0)
    bridge.receive(h("5A 02 60 05"), 2.0)
    bridge.read_output(3.0)
    bridge.receive(h("56 53 00 62 01"), 3.0)
    # START, 52 00 62, RESTART, 53, one byte read, STOP: 1 + 27 + 1 + 9 + 9 + 1 clocks
    assert bridge.next_event_s() == pytest.approx(3.001 + 48e-5)


# -- the factory --------------------------------------------------------------------------------


def test_factory_addresses() -> None:
    bridge = bridge_with_sensors("buspirate", [(0x30, None), (0x29, "AUX"), (0x31, "CS")])
    chips = sensor_chips(bridge)
    assert [c.sensor_id for c in chips] == [0, 1, 2]
    assert [c.address for c in chips] == [0x30, 0x29, 0x29]  # CE sensors: moved by the host
    assert isinstance(bridge, BusPirateBridge)
    assert isinstance(bridge_with_sensors("usb-iss"), UsbIssBridge)
    assert buspirate.PINS == ("AUX", "CS") and usb_iss.PINS == ("IO1", "IO2")


@pytest.mark.parametrize(
    "sensors",
    [
        [(0x30, None), (0x30, "AUX")],
        [(0x30, "AUX"), (0x31, "AUX")],
        [(0x30, "IO1")],
        [(0x29, None), (0x30, "CS")],
        [(0x80, None)],
    ],
)
def test_factory_refuses_what_no_bring_up_can_fix(sensors: list[tuple[int, str | None]]) -> None:
    with pytest.raises(CommandRangeError):
        bridge_with_sensors("buspirate", sensors)


def test_sensor_option() -> None:
    assert parse_sensor_option("0x29") == (0x29, None)
    assert parse_sensor_option("48,ce=aux") == (0x30, "AUX")
    for bad in ("x", "0x30,pin=AUX", "0x30,ce=", "0x30,ce=AUX,ce=CS"):
        with pytest.raises(CommandRangeError):
            parse_sensor_option(bad)


def test_graspio_urls_build_bridges_from_a_query() -> None:
    register_url_scheme()
    register_factory("buspirate", lambda q: bridge_from_query("buspirate", q))
    register_factory("usb-iss", lambda q: bridge_from_query("usb-iss", q))
    try:
        query = "vl6180x=0x30&vl6180x=0x31,ce=AUX&timing=fast&target_mm=50&reflectivity=0.9"
        with serial.serial_for_url(
            f"graspio://buspirate?{query}", timeout=0.2, baudrate=115200
        ) as port:
            port.write(bytes(20) + h("02"))
            assert port.read(9) == b"BBIO1I2C1"
            port.write(h("08 00 03 00 00 60 00 00 08 00 01 00 01 61"))  # 0x30: model id
            assert port.read(3) == h("01 01 B4")
        with serial.serial_for_url("graspio://usb-iss", timeout=0.2) as port:
            port.write(h("5A 01"))
            assert port.read(3) == h("07 07 00")
        with pytest.raises(serial.SerialException):
            serial.serial_for_url("graspio://usb-iss?colour=red")
    finally:
        unregister_factory("buspirate")
        unregister_factory("usb-iss")


# -- robustness ---------------------------------------------------------------------------------

chunks = st.lists(st.tuples(st.binary(max_size=40), st.floats(0.0, 0.03)), max_size=25)


@settings(max_examples=150, deadline=None)
@given(chunks)
def test_bus_pirate_survives_any_bytes(stream: list[tuple[bytes, float]]) -> None:
    host = pirate((0x30, "AUX"), (0x29, "CS"))
    for data, wait in stream:
        assert isinstance(host.send(data, wait), bytes)
        assert isinstance(host.bridge, BusPirateBridge) and isinstance(host.bridge.mode, Mode)
    # Recovery: 0x08 takes at most 4 + 4096 bytes, so enough 0x00 always reach BBIO.
    zeros = 4 + bp.MAX_WRITE_THEN_READ + bp.ENTRY_ZEROS
    host.send(bytes(zeros), wait_s=5.0)  # ~4100 BBIO1 answers take 1.8 s
    assert host.bridge.mode == Mode.BBIO
    assert host.send(h("00")) == b"BBIO1"
    assert host.send(h("02")) == b"I2C1"
    assert host.send(h("4F 08 00 03 00 00 52 00 00 08 00 01 00 01 53")) == h("01 01 01 B4")


@settings(max_examples=150, deadline=None)
@given(chunks)
def test_usb_iss_survives_any_bytes(stream: list[tuple[bytes, float]]) -> None:
    host = iss_host((0x30, "IO1"), (0x29, "IO2"))
    for data, wait in stream:
        assert isinstance(host.send(data, wait), bytes)
    # Recovery: after a gap, a fresh command is understood.
    assert host.send(b"", wait_s=0.02) is not None
    host.bridge.read_output(host.now)
    assert host.send(h("5A 01"))[:2] == h("07 07")
    assert host.send(h("5A 02 60 05")) == h("FF 00")
    assert host.send(h("63 03")) == h("FF")
    assert host.send(h("56 53 00 00 01")) == h("B4")
