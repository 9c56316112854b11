"""The VL6180X register map and init tables against specs/reference/vl6180x-i2c-bridges-remodel.md
§1.1-1.5 and the VL6180X section of specs/README.md. Golden values are written out here, not
derived from the module under test."""

from __future__ import annotations

import re
from typing import Any

import pytest
from graspio.protocols import vl6180x
from graspio.protocols.errors import CommandRangeError, FrameError
from graspio.protocols.vl6180x import RangeStatus
from hypothesis import given
from hypothesis import strategies as st

# §1.2: index, width (bits), name.
GOLDEN_REGISTERS = [
    (0x000, 8, "IDENTIFICATION__MODEL_ID"),
    (0x011, 8, "SYSTEM__MODE_GPIO1"),
    (0x014, 8, "SYSTEM__INTERRUPT_CONFIG_GPIO"),
    (0x015, 8, "SYSTEM__INTERRUPT_CLEAR"),
    (0x016, 8, "SYSTEM__FRESH_OUT_OF_RESET"),
    (0x017, 8, "SYSTEM__GROUPED_PARAMETER_HOLD"),
    (0x018, 8, "SYSRANGE__START"),
    (0x01B, 8, "SYSRANGE__INTERMEASUREMENT_PERIOD"),
    (0x01C, 8, "SYSRANGE__MAX_CONVERGENCE_TIME"),
    (0x01E, 16, "SYSRANGE__CROSSTALK_COMPENSATION_RATE"),
    (0x024, 8, "SYSRANGE__PART_TO_PART_RANGE_OFFSET"),
    (0x02E, 8, "SYSRANGE__VHV_RECALIBRATE"),
    (0x031, 8, "SYSRANGE__VHV_REPEAT_RATE"),
    (0x03F, 8, "SYSALS__ANALOGUE_GAIN"),
    (0x040, 16, "SYSALS__INTEGRATION_PERIOD"),
    (0x04D, 8, "RESULT__RANGE_STATUS"),
    (0x04F, 8, "RESULT__INTERRUPT_STATUS_GPIO"),
    (0x050, 16, "RESULT__ALS_VAL"),
    (0x062, 8, "RESULT__RANGE_VAL"),
    (0x064, 8, "RESULT__RANGE_RAW"),
    (0x066, 16, "RESULT__RANGE_RETURN_RATE"),
    (0x07C, 32, "RESULT__RANGE_RETURN_CONV_TIME"),
    (0x096, 16, "RANGE_SCALER"),
    (0x10A, 8, "READOUT__AVERAGING_SAMPLE_PERIOD"),
    (0x212, 8, "I2C_SLAVE__DEVICE_ADDRESS"),
    (0x2A3, 8, "INTERLEAVED_MODE__ENABLE"),
]


@pytest.mark.parametrize(("address", "width", "name"), GOLDEN_REGISTERS)
def test_register_table(address: int, width: int, name: str) -> None:
    register = vl6180x.BY_NAME[name]
    assert (register.address, register.width) == (address, width)
    assert vl6180x.BY_ADDRESS[address] is register


def test_register_table_is_consistent() -> None:
    addresses = [r.address for r in vl6180x.REGISTERS]
    assert addresses == sorted(addresses)
    assert len(set(addresses)) == len(addresses)
    for r in vl6180x.REGISTERS:
        assert r.width in (8, 16, 32)
        assert r.access in ("r", "w", "rw")
    # No register overlaps the next one.
    for a, b in zip(vl6180x.REGISTERS, vl6180x.REGISTERS[1:], strict=False):
        assert a.address + a.size <= b.address, (a, b)
    assert vl6180x.BY_NAME["RESULT__RANGE_STATUS"].access == "r"
    assert vl6180x.BY_NAME["IDENTIFICATION__MODEL_ID"].access == "r"


def test_constants() -> None:
    assert vl6180x.DEFAULT_ADDRESS == 0x29
    assert vl6180x.MODEL_ID == 0xB4
    assert vl6180x.SYSRANGE__START == 0x018
    assert vl6180x.I2C_SLAVE__DEVICE_ADDRESS == 0x212
    assert vl6180x.RESULT__INTERRUPT_STATUS_GPIO == 0x04F


def test_index_is_big_endian() -> None:
    # §1.1: index MSB first. The little-endian bug (ST-19) would send 12 02.
    assert vl6180x.encode_index(0x0212) == b"\x02\x12"
    assert vl6180x.encode_index(0x0000) == b"\x00\x00"
    assert vl6180x.write_message(0x018, b"\x01") == b"\x00\x18\x01"
    assert vl6180x.write_message(0x0E3, b"\x01\x03") == b"\x00\xe3\x01\x03"
    assert vl6180x.decode_index(b"\x01\x0a\xff") == 0x010A
    assert vl6180x.encode_value(0x0063, 16) == b"\x00\x63"
    assert vl6180x.decode_value(b"\x00\x00\x10\x00") == 0x1000


def test_index_and_value_errors() -> None:
    with pytest.raises(CommandRangeError):
        vl6180x.encode_index(0x10000)
    with pytest.raises(FrameError):
        vl6180x.decode_index(b"\x01")
    with pytest.raises(CommandRangeError):
        vl6180x.encode_value(256, 8)
    with pytest.raises(CommandRangeError):
        vl6180x.encode_value(1, 12)
    with pytest.raises(FrameError):
        vl6180x.decode_value(b"\x00\x00\x00")


@given(st.integers(0, 0xFFFF), st.binary(max_size=8))
def test_index_round_trip(register: int, data: bytes) -> None:
    message = vl6180x.write_message(register, data)
    assert len(message) == 2 + len(data)
    assert vl6180x.decode_index(message) == register
    assert message[2:] == data


@given(st.sampled_from([8, 16, 32]), st.data())
def test_value_round_trip(width: int, data: st.DataObject) -> None:
    value = data.draw(st.integers(0, (1 << width) - 1))
    encoded = vl6180x.encode_value(value, width)
    assert len(encoded) == width // 8
    assert vl6180x.decode_value(encoded) == value


def test_range_status_codes() -> None:
    # §1.5
    assert RangeStatus.NO_ERROR == 0
    assert RangeStatus.EARLY_CONVERGENCE_ESTIMATE == 6
    assert RangeStatus.MAX_CONVERGENCE == 7
    assert RangeStatus.NO_TARGET_IGNORE == 8
    assert RangeStatus.MAX_SIGNAL_TO_NOISE_RATIO == 11
    assert RangeStatus.RAW_RANGING_ALGO_UNDERFLOW == 12
    assert RangeStatus.RANGING_ALGO_OVERFLOW == 15
    assert [int(s) for s in RangeStatus] == list(range(16))
    assert RangeStatus.NO_ERROR.valid and not RangeStatus.MAX_CONVERGENCE.valid
    assert RangeStatus.PLL2_LOCK.system_error and not RangeStatus.MAX_CONVERGENCE.system_error


def test_range_status_byte() -> None:
    assert vl6180x.parse_range_status(0x71) == (RangeStatus.MAX_CONVERGENCE, True)
    assert vl6180x.parse_range_status(0x19) == (RangeStatus.VCSEL_CONTINUITY_TEST, True)
    assert vl6180x.parse_range_status(0x00) == (RangeStatus.NO_ERROR, False)
    assert vl6180x.range_status_byte(12, True) == 0xC1
    with pytest.raises(CommandRangeError):
        vl6180x.range_status_byte(16, True)


def test_new_sample_ready_is_tested_as_equal_four() -> None:
    assert vl6180x.new_sample_ready(0x04)
    assert vl6180x.new_sample_ready(0x24)  # ALS bits do not matter
    assert not vl6180x.new_sample_ready(0xFF)  # a disconnected bus (§1.10)
    assert not vl6180x.new_sample_ready(0x00)
    assert not vl6180x.new_sample_ready(0x01)


def test_private_settings_both_variants() -> None:
    # §1.3, in order.
    rev2 = [
        (0x207, 0x01), (0x208, 0x01), (0x096, 0x00), (0x097, 0xFD), (0x0E3, 0x01), (0x0E4, 0x03),
        (0x0E5, 0x02), (0x0E6, 0x01), (0x0E7, 0x03), (0x0F5, 0x02), (0x0D9, 0x05), (0x0DB, 0xCE),
        (0x0DC, 0x03), (0x0DD, 0xF8), (0x09F, 0x00), (0x0A3, 0x3C), (0x0B7, 0x00), (0x0BB, 0x3C),
        (0x0B2, 0x09), (0x0CA, 0x09), (0x198, 0x01), (0x1B0, 0x17), (0x1AD, 0x00), (0x0FF, 0x05),
        (0x100, 0x05), (0x199, 0x05), (0x1A6, 0x1B), (0x1AC, 0x3E), (0x1A7, 0x1F), (0x030, 0x00),
    ]  # fmt: skip
    assert list(vl6180x.PRIVATE_SETTINGS_REV2) == rev2
    assert vl6180x.PRIVATE_SETTINGS == vl6180x.PRIVATE_SETTINGS_REV2
    rev1 = dict(vl6180x.PRIVATE_SETTINGS_REV1)
    assert (rev1[0x0E3], rev1[0x0E4]) == (0x00, 0x04)
    differing = {a for (a, v), (_, w) in zip(rev2, vl6180x.PRIVATE_SETTINGS_REV1, strict=True)
                 if v != w}  # fmt: skip
    assert differing == {0x0E3, 0x0E4}


def test_public_settings() -> None:
    assert list(vl6180x.RECOMMENDED_PUBLIC_SETTINGS) == [
        (0x011, 0x10), (0x10A, 0x30), (0x03F, 0x46), (0x031, 0xFF), (0x040, 0x63), (0x02E, 0x01),
    ]  # fmt: skip
    assert list(vl6180x.OPTIONAL_PUBLIC_SETTINGS) == [(0x01B, 0x09), (0x03E, 0x31), (0x014, 0x24)]


def test_address_register_keeps_bits_6_to_0() -> None:
    assert vl6180x.address_from_register(0x80) == 0x00  # REMODEL's first sensor
    assert vl6180x.address_from_register(0x86) == 0x06
    assert vl6180x.address_from_register(0x30) == 0x30
    assert vl6180x.address_register_value(0x30) == 0x30
    with pytest.raises(CommandRangeError):
        vl6180x.address_register_value(0x80)


def test_intermeasurement_period() -> None:
    assert vl6180x.intermeasurement_code(0.1) == 9  # 100 ms, AN4545's optional 0x01B = 09
    assert vl6180x.intermeasurement_code(0.01) == 0
    assert vl6180x.intermeasurement_code(2.55) == 254
    assert vl6180x.intermeasurement_code(0.104) == 9  # the nearest 10 ms step
    assert vl6180x.intermeasurement_period_s(9) == pytest.approx(0.1)


HOSTILE = [float("nan"), float("inf"), -float("inf"), 41.5, 41.0, True, None, "41", 1 + 0j]


@pytest.mark.parametrize("value", HOSTILE, ids=repr)
@pytest.mark.parametrize(
    "encode",
    [
        vl6180x.encode_index,
        vl6180x.address_register_value,
        lambda value: vl6180x.encode_value(value, 8),
        lambda value: vl6180x.range_status_byte(value, True),
        lambda value: vl6180x.write_message(value, b"\x01"),
    ],
    ids=["encode_index", "address_register_value", "encode_value", "range_status", "write"],
)
def test_hostile_numbers_are_refused_with_a_clean_message(encode: Any, value: object) -> None:
    """NaN once failed while formatting its own error (``{nan:#x}``); a fraction reached
    ``int.to_bytes``. Each is a CommandRangeError whose message names the value as given."""
    with pytest.raises(CommandRangeError) as refused:
        encode(value)
    assert repr(value) in str(refused.value)


@pytest.mark.parametrize("period_s", [float("nan"), float("inf"), 0.0, 0.004, 2.6, 10.0, -1.0])
def test_an_intermeasurement_period_it_cannot_hold_is_refused_not_clamped(period_s: float) -> None:
    with pytest.raises(CommandRangeError, match=re.escape("0.01..2.55 s")):
        vl6180x.intermeasurement_code(period_s)


@pytest.mark.parametrize("period_s", [True, None, "0.1"])
def test_an_intermeasurement_period_that_is_no_number_is_refused(period_s: object) -> None:
    with pytest.raises(CommandRangeError):
        vl6180x.intermeasurement_code(period_s)  # type: ignore[arg-type]


def test_register_values_and_addresses_at_their_bounds() -> None:
    assert vl6180x.encode_index(0xFFFF) == b"\xff\xff"
    assert vl6180x.address_register_value(0x7F) == 0x7F
    assert vl6180x.address_register_value(0x00) == 0x00  # REMODEL's first sensor (bits 6:0)
    assert vl6180x.encode_value(0xFFFF_FFFF, 32) == b"\xff\xff\xff\xff"
    for refused in (-1, 0x10000):
        with pytest.raises(CommandRangeError):
            vl6180x.encode_index(refused)
    with pytest.raises(CommandRangeError):
        vl6180x.encode_value(1 << 32, 32)
