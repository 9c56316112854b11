"""Modbus protocol data units (Modbus Application Protocol V1.1b3 §6) for register access.

Only what graspio's devices speak: FC03 and FC04 (read), FC06 (write one), FC16 (write many),
FC23 (write, then read) and exception responses. A PDU here is the function code and its data;
the RTU layer (``modbus_rtu``) adds the slave id and the CRC.

Parsing is total: any byte string either parses into one of these values or raises
``FrameError`` / ``UnknownMessageError``. Encoding validates every field and raises
``CommandRangeError`` for values the protocol cannot carry.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from enum import IntEnum

from graspio.protocols.errors import CommandRangeError, FrameError, UnknownMessageError


class FunctionCode(IntEnum):
    READ_HOLDING_REGISTERS = 0x03
    READ_INPUT_REGISTERS = 0x04
    WRITE_SINGLE_REGISTER = 0x06
    WRITE_MULTIPLE_REGISTERS = 0x10
    READ_WRITE_MULTIPLE_REGISTERS = 0x17


class ExceptionCode(IntEnum):
    """Standard exception codes (Modbus Application Protocol §7)."""

    ILLEGAL_FUNCTION = 0x01
    ILLEGAL_DATA_ADDRESS = 0x02
    ILLEGAL_DATA_VALUE = 0x03
    SERVER_DEVICE_FAILURE = 0x04
    ACKNOWLEDGE = 0x05
    SERVER_DEVICE_BUSY = 0x06
    MEMORY_PARITY_ERROR = 0x08
    GATEWAY_PATH_UNAVAILABLE = 0x0A
    GATEWAY_TARGET_DEVICE_FAILED_TO_RESPOND = 0x0B


EXCEPTION_CODES: frozenset[int] = frozenset(code.value for code in ExceptionCode)
"""Exception codes a reply may carry: exactly those Modbus Application Protocol V1.1b3 §7
defines (01-06, 08, 0A, 0B). 00, 07, 09 and codes above 0B are not defined there (07 was
NEGATIVE ACKNOWLEDGE in Modicon's older PI-MBUS-300; no graspio device sends it), so a frame
carrying one is not an exception reply but a chance CRC match: the content-based RTU
decoder relies on this to refuse such candidates, and the encoder refuses to produce one."""


# Spec limits (Modbus Application Protocol §6.3, §6.12, §6.17).
MAX_READ_COUNT = 125
MAX_WRITE_COUNT = 123
MAX_RW_WRITE_COUNT = 121
EXCEPTION_FLAG = 0x80


@dataclass(frozen=True, slots=True)
class ReadRegisters:
    """FC03 or FC04 request: ``count`` registers from ``address``."""

    function: FunctionCode
    address: int
    count: int


@dataclass(frozen=True, slots=True)
class WriteSingleRegister:
    """FC06 request, and its response (an echo)."""

    address: int
    value: int


@dataclass(frozen=True, slots=True)
class WriteMultipleRegisters:
    """FC16 request."""

    address: int
    values: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class ReadWriteRegisters:
    """FC23 request: write ``values`` at ``write_address`` first, then read."""

    read_address: int
    read_count: int
    write_address: int
    values: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class RegistersResponse:
    """Response to FC03, FC04 or FC23: the registers read."""

    function: FunctionCode
    values: tuple[int, ...]


@dataclass(frozen=True, slots=True)
class WriteMultipleResponse:
    """Response to FC16: where and how many registers were written."""

    address: int
    count: int


@dataclass(frozen=True, slots=True)
class ExceptionResponse:
    """An exception response: the request's function code and the reason."""

    function: int
    code: int


@dataclass(frozen=True, slots=True)
class UnsupportedRequest:
    """A CRC-valid request with a function code graspio's devices do not serve."""

    function: int
    data: bytes


Request = ReadRegisters | WriteSingleRegister | WriteMultipleRegisters | ReadWriteRegisters
Response = RegistersResponse | WriteSingleRegister | WriteMultipleResponse | ExceptionResponse

_READS = (FunctionCode.READ_HOLDING_REGISTERS, FunctionCode.READ_INPUT_REGISTERS)


def _is_int(value: object) -> bool:
    # A float (even 3.0), a bool or anything else is refused: the wire carries integers, and
    # struct would raise its own error for a float after validation let it through.
    return isinstance(value, int) and not isinstance(value, bool)


def _check_u16(name: str, value: int) -> None:
    if not _is_int(value) or not 0 <= value <= 0xFFFF:
        raise CommandRangeError(f"{name} {value!r} is not an integer in 0..65535")


def _check_count(name: str, value: int, limit: int) -> None:
    if not _is_int(value) or not 1 <= value <= limit:
        raise CommandRangeError(f"{name} {value!r} is not an integer in 1..{limit}")


def _check_values(values: tuple[int, ...], limit: int) -> None:
    if not 1 <= len(values) <= limit:
        raise CommandRangeError(f"{len(values)} registers; Modbus allows 1..{limit} per request")
    for value in values:
        _check_u16("register value", value)


def _words(data: bytes) -> tuple[int, ...]:
    return struct.unpack(f">{len(data) // 2}H", data)


def _pack_words(values: tuple[int, ...]) -> bytes:
    return struct.pack(f">{len(values)}H", *values)


def encode_request(pdu: Request) -> bytes:
    """The PDU bytes (function code first) of a request."""
    if isinstance(pdu, ReadRegisters):
        if not _is_int(pdu.function) or pdu.function not in _READS:
            raise CommandRangeError(f"function {pdu.function} is not a register read")
        _check_u16("address", pdu.address)
        _check_count("read count", pdu.count, MAX_READ_COUNT)
        return struct.pack(">BHH", pdu.function, pdu.address, pdu.count)
    if isinstance(pdu, WriteSingleRegister):
        _check_u16("address", pdu.address)
        _check_u16("register value", pdu.value)
        return struct.pack(">BHH", FunctionCode.WRITE_SINGLE_REGISTER, pdu.address, pdu.value)
    if isinstance(pdu, WriteMultipleRegisters):
        _check_u16("address", pdu.address)
        _check_values(pdu.values, MAX_WRITE_COUNT)
        head = struct.pack(
            ">BHHB",
            FunctionCode.WRITE_MULTIPLE_REGISTERS,
            pdu.address,
            len(pdu.values),
            2 * len(pdu.values),
        )
        return head + _pack_words(pdu.values)
    _check_u16("read address", pdu.read_address)
    _check_u16("write address", pdu.write_address)
    _check_count("read count", pdu.read_count, MAX_READ_COUNT)
    _check_values(pdu.values, MAX_RW_WRITE_COUNT)
    head = struct.pack(
        ">BHHHHB",
        FunctionCode.READ_WRITE_MULTIPLE_REGISTERS,
        pdu.read_address,
        pdu.read_count,
        pdu.write_address,
        len(pdu.values),
        2 * len(pdu.values),
    )
    return head + _pack_words(pdu.values)


def encode_response(pdu: Response) -> bytes:
    """The PDU bytes (function code first) of a response."""
    if isinstance(pdu, RegistersResponse):
        if not _is_int(pdu.function) or pdu.function not in (
            *_READS,
            FunctionCode.READ_WRITE_MULTIPLE_REGISTERS,
        ):
            raise CommandRangeError(f"function {pdu.function} does not answer with registers")
        if not 1 <= len(pdu.values) <= MAX_READ_COUNT:
            raise CommandRangeError(f"{len(pdu.values)} registers: a response carries 1..125")
        for value in pdu.values:
            _check_u16("register value", value)
        return struct.pack(">BB", pdu.function, 2 * len(pdu.values)) + _pack_words(pdu.values)
    if isinstance(pdu, WriteSingleRegister):
        return encode_request(pdu)
    if isinstance(pdu, WriteMultipleResponse):
        _check_u16("address", pdu.address)
        _check_u16("count", pdu.count)
        return struct.pack(">BHH", FunctionCode.WRITE_MULTIPLE_REGISTERS, pdu.address, pdu.count)
    valid = _is_int(pdu.function) and _is_int(pdu.code)
    if not valid or not 0 < pdu.function < EXCEPTION_FLAG or pdu.code not in EXCEPTION_CODES:
        raise CommandRangeError(
            f"exception {pdu.code} for function {pdu.function} is not encodable"
        )
    return bytes((pdu.function | EXCEPTION_FLAG, pdu.code))


def _expect_len(data: bytes, length: int, what: str) -> None:
    if len(data) != length:
        raise FrameError(f"{what}: {len(data)} data bytes, expected {length}")


def parse_request(pdu: bytes) -> Request | UnsupportedRequest:
    """Parse request PDU bytes (function code first).

    Field values are not range-checked here: a server answers an illegal count with an
    exception, so it needs to see the request. Structure (lengths, byte counts) is checked.
    """
    if not pdu:
        raise FrameError("empty PDU")
    function, data = pdu[0], bytes(pdu[1:])
    if function in _READS:
        _expect_len(data, 4, "read request")
        address, count = struct.unpack(">HH", data)
        return ReadRegisters(FunctionCode(function), address, count)
    if function == FunctionCode.WRITE_SINGLE_REGISTER:
        _expect_len(data, 4, "write-single request")
        return WriteSingleRegister(*struct.unpack(">HH", data))
    if function == FunctionCode.WRITE_MULTIPLE_REGISTERS:
        if len(data) < 5:
            raise FrameError("write-multiple request shorter than its header")
        address, quantity, byte_count = struct.unpack(">HHB", data[:5])
        _expect_len(data[5:], byte_count, "write-multiple payload")
        if byte_count != 2 * quantity:
            raise FrameError(f"byte count {byte_count} does not match {quantity} registers")
        return WriteMultipleRegisters(address, _words(data[5:]))
    if function == FunctionCode.READ_WRITE_MULTIPLE_REGISTERS:
        if len(data) < 9:
            raise FrameError("read/write request shorter than its header")
        read_address, read_count, write_address, quantity, byte_count = struct.unpack(
            ">HHHHB", data[:9]
        )
        _expect_len(data[9:], byte_count, "read/write payload")
        if byte_count != 2 * quantity:
            raise FrameError(f"byte count {byte_count} does not match {quantity} registers")
        return ReadWriteRegisters(read_address, read_count, write_address, _words(data[9:]))
    return UnsupportedRequest(function, data)


def parse_response(pdu: bytes) -> Response:
    """Parse response PDU bytes (function code first)."""
    if not pdu:
        raise FrameError("empty PDU")
    function, data = pdu[0], bytes(pdu[1:])
    if function & EXCEPTION_FLAG:
        _expect_len(data, 1, "exception response")
        if data[0] not in EXCEPTION_CODES:
            raise FrameError(
                f"exception code {data[0]} is not a Modbus exception code (01-06, 08, 0A, 0B)"
            )
        return ExceptionResponse(function & ~EXCEPTION_FLAG, data[0])
    if function in (*_READS, FunctionCode.READ_WRITE_MULTIPLE_REGISTERS):
        if not data or data[0] != len(data) - 1 or data[0] % 2 or not data[0]:
            raise FrameError(f"register response byte count does not match {len(data) - 1} bytes")
        return RegistersResponse(FunctionCode(function), _words(data[1:]))
    if function == FunctionCode.WRITE_SINGLE_REGISTER:
        _expect_len(data, 4, "write-single response")
        return WriteSingleRegister(*struct.unpack(">HH", data))
    if function == FunctionCode.WRITE_MULTIPLE_REGISTERS:
        _expect_len(data, 4, "write-multiple response")
        return WriteMultipleResponse(*struct.unpack(">HH", data))
    raise UnknownMessageError(f"unknown response function code 0x{function:02X}")
