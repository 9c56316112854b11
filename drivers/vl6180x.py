"""VL6180X time-of-flight range sensor on any `I2CBus` (specs README, VL6180X; reference §1).

- `VL6180X.init` checks the model id (0xB4) and, when SYSTEM__FRESH_OUT_OF_RESET reads 1, writes
  the AN4545 private settings with the Rev 2 values (0x0E3 = 01, 0x0E4 = 03), the recommended
  public settings and the optional ones (range period 100 ms, ALS period 500 ms, new-sample-ready
  interrupts), then clears FRESH_OUT_OF_RESET (§1.3, Pololu's order). A chip that is not fresh
  keeps its settings (``force=True`` writes them anyway, as Adafruit does).
- Single shot (§1.4): wait for device ready (RESULT__RANGE_STATUS bit 0), SYSRANGE__START = 1,
  poll RESULT__INTERRUPT_STATUS_GPIO until its range field ``== 4`` (never ``!= 0``: a bus that
  reads 0xFF would pass, §1.10), read status and RESULT__RANGE_VAL, clear all interrupts. Every
  poll is bounded on the injected clock; a chip that never finishes is a `DeviceTimeoutError`.
- Continuous: SYSRANGE__INTERMEASUREMENT_PERIOD, then SYSRANGE__START = 3. Because a start bit
  *toggles* continuous mode, the driver tracks the mode and never writes a second start.
- Readings keep the raw RESULT__RANGE_VAL and the status; ``range_mm`` is set only for status 0
  (`graspio.drivers.interfaces.RangeReading`).
- Several sensors: `bring_up_sensors` holds every chip-enable low, then raises one at a time and
  writes its new address to I2C_SLAVE__DEVICE_ADDRESS (§1.8).

NACKs surface as `I2CNackError` from the bus, unchanged. Register I/O is one transaction per
call: index then data (write), index then read with the bus's write-then-read (§1.1).
"""

from __future__ import annotations

from collections.abc import Sequence

from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import CommandRangeError, DeviceTimeoutError, FrameError, ProtocolError
from graspio.drivers.interfaces import Clock, I2CBus, RangeReading
from graspio.protocols import vl6180x as reg
from graspio.protocols.vl6180x import RangeStatus

POLL_INTERVAL_S = 0.001
# No target: 3.2 ms + 63 ms (the largest max convergence) + 4.4 ms ~ 71 ms; twice that and more.
DEFAULT_TIMEOUT_S = 0.25
BOOT_WAIT_S = 0.002  # after chip enable rises (ST: "one or two ms"; boot takes ~400 µs)
CE_LOW_S = 0.001  # hardware standby long enough to reset (REMODEL holds 5 ms)

INIT_WRITES: tuple[tuple[int, int], ...] = (
    *reg.PRIVATE_SETTINGS_REV2,
    *reg.RECOMMENDED_PUBLIC_SETTINGS,
    *reg.OPTIONAL_PUBLIC_SETTINGS,
    (reg.SYSTEM__FRESH_OUT_OF_RESET, 0x00),
)


class VL6180X:
    """One VL6180X at ``address`` on ``bus``. The constructor does no I/O; call `init`."""

    def __init__(
        self,
        bus: I2CBus,
        *,
        address: int = reg.DEFAULT_ADDRESS,
        clock: Clock | None = None,
        timeout_s: float = DEFAULT_TIMEOUT_S,
        poll_interval_s: float = POLL_INTERVAL_S,
    ) -> None:
        self._bus = bus
        self._address = checks.i2c_address("address", address)
        self._clock: Clock = clock or REAL_CLOCK
        self.timeout_s = checks.timeout_s("timeout_s", timeout_s)
        self.poll_interval_s = checks.timeout_s("poll_interval_s", poll_interval_s)
        self._continuous = False
        self.settings_loaded = False
        self.last: RangeReading | None = None

    @property
    def address(self) -> int:
        return self._address

    @property
    def continuous(self) -> bool:
        """Continuous ranging was started by this driver and not stopped."""
        return self._continuous

    # ---- register access --------------------------------------------------------------
    def read_register(self, register: int, size: int = 1) -> int:
        """A big-endian register value of ``size`` bytes (1, 2 or 4)."""
        register, size = _index(register), _size(size)
        data = self._bus.write_read(self._address, reg.encode_index(register), size)
        if len(data) != size:
            raise FrameError(f"VL6180X {self._address:#04x}: {len(data)} bytes, asked {size}")
        return reg.decode_value(data)

    def write_register(self, register: int, value: int, size: int = 1) -> None:
        register, size = _index(register), _size(size)
        value = checks.integral_in_range("register value", value, 0, (1 << 8 * size) - 1)
        self._bus.write(
            self._address, reg.write_message(register, reg.encode_value(value, 8 * size))
        )

    # ---- identity and init ------------------------------------------------------------
    def model_id(self) -> int:
        return self.read_register(reg.IDENTIFICATION__MODEL_ID)

    def fresh_out_of_reset(self) -> bool:
        return bool(self.read_register(reg.SYSTEM__FRESH_OUT_OF_RESET) & 0x01)

    def init(self, *, force: bool = False) -> bool:
        """Check the model id; load the settings if the chip is fresh out of reset (or
        ``force``). Returns whether the settings were written."""
        model = self.model_id()
        if model != reg.MODEL_ID:
            raise ProtocolError(
                f"device at {self._address:#04x} has model id {model:#04x}, not a VL6180X (0xB4)"
            )
        if not (force or self.fresh_out_of_reset()):
            self.settings_loaded = False
            return False
        for register, value in INIT_WRITES:
            self.write_register(register, value)
        self.settings_loaded = True
        return True

    def change_address(self, new_address: int) -> None:
        """Write I2C_SLAVE__DEVICE_ADDRESS; the chip answers ``new_address`` at once and until
        its chip enable drops or it loses power. Verified by reading the model id there."""
        # The reference (AN4478) and the I2C spec reserve 0x00-0x07 and 0x78-0x7F; 0x00 is the
        # general call, which every device on the bus would take as addressed to it.
        new_address = checks.i2c_address("new_address", new_address)
        value = reg.address_register_value(new_address)
        self.write_register(reg.I2C_SLAVE__DEVICE_ADDRESS, value)
        self._address = new_address
        model = self.model_id()
        if model != reg.MODEL_ID:
            raise ProtocolError(f"after the address change {new_address:#04x} reads {model:#04x}")

    # ---- ranging ----------------------------------------------------------------------
    def range_single_shot(self, timeout_s: float | None = None) -> RangeReading:
        bound = self._bound(timeout_s)
        if self._continuous:
            raise ProtocolError("continuous ranging is running: stop it before a single shot")
        deadline = self._clock.now() + bound
        self._wait_device_ready(deadline, bound)
        self.write_register(reg.SYSRANGE__START, reg.START_STOP)
        return self._wait_sample(deadline, bound)

    def start_continuous(self, period_s: float = 0.1) -> None:
        """Range every ``period_s`` (10 ms steps, 10..2550 ms). No-op if already running."""
        period_s = checks.finite_in_range("period_s", period_s, 0.01, 2.55, unit="s")
        if self._continuous:
            return
        self.write_register(
            reg.SYSRANGE__INTERMEASUREMENT_PERIOD, reg.intermeasurement_code(period_s)
        )
        self.write_register(reg.SYSTEM__INTERRUPT_CLEAR, reg.CLEAR_ALL)
        self.write_register(reg.SYSRANGE__START, reg.START_STOP | reg.MODE_CONTINUOUS)
        self._continuous = True

    def stop_continuous(self, timeout_s: float | None = None) -> None:
        """Stop continuous ranging (the start bit toggles it off), wait until the measurement
        under way has finished, and clear the interrupts. No-op if not running."""
        bound = self._bound(timeout_s)
        if not self._continuous:
            return
        self.write_register(reg.SYSRANGE__START, reg.START_STOP)
        self._continuous = False
        self._wait_device_ready(self._clock.now() + bound, bound)
        self.write_register(reg.SYSTEM__INTERRUPT_CLEAR, reg.CLEAR_ALL)

    def read_continuous(self, timeout_s: float | None = None) -> RangeReading:
        """The next continuous-mode result, waiting at most ``timeout_s``."""
        bound = self._bound(timeout_s)
        if not self._continuous:
            raise ProtocolError("continuous ranging is not running")
        return self._wait_sample(self._clock.now() + bound, bound)

    def poll(self) -> RangeReading | None:
        """One look at the interrupt status: the new result if there is one, else None."""
        if reg.new_sample_ready(self.read_register(reg.RESULT__INTERRUPT_STATUS_GPIO)):
            return self._take_result()
        return None

    # ---- internals --------------------------------------------------------------------
    def _bound(self, timeout_s: float | None) -> float:
        return self.timeout_s if timeout_s is None else checks.timeout_s("timeout_s", timeout_s)

    def _wait_device_ready(self, deadline: float, bound: float) -> None:
        while True:
            status = self.read_register(reg.RESULT__RANGE_STATUS)
            if status & reg.RANGE_DEVICE_READY:
                return
            self._check_deadline(deadline, bound, f"become ready (range status {status:#04x})")

    def _wait_sample(self, deadline: float, bound: float) -> RangeReading:
        while True:
            interrupt = self.read_register(reg.RESULT__INTERRUPT_STATUS_GPIO)
            if reg.new_sample_ready(interrupt):
                return self._take_result()
            self._check_deadline(deadline, bound, f"finish ranging (interrupt {interrupt:#04x})")

    def _check_deadline(self, deadline: float, bound: float, what: str) -> None:
        if self._clock.now() >= deadline:
            raise DeviceTimeoutError(f"VL6180X {self._address:#04x} did not {what} in {bound} s")
        self._clock.sleep(self.poll_interval_s)

    def _take_result(self) -> RangeReading:
        status, _ready = reg.parse_range_status(self.read_register(reg.RESULT__RANGE_STATUS))
        raw = self.read_register(reg.RESULT__RANGE_VAL)
        self.write_register(reg.SYSTEM__INTERRUPT_CLEAR, reg.CLEAR_ALL)
        reading = RangeReading(
            range_mm=raw if status is RangeStatus.NO_ERROR else None,
            status=status,
            timestamp_s=self._clock.now(),
            raw_range_mm=raw,
        )
        self.last = reading
        return reading


def bring_up_sensors(
    bus: I2CBus,
    sensors: Sequence[tuple[str, int]],
    clock: Clock | None = None,
    *,
    init: bool = True,
    boot_s: float = BOOT_WAIT_S,
    timeout_s: float = DEFAULT_TIMEOUT_S,
) -> list[VL6180X]:
    """Give each VL6180X on ``bus`` its own address through its chip-enable pin (§1.8).

    ``sensors`` is ``[(ce_pin, new_address), ...]``. Every pin is driven low, then for each in
    turn: raise it, wait ``boot_s``, check the model id at 0x29, write ``new_address`` to
    I2C_SLAVE__DEVICE_ADDRESS. Pins are never dropped again (that would reset the address).
    With ``init``, each sensor is then initialised. A sensor that does not answer raises
    `I2CNackError` naming 0x29.
    """
    clk: Clock = clock or REAL_CLOCK
    addresses = [checks.i2c_address("new_address", address) for _pin, address in sensors]
    checks.finite_non_negative("boot_s", boot_s)
    checks.timeout_s("timeout_s", timeout_s)
    if len(set(addresses)) != len(addresses) or reg.DEFAULT_ADDRESS in addresses[:-1]:
        # 0x29 may be the last one only: any later chip would come up on top of it.
        raise ProtocolError(f"new addresses must be distinct, 0x29 last if at all: {addresses}")
    for pin, _address in sensors:
        bus.set_chip_enable(pin, False)
    clk.sleep(CE_LOW_S)
    drivers: list[VL6180X] = []
    for pin, address in sensors:
        bus.set_chip_enable(pin, True)
        clk.sleep(boot_s)
        sensor = VL6180X(bus, address=reg.DEFAULT_ADDRESS, clock=clk, timeout_s=timeout_s)
        if address != reg.DEFAULT_ADDRESS:
            model = sensor.model_id()
            if model != reg.MODEL_ID:
                raise ProtocolError(f"chip on {pin} has model id {model:#04x}, not 0xB4")
            sensor.change_address(address)
        drivers.append(sensor)
    if init:
        for sensor in drivers:
            sensor.init()
    return drivers


def _index(register: object) -> int:
    return checks.integral_in_range("register", register, 0, 0xFFFF)


def _size(size: object) -> int:
    if isinstance(size, bool) or not isinstance(size, int) or size not in (1, 2, 4):
        raise CommandRangeError(f"register size {size!r} is not 1, 2 or 4 bytes")
    return size
