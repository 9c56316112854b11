"""The REMODEL proximity finger's PIC16F19176 firmware: up to four VL6180X on its I2C bus.

specs/README.md (REMODEL) settles reference §3.2 and §1.8; the PIC runs the published program
(``vl6180x_multiple_device``), step by step on an `EmulatedI2CBus` with `VL6180XChip` targets:

- Power-up: the pin manager drives the four chip-enable lines (RA6, RA7, RB0, RB1) low. Then, for
  each line in turn: CE low 5 ms, high 5 ms, read IDENTIFICATION__MODEL_ID at 0x29; if it is 0xB4
  the n-th chip found gets I2C_SLAVE__DEVICE_ADDRESS = 0x80 + 2 (n - 1). The firmware keeps that
  byte and puts ``address << 1`` (a uint8) on the wire, so it reaches the chips at 7-bit 0x00,
  0x02, 0x04, 0x06; the chips keep bits 6:0 of 0x212 and the emulated bus has no general call.
  Every chip found then gets ST's SR03 tuning (the Rev 1 0x0E3 / 0x0E4 = 00 / 04 pair, as this
  firmware writes it) and the recommended and optional public settings. FRESH_OUT_OF_RESET is
  never cleared, as in the source.
- Main loop: bytes wait in the 8-byte receive buffer and are taken one at a time. ``a``: for
  every chip, wait for RESULT__RANGE_STATUS bit 0 (ready) and write SYSRANGE__START = 1 (all
  chips start first, so they range in parallel); then for every chip poll
  RESULT__INTERRUPT_STATUS_GPIO bit 2, read RESULT__RANGE_VAL, write SYSTEM__INTERRUPT_CLEAR =
  7, wait for ready, take RESULT__RANGE_STATUS >> 4; send one byte per chip (range, 253, 254,
  255). ``b``: ``P001``. ``c``: the number of chips found. Anything else is ignored.
- Single shot per poll, as the source does: a reply comes when the slowest chip has finished
  its measurement (3.2 ms + convergence + 4.4 ms, the chip emulator's figure) and the register
  traffic after it is done. With the register timing below, a grey target at 50 mm (an 8.3 ms
  measurement) is answered about 13 ms after the poll by one chip, 21 ms by three and 25 ms by
  four (so four sensors cannot keep the host's 50 Hz); with no target every chip runs to the
  49 ms max convergence time and four answer after about 73 ms. Bring-up takes about 170 ms;
  polls received meanwhile wait in the buffer.
- Register timing (reference profile): MSSP at 100 kHz (SSP1ADD 0x4F at 32 MHz), 9 bit times a
  byte, and the source's 50 us delay between I2C operations: a register write takes 0.78 ms, a
  read (index write, STOP, START, read) 0.99 ms, an address NACK 0.26 ms. The bus actions of an
  operation happen at the moment its last data byte completes.
- Hangs (reference §1.10): the wait loops have no timeout and a NACKed read returns 0, so a chip
  that stops acknowledging (`power_glitch` puts it back at 0x29) leaves the PIC spinning for
  ever: the board then answers nothing until it is powered again (`hung`, `hang_reason`). A
  NACKed data byte also hangs it (the source waits on the ACK flag).

The ``fast`` profile divides every PIC duration by 10 and runs the chips' ``fast`` profile.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence

from graspio.emulators.device import BufferStats, OutputQueue, ReceiveRing
from graspio.emulators.firmware.remodel_pic import (
    PicHangError,
    PicI2cRoutines,
    ProximityTiming,
    proximity_timing,
)
from graspio.emulators.firmware.vl6180x import VL6180XChip
from graspio.emulators.i2c_bus import EmulatedI2CBus
from graspio.emulators.range_plant import NoTargetPlant, RangePlant
from graspio.protocols import vl6180x as reg
from graspio.protocols.remodel import (
    BAUD,
    MAX_PROXIMITY_SENSORS,
    POLL_COUNT,
    POLL_DATA,
    POLL_ID,
    PROXIMITY_ID,
    encode_count,
    encode_proximity_reply,
)

__all__ = [
    "CE_PINS",
    "NEW_ADDRESS_STEP",
    "NEW_BASE_ADDRESS",
    "SETUP_WRITES",
    "ProximityTiming",
    "RemodelProximityFirmware",
    "proximity_timing",
    "remodel_proximity",
]

CE_PINS = ("RA6", "RA7", "RB0", "RB1")
NEW_BASE_ADDRESS = 0x80
NEW_ADDRESS_STEP = 2
SETUP_WRITES: tuple[tuple[int, int], ...] = (
    reg.PRIVATE_SETTINGS_REV1 + reg.RECOMMENDED_PUBLIC_SETTINGS + reg.OPTIONAL_PUBLIC_SETTINGS
)
"""VL6180X_SetupRegisters, in the source's order."""
RX_BUFFER_BYTES = 8
"""The MCC EUSART driver's receive ring buffer."""
OUTPUT_CAPACITY = 1024
"""Replies waiting for the host (bytes): the firmware answers one poll at a time, so at most
one reply is on the line; the rest is what the host has not collected."""
_INTERRUPT_NEW_SAMPLE_BIT = 0x04  # the source tests bit 2, not the field == 4


_RX = object()  # what the program yields to wait for a received byte
_Program = Generator[object, int | None, None]


class RemodelProximityFirmware(PicI2cRoutines):
    """The proximity finger as a `ByteDevice`; ``start_s`` is power-up on the host's clock.

    ``sensors``: how many chips are fitted, on the first CE lines, or the CE pins that have one
    (``("RA6", "RB0", "RB1")``: a gap). A chip's ``sensor_id`` (what it asks the plant about) is
    its CE line's index, 0..3; replies come in detection order.
    """

    def __init__(
        self,
        *,
        sensors: int | Sequence[str] = MAX_PROXIMITY_SENSORS,
        plant: RangePlant | None = None,
        timing: str | ProximityTiming = "reference",
        start_s: float = 0.0,
        seed: int = 0,
        noise_mm: float = 1.0,
        bus: EmulatedI2CBus | None = None,
    ) -> None:
        pins = CE_PINS[:sensors] if isinstance(sensors, int) else tuple(sensors)
        if isinstance(sensors, int) and not 0 <= sensors <= MAX_PROXIMITY_SENSORS:
            raise ValueError(f"{sensors} sensors: the board has {MAX_PROXIMITY_SENSORS} CE lines")
        if len(set(pins)) != len(pins) or not set(pins) <= set(CE_PINS):
            raise ValueError(f"sensors must be distinct CE pins of {CE_PINS}, got {pins}")
        self.timing = proximity_timing(timing)
        self.plant: RangePlant = NoTargetPlant() if plant is None else plant
        self.bus = EmulatedI2CBus() if bus is None else bus
        self.chips: dict[str, VL6180XChip] = {}
        for pin in CE_PINS:
            if pin in pins:
                chip = VL6180XChip(
                    CE_PINS.index(pin),
                    plant=self.plant,
                    timing=self.timing.chip,
                    start_s=start_s,
                    seed=seed,
                    noise_mm=noise_mm,
                )
                self.chips[pin] = chip
                self.bus.attach(chip, ce_pin=pin, now=start_s)
            else:
                self.bus.add_pin(pin)
        self.addresses: list[int] = []
        """The addresses the firmware holds for the chips found (0x80, 0x82, ...)."""
        self.booted = False
        self.hung = False
        self.hang_reason = ""
        self.polls_answered = 0
        self._t = start_s
        self._now = start_s
        self._rx = ReceiveRing(RX_BUFFER_BYTES, self.timing.byte_s)
        self._out = OutputQueue(OUTPUT_CAPACITY)
        self._line_free_s = start_s
        self._waiting_rx = False
        self._program: _Program = self._main()

    @property
    def line_baud(self) -> int:
        """The PIC's 1 Mbaud UART (`graspio.protocols.remodel.BAUD`)."""
        return BAUD

    # -- ByteDevice ------------------------------------------------------------------------------

    def advance_to(self, now_s: float) -> None:
        self._now = max(self._now, now_s)
        while not self.hung:
            if self._waiting_rx:
                if not self._rx or self._rx.peek()[0] > now_s:
                    break
                arrived_s, byte = self._rx.pop()
                self._t = max(self._t, arrived_s)
                self._step(byte)
            elif self._t <= now_s:
                self._step(None)
            else:
                break

    def receive(self, data: bytes, now_s: float) -> None:
        self.advance_to(now_s)
        self._rx.push(data, now_s)

    @property
    def rx_overruns(self) -> int:
        """Bytes lost to a full receive buffer."""
        return self._rx.dropped_bytes

    def buffer_stats(self, now_s: float) -> BufferStats:
        return BufferStats.of(self._rx, self._out, now_s)

    def read_output(self, now_s: float) -> bytes:
        self.advance_to(now_s)
        return self._out.pop_due(now_s)

    def next_event_s(self) -> float | None:
        times = []
        ready = self._out.next_ready_s()
        if ready is not None:
            times.append(ready)
        if not self.hung:
            if not self._waiting_rx:
                times.append(self._t)
            elif self._rx:
                times.append(max(self._rx.peek()[0], self._t))
        return min(times) if times else None

    # -- fault injection -------------------------------------------------------------------------

    def power_glitch(self, pin: str, now_s: float) -> None:
        """The chip on ``pin`` loses power for an instant: it comes back at 0x29, un-tuned."""
        self.advance_to(now_s)
        chip = self.chips[pin]
        chip.set_enabled(False, now_s)
        chip.set_enabled(True, now_s)

    # -- the PIC program -------------------------------------------------------------------------

    def _step(self, value: int | None) -> None:
        try:
            request = self._program.send(value)
        except PicHangError as hang:
            self.hung, self.hang_reason = True, str(hang)
            return
        except StopIteration:  # pragma: no cover - the main loop never ends
            self.hung, self.hang_reason = True, "the program ended"
            return
        if request is _RX:
            self._waiting_rx = True
        else:
            assert isinstance(request, float)
            self._waiting_rx = False
            self._t += request

    def _main(self) -> _Program:
        t, bus = self.timing, self.bus
        for pin in CE_PINS:  # SYSTEM_Initialize: the CE outputs start low
            bus.set_pin(pin, False, self._t)
        for pin in CE_PINS:  # VL6180X_IdentifyDevices
            bus.set_pin(pin, False, self._t)
            yield t.ce_low_s
            bus.set_pin(pin, True, self._t)
            yield t.ce_high_s
            model_id, ok = yield from self._read_register(
                reg.DEFAULT_ADDRESS, reg.IDENTIFICATION__MODEL_ID
            )
            if ok and model_id == reg.MODEL_ID:
                new_address = NEW_BASE_ADDRESS + len(self.addresses) * NEW_ADDRESS_STEP
                yield from self._write_register(
                    reg.DEFAULT_ADDRESS, reg.I2C_SLAVE__DEVICE_ADDRESS, new_address
                )
                self.addresses.append(new_address)
        for address in self.addresses:  # VL6180X_SetupRegisters
            for index, value in SETUP_WRITES:
                yield from self._write_register(address, index, value)
        self.booted = True
        while True:
            byte = yield _RX
            letter = bytes((byte or 0,))
            if letter == POLL_DATA:
                readings = yield from self._measure_range()
                self._send(encode_proximity_reply(readings))
                self.polls_answered += 1
            elif letter == POLL_ID:
                self._send(PROXIMITY_ID)
            elif letter == POLL_COUNT:
                self._send(encode_count(len(self.addresses)))

    def _measure_range(self) -> Generator[object, int | None, list[tuple[int, int]]]:
        """VL6180X_MeasureRange: (status code, range mm) per chip, in detection order."""
        for address in self.addresses:
            yield from self._wait_bit(address, reg.RESULT__RANGE_STATUS, reg.RANGE_DEVICE_READY)
            yield from self._write_register(address, reg.SYSRANGE__START, reg.START_STOP)
        readings = []
        for address in self.addresses:
            yield from self._wait_bit(
                address, reg.RESULT__INTERRUPT_STATUS_GPIO, _INTERRUPT_NEW_SAMPLE_BIT
            )
            range_mm, _ = yield from self._read_register(address, reg.RESULT__RANGE_VAL)
            yield from self._write_register(address, reg.SYSTEM__INTERRUPT_CLEAR, reg.CLEAR_ALL)
            status = yield from self._wait_bit(
                address, reg.RESULT__RANGE_STATUS, reg.RANGE_DEVICE_READY
            )
            readings.append((status >> 4, range_mm))
        return readings

    def _send(self, reply: bytes) -> None:
        start = max(self._t, self._line_free_s)
        self._line_free_s = start + len(reply) * self.timing.byte_s
        self._out.put(self._line_free_s, reply)


def remodel_proximity(
    *,
    sensors: int | Sequence[str] = MAX_PROXIMITY_SENSORS,
    plant: RangePlant | None = None,
    timing: str | ProximityTiming = "reference",
    start_s: float = 0.0,
    seed: int = 0,
    noise_mm: float = 1.0,
) -> RemodelProximityFirmware:
    """The proximity finger, by its sensors-contract.md name."""
    return RemodelProximityFirmware(
        sensors=sensors, plant=plant, timing=timing, start_s=start_s, seed=seed, noise_mm=noise_mm
    )
