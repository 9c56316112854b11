"""A Modbus RTU server for register devices sharing one serial line (a `ByteDevice`).

Semantics follow specs/README.md (Robotiq section) and Modbus Application Protocol V1.1b3 §6:
FC03 and FC04 read, FC06 and FC16 write, FC23 writes first and then reads. Frames are found by
content (expected length + CRC-16/MODBUS, `RtuDecoder`), never by gaps between them; an idle
timeout only drops a stuck partial frame. A slave id the line does not serve gets silence;
broadcast id 0 executes writes on every slave and never answers. A malformed, unsupported or
out-of-block request gets no reply (the Robotiq manual's "exception responses: not supported",
reference §1.1); with ``exceptions=True`` it gets the standard exception reply instead: 01
illegal function, 02 illegal data address, 03 illegal data value.

Slaves signal 02 and 03 by raising `IllegalAddressError` / `IllegalValueError`; the server turns
them into a reply or silence. With wire timing on, a reply is released when the request could
have crossed the line and the reply's own bytes have too (10 bits a byte); otherwise at once.

Bounds: the line's receive path holds at most `INPUT_CAPACITY` bytes not yet crossed (without
wire timing: at most that many at one instant), the reply side at most `OUTPUT_CAPACITY` bytes
not yet collected; past them bytes are dropped and counted (`buffer_stats`). Both are four
maximal RTU frames (256 bytes, Modbus over Serial Line §2.5.1): a master waits for each reply,
so a line never legitimately holds more.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Mapping
from typing import ClassVar, Generic, Protocol, TypeVar

from graspio.emulators.device import BufferStats, InputFifo, OutputQueue, WireTiming
from graspio.protocols.crc import crc16_modbus_bytes
from graspio.protocols.errors import ProtocolError
from graspio.protocols.modbus_pdu import (
    EXCEPTION_FLAG,
    MAX_READ_COUNT,
    MAX_RW_WRITE_COUNT,
    MAX_WRITE_COUNT,
    ExceptionCode,
    ExceptionResponse,
    FunctionCode,
    ReadRegisters,
    ReadWriteRegisters,
    RegistersResponse,
    Request,
    Response,
    UnsupportedRequest,
    WriteMultipleRegisters,
    WriteMultipleResponse,
    WriteSingleRegister,
    parse_request,
)
from graspio.protocols.modbus_rtu import (
    MAX_ADU_BYTES,
    MAX_SLAVE_ID,
    Role,
    RtuDecoder,
    RtuFrame,
    encode_response_frame,
)

BROADCAST_ID = 0
BITS_PER_BYTE = 10  # 8N1: start, 8 data, stop
MIN_IDLE_TIMEOUT_S = 0.002
INPUT_CAPACITY = 4 * MAX_ADU_BYTES
OUTPUT_CAPACITY = 4 * MAX_ADU_BYTES


class ModbusServerError(ProtocolError):
    """A request a slave refuses; ``code`` is the exception reply it earns (Modbus §7)."""

    code: ClassVar[ExceptionCode] = ExceptionCode.SERVER_DEVICE_FAILURE


class IllegalFunctionError(ModbusServerError):
    code = ExceptionCode.ILLEGAL_FUNCTION


class IllegalAddressError(ModbusServerError):
    code = ExceptionCode.ILLEGAL_DATA_ADDRESS


class IllegalValueError(ModbusServerError):
    code = ExceptionCode.ILLEGAL_DATA_VALUE


class RegisterSlave(Protocol):
    """What one device behind the server provides (one slave id)."""

    def advance_to(self, now_s: float) -> None:
        """Run the device up to ``now_s`` (s, the host's clock)."""
        ...

    def read_registers(self, function: FunctionCode, address: int, count: int) -> tuple[int, ...]:
        """``count`` 16-bit registers from ``address`` for FC03, FC04 or FC23; no side effects.

        Raises `IllegalAddressError` or `IllegalValueError` for a range the device refuses.
        """
        ...

    def write_registers(self, address: int, values: tuple[int, ...]) -> None:
        """Store ``values`` from ``address`` (FC06, FC16, FC23); all or nothing, same errors."""
        ...

    def exchange_cycle(self) -> None:
        """FC23 only, between its write and its read: take the written command into the outputs
        ("executes the input command ... updates the output, then returns the read",
        robotiq-modbus.md §3.1)."""
        ...

    def request_served(self, now_s: float) -> None:
        """A valid request for this slave was executed at ``now_s`` (after its reply was built);
        feeds a communication watchdog."""
        ...


SlaveT = TypeVar("SlaveT", bound=RegisterSlave)


class ModbusRtuServer(Generic[SlaveT]):
    """One RS-485 line: slaves by id, bytes in, replies out, time passed in (`ByteDevice`).

    ``baud`` sets the byte time for wire timing and the idle timeout; ``idle_timeout_s``
    defaults to max(3.5 character times, 2 ms).
    """

    def __init__(
        self,
        slaves: Mapping[int, SlaveT],
        *,
        exceptions: bool = False,
        baud: int = 115200,
        wire_timing: bool = False,
        idle_timeout_s: float | None = None,
    ) -> None:
        if not slaves:
            raise ValueError("a Modbus line needs at least one slave")
        for slave_id in slaves:
            if not 1 <= slave_id <= MAX_SLAVE_ID:
                raise ValueError(f"slave id {slave_id} is outside 1..{MAX_SLAVE_ID}")
        if baud <= 0:
            raise ValueError(f"baud {baud} must be positive")
        self._slaves = dict(slaves)
        self._exceptions = exceptions
        self._baud = baud
        self._decoder = RtuDecoder(
            Role.REQUESTS, slave_ids=self._slaves, detect_unsupported=exceptions
        )
        self._wire = WireTiming(baud) if wire_timing else None
        byte_s = BITS_PER_BYTE / baud
        self.idle_timeout_s = (
            max(3.5 * byte_s, MIN_IDLE_TIMEOUT_S) if idle_timeout_s is None else idle_timeout_s
        )
        self._output = OutputQueue(OUTPUT_CAPACITY)
        self._input = InputFifo(INPUT_CAPACITY, byte_s if wire_timing else 0.0)
        # Recent received bytes with the arrival time of each chunk, by stream position, so a
        # frame's first byte can be dated however the host split the stream.
        self._rx_base = 0  # stream position of _rx_bytes[0]
        self._rx_bytes = bytearray()
        self._rx_chunks: deque[tuple[int, float]] = deque()
        self._rx_cursor = 0  # stream position just past the last frame served
        self._last_rx_s = float("-inf")

    @property
    def slaves(self) -> Mapping[int, SlaveT]:
        return self._slaves

    @property
    def line_baud(self) -> int:
        """The RS-485 line's rate (``baud``): a client at another rate reads garbage."""
        return self._baud

    @property
    def discarded_bytes(self) -> int:
        """Bytes the decoder skipped as garbage or dropped at idle timeouts."""
        return self._decoder.discarded_bytes

    def advance_to(self, now_s: float) -> None:
        for slave in self._slaves.values():
            slave.advance_to(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        """Bytes from the line, all arrived at ``now_s``; each complete request is served."""
        self.advance_to(now_s)
        if self._decoder.buffered and now_s - self._last_rx_s > self.idle_timeout_s:
            self._decoder.reset()
            self._rx_cursor = self._rx_base + len(self._rx_bytes)
        data, _ = self._input.admit(data, now_s)
        if not data:
            return
        self._last_rx_s = now_s
        self._rx_chunks.append((self._rx_base + len(self._rx_bytes), now_s))
        self._rx_bytes += data
        for frame in self._decoder.feed(data):
            raw = bytes((frame.slave_id,)) + frame.pdu
            raw += crc16_modbus_bytes(raw)
            self._serve(frame, len(raw), self._first_byte_s(raw, now_s), now_s)
        self._prune_rx()

    def read_output(self, now_s: float) -> bytes:
        return self._output.pop_due(now_s)

    def next_event_s(self) -> float | None:
        return self._output.next_ready_s()

    def buffer_stats(self, now_s: float) -> BufferStats:
        return BufferStats.of(self._input, self._output, now_s)

    # -- serving -------------------------------------------------------------------------------

    def _serve(self, frame: RtuFrame, size: int, first_byte_s: float, now_s: float) -> None:
        if frame.slave_id == BROADCAST_ID:
            self._serve_broadcast(frame.pdu, now_s)
            return
        slave = self._slaves.get(frame.slave_id)
        if slave is None:
            return
        try:
            response: Response = self._execute(slave, self._parse(frame.pdu))
        except ModbusServerError as refused:
            if not self._exceptions or not 0 < frame.function < EXCEPTION_FLAG:
                return
            response = ExceptionResponse(frame.function, refused.code)
        else:
            slave.request_served(now_s)
        reply = encode_response_frame(frame.slave_id, response)
        if self._wire is None:
            ready_s = now_s
        else:
            ready_s = self._wire.reply_ready_s(first_byte_s, size, len(reply))
        self._output.put(ready_s, reply)

    def _serve_broadcast(self, pdu: bytes, now_s: float) -> None:
        try:
            request = self._parse(pdu)
        except ModbusServerError:
            return
        if isinstance(request, ReadRegisters | UnsupportedRequest):
            return
        for slave in self._slaves.values():
            try:
                self._execute(slave, request)
            except ModbusServerError:
                continue
            slave.request_served(now_s)

    @staticmethod
    def _parse(pdu: bytes) -> Request | UnsupportedRequest:
        try:
            return parse_request(pdu)
        except ProtocolError as malformed:
            # Byte count disagreeing with the quantity: Modbus §6.12 answers 03.
            raise IllegalValueError(str(malformed)) from malformed

    @staticmethod
    def _execute(slave: RegisterSlave, request: Request | UnsupportedRequest) -> Response:
        if isinstance(request, UnsupportedRequest):
            raise IllegalFunctionError(f"function 0x{request.function:02X} is not served")
        if isinstance(request, ReadRegisters):
            _check_range(request.address, request.count, MAX_READ_COUNT)
            values = slave.read_registers(request.function, request.address, request.count)
            return RegistersResponse(request.function, values)
        if isinstance(request, WriteSingleRegister):
            slave.write_registers(request.address, (request.value,))
            return request
        if isinstance(request, WriteMultipleRegisters):
            _check_range(request.address, len(request.values), MAX_WRITE_COUNT)
            slave.write_registers(request.address, request.values)
            return WriteMultipleResponse(request.address, len(request.values))
        return _read_write(slave, request)

    # -- receive bookkeeping -------------------------------------------------------------------

    def _first_byte_s(self, raw: bytes, now_s: float) -> float:
        """When the first byte of a decoded frame arrived: frames come out in stream order, so
        it is the first copy of its bytes after the previous frame."""
        found = self._rx_bytes.find(raw, max(self._rx_cursor - self._rx_base, 0))
        if found < 0:
            return now_s
        start = self._rx_base + found
        self._rx_cursor = start + len(raw)
        for chunk_start, arrived_s in reversed(self._rx_chunks):
            if chunk_start <= start:
                return arrived_s
        return now_s

    def _prune_rx(self) -> None:
        # The decoder holds at most one frame (MAX_ADU_BYTES): older bytes cannot start one.
        excess = len(self._rx_bytes) - 2 * MAX_ADU_BYTES
        if excess > 0:
            del self._rx_bytes[:excess]
            self._rx_base += excess
        chunks = self._rx_chunks
        while len(chunks) > 1 and chunks[1][0] <= self._rx_base:
            chunks.popleft()


def _read_write(slave: RegisterSlave, request: ReadWriteRegisters) -> RegistersResponse:
    """FC23: the write happens first, then the read (reference §3.1); all or nothing."""
    function = FunctionCode.READ_WRITE_MULTIPLE_REGISTERS
    _check_range(request.read_address, request.read_count, MAX_READ_COUNT)
    _check_range(request.write_address, len(request.values), MAX_RW_WRITE_COUNT)
    # Reads have no side effects: trying the read first refuses a bad read range before writing.
    slave.read_registers(function, request.read_address, request.read_count)
    slave.write_registers(request.write_address, request.values)
    slave.exchange_cycle()
    values = slave.read_registers(function, request.read_address, request.read_count)
    return RegistersResponse(function, values)


def _check_range(address: int, count: int, limit: int) -> None:
    """Protocol limits (Modbus §6.3, §6.12, §6.17): count 1..limit, range inside 0..0xFFFF."""
    if not 1 <= count <= limit:
        raise IllegalValueError(f"register count {count} is outside 1..{limit}")
    if address + count > 0x10000:
        raise IllegalAddressError(f"registers 0x{address:04X}+{count} pass the address space")
