"""Modbus RTU framing (Modbus over Serial Line V1.02 §2.5.1) with content-based decoding.

An RTU frame is ``slave id, PDU, CRC-16`` of at most 256 bytes. The standard separates frames by
3.5 characters of silence, but USB converters, OS drivers and pseudo-terminals destroy that timing
(specs/reference/reliability.md §2.3, §3), so `RtuDecoder` finds frames by content: it knows the
length of every frame it serves from the first bytes, and a frame is accepted only when its CRC
matches. A candidate that fails is garbage; the decoder hunts on from the next byte, so garbage
before, inside or after a frame never costs a later valid frame.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import Enum

from graspio.protocols.crc import crc16_modbus
from graspio.protocols.errors import ChecksumError, CommandRangeError, FrameError
from graspio.protocols.modbus_pdu import (
    EXCEPTION_CODES,
    EXCEPTION_FLAG,
    Request,
    Response,
    encode_request,
    encode_response,
)

MAX_ADU_BYTES = 256
MIN_ADU_BYTES = 4
MAX_SLAVE_ID = 247
_BROADCAST_FUNCTIONS = frozenset((0x06, 0x10))


class Role(Enum):
    """Which side's frames a decoder reads: a server reads requests, a client responses."""

    REQUESTS = "requests"
    RESPONSES = "responses"


@dataclass(frozen=True, slots=True)
class RtuFrame:
    """One CRC-checked frame: the slave id and the PDU (function code first)."""

    slave_id: int
    pdu: bytes

    @property
    def function(self) -> int:
        return self.pdu[0]


def encode_frame(slave_id: int, pdu: bytes) -> bytes:
    """The RTU frame around PDU bytes: slave id first, CRC (low byte first) last."""
    if isinstance(slave_id, bool) or not isinstance(slave_id, int):
        raise CommandRangeError(f"slave id {slave_id!r} is not an integer in 0..{MAX_SLAVE_ID}")
    if not 0 <= slave_id <= MAX_SLAVE_ID:
        raise CommandRangeError(f"slave id {slave_id} is outside 0..{MAX_SLAVE_ID}")
    if not 1 <= len(pdu) <= MAX_ADU_BYTES - 3:
        raise CommandRangeError(f"a {len(pdu)}-byte PDU does not fit an RTU frame")
    body = bytes((slave_id,)) + pdu
    crc = crc16_modbus(body)
    return body + bytes((crc & 0xFF, crc >> 8))


def encode_request_frame(slave_id: int, request: Request) -> bytes:
    """A request frame; slave id 0 (broadcast) carries writes only (Serial Line §2.2)."""
    pdu = encode_request(request)
    if slave_id == 0 and pdu[0] not in _BROADCAST_FUNCTIONS:
        raise CommandRangeError(f"function 0x{pdu[0]:02X} cannot be broadcast: only writes can")
    return encode_frame(slave_id, pdu)


def encode_response_frame(slave_id: int, response: Response) -> bytes:
    """A response frame; nothing answers a broadcast, so slave id 0 is refused."""
    if slave_id == 0:
        raise CommandRangeError("no device answers from slave id 0 (broadcast)")
    return encode_frame(slave_id, encode_response(response))


def decode_frame(frame: bytes) -> RtuFrame:
    """Check one whole frame (CRC included) and split it; for callers that already framed it."""
    if not MIN_ADU_BYTES <= len(frame) <= MAX_ADU_BYTES:
        raise FrameError(f"a {len(frame)}-byte RTU frame is outside {MIN_ADU_BYTES}..256 bytes")
    if crc16_modbus(frame) != 0:
        raise ChecksumError(f"CRC mismatch in {frame.hex(' ')}")
    return RtuFrame(frame[0], bytes(frame[1:-2]))


# A frame's length from its first bytes. None: more bytes are needed to tell. 0: no frame of
# this role can start here.
_NEED_MORE = None
_IMPOSSIBLE = 0

_FIXED_REQUEST = {0x03: 8, 0x04: 8, 0x06: 8}
_FIXED_RESPONSE = {0x06: 8, 0x10: 8}
_COUNTED_RESPONSE = (0x03, 0x04, 0x17)


def _request_length(buf: bytearray, start: int, available: int) -> int | None:
    function = buf[start + 1]
    fixed = _FIXED_REQUEST.get(function)
    if fixed is not None:
        return fixed
    if function == 0x10:
        return 9 + buf[start + 6] if available >= 7 else _NEED_MORE
    if function == 0x17:
        return 13 + buf[start + 10] if available >= 11 else _NEED_MORE
    return _IMPOSSIBLE


def _response_length(buf: bytearray, start: int, available: int) -> int | None:
    function = buf[start + 1]
    fixed = _FIXED_RESPONSE.get(function)
    if fixed is not None:
        return fixed
    if function in _COUNTED_RESPONSE:
        return 5 + buf[start + 2] if available >= 3 else _NEED_MORE
    if function & EXCEPTION_FLAG and function != EXCEPTION_FLAG:
        # An exception reply carries a defined code (Application Protocol §7): a candidate
        # with code 0 is a chance CRC match inside a real reply, and as it ends first it
        # would otherwise beat the reply it sits in (09 04 06 00 09 84 00 C2 C2 23 53).
        if available < 3:
            return _NEED_MORE
        return 5 if buf[start + 2] in EXCEPTION_CODES else _IMPOSSIBLE
    return _IMPOSSIBLE


class RtuDecoder:
    """Incremental RTU decoder: ``feed(bytes) -> frames``, hunting past garbage.

    ``role`` says whether the stream carries requests (a server's view) or responses (a
    client's). ``slave_ids`` names the ids whose frames are wanted (a server's own ids, the id a
    client addressed); bytes for other ids are hunted past like garbage, so a chance CRC match
    inside a frame cannot pose as a frame of a device nobody asked for. With None, frames of
    every id come out. Of overlapping candidates, the one that ends first wins, which makes the
    output independent of how the stream was split into reads. The price: a chance CRC match
    inside a frame (about 1 in 65536 per inner "id, function" pair that passes the filter) is
    taken for a frame; naming ``slave_ids`` makes such pairs rare, which is why masters and
    servers should. ``functions`` does the same for function codes: a client names the one
    its request used, and a candidate of another function (or an exception reply to another
    function) is garbage, not a reply that could end first and beat the awaited one.
    ``detect_unsupported`` also
    reports CRC-valid requests with function codes the decoder does not frame, when such a
    request is the whole buffer (a server that answers them with exception 01 needs to see
    them; off by default because a chance CRC match over garbage would then be reported as a
    request).
    """

    def __init__(
        self,
        role: Role,
        *,
        slave_ids: Iterable[int] | None = None,
        functions: Iterable[int] | None = None,
        detect_unsupported: bool = False,
    ) -> None:
        self._role = role
        self._allowed = bytearray(256)
        self._functions_allowed = bytearray(b"\x01" * 256)
        self.slave_ids = slave_ids
        self.functions = functions
        self._length = _request_length if role is Role.REQUESTS else _response_length
        self._detect_unsupported = detect_unsupported and role is Role.REQUESTS
        self._buf = bytearray()
        # Absolute stream offset of _buf[0], and the absolute starts of complete candidates
        # whose CRC failed: checked once, not again on every feed.
        self._base = 0
        self._rejected: set[int] = set()
        self.discarded_bytes = 0
        """Bytes skipped as garbage since construction."""

    @property
    def slave_ids(self) -> frozenset[int] | None:
        """The slave ids whose frames are wanted (None: every id); others count as garbage."""
        return self._slave_ids

    @slave_ids.setter
    def slave_ids(self, slave_ids: Iterable[int] | None) -> None:
        wanted = None if slave_ids is None else frozenset(slave_ids)
        if wanted is not None and not all(1 <= s <= MAX_SLAVE_ID for s in wanted):
            raise CommandRangeError(f"slave ids {sorted(wanted)} are outside 1..{MAX_SLAVE_ID}")
        self._slave_ids = wanted
        # Slave 0 is broadcast: only write requests may use it (Modbus over Serial Line §2.2),
        # and nothing answers from it. Ruling it out matters: every Robotiq FC16 write to
        # 0x03E8 holds "00 03", which would otherwise start a candidate broadcast read.
        for slave in range(1, MAX_SLAVE_ID + 1):
            self._allowed[slave] = wanted is None or slave in wanted
        self._allowed[0] = self._role is Role.REQUESTS

    @property
    def functions(self) -> frozenset[int] | None:
        """The function codes whose frames are wanted (None: every one); an exception reply
        counts as its function's (code | 0x80). Frames of others count as garbage."""
        return self._functions

    @functions.setter
    def functions(self, functions: Iterable[int] | None) -> None:
        wanted = None if functions is None else frozenset(functions)
        if wanted is not None and not all(0 < f < EXCEPTION_FLAG for f in wanted):
            raise CommandRangeError(f"function codes {sorted(wanted)} are outside 1..127")
        self._functions = wanted
        for byte in range(256):
            self._functions_allowed[byte] = wanted is None or byte & 0x7F in wanted

    def _eligible(self, buf: bytearray, start: int) -> bool:
        slave = buf[start]
        if not self._allowed[slave]:
            return False
        if len(buf) - start < 2:
            return True
        function = buf[start + 1]
        if not self._functions_allowed[function]:
            return False
        return slave != 0 or function in _BROADCAST_FUNCTIONS

    @property
    def buffered(self) -> int:
        """Bytes held while waiting for the rest of a possible frame."""
        return len(self._buf)

    def reset(self) -> int:
        """Drop a partial frame (an idle timeout expired, or a feed was interrupted); returns
        the bytes dropped.

        Whatever state an interrupted `feed` left (a KeyboardInterrupt can land between any
        two steps of it), this leaves the decoder as new apart from its counters: an empty
        buffer has no rejected candidates, so the offsets need not have been kept in step.
        """
        dropped = len(self._buf)
        self.discarded_bytes += dropped
        self._buf.clear()
        self._base += dropped
        self._rejected = set()
        return dropped

    def feed(self, data: bytes | bytearray | memoryview) -> list[RtuFrame]:
        """Add received bytes; return every complete, CRC-valid frame, oldest first."""
        buf = self._buf
        buf += data
        frames: list[RtuFrame] = []
        while len(buf) >= MIN_ADU_BYTES:
            found = self._find_frame()
            if found is None:
                break
            start, length = found
            self.discarded_bytes += start
            frames.append(RtuFrame(buf[start], bytes(buf[start + 1 : start + length - 2])))
            self._drop(start + length)
        self._trim()
        return frames

    def _find_frame(self) -> tuple[int, int] | None:
        """The complete CRC-valid candidate that ends first (ties: the earliest start).

        Taking the first to end, not the first to start, makes the result independent of how
        the bytes were split into reads: a chance CRC match spanning real frames cannot
        swallow them (reliability.md §4.4, items 2 and 4).
        """
        buf = self._buf
        size = len(buf)
        base = self._base
        rejected = self._rejected
        length_at = self._length
        best_end = MAX_ADU_BYTES + size + 1
        best_start = -1
        for start in range(size - MIN_ADU_BYTES + 1):
            if start + MIN_ADU_BYTES >= best_end:
                break
            if not self._eligible(buf, start) or base + start in rejected:
                continue
            length = length_at(buf, start, size - start)
            if length is None:
                continue
            end = start + length
            if not length or length > MAX_ADU_BYTES:
                rejected.add(base + start)
            elif end <= size and end < best_end:
                # A copy, not a memoryview: an interrupt (SIGTERM, Ctrl-C) inside the CRC
                # would keep the view alive in its traceback, and while it lives the
                # bytearray cannot shrink, so reset() and feed() would raise BufferError.
                if crc16_modbus(buf[start:end]) == 0:
                    best_end, best_start = end, start
                else:
                    rejected.add(base + start)  # never check this candidate's CRC again
        if best_start >= 0:
            return best_start, best_end - best_start
        if (
            self._detect_unsupported
            and self._eligible(buf, 0)
            and length_at(buf, 0, size) == _IMPOSSIBLE
            and crc16_modbus(buf) == 0
        ):
            return 0, size
        return None

    def _drop(self, count: int) -> None:
        """Remove ``count`` bytes from the front of the buffer."""
        del self._buf[:count]
        self._base += count
        if self._rejected:
            base = self._base
            self._rejected = {start for start in self._rejected if start >= base}

    def _trim(self) -> None:
        """Drop leading bytes that cannot begin a frame, and cap the buffer at one frame."""
        buf = self._buf
        size = len(buf)
        keep_from = size
        for start in range(size):
            if not self._eligible(buf, start):
                continue
            if size - start < 2:
                keep_from = start
                break
            length = self._length(buf, start, size - start)
            possible = length is _NEED_MORE or (
                length is not None and length <= MAX_ADU_BYTES and start + length > size
            )
            if possible or (self._detect_unsupported and length == _IMPOSSIBLE and start == 0):
                keep_from = start
                break
        if size - keep_from > MAX_ADU_BYTES:
            keep_from = size - MAX_ADU_BYTES
        if keep_from:
            self.discarded_bytes += keep_from
            self._drop(keep_from)
