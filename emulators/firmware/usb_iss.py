"""Devantech USB-ISS in I2C mode, in front of an emulated I2C bus (a `ByteDevice`).

Commands as `graspio.protocols.usb_iss` describes them (specs reference §2.5). Choices where the
sources are silent, each marked so a measurement can replace it:

- Framing: a fixed-format command runs as soon as its last byte is in. I2C_DIRECT has no
  length: it runs at its first STOP primitive, or when the line has been quiet for ``gap_s``
  (the module "re-starts its internal command synchronization loop" after a gap, Devantech).
  After a gap a partial fixed-format command is dropped, unanswered; an unknown command byte,
  or an unknown I2C_DIRECT primitive (answered ``00 04``), makes the module ignore everything
  until the next gap.
- I2C_AD1 / I2C_AD2 reads: START, address+W, register, repeated START, address+R, n bytes
  (ACK all but the last), STOP (reference §5.6: unverified; the VL6180X serves both styles).
  A read whose address is not acknowledged answers n bytes of 0xFF (SDA floats high).
- A NACK inside I2C_DIRECT ends it: STOP, ``00 01``. A count of 0 or past a command's limit is
  refused without bus traffic (a write answers 0x00; a read answers n bytes of 0xFF).
- Power-up: I/O mode, every pin a digital input (mode byte 0x00); I2C commands outside an I2C
  mode find nobody on the bus. Firmware version 7; serial number ``serial_number``.
- Pins: in I2C mode I/O3 and I/O4 are SDA and SCL, so the chip-enable pins are ``IO1`` and
  ``IO2``. A pin configured as an output (ISS_MODE I/O type, then SETPINS) drives its level; an
  input, or a pin in use by the serial port, reads high (the sensor board pulls CE up).
- Time: USB CDC ignores the baud rate; each command costs ``turnaround_s`` of USB latency (half
  before it runs, half before its answer is released: one full-speed frame, assumed) plus its
  I2C time, 9 clock periods a byte at the mode's speed and one each for START, RESTART and STOP.
  ``timing="fast"`` divides these by 10 (not the gap).
- Bounds (assumed: the module's buffer sizes are not published): the receive path takes at
  most `INPUT_CAPACITY` bytes at one instant and holds them while the module is busy; a command
  still incomplete past `COMMAND_CAPACITY` bytes (only an I2C_DIRECT without STOP can be) is
  dropped with ``00 02`` (the documented buffer-overflow error) and the rest ignored until the
  next gap; answers wait in at most `OUTPUT_CAPACITY` bytes. Dropped bytes, and bytes ignored
  until a gap, are counted (`buffer_stats`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from graspio.emulators.device import BufferStats, InputFifo, OutputQueue
from graspio.emulators.i2c_bus import EmulatedI2CBus
from graspio.emulators.timing import select_profile
from graspio.protocols import usb_iss as iss
from graspio.protocols.errors import CommandRangeError, FrameError

PINS = ("IO1", "IO2")
_FLOAT = 0xFF
_OUTPUTS = (iss.IOType.OUTPUT_LOW, iss.IOType.OUTPUT_HIGH)
INPUT_CAPACITY = 1024
"""Receive bound (bytes): 16 full-speed USB packets of 64 bytes."""
COMMAND_CAPACITY = 256
"""The longest partial command kept: the longest fixed command is 5 + 60 bytes."""
OUTPUT_CAPACITY = 1024
"""Transmit bound (bytes): the longest answer is 64 bytes."""


@dataclass(frozen=True, slots=True)
class UsbIssTiming:
    turnaround_s: float = 1e-3
    gap_s: float = 10e-3
    scale: float = 1.0

    def i2c_bit_s(self, speed_khz: int) -> float:
        return self.scale / (speed_khz * 1e3)


TIMING_PROFILES = {"reference": UsbIssTiming(), "fast": UsbIssTiming(scale=0.1)}


def timing_profile(timing: str | UsbIssTiming) -> UsbIssTiming:
    return select_profile(timing, TIMING_PROFILES, UsbIssTiming)


class UsbIssBridge:
    """A USB-ISS on ``bus``; IO1 and IO2 are added to the bus as chip-enable pins."""

    def __init__(
        self,
        bus: EmulatedI2CBus,
        *,
        timing: str | UsbIssTiming = "reference",
        start_s: float = 0.0,
        serial_number: str = "00000001",
        firmware: int = 7,
    ) -> None:
        if len(serial_number) != iss.SERIAL_NUMBER_LEN or not serial_number.isascii():
            raise CommandRangeError("the serial number is 8 ASCII characters")
        self.bus = bus
        self.timing = timing_profile(timing)
        self.serial_number = serial_number.encode("ascii")
        self.firmware = firmware
        for pin in PINS:
            bus.add_pin(pin, True)
        self._out = OutputQueue(OUTPUT_CAPACITY)
        self._input = InputFifo(INPUT_CAPACITY)
        self._t = start_s
        self._rx = bytearray()
        self._last_rx_s = start_s
        self._discarding = False
        self.mode = iss.IO_MODE
        self.io_types = [iss.IOType.DIGITAL_INPUT] * 4
        self._latches = 0
        self.speed_khz = 100
        self.commands = 0  # commands answered, for tests

    @property
    def line_baud(self) -> None:
        """None: a USB CDC device, which ignores the baud rate a client sets."""
        return None

    # -- observation ---------------------------------------------------------------------------
    @property
    def i2c_enabled(self) -> bool:
        return self.mode & ~iss.SERIAL_FLAG in iss.I2C_MODES

    def free_pins(self) -> tuple[int, ...]:
        """Indices (0 = I/O1) of the pins the current mode leaves as I/O."""
        if self.mode == iss.IO_MODE:
            return (0, 1, 2, 3)
        if self.mode == iss.SERIAL_MODE:
            return (2, 3)  # I/O1 and I/O2 are the serial port
        if self.mode in iss.I2C_MODES:
            return (0, 1)  # I/O3 and I/O4 are SDA and SCL
        return ()  # I2C + serial, SPI

    def pin_level(self, pin: str) -> bool:
        index = iss.PINS.index(pin)
        if index in self.free_pins() and self.io_types[index] in _OUTPUTS:
            return bool(self._latches >> index & 1)
        return True  # an input, or a peripheral's line idling high

    # -- ByteDevice ----------------------------------------------------------------------------
    def advance_to(self, now_s: float) -> None:
        if (self._rx or self._discarding) and now_s >= self._last_rx_s + self.timing.gap_s:
            self._gap(self._last_rx_s + self.timing.gap_s)
        self.bus.advance_to(max(now_s, self._t))

    def receive(self, data: bytes, now_s: float) -> None:
        self.advance_to(now_s)
        if not data:
            return
        self._last_rx_s = now_s
        if self._discarding:
            self._input.dropped_bytes += len(data)  # ignored until the gap: lost all the same
            return
        data, _ = self._input.admit(data, now_s)
        self._rx += data
        while self._rx and not self._discarding:
            if not self._frame(now_s):
                break
        if len(self._rx) > COMMAND_CAPACITY:
            self._input.dropped_bytes += len(self._rx)
            self._rx.clear()
            self._discarding = True
            self._reply(now_s, bytes((iss.NACK, iss.DirectError.BUFFER_OVERFLOW)))
        self._input.hold_until(self._t)

    def buffer_stats(self, now_s: float) -> BufferStats:
        # The receive side is the USB FIFO plus the firmware's command buffer behind it.
        stats = BufferStats.of(self._input, self._out, now_s)
        return replace(
            stats,
            input_bytes=stats.input_bytes + len(self._rx),
            input_capacity=stats.input_capacity + COMMAND_CAPACITY,
        )

    def read_output(self, now_s: float) -> bytes:
        return self._out.pop_due(now_s)

    def next_event_s(self) -> float | None:
        events = [t for t in (self._out.next_ready_s(),) if t is not None]
        if self._rx and self._rx[0] == iss.I2C_DIRECT:
            events.append(self._last_rx_s + self.timing.gap_s)
        return min(events) if events else None

    # -- framing -------------------------------------------------------------------------------
    def _frame(self, now_s: float) -> bool:
        """Run the command at the head of the buffer if it is complete; False if it is not."""
        rx = self._rx
        if rx[0] == iss.I2C_DIRECT:
            end = _direct_end(bytes(rx))
            if end is None:
                return False
            self._run(bytes(rx[:end]), now_s)
            unknown = rx[end - 1] != iss.DirectOp.STOP
            del rx[:end]
            if unknown:  # the rest of that transfer is not understood either
                rx.clear()
                self._discarding = True
            return not unknown
        try:
            length = iss.request_length(bytes(rx))
        except FrameError:
            self._rx.clear()
            self._discarding = True
            return False
        if length is None or len(rx) < length:
            return False
        self._run(bytes(rx[:length]), now_s)
        del rx[:length]
        return True

    def _gap(self, t: float) -> None:
        if self._rx and self._rx[0] == iss.I2C_DIRECT:
            self._run(bytes(self._rx), t)
        self._rx.clear()
        self._discarding = False

    def _run(self, command: bytes, now_s: float) -> None:
        self._t = max(self._t, now_s + self.timing.turnaround_s * self.timing.scale / 2)
        reply = self._execute(command)
        if reply:
            self.commands += 1
            self._reply(now_s, reply)

    def _reply(self, now_s: float, reply: bytes) -> None:
        self._t = max(self._t, now_s)
        self._out.put(self._t + self.timing.turnaround_s * self.timing.scale / 2, reply)

    # -- commands ------------------------------------------------------------------------------
    def _execute(self, command: bytes) -> bytes:
        op = command[0]
        if op == iss.ISS_CMD:
            return self._iss(command)
        if op == iss.SETPINS:
            self._set_latches(command[1])
            return bytes((iss.ACK,))
        if op == iss.GETPINS:
            return bytes((sum(int(self.pin_level(p)) << i for i, p in enumerate(iss.PINS)),))
        if op == iss.I2C_TEST:
            if not self.i2c_enabled:
                return bytes((iss.NACK,))
            acked = self._start(command[1])
            self._stop()
            return bytes((iss.I2C_WRITE_OK if acked else iss.NACK,))
        if op == iss.I2C_DIRECT:
            return self._direct(command[1:])
        return self._registered(command)

    def _iss(self, command: bytes) -> bytes:
        sub = command[1]
        if sub == iss.ISS_VERSION:
            return iss.IssVersion(iss.MODULE_ID, self.firmware, self.mode).encode()
        if sub == iss.GET_SER_NUM:
            return self.serial_number
        if sub != iss.ISS_MODE or iss.mode_operand_count(command[2]) is None:
            return bytes((iss.NACK, iss.ModeError.UNKNOWN_COMMAND))
        mode, operands = command[2], command[3:]
        if mode != iss.IO_CHANGE:
            self.mode = mode
        configured: tuple[iss.IOType, ...] = tuple(self.io_types)
        if mode in (iss.IO_CHANGE, iss.IO_MODE) or mode in iss.I2C_MODES:
            configured = iss.decode_io_types(operands[0])
        elif mode == iss.SERIAL_MODE:
            configured = iss.decode_io_types(operands[2])
        for index in self.free_pins():
            self.io_types[index] = configured[index]
            if configured[index] in _OUTPUTS:
                bit = 1 << index
                high = configured[index] is iss.IOType.OUTPUT_HIGH
                self._latches = self._latches & ~bit | (bit if high else 0)
        if self.i2c_enabled and mode != iss.IO_CHANGE:
            self.speed_khz = iss.I2C_MODES[mode & ~iss.SERIAL_FLAG][0]
            self._stop()
        self._update_pins()
        return bytes((iss.ACK, 0x00))

    def _set_latches(self, bits: int) -> None:
        for i in self.free_pins():
            if self.io_types[i] in _OUTPUTS:
                self._latches = self._latches & ~(1 << i) | (bits & (1 << i))
        self._update_pins()

    def _update_pins(self) -> None:
        for pin in PINS:
            if self.bus.pin(pin) != self.pin_level(pin):
                self.bus.set_pin(pin, self.pin_level(pin), self._t)

    def _registered(self, command: bytes) -> bytes:
        """I2C_SGL, I2C_AD0, I2C_AD1, I2C_AD2: ``op addr [register] [n] [data]``."""
        op, address = command[0], command[1]
        read = bool(address & 1)
        if op == iss.I2C_SGL:
            index, count, data, limit = b"", 1, command[2:], 1
        else:
            head = {iss.I2C_AD0: 2, iss.I2C_AD1: 3, iss.I2C_AD2: 4}[op]
            index, count, data = command[2:head], command[head], command[head + 1 :]
            limit = _LIMITS[op][read]
        if not 1 <= count <= limit or not self.i2c_enabled:
            return bytes((_FLOAT,)) * count if read else bytes((iss.NACK,))
        if not read:
            ok = self._start(address) and all(self._send(b) for b in index + data)
            self._stop()
            return bytes((iss.I2C_WRITE_OK if ok else iss.NACK,))
        wrote = not index or (
            self._start(address & 0xFE) and all(self._send(b) for b in index)
        )  # then a repeated START
        if not (wrote and self._start(address)):
            self._stop()
            return bytes((_FLOAT,)) * count
        out = bytes(self._receive() for _ in range(count))
        self._stop()
        return out

    def _direct(self, ops: bytes) -> bytes:
        if not self.i2c_enabled:
            return bytes((iss.NACK, iss.DirectError.DEVICE_ERROR))
        data = bytearray()
        i = 0
        while i < len(ops):
            op = ops[i]
            i += 1
            if op in (iss.DirectOp.START, iss.DirectOp.RESTART):
                self._bus_time(1)
                self.bus.start(None, self._t)
            elif op == iss.DirectOp.STOP:
                self._stop()
            elif op == iss.DirectOp.NACK:
                pass  # the next read's last byte is NACKed: nothing the emulated bus needs
            elif op & 0xF0 == iss.DIRECT_READ:
                count = (op & 0x0F) + 1
                if len(data) + count > iss.DIRECT_MAX_READ:
                    self._stop()
                    return bytes((iss.NACK, iss.DirectError.BUFFER_OVERFLOW))
                data += bytes(self._receive() for _ in range(count))
            elif op & 0xF0 == iss.DIRECT_WRITE:
                chunk = ops[i : i + (op & 0x0F) + 1]
                i += len(chunk)
                if len(chunk) < (op & 0x0F) + 1:
                    self._stop()
                    return bytes((iss.NACK, iss.DirectError.BUFFER_UNDERFLOW))
                for byte in chunk:
                    if not self._send(byte):
                        self._stop()
                        return bytes((iss.NACK, iss.DirectError.DEVICE_ERROR))
            else:
                self._stop()
                return bytes((iss.NACK, iss.DirectError.UNKNOWN_COMMAND))
        return bytes((iss.ACK, len(data))) + bytes(data)

    # -- the bus -------------------------------------------------------------------------------
    def _bus_time(self, bits: int) -> None:
        self._t += bits * self.timing.i2c_bit_s(self.speed_khz)

    def _start(self, address_byte: int) -> bool:
        self._bus_time(1)
        self.bus.start(None, self._t)
        return self._send(address_byte)

    def _send(self, byte: int) -> bool:
        self._bus_time(9)
        return self.bus.send(byte, self._t)

    def _receive(self) -> int:
        self._bus_time(9)
        return self.bus.receive(True, self._t)

    def _stop(self) -> None:
        self._bus_time(1)
        self.bus.stop(self._t)


_LIMITS = {
    iss.I2C_AD0: (iss.AD0_MAX_WRITE, iss.AD0_MAX_READ),
    iss.I2C_AD1: (iss.AD1_MAX_WRITE, iss.AD1_MAX_READ),
    iss.I2C_AD2: (iss.AD2_MAX_WRITE, iss.AD2_MAX_READ),
}


def _direct_end(buffer: bytes) -> int | None:
    """Length of the I2C_DIRECT command at the head of ``buffer`` (through its first STOP, or an
    unknown primitive), or None while neither has arrived."""
    i = 1
    while i < len(buffer):
        op = buffer[i]
        i += 1
        if op == iss.DirectOp.STOP:
            return i
        if op & 0xF0 == iss.DIRECT_WRITE:
            i += (op & 0x0F) + 1
        elif op not in (iss.DirectOp.START, iss.DirectOp.RESTART, iss.DirectOp.NACK) and (
            op & 0xF0 != iss.DIRECT_READ
        ):
            return i
    return None
