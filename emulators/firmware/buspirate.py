"""Bus Pirate v3/v4 legacy firmware, binary I2C mode, in front of an emulated I2C bus.

A byte-level state machine (a `ByteDevice`) after `graspio.protocols.buspirate` and the
firmware's ``binI2C`` (specs reference §2.4):

- Power-up is the user terminal: printable bytes echo, CR answers ``\\r\\nHiZ>``, and 20 0x00 in
  a row enter BBIO (``BBIO1``). In BBIO each 0x00 answers ``BBIO1``; 0x02 enters I2C (``I2C1``);
  0x01/0x03/0x04/0x05 answer their mode's version string and enter a mode that only knows 0x00
  (back to BBIO) and 0x01; 0x0F answers 0x01 and the version banner, resets the peripherals and
  returns to the terminal; 0x40-0x5F (pin directions) and 0x80-0xFF (pin levels) drive AUX and CS
  and answer the pin byte; anything else answers 0x00 (self-tests, PWM and the ADC are not
  emulated).
- I2C mode as the protocol module says. AUX and CS are the bridge's chip-enable pins: a pin that
  is an input (the state after BBIO entry or a reset) reads high (the sensor board pulls CE up);
  0x4x, 0x09 and the BBIO pin commands drive them. Power and pull-ups are recorded only: the
  emulated sensor boards have their own supply and pull-ups.
- Time: bytes cross the UART at ``baud`` (10 bits a byte) in both directions; each I2C byte
  takes 9 clock periods at the configured speed (8 for 0x04, whose ACK/NACK is its own 1-bit
  command), START and STOP one each. Replies are released when their bytes have crossed the line;
  the chips see every bus event at the time it happens on the bus. ``timing="fast"`` divides all
  of these by 10. Speed after I2C entry: 100 kHz until 0x6x (assumed; the driver always sets it).
- Bounds: the receive path holds at most `INPUT_CAPACITY` bytes the firmware has not taken (a
  chunk is held until the firmware is done with it); the transmit side at most
  `OUTPUT_CAPACITY` bytes not yet collected. Past them bytes are dropped and counted
  (`buffer_stats`), as the FT232's buffers overrun, so a client writing faster than the baud
  meets a full FIFO, not a queue seconds long. Both fit the largest legitimate exchange: a 0x08
  of 5 + 4096 bytes and its 1 + 4096-byte answer (4096 is the firmware's own buffer, §2.4).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import Enum

from graspio.emulators.device import BufferStats, InputFifo, OutputQueue
from graspio.emulators.i2c_bus import EmulatedI2CBus
from graspio.emulators.timing import select_profile
from graspio.protocols import buspirate as bp

PINS = ("AUX", "CS")
BANNER = b"Bus Pirate v3.5 (graspio emulator)\r\nFirmware v6.1 r1676  Bootloader v4.4\r\nHiZ>"
_PROMPT = b"\r\nHiZ>"
_BITS_PER_UART_BYTE = 10
_AUX_BIT, _CS_BIT = 0x10, 0x08  # in the BBIO pin byte: 1|POWER|PULLUP|AUX|CS|MISO|CLK|MOSI
INPUT_CAPACITY = 4608
"""Receive bound (bytes): a 0x08 with 4096 write bytes (5 + 4096) and room to spare."""
OUTPUT_CAPACITY = 4608
"""Transmit bound (bytes): a 0x08 answer of 1 + 4096 bytes and room to spare."""


@dataclass(frozen=True, slots=True)
class BusPirateTiming:
    """The serial line's baud rate, and ``scale`` multiplying every duration ("fast": 0.1)."""

    baud: int = bp.DEFAULT_BAUD
    scale: float = 1.0

    @property
    def uart_byte_s(self) -> float:
        return _BITS_PER_UART_BYTE / self.baud * self.scale

    def i2c_bit_s(self, speed_khz: int) -> float:
        return self.scale / (speed_khz * 1e3)


TIMING_PROFILES = {"reference": BusPirateTiming(), "fast": BusPirateTiming(scale=0.1)}


def timing_profile(timing: str | BusPirateTiming) -> BusPirateTiming:
    return select_profile(timing, TIMING_PROFILES, BusPirateTiming)


class Mode(Enum):
    TERMINAL = "terminal"
    BBIO = "bbio"
    I2C = "i2c"
    SNIFFER = "sniffer"
    OTHER = "other"  # a binary mode that is not emulated (SPI, UART, 1-Wire, raw wire)


class BusPirateBridge:
    """A Bus Pirate on ``bus`` (a `ByteDevice`); AUX and CS are added to the bus as pins."""

    def __init__(
        self,
        bus: EmulatedI2CBus,
        *,
        timing: str | BusPirateTiming = "reference",
        start_s: float = 0.0,
    ) -> None:
        self.bus = bus
        self.timing = timing_profile(timing)
        for pin in PINS:
            bus.add_pin(pin, True)
        self._out = OutputQueue(OUTPUT_CAPACITY)
        self._rx = InputFifo(INPUT_CAPACITY, self.timing.uart_byte_s)
        self._tx_free = start_s
        self._start_s = start_s
        self._t = start_s  # the firmware's own time: it is busy until then
        self.mode = Mode.TERMINAL
        self._zeros = 0
        self._other_version = b""
        self._pending: list[int] = []  # bytes of the command being collected
        self.speed_khz = 100
        self.power = False
        self.pullups = False
        self._outputs = {pin: False for pin in PINS}  # False: input (reads high)
        self._latches = {pin: False for pin in PINS}
        self._alt_aux = False  # 0x09 0x20: "AUX" commands act on CS

    # -- observation ---------------------------------------------------------------------------
    def pin_level(self, pin: str) -> bool:
        return self._latches[pin] if self._outputs[pin] else True

    @property
    def line_baud(self) -> int:
        """The FT232's UART rate (``timing.baud``, 115200): the Bus Pirate answers no other."""
        return self.timing.baud

    # -- ByteDevice ----------------------------------------------------------------------------
    def advance_to(self, now_s: float) -> None:
        self.bus.advance_to(max(now_s, self._t))

    def receive(self, data: bytes, now_s: float) -> None:
        taken, start_s = self._rx.admit(data, max(now_s, self._start_s))
        byte_s = self.timing.uart_byte_s
        for k, byte in enumerate(taken):
            self._t = max(self._t, start_s + (k + 1) * byte_s)
            self._byte(byte)
        self._rx.hold_until(self._t)  # bytes wait while the firmware is busy with earlier ones

    def read_output(self, now_s: float) -> bytes:
        return self._out.pop_due(now_s)

    def next_event_s(self) -> float | None:
        return self._out.next_ready_s()

    def buffer_stats(self, now_s: float) -> BufferStats:
        return BufferStats.of(self._rx, self._out, now_s)

    # -- the firmware --------------------------------------------------------------------------
    def _reply(self, data: bytes) -> None:
        self._tx_free = max(self._tx_free, self._t) + len(data) * self.timing.uart_byte_s
        self._out.put(self._tx_free, data)

    def _byte(self, byte: int) -> None:
        if self.mode is Mode.TERMINAL:
            self._terminal(byte)
        elif self.mode is Mode.BBIO:
            self._bbio(byte)
        elif self.mode is Mode.I2C:
            if self._pending:
                self._continue(byte)
            else:
                self._i2c(byte)
        elif self.mode is Mode.SNIFFER:
            self.mode = Mode.I2C  # any byte ends the sniffer (nobody else drives this bus)
            self._reply(bytes((bp.OK,)))
        elif byte == bp.BBIO_RESET:
            self._enter_bbio()
        else:
            self._reply(self._other_version if byte == bp.VERSION else bytes((bp.FAILED,)))

    def _terminal(self, byte: int) -> None:
        if byte == 0x00:
            self._zeros += 1
            if self._zeros >= bp.ENTRY_ZEROS:
                self._enter_bbio()
            return
        self._zeros = 0
        if byte == 0x0D:
            self._reply(_PROMPT)
        elif 0x20 <= byte < 0x7F:
            self._reply(bytes((byte,)))

    def _enter_bbio(self) -> None:
        """BBIO entry resets the pins to inputs, as the firmware's bitbang mode starts."""
        self.bus.stop(self._t)  # SDA and SCL released
        self.mode = Mode.BBIO
        self._zeros = 0
        self._pending = []
        for pin in PINS:
            self._drive(pin, output=False)
        self._reply(bp.BBIO_VERSION)

    def _bbio(self, byte: int) -> None:
        if byte == bp.BBIO_RESET:
            self._reply(bp.BBIO_VERSION)
        elif byte == bp.BBIO_ENTER_I2C:
            self.mode = Mode.I2C
            self.speed_khz = 100
            self._reply(bp.I2C_VERSION)
        elif byte in bp.OTHER_MODE_VERSIONS:
            self.mode = Mode.OTHER
            self._other_version = bp.OTHER_MODE_VERSIONS[byte]
            self._reply(self._other_version)
        elif byte == bp.BBIO_HARDWARE_RESET:
            self._hardware_reset()
        elif byte & 0xE0 == 0x40:  # 010xxxxx: AUX|CS|MISO|CLK|MOSI directions, 1 = input
            self._drive("AUX", output=not byte & _AUX_BIT)
            self._drive("CS", output=not byte & _CS_BIT)
            self._reply(bytes((self._pin_byte(),)))
        elif byte & 0x80:  # 1|POWER|PULLUP|AUX|CS|MISO|CLK|MOSI levels
            self.power, self.pullups = bool(byte & 0x40), bool(byte & 0x20)
            self._drive("AUX", latch=bool(byte & _AUX_BIT))
            self._drive("CS", latch=bool(byte & _CS_BIT))
            self._reply(bytes((self._pin_byte(),)))
        else:
            self._reply(bytes((bp.FAILED,)))

    def _hardware_reset(self) -> None:
        self._reply(bytes((bp.OK,)))
        self.bus.stop(self._t)
        self.mode = Mode.TERMINAL
        self._zeros = 0
        self.power = self.pullups = False
        self._alt_aux = False
        for pin in PINS:
            self._drive(pin, output=False, latch=False)
        self._reply(b"\r\n" + BANNER)

    def _pin_byte(self) -> int:
        value = int(self.power) << 6 | int(self.pullups) << 5
        value |= int(self.pin_level("AUX")) << 4 | int(self.pin_level("CS")) << 3
        return value | 0x07  # MISO, CLK, MOSI: released, pulled high (bus idle)

    def _drive(self, pin: str, *, output: bool | None = None, latch: bool | None = None) -> None:
        before = self.pin_level(pin)
        if output is not None:
            self._outputs[pin] = output
        if latch is not None:
            self._latches[pin] = latch
        if self.pin_level(pin) != before:
            self.bus.set_pin(pin, self.pin_level(pin), self._t)

    # -- I2C mode ------------------------------------------------------------------------------
    def _i2c(self, byte: int) -> None:
        high = byte & 0xF0
        if byte == bp.EXIT_TO_BBIO:
            self._enter_bbio()
        elif byte == bp.VERSION:
            self._reply(bp.I2C_VERSION)
        elif byte == bp.START:
            self._bus_time(1)
            self.bus.start(None, self._t)
            self._reply(bytes((bp.OK,)))
        elif byte == bp.STOP:
            self._bus_time(1)
            self.bus.stop(self._t)
            self._reply(bytes((bp.OK,)))
        elif byte == bp.READ_BYTE:
            self._bus_time(8)
            self._reply(bytes((self.bus.receive(True, self._t),)))
        elif byte in (bp.ACK, bp.NACK):
            self._bus_time(1)
            self._reply(bytes((bp.OK,)))
        elif byte in (bp.WRITE_THEN_READ, bp.EXTENDED_AUX):
            self._pending = [byte]
            if byte == bp.EXTENDED_AUX:
                self._reply(bytes((bp.OK,)))
        elif byte == bp.SNIFFER:
            self.mode = Mode.SNIFFER
        elif high == bp.BULK_WRITE:
            self._pending = [byte]
            self._reply(bytes((bp.OK,)))
        elif high == bp.PERIPHERALS:
            config = bp.Peripherals.decode(byte)
            self.power, self.pullups = config.power, config.pullups
            self._drive("AUX", output=True, latch=config.aux)
            self._drive("CS", output=True, latch=config.cs)
            self._reply(bytes((bp.OK,)))
        elif high == bp.SPEED:
            self.speed_khz = bp.decode_speed(byte).khz
            self._reply(bytes((bp.OK,)))
        else:
            self._reply(bytes((bp.FAILED,)))

    def _continue(self, byte: int) -> None:
        command = self._pending[0]
        if command & 0xF0 == bp.BULK_WRITE:
            self._pending.append(byte)
            self._bus_time(9)
            acked = self.bus.send(byte, self._t)
            self._reply(bytes((bp.BIT_ACK if acked else bp.BIT_NACK,)))
            if len(self._pending) > bp.bulk_write_count(command):
                self._pending = []
        elif command == bp.EXTENDED_AUX:
            self._pending = []
            self._extended_aux(byte)
        else:
            self._pending.append(byte)
            self._write_then_read_byte()

    def _extended_aux(self, sub: int) -> None:
        pin = "CS" if self._alt_aux else "AUX"
        result = 1
        if sub == bp.ExtendedAux.LOW:
            self._drive(pin, output=True, latch=False)
        elif sub == bp.ExtendedAux.HIGH:
            self._drive(pin, output=True, latch=True)
        elif sub == bp.ExtendedAux.HIZ:
            self._drive(pin, output=False)
        elif sub == bp.ExtendedAux.READ:
            result = int(self.pin_level(pin))
        elif sub in (bp.ExtendedAux.USE_AUX, bp.ExtendedAux.USE_CS):
            self._alt_aux = sub == bp.ExtendedAux.USE_CS
        self._reply(bytes((result,)))

    def _write_then_read_byte(self) -> None:
        pending = self._pending
        if len(pending) < 5:
            return
        write_count, read_count = bp.decode_counts(bytes(pending[1:5]))
        if write_count > bp.MAX_WRITE_THEN_READ or read_count > bp.MAX_WRITE_THEN_READ:
            self._pending = []  # refused before any write byte is taken
            self._reply(bytes((bp.FAILED,)))
            return
        if len(pending) < 5 + write_count:
            return
        self._pending = []
        self._bus_time(1)
        self.bus.start(None, self._t)
        for byte in pending[5:]:
            self._bus_time(9)
            if not self.bus.send(byte, self._t):
                self._reply(bytes((bp.FAILED,)))  # and no STOP: the bus stays taken
                return
        data = bytearray()
        for _ in range(read_count):
            self._bus_time(9)
            data.append(self.bus.receive(True, self._t))
        self._bus_time(1)
        self.bus.stop(self._t)
        self._reply(bytes((bp.OK,)) + bytes(data))

    def _bus_time(self, bits: int) -> None:
        self._t += bits * self.timing.i2c_bit_s(self.speed_khz)
