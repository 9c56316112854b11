"""The REMODEL proximity PIC's I2C master: its register routines, their timing and profiles.

The published program's VL6180X_ReadRegister / VL6180X_WriteRegister and its ready-bit wait
loops, as generators that yield the time each MSSP step takes (`ProximityTiming`) and act on
the bus when the step's last byte completes; `RemodelProximityFirmware` runs them. Split from
the firmware module at this seam: the line protocol and the main loop there, the I2C sequences
here.
"""

from __future__ import annotations

from collections.abc import Generator
from dataclasses import dataclass, replace

from graspio.emulators.i2c_bus import EmulatedI2CBus
from graspio.emulators.timing import FAST_FACTOR, select_profile
from graspio.protocols import vl6180x as reg
from graspio.protocols.remodel import BAUD, BYTE_BITS

__all__ = [
    "FAST_TIMING",
    "REFERENCE_TIMING",
    "TIMING_PROFILES",
    "PicHangError",
    "PicI2cRoutines",
    "ProximityTiming",
    "proximity_timing",
]


@dataclass(frozen=True)
class ProximityTiming:
    """PIC-side durations (s); the chips have their own profile, ``chip``."""

    byte_s: float = BYTE_BITS / BAUD
    i2c_bit_s: float = 1e-5
    op_delay_s: float = 50e-6
    ce_low_s: float = 5e-3
    ce_high_s: float = 5e-3
    chip: str = "reference"

    @property
    def i2c_byte_s(self) -> float:
        return 9 * self.i2c_bit_s

    @property
    def write_register_s(self) -> float:
        return 8 * self.op_delay_s + 4 * self.i2c_byte_s + 2 * self.i2c_bit_s

    @property
    def read_register_s(self) -> float:
        return 10 * self.op_delay_s + 5 * self.i2c_byte_s + 4 * self.i2c_bit_s


REFERENCE_TIMING = ProximityTiming()
FAST_TIMING = replace(
    REFERENCE_TIMING,
    byte_s=REFERENCE_TIMING.byte_s / FAST_FACTOR,
    i2c_bit_s=REFERENCE_TIMING.i2c_bit_s / FAST_FACTOR,
    op_delay_s=REFERENCE_TIMING.op_delay_s / FAST_FACTOR,
    ce_low_s=REFERENCE_TIMING.ce_low_s / FAST_FACTOR,
    ce_high_s=REFERENCE_TIMING.ce_high_s / FAST_FACTOR,
    chip="fast",
)
TIMING_PROFILES = {"reference": REFERENCE_TIMING, "fast": FAST_TIMING}


def proximity_timing(profile: str | ProximityTiming) -> ProximityTiming:
    """``"reference"``, ``"fast"`` (PIC durations / 10, chips "fast") or a `ProximityTiming`;
    `CommandRangeError` (a ValueError) naming the profiles otherwise."""
    return select_profile(profile, TIMING_PROFILES, ProximityTiming)


class PicHangError(Exception):
    """The PIC entered a loop it never leaves."""


class PicI2cRoutines:
    """The register routines; the firmware provides ``timing``, ``bus`` and ``_t`` (the PIC's
    time, which it advances by what each step yields)."""

    timing: ProximityTiming
    bus: EmulatedI2CBus
    _t: float

    def _wait_bit(self, address: int, index: int, bit: int) -> Generator[object, int | None, int]:
        """``do { v = read } while (!(v & bit))``: no timeout, as in the source."""
        while True:
            value, ok = yield from self._read_register(address, index)
            if not ok:
                raise PicHangError(
                    f"the chip at {address & 0x7F:#04x} stopped acknowledging while the firmware"
                    f" waited on register {index:#05x}: it spins for ever (reference §1.10)"
                )
            if value & bit:
                return value

    def _read_register(
        self, address: int, index: int
    ) -> Generator[object, int | None, tuple[int, bool]]:
        """VL6180X_ReadRegister: index write, STOP, START, one byte. (value, acknowledged);
        a NACKed address gives (0, False), as the source returns 0 with its error flag."""
        t, bus, target = self.timing, self.bus, _on_wire(address)
        d, bit, byte = t.op_delay_s, t.i2c_bit_s, t.i2c_byte_s
        yield 2 * d + bit + byte  # open, START, address+W
        if not bus.start(target << 1, self._t):
            bus.stop(self._t)
            yield bit + d  # gives up after I2C_TIMEOUT polls of the NACK flag, STOP, close
            return 0, False
        yield 2 * d + 2 * byte
        for part in reg.encode_index(index):
            if not bus.send(part, self._t):
                raise PicHangError(f"the chip at {target:#04x} refused an index byte")
        bus.stop(self._t)
        yield 3 * d + 2 * bit + 2 * byte  # STOP, START, address+R, the data byte
        bus.start(target << 1 | 1, self._t)  # this ACK is not checked
        value = bus.receive(ack=False, now=self._t)  # the idle bus (0xFF) if nobody answers
        bus.stop(self._t)
        yield 3 * d + bit
        return value, True

    def _write_register(
        self, address: int, index: int, value: int
    ) -> Generator[object, int | None, bool]:
        """VL6180X_WriteRegister: False when the address is NACKed (the source ignores it)."""
        t, bus, target = self.timing, self.bus, _on_wire(address)
        d, bit, byte = t.op_delay_s, t.i2c_bit_s, t.i2c_byte_s
        yield 2 * d + bit + byte  # open, START, address+W
        if not bus.start(target << 1, self._t):
            bus.stop(self._t)
            yield bit + d
            return False
        yield 3 * d + 3 * byte
        for part in reg.encode_index(index) + bytes((value,)):
            if not bus.send(part, self._t):
                raise PicHangError(
                    f"the chip at {target:#04x} refused a byte: the firmware waits on ACK"
                )
        bus.stop(self._t)
        yield 3 * d + bit
        return True


def _on_wire(address: int) -> int:
    """The 7-bit address the firmware reaches: it sends ``address << 1`` as a uint8."""
    return ((address << 1) & 0xFF) >> 1
