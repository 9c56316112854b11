"""What a UART does to bytes sent at one baud rate and sampled at another, and how a host learns
the rate a client set.

A real serial device has a UART at a fixed line rate; a client that opens the port at another
rate gets garbage, never a working link. A pty carries bytes whatever the termios speed says,
so the hosts put the mismatch back (issue 10, "Wire fidelity"):

- a device states its line rate as ``line_baud`` (an int); ``None`` means it has no UART on the
  line (a USB CDC device such as the USB-ISS or an SLCAN adapter ignores the baud rate a client
  sets, so nothing is garbled there);
- the pty host reads the client's rate back from the pty pair's termios through its own slave
  fd (`termios_speeds`), each time bytes cross; the in-process port knows its own ``baudrate``;
- on a mismatch the bytes are re-sampled bit by bit (`resample`): 8N1 frames, the receiver
  finds each start edge, samples the middle of each of its own bit times, and a frame whose
  stop bit reads 0 is a framing error. Deterministic: the same bytes at the same pair of rates
  always give the same garbage.
"""

from __future__ import annotations

import array
import contextlib
import fcntl
import termios
from typing import Final

__all__ = ["FramingError", "PtyLine", "line_baud_of", "resample", "termios_speeds"]

_TCGETS2: Final = 0x802C542A  # Linux: struct termios2, whose c_ispeed/c_ospeed are plain ints
_TERMIOS2_ISPEED, _TERMIOS2_OSPEED = 9, 10  # int indices, as pyserial's _set_special_baudrate
_BITS_PER_FRAME = 10  # 8N1: start, 8 data bits (LSB first), stop

# tcgetattr's speeds are B-constants; a table of the ones this platform defines.
_SPEED_OF_CONSTANT: Final = {
    getattr(termios, name): int(name[1:])
    for name in dir(termios)
    if name.startswith("B") and name[1:].isdigit()
}


class FramingError:
    """What a receiver does with a frame whose stop bit reads 0."""

    DROP: Final = "drop"  # the byte is discarded (a microcontroller's UART; Linux with IGNPAR)
    NUL: Final = "nul"  # the byte reads as 0x00 (Linux's n_tty without IGNPAR or PARMRK)


def line_baud_of(device: object) -> int | None:
    """The line rate ``device`` states (``line_baud``), or None: no UART, the baud is ignored.

    Each serial firmware states its own (issue 10): the Robotiq's Modbus line its configured
    baud (115200 by default), the Bus Pirate 115200, framed boards their ``settings.baud``
    (921600), REMODEL fingers 1 Mbaud; the USB-ISS and SLCAN adapters are USB CDC devices and
    state None (or nothing): the rate a client sets is ignored and nothing is garbled.
    """
    baud = getattr(device, "line_baud", None)
    if baud is None:
        return None
    if not isinstance(baud, int) or isinstance(baud, bool) or baud <= 0:
        raise ValueError(f"{type(device).__name__}.line_baud {baud!r} must be a positive int")
    return baud


def termios_speeds(fd: int) -> tuple[int, int]:
    """(input baud, output baud) of the tty ``fd`` is one end of, as plain numbers.

    Linux's TCGETS2 gives both as integers, custom rates (BOTHER, the termios2 path pyserial
    takes for rates without a B-constant) included; elsewhere the B-constants of tcgetattr are
    mapped back to numbers (0 for a constant this platform does not name).
    """
    buf = array.array("i", [0] * 64)  # struct termios2 is 44 bytes on Linux; room to spare
    with contextlib.suppress(OSError):
        fcntl.ioctl(fd, _TCGETS2, buf)
        return buf[_TERMIOS2_ISPEED], buf[_TERMIOS2_OSPEED]
    attrs = termios.tcgetattr(fd)
    return _SPEED_OF_CONSTANT.get(attrs[4], 0), _SPEED_OF_CONSTANT.get(attrs[5], 0)


def resample(
    data: bytes, *, sent_baud: int, read_baud: int, framing_error: str = FramingError.DROP
) -> tuple[bytes, int]:
    """The bytes a UART at ``read_baud`` reads from ``data`` sent back to back at ``sent_baud``.

    Returns (bytes read, framing errors). Equal rates give ``data`` unchanged. A rate of 0
    (termios B0, hang up) reads nothing. Time is kept in integer ticks of 1/(2 * sent * read)
    seconds, so the result is exact and the same on every machine: a sent bit lasts
    ``2 * read_baud`` ticks, a read bit ``2 * sent_baud``; the line idles high around the burst.
    """
    if sent_baud == read_baud or not data:
        return data, 0
    if sent_baud <= 0 or read_baud <= 0:
        return b"", 0
    bits = bytearray()
    for byte in data:
        bits.append(0)
        bits.extend((byte >> i) & 1 for i in range(8))
        bits.append(1)
    sent_bit = 2 * read_baud
    read_bit = 2 * sent_baud
    half = sent_baud
    end = len(bits) * sent_bit

    def level(tick: int) -> int:
        index = tick // sent_bit
        return bits[index] if index < len(bits) else 1

    out = bytearray()
    errors = 0
    tick = 0  # the receiver looks for a falling edge from here on
    while tick < end:
        # Falling edges happen only at sent-bit boundaries: the next 1 -> 0 at or after `tick`.
        index = -(-tick // sent_bit)
        while index < len(bits) and not (bits[index] == 0 and (index == 0 or bits[index - 1])):
            index += 1
        if index >= len(bits):
            break
        edge = index * sent_bit
        if level(edge + half):  # a glitch, not a start bit: look again after it
            tick = edge + half
            continue
        value = 0
        for bit in range(8):
            value |= level(edge + half + (bit + 1) * read_bit) << bit
        stop_at = edge + half + (_BITS_PER_FRAME - 1) * read_bit
        if level(stop_at):
            out.append(value)
        else:
            errors += 1
            if framing_error == FramingError.NUL:
                out.append(0)
        tick = stop_at
    return bytes(out), errors


class PtyLine:
    """The line between a pty's client and a device whose UART runs at ``device_baud``.

    The pty pair shares one termios, so the client's ``tcsetattr`` on its slave fd is read back
    on the host's own slave fd (``slave_fd``) each time bytes cross: a client that changes its
    rate mid-session is garbled from then on, as a real line would be. Bytes the device cannot
    frame are dropped (a microcontroller's UART flags and discards them); bytes the client
    cannot frame follow the client's termios: dropped with IGNPAR, else read as 0x00 (Linux).
    """

    def __init__(self, slave_fd: int, device_baud: int) -> None:
        self._fd = slave_fd
        self.device_baud = device_baud
        self.framing_errors = 0
        """Frames either side could not read (stop bit low), counted as a UART's FE flag is."""

    def from_client(self, data: bytes) -> bytes:
        _, client_out = termios_speeds(self._fd)
        out, errors = resample(data, sent_baud=client_out, read_baud=self.device_baud)
        self.framing_errors += errors
        return out

    def to_client(self, data: bytes) -> bytes:
        client_in, _ = termios_speeds(self._fd)
        if client_in == self.device_baud:
            return data
        ignpar = termios.tcgetattr(self._fd)[0] & termios.IGNPAR
        mode = FramingError.DROP if ignpar else FramingError.NUL
        out, errors = resample(
            data, sent_baud=self.device_baud, read_baud=client_in, framing_error=mode
        )
        self.framing_errors += errors
        return out
