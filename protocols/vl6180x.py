"""The VL6180X register map, status codes and init tables (specs/reference §1, specs README).

Register indices are 16 bits, sent most significant byte first; multi-byte registers are
big-endian (MSB at the lower index) and the device auto-increments the index after every data
byte, so one index starts a block read or write (§1.1). Field names follow the datasheet and the
ST API (``SYSRANGE__START``); the driver turns them into plain English.

The private "SR03" settings of AN4545 (§1.3) come in two published variants that differ only at
0x0E3/0x0E4: Rev 1 (ST API 3.0.0, Adafruit CircuitPython, the REMODEL firmware: 00/04) and Rev 2
(Pololu since 2021, Adafruit Arduino: 01/03). The driver writes Rev 2 (specs README); the emulator
accepts either.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import IntEnum

from graspio.protocols import checks
from graspio.protocols.errors import CommandRangeError, FrameError

DEFAULT_ADDRESS = 0x29  # 7-bit; 0x52 / 0x53 on the wire (§1.1)
MODEL_ID = 0xB4
INDEX_BYTES = 2
ADDRESS_MASK = 0x7F  # I2C_SLAVE__DEVICE_ADDRESS keeps bits 6:0 (specs README, REMODEL section)


@dataclass(frozen=True, slots=True)
class Register:
    """One register: 16-bit index, width in bits (8, 16 or 32), access ``"r"``, ``"w"``,
    ``"rw"``."""

    address: int
    width: int
    name: str
    access: str = "rw"

    @property
    def size(self) -> int:
        """Width in bytes."""
        return self.width // 8


# §1.2, in index order. Widths and access as the ST API header and the datasheet give them.
REGISTERS: tuple[Register, ...] = (
    Register(0x000, 8, "IDENTIFICATION__MODEL_ID", "r"),
    Register(0x001, 8, "IDENTIFICATION__MODEL_REV_MAJOR", "r"),
    Register(0x002, 8, "IDENTIFICATION__MODEL_REV_MINOR", "r"),
    Register(0x003, 8, "IDENTIFICATION__MODULE_REV_MAJOR", "r"),
    Register(0x004, 8, "IDENTIFICATION__MODULE_REV_MINOR", "r"),
    Register(0x006, 16, "IDENTIFICATION__DATE", "r"),
    Register(0x008, 16, "IDENTIFICATION__TIME", "r"),
    Register(0x010, 8, "SYSTEM__MODE_GPIO0"),
    Register(0x011, 8, "SYSTEM__MODE_GPIO1"),
    Register(0x012, 8, "SYSTEM__HISTORY_CTRL"),
    Register(0x014, 8, "SYSTEM__INTERRUPT_CONFIG_GPIO"),
    Register(0x015, 8, "SYSTEM__INTERRUPT_CLEAR", "w"),
    Register(0x016, 8, "SYSTEM__FRESH_OUT_OF_RESET"),
    Register(0x017, 8, "SYSTEM__GROUPED_PARAMETER_HOLD"),
    Register(0x018, 8, "SYSRANGE__START"),
    Register(0x019, 8, "SYSRANGE__THRESH_HIGH"),
    Register(0x01A, 8, "SYSRANGE__THRESH_LOW"),
    Register(0x01B, 8, "SYSRANGE__INTERMEASUREMENT_PERIOD"),
    Register(0x01C, 8, "SYSRANGE__MAX_CONVERGENCE_TIME"),
    Register(0x01E, 16, "SYSRANGE__CROSSTALK_COMPENSATION_RATE"),
    Register(0x021, 8, "SYSRANGE__CROSSTALK_VALID_HEIGHT"),
    Register(0x022, 16, "SYSRANGE__EARLY_CONVERGENCE_ESTIMATE"),
    Register(0x024, 8, "SYSRANGE__PART_TO_PART_RANGE_OFFSET"),
    Register(0x025, 8, "SYSRANGE__RANGE_IGNORE_VALID_HEIGHT"),
    Register(0x026, 16, "SYSRANGE__RANGE_IGNORE_THRESHOLD"),
    Register(0x02D, 8, "SYSRANGE__RANGE_CHECK_ENABLES"),
    Register(0x02E, 8, "SYSRANGE__VHV_RECALIBRATE"),
    Register(0x031, 8, "SYSRANGE__VHV_REPEAT_RATE"),
    Register(0x038, 8, "SYSALS__START"),
    Register(0x03A, 16, "SYSALS__THRESH_HIGH"),
    Register(0x03C, 16, "SYSALS__THRESH_LOW"),
    Register(0x03E, 8, "SYSALS__INTERMEASUREMENT_PERIOD"),
    Register(0x03F, 8, "SYSALS__ANALOGUE_GAIN"),
    Register(0x040, 16, "SYSALS__INTEGRATION_PERIOD"),
    Register(0x04D, 8, "RESULT__RANGE_STATUS", "r"),
    Register(0x04E, 8, "RESULT__ALS_STATUS", "r"),
    Register(0x04F, 8, "RESULT__INTERRUPT_STATUS_GPIO", "r"),
    Register(0x050, 16, "RESULT__ALS_VAL", "r"),
    Register(0x052, 16, "RESULT__HISTORY_BUFFER_0", "r"),
    Register(0x062, 8, "RESULT__RANGE_VAL", "r"),
    Register(0x064, 8, "RESULT__RANGE_RAW", "r"),
    Register(0x066, 16, "RESULT__RANGE_RETURN_RATE", "r"),
    Register(0x068, 16, "RESULT__RANGE_REFERENCE_RATE", "r"),
    Register(0x06C, 32, "RESULT__RANGE_RETURN_SIGNAL_COUNT", "r"),
    Register(0x070, 32, "RESULT__RANGE_REFERENCE_SIGNAL_COUNT", "r"),
    Register(0x074, 32, "RESULT__RANGE_RETURN_AMB_COUNT", "r"),
    Register(0x078, 32, "RESULT__RANGE_REFERENCE_AMB_COUNT", "r"),
    Register(0x07C, 32, "RESULT__RANGE_RETURN_CONV_TIME", "r"),
    Register(0x080, 32, "RESULT__RANGE_REFERENCE_CONV_TIME", "r"),
    Register(0x096, 16, "RANGE_SCALER"),
    Register(0x10A, 8, "READOUT__AVERAGING_SAMPLE_PERIOD"),
    Register(0x119, 8, "FIRMWARE__BOOTUP"),
    Register(0x120, 8, "FIRMWARE__RESULT_SCALER"),
    Register(0x212, 8, "I2C_SLAVE__DEVICE_ADDRESS"),
    Register(0x2A3, 8, "INTERLEAVED_MODE__ENABLE"),
)
BY_NAME: dict[str, Register] = {r.name: r for r in REGISTERS}
BY_ADDRESS: dict[int, Register] = {r.address: r for r in REGISTERS}

IDENTIFICATION__MODEL_ID = 0x000
SYSTEM__MODE_GPIO1 = 0x011
SYSTEM__INTERRUPT_CONFIG_GPIO = 0x014
SYSTEM__INTERRUPT_CLEAR = 0x015
SYSTEM__FRESH_OUT_OF_RESET = 0x016
SYSRANGE__START = 0x018
SYSRANGE__THRESH_HIGH = 0x019
SYSRANGE__THRESH_LOW = 0x01A
SYSRANGE__INTERMEASUREMENT_PERIOD = 0x01B
SYSRANGE__MAX_CONVERGENCE_TIME = 0x01C
SYSRANGE__VHV_RECALIBRATE = 0x02E
RESULT__RANGE_STATUS = 0x04D
RESULT__INTERRUPT_STATUS_GPIO = 0x04F
RESULT__RANGE_VAL = 0x062
RESULT__RANGE_RAW = 0x064
RESULT__RANGE_RETURN_RATE = 0x066
RESULT__RANGE_RETURN_CONV_TIME = 0x07C
READOUT__AVERAGING_SAMPLE_PERIOD = 0x10A
I2C_SLAVE__DEVICE_ADDRESS = 0x212

# SYSRANGE__START bits (§1.2): bit 0 start/stop, bit 1 continuous.
START_STOP = 0x01
MODE_CONTINUOUS = 0x02
# RESULT__RANGE_STATUS: bit 0 device ready, bits 7:4 error code.
RANGE_DEVICE_READY = 0x01
# RESULT__INTERRUPT_STATUS_GPIO / SYSTEM__INTERRUPT_CONFIG_GPIO range field (bits 2:0).
RANGE_INTERRUPT_MASK = 0x07
# SYSTEM__INTERRUPT_CLEAR bits.
CLEAR_RANGE = 0x01
CLEAR_ALS = 0x02
CLEAR_ERROR = 0x04
CLEAR_ALL = 0x07


class InterruptMode(IntEnum):
    """SYSTEM__INTERRUPT_CONFIG_GPIO / RESULT__INTERRUPT_STATUS_GPIO range field (bits 2:0)."""

    OFF = 0
    LEVEL_LOW = 1
    LEVEL_HIGH = 2
    OUT_OF_WINDOW = 3
    NEW_SAMPLE_READY = 4


class RangeStatus(IntEnum):
    """RESULT__RANGE_STATUS bits 7:4 (§1.5, ST API names). 9 and 10 are unused; 16 (wrap-around
    filter) exists only inside the ST API and never on the wire."""

    NO_ERROR = 0
    VCSEL_CONTINUITY_TEST = 1
    VCSEL_WATCHDOG_TEST = 2
    VCSEL_WATCHDOG = 3
    PLL1_LOCK = 4
    PLL2_LOCK = 5
    EARLY_CONVERGENCE_ESTIMATE = 6
    MAX_CONVERGENCE = 7
    NO_TARGET_IGNORE = 8
    UNUSED_9 = 9
    UNUSED_10 = 10
    MAX_SIGNAL_TO_NOISE_RATIO = 11
    RAW_RANGING_ALGO_UNDERFLOW = 12
    RAW_RANGING_ALGO_OVERFLOW = 13
    RANGING_ALGO_UNDERFLOW = 14
    RANGING_ALGO_OVERFLOW = 15

    @property
    def valid(self) -> bool:
        """Only status 0 is a measurement."""
        return self is RangeStatus.NO_ERROR

    @property
    def system_error(self) -> bool:
        """Codes 1-5: the device could not measure at all."""
        return 1 <= self.value <= 5


def range_status_byte(status: int, ready: bool) -> int:
    """RESULT__RANGE_STATUS from an error code and the device-ready bit."""
    status = checks.integral_in_range("range status", status, 0, 0x0F)
    return status << 4 | int(ready)


def parse_range_status(value: int) -> tuple[RangeStatus, bool]:
    """RESULT__RANGE_STATUS -> (error code, device ready)."""
    return RangeStatus(value >> 4 & 0x0F), bool(value & RANGE_DEVICE_READY)


def new_sample_ready(interrupt_status: int) -> bool:
    """The range field of RESULT__INTERRUPT_STATUS_GPIO says a new sample is ready: tested as
    ``== 4``, never ``!= 0``, since a disconnected bus reads 0xFF (§1.10, Pololu PR #15)."""
    return interrupt_status & RANGE_INTERRUPT_MASK == InterruptMode.NEW_SAMPLE_READY


# ---- index encoding (§1.1) -------------------------------------------------------------------
def encode_index(register: int) -> bytes:
    """The 16-bit register index, most significant byte first."""
    register = checks.integral_in_range("register index", register, 0, 0xFFFF)
    return bytes((register >> 8, register & 0xFF))


def decode_index(data: bytes) -> int:
    """The index at the start of a write transaction's data."""
    if len(data) < INDEX_BYTES:
        raise FrameError(f"a register index needs 2 bytes, got {len(data)}")
    return data[0] << 8 | data[1]


def encode_value(value: int, width: int) -> bytes:
    """A register value of ``width`` bits, big-endian."""
    if isinstance(width, bool) or width not in (8, 16, 32):
        raise CommandRangeError(f"register width {width!r} is not 8, 16 or 32")
    value = checks.integral_in_range(f"{width}-bit register value", value, 0, (1 << width) - 1)
    return value.to_bytes(width // 8, "big")


def decode_value(data: bytes) -> int:
    """A big-endian register value (1, 2 or 4 bytes)."""
    if len(data) not in (1, 2, 4):
        raise FrameError(f"a register value is 1, 2 or 4 bytes, got {len(data)}")
    return int.from_bytes(data, "big")


def write_message(register: int, data: bytes) -> bytes:
    """The data of one write transaction: index, then bytes for consecutive registers."""
    return encode_index(register) + bytes(data)


def address_register_value(new_address: int) -> int:
    """The byte for I2C_SLAVE__DEVICE_ADDRESS: a 7-bit address (Pololu's convention, §1.2).

    Any 7-bit value is encodable (the REMODEL firmware gives its sensors 0x00-0x06); which
    addresses a host may hand a chip is the driver's rule (`checks.i2c_address`)."""
    return checks.integral_in_range("I2C address", new_address, 0, ADDRESS_MASK)


def address_from_register(value: int) -> int:
    """The address a chip answers after 0x212 = ``value``: bits 6:0 (specs README)."""
    return value & ADDRESS_MASK


INTERMEASUREMENT_PERIOD_RANGE_S = (0.01, 2.55)
"""Periods SYSRANGE__INTERMEASUREMENT_PERIOD can hold: codes 0..254 (§1.4)."""


def intermeasurement_code(period_s: float) -> int:
    """SYSRANGE__INTERMEASUREMENT_PERIOD for ``period_s``: period = (code + 1) x 10 ms (§1.4,
    Pololu's convention), rounded to the nearest 10 ms step. A period outside 10..2550 ms is
    refused rather than clamped: a caller asking for 10 s would otherwise range every 2.55 s
    without knowing it."""
    low, high = INTERMEASUREMENT_PERIOD_RANGE_S
    period_s = checks.finite_in_range("intermeasurement period", period_s, low, high, unit="s")
    return max(0, min(254, round(period_s * 100.0) - 1))


def intermeasurement_period_s(code: int) -> float:
    return (code + 1) * 0.010


# ---- init tables (§1.3) ----------------------------------------------------------------------
def _private(e3: int, e4: int) -> tuple[tuple[int, int], ...]:
    return (
        (0x207, 0x01), (0x208, 0x01), (0x096, 0x00), (0x097, 0xFD), (0x0E3, e3), (0x0E4, e4),
        (0x0E5, 0x02), (0x0E6, 0x01), (0x0E7, 0x03), (0x0F5, 0x02), (0x0D9, 0x05), (0x0DB, 0xCE),
        (0x0DC, 0x03), (0x0DD, 0xF8), (0x09F, 0x00), (0x0A3, 0x3C), (0x0B7, 0x00), (0x0BB, 0x3C),
        (0x0B2, 0x09), (0x0CA, 0x09), (0x198, 0x01), (0x1B0, 0x17), (0x1AD, 0x00), (0x0FF, 0x05),
        (0x100, 0x05), (0x199, 0x05), (0x1A6, 0x1B), (0x1AC, 0x3E), (0x1A7, 0x1F), (0x030, 0x00),
    )  # fmt: skip


PRIVATE_SETTINGS_REV1 = _private(0x00, 0x04)  # ST API 3.0.0, Adafruit CircuitPython, REMODEL FW
PRIVATE_SETTINGS_REV2 = _private(0x01, 0x03)  # AN4545 Rev 2 (Pololu f94abcd, Adafruit #14)
PRIVATE_SETTINGS = PRIVATE_SETTINGS_REV2
# The registers where the two variants differ, and the values each may hold.
PRIVATE_VARIANTS: dict[int, tuple[int, int]] = {0x0E3: (0x00, 0x01), 0x0E4: (0x04, 0x03)}

RECOMMENDED_PUBLIC_SETTINGS: tuple[tuple[int, int], ...] = (
    (SYSTEM__MODE_GPIO1, 0x10),  # GPIO1 interrupt output, active low
    (READOUT__AVERAGING_SAMPLE_PERIOD, 0x30),  # 48: about 4.3 ms of readout averaging
    (0x03F, 0x46),  # SYSALS__ANALOGUE_GAIN: gain 1
    (0x031, 0xFF),  # SYSRANGE__VHV_REPEAT_RATE: every 255 ranges
    (0x040, 0x63),  # SYSALS__INTEGRATION_PERIOD high byte, as ST and REMODEL write it
    (SYSRANGE__VHV_RECALIBRATE, 0x01),  # one temperature calibration
)
OPTIONAL_PUBLIC_SETTINGS: tuple[tuple[int, int], ...] = (
    (SYSRANGE__INTERMEASUREMENT_PERIOD, 0x09),  # 100 ms
    (0x03E, 0x31),  # SYSALS__INTERMEASUREMENT_PERIOD: 500 ms
    (SYSTEM__INTERRUPT_CONFIG_GPIO, 0x24),  # new-sample-ready for range and ALS
)
