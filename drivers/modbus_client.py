"""A Modbus RTU master on one serial line, shared by every device (slave id) on it.

One transaction at a time (Modbus over Serial Line §2.4.1): flush stale input, send the request,
then read until the response of that slave and function arrives or the bound passes. Responses
are found by content (`RtuDecoder`), so a late reply or line noise is skipped, not mistaken for
the answer. Time comes from the injected `Clock`; on an in-process port the read itself advances
simulated time.
"""

from __future__ import annotations

import threading

import serial
from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import DeviceRejectedError, DeviceTimeoutError, PortNotOpenError
from graspio.drivers.interfaces import Clock
from graspio.drivers.serial_link import open_serial, serial_errors
from graspio.protocols.modbus_pdu import (
    ExceptionCode,
    ExceptionResponse,
    FunctionCode,
    ReadRegisters,
    ReadWriteRegisters,
    RegistersResponse,
    Request,
    Response,
    WriteMultipleRegisters,
    WriteMultipleResponse,
    WriteSingleRegister,
    parse_response,
)
from graspio.protocols.modbus_rtu import MAX_SLAVE_ID, Role, RtuDecoder, encode_request_frame

EXCEPTION_RESPONSE_BYTES = 5
MAX_BAUD = 12_000_000
"""Above any UART's rate (FTDI's FT232H tops out at 12 Mbaud)."""
MAX_RETRIES = 100


def _function_of(request: Request) -> int:
    if isinstance(request, ReadRegisters):
        return int(request.function)
    if isinstance(request, WriteSingleRegister):
        return FunctionCode.WRITE_SINGLE_REGISTER
    if isinstance(request, WriteMultipleRegisters):
        return FunctionCode.WRITE_MULTIPLE_REGISTERS
    return FunctionCode.READ_WRITE_MULTIPLE_REGISTERS


def _response_bytes(request: Request) -> int:
    if isinstance(request, ReadRegisters | ReadWriteRegisters):
        count = request.count if isinstance(request, ReadRegisters) else request.read_count
        return 5 + 2 * count
    return 8


class ModbusRtuClient:
    """Modbus RTU master on ``port`` (a device path or a pyserial URL).

    ``response_timeout_s`` bounds each attempt; a request is sent ``1 + retries`` times at most,
    so a device that never answers costs at most ``(1 + retries) * response_timeout_s``.
    """

    def __init__(
        self,
        port: str,
        *,
        baudrate: int = 115200,
        clock: Clock = REAL_CLOCK,
        response_timeout_s: float = 0.2,
        retries: int = 1,
    ) -> None:
        self.port_name = port
        self.baudrate = checks.integral_in_range("baudrate", baudrate, 1, MAX_BAUD)
        self.response_timeout_s = checks.timeout_s("response_timeout_s", response_timeout_s)
        self.retries = checks.integral_in_range("retries", retries, 0, MAX_RETRIES)
        self._clock = clock
        self._port: serial.SerialBase | None = None
        self._decoders: dict[int, RtuDecoder] = {}
        self._lock = threading.Lock()
        self.transactions = 0
        self.timeouts = 0

    @property
    def is_open(self) -> bool:
        return self._port is not None

    def open(self) -> None:
        if self._port is None:
            self._port = open_serial(
                self.port_name, baudrate=self.baudrate, timeout_s=self.response_timeout_s
            )

    def close(self) -> None:
        port, self._port = self._port, None
        if port is not None:
            with serial_errors(self.port_name):
                port.close()

    def __enter__(self) -> ModbusRtuClient:
        self.open()
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    def transact(self, slave_id: int, request: Request) -> Response:
        """Send ``request`` to ``slave_id`` and return its response (never an exception PDU).

        Raises `DeviceRejectedError` for an exception response, `DeviceTimeoutError` when no
        response comes within the bound, transport errors when the port fails.
        """
        # Slave 0 is broadcast, which nobody answers: a transaction waits for an answer.
        checks.integral_in_range("slave id", slave_id, 1, MAX_SLAVE_ID)
        frame = encode_request_frame(slave_id, request)
        function = _function_of(request)
        expected = _response_bytes(request)
        with self._lock:
            port = self._port
            if port is None:
                raise PortNotOpenError(f"{self.port_name!r} is not open")
            for _attempt in range(1 + self.retries):
                response = self._attempt(port, frame, slave_id, function, expected)
                if response is not None:
                    self.transactions += 1
                    if isinstance(response, ExceptionResponse):
                        raise DeviceRejectedError(
                            _exception_text(slave_id, response), response.code
                        )
                    return response
                self.timeouts += 1
        bound = (1 + self.retries) * self.response_timeout_s
        raise DeviceTimeoutError(
            f"slave {slave_id} on {self.port_name!r} did not answer function 0x{function:02X} "
            f"within {bound:.3g} s ({1 + self.retries} attempts)"
        )

    def _attempt(
        self, port: serial.SerialBase, frame: bytes, slave_id: int, function: int, expected: int
    ) -> Response | None:
        clock = self._clock
        decoder = self._decoders.get(slave_id)
        if decoder is None:
            # Only the addressed slave's frames are wanted: other ids are noise on the line.
            decoder = self._decoders[slave_id] = RtuDecoder(Role.RESPONSES, slave_ids=(slave_id,))
        # Only replies to this request's function, too: an exception frame for another function
        # (or a chance match of one inside the awaited reply) must not pose as the answer.
        if decoder.functions != frozenset((function,)):
            decoder.functions = (function,)
        with serial_errors(self.port_name):
            if port.timeout != self.response_timeout_s:
                port.timeout = self.response_timeout_s
            port.reset_input_buffer()
            decoder.reset()
            port.write(frame)
            deadline = clock.now() + self.response_timeout_s
            # An exception reply is 5 bytes: never ask for more than that before looking.
            want = min(expected, EXCEPTION_RESPONSE_BYTES)
            while True:
                remaining = deadline - clock.now()
                if remaining <= 0:
                    return None
                if port.timeout is None or remaining < port.timeout:
                    # Reconfiguring a port costs syscalls: only shorten it near the deadline.
                    port.timeout = remaining
                data = port.read(want)
                if not data:
                    continue
                for candidate in decoder.feed(data):
                    if candidate.slave_id == slave_id and candidate.function & 0x7F == function:
                        return parse_response(candidate.pdu)
                want = max(1, expected - decoder.buffered)

    def read_registers(
        self,
        slave_id: int,
        address: int,
        count: int,
        function: FunctionCode = FunctionCode.READ_INPUT_REGISTERS,
    ) -> tuple[int, ...]:
        response = self.transact(slave_id, ReadRegisters(function, address, count))
        return _registers(response, count)

    def write_registers(self, slave_id: int, address: int, values: tuple[int, ...]) -> None:
        response = self.transact(slave_id, WriteMultipleRegisters(address, values))
        if not isinstance(response, WriteMultipleResponse) or (
            response.address,
            response.count,
        ) != (
            address,
            len(values),
        ):
            raise DeviceRejectedError(f"slave {slave_id} acknowledged another write: {response}", 0)

    def write_register(self, slave_id: int, address: int, value: int) -> None:
        response = self.transact(slave_id, WriteSingleRegister(address, value))
        if response != WriteSingleRegister(address, value):
            raise DeviceRejectedError(f"slave {slave_id} echoed another write: {response}", 0)

    def read_write_registers(
        self,
        slave_id: int,
        read_address: int,
        read_count: int,
        write_address: int,
        values: tuple[int, ...],
    ) -> tuple[int, ...]:
        """FC23: the device writes first, then reads (Robotiq manual §4.7)."""
        request = ReadWriteRegisters(read_address, read_count, write_address, values)
        return _registers(self.transact(slave_id, request), read_count)


def _registers(response: Response, count: int) -> tuple[int, ...]:
    if not isinstance(response, RegistersResponse) or len(response.values) != count:
        raise DeviceRejectedError(f"expected {count} registers, got {response}", 0)
    return response.values


def _exception_text(slave_id: int, response: ExceptionResponse) -> str:
    try:
        reason = ExceptionCode(response.code).name.lower().replace("_", " ")
    except ValueError:
        reason = f"code {response.code}"
    return f"slave {slave_id} rejected function 0x{response.function:02X}: {reason}"
