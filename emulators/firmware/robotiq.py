"""Robotiq 2F-85 / 2F-140 / Hand-E firmware: the gripper as a state machine behind Modbus RTU.

Behaviour follows specs/README.md (Robotiq section), which settles robotiq-modbus.md §4:

- Reset (rACT 0): gACT 0, gSTA 0, the fault status cleared, latched major faults included.
- A rising rACT edge runs the activation sweep (gSTA 1, about 1 s: close, then open to the
  model's open count), then gSTA 3. Only rACT 0 loses the activation.
- gPR echoes rPR as soon as a command is taken, go or no go (the manual's FC23 example answers
  gPR 0xE6 with gGTO 0; gPR "tells that the command was well received", reference §2.5, §3.2),
  except under a latched major fault, which takes no command until a reset.
- rGTO 1 (a rising edge, or a new rPR while it is set) starts a go-to: gGTO 1, gOBJ 0,
  motion at the rSP speed under the rFR force; gOBJ 2 / 1 when the plant stops the jaws while
  closing / opening, 3 at the target. rGTO 0 holds where the jaws are. After a contact the jaws
  stay put until rPR changes, rGTO is cleared and set again, or rFR rises (then they push on).
- gFLT: 0x05 go while activating, 0x07 rGTO without rACT, 0x08 overtemperature (injected; motion
  refused), 0x09 no valid request for `RobotiqTiming.comm_loss_s` (shown to the next valid
  request, then cleared), 0x0B / 0x0F auto-release, 0x0A / 0x0E injected; majors latch and stop
  all motion until a reset. Shown by precedence: major, 0x07, 0x08, 0x09, 0x05. Auto-release
  runs at the slowest speed to the model's open / closed count (rARD 1 / 0); a sweep that cannot
  open is an activation fault (0x0D).

The internal update runs at 200 Hz on a fixed grid from ``start_s``; a command written between
ticks is taken at the next one (FC23 takes it at once, `exchange_cycle`).
"""

from __future__ import annotations

from collections.abc import Mapping
from enum import Enum
from math import floor

from graspio.emulators.firmware.modbus_server import (
    IllegalAddressError,
    IllegalValueError,
    ModbusRtuServer,
)
from graspio.emulators.firmware.robotiq_motion import (
    GripperMotion,
    RobotiqTiming,
    Step,
    timing_profile,
)
from graspio.emulators.plants import GripperPlant, NoObjectPlant
from graspio.protocols.errors import CommandRangeError
from graspio.protocols.modbus_pdu import FunctionCode
from graspio.protocols.robotiq import (
    BLOCK_REGISTERS,
    COMMAND_ADDRESS,
    DEFAULT_BAUD,
    DEFAULT_SLAVE_ID,
    STATUS_ADDRESS,
    UPDATE_RATE_HZ,
    ActivationStatus,
    FaultCode,
    ModelSpec,
    ObjectStatus,
    RobotiqCommand,
    RobotiqStatus,
    block_to_registers,
    model_spec,
    registers_to_block,
)

_EPS_S = 1e-9
_RESERVED_STATUS = bytes(2 * BLOCK_REGISTERS - 6)  # status bytes 6..15 read as zero (§2.1)
INJECTABLE_FAULTS = {
    int(fault): fault
    for fault in (FaultCode.OVERTEMPERATURE, FaultCode.UNDERVOLTAGE, FaultCode.OVERCURRENT)
}


class _Mode(Enum):
    RESET = "reset"
    ACTIVATING = "activating"
    READY = "ready"
    AUTO_RELEASE = "auto-release"


_GSTA = {
    _Mode.RESET: ActivationStatus.RESET,
    _Mode.ACTIVATING: ActivationStatus.IN_PROGRESS,
    _Mode.READY: ActivationStatus.COMPLETED,
    _Mode.AUTO_RELEASE: ActivationStatus.RESET,
}


class RobotiqFirmware:
    """One gripper (a `RegisterSlave`): ``model`` "2F-85", "2F-140" or "Hand-E".

    ``timing`` is "reference", "fast" (durations / 10) or a `RobotiqTiming`; ``start_s`` is the
    power-up time (s) on the host's clock. The jaws power up at ``initial_count`` (default: the
    open count). Call `advance_to` before `inject_fault` / `clear_fault`, or pass ``now_s``.
    """

    def __init__(
        self,
        model: str = "2F-85",
        plant: GripperPlant | None = None,
        timing: str | RobotiqTiming = "reference",
        start_s: float = 0.0,
        *,
        initial_count: int | None = None,
    ) -> None:
        self.spec: ModelSpec = model_spec(model)
        self.timing = timing_profile(timing)
        self._motion = GripperMotion(
            self.spec,
            NoObjectPlant() if plant is None else plant,
            self.timing,
            self.spec.open_count if initial_count is None else initial_count,
        )
        self._dt_s = 1.0 / UPDATE_RATE_HZ
        self._start_s = start_s
        self._ticks = 0
        self._command = [0] * BLOCK_REGISTERS
        self._applied = RobotiqCommand()  # the command as the last update took it
        self._dirty = False
        self._activate_edge = False
        self._go_edge = False
        self._reset_request = False
        self._mode = _Mode.RESET
        self._major: FaultCode | None = None
        self._overheated = False
        self._comm_lost = False
        self._last_request_s = start_s

    # -- observation (for hosts and the world; drivers see only bytes) -------------------------

    @property
    def now_s(self) -> float:
        """Time of the last internal update (s)."""
        return self._tick_s(self._ticks)

    @property
    def opening_mm(self) -> float:
        """The jaw opening now (mm, 0 = closed), for a world that draws the fingers."""
        return self._motion.jaws.opening_mm

    def command(self) -> RobotiqCommand:
        """The command block as last written."""
        return RobotiqCommand.from_block(registers_to_block(self._command))

    def status(self) -> RobotiqStatus:
        """The status block's documented bytes as a read would return them now."""
        mode, motion = self._mode, self._motion
        ready = mode is _Mode.READY
        return RobotiqStatus(
            gACT=int(mode is not _Mode.RESET),
            gGTO=int(ready and self._applied.rGTO == 1),
            gSTA=_GSTA[mode],
            gOBJ=motion.obj if ready else ObjectStatus.MOVING,
            gFLT=self._fault_code(),
            gPR=motion.requested,
            gPO=motion.jaws.count,
            gCU=min(round(motion.current_ma / 10.0), 0xFF),
        )

    # -- fault injection -----------------------------------------------------------------------

    def inject_fault(self, code: int, now_s: float | None = None) -> None:
        """Raise 0x08 (overtemperature: motion refused until `clear_fault`), 0x0A (undervoltage)
        or 0x0E (overcurrent): majors latch until an rACT reset."""
        if now_s is not None:
            self.advance_to(now_s)
        fault = INJECTABLE_FAULTS.get(code)
        if fault is None:
            raise CommandRangeError(f"gFLT 0x{code:02X} cannot be injected; use 0x08, 0x0A, 0x0E")
        if fault is FaultCode.OVERTEMPERATURE:
            self._overheated = True
        else:
            self._major = fault
            self._motion.current_ma = 0.0

    def clear_fault(self, now_s: float | None = None) -> None:
        """The gripper has cooled down: 0x08 clears and a go in progress resumes."""
        if now_s is not None:
            self.advance_to(now_s)
        self._overheated = False

    # -- RegisterSlave -------------------------------------------------------------------------

    def advance_to(self, now_s: float) -> None:
        """Run every 200 Hz update due by ``now_s``; idle stretches are skipped in one go."""
        while self._tick_s(self._ticks + 1) <= now_s:
            if self._idle():
                # Nothing moves or times out but the comm-loss watchdog, which only needs the
                # last update's time: jump to it.
                self._ticks = max(self._ticks, self._last_tick_index(now_s) - 1)
            self._ticks += 1
            self._update(self._tick_s(self._ticks))

    def read_registers(self, function: FunctionCode, address: int, count: int) -> tuple[int, ...]:
        base = self._block_base(address, count)
        if base == COMMAND_ADDRESS:
            registers = tuple(self._command)
        else:
            registers = block_to_registers(self.status().to_block() + _RESERVED_STATUS)
        return registers[address - base : address - base + count]

    def write_registers(self, address: int, values: tuple[int, ...]) -> None:
        if self._block_base(address, len(values)) != COMMAND_ADDRESS:
            raise IllegalAddressError(f"0x{address:04X} is in the read-only status block")
        before = self.command()
        offset = address - COMMAND_ADDRESS
        self._command[offset : offset + len(values)] = values
        after = self.command()
        # Edges are taken at write time, so a bit cleared and set again between two updates
        # still counts (§4.3: "rGTO is cleared and set again").
        self._dirty = True
        if not after.rACT:
            self._reset_request = True
        if after.rACT and not before.rACT:
            self._activate_edge = True
        if after.rGTO and (not before.rGTO or after.rPR != before.rPR):
            self._go_edge = True

    def exchange_cycle(self) -> None:
        if self._dirty:
            self._apply_command()

    def request_served(self, now_s: float) -> None:
        self._comm_lost = False
        self._last_request_s = max(self._last_request_s, now_s)

    # -- the update ----------------------------------------------------------------------------

    def _tick_s(self, index: int) -> float:
        return self._start_s + index * self._dt_s

    def _last_tick_index(self, now_s: float) -> int:
        index = floor((now_s - self._start_s) * UPDATE_RATE_HZ)
        while self._tick_s(index + 1) <= now_s:
            index += 1
        while index > 0 and self._tick_s(index) > now_s:
            index -= 1
        return index

    def _block_base(self, address: int, count: int) -> int:
        # The server has checked the count against the protocol's maximum (03); a range that
        # starts in a block and runs past its end is an address error (02, Modbus §6.3).
        for base in (COMMAND_ADDRESS, STATUS_ADDRESS):
            if base <= address < base + BLOCK_REGISTERS:
                if count < 1:
                    raise IllegalValueError(f"{count} registers; a request carries at least one")
                if address + count > base + BLOCK_REGISTERS:
                    raise IllegalAddressError(f"0x{address:04X}+{count} runs past the block")
                return base
        raise IllegalAddressError(f"0x{address:04X} is outside the command and status blocks")

    def _can_move(self) -> bool:
        """Whether this update moves the jaws (the routine of the mode, if faults allow)."""
        mode, major = self._mode, self._major
        if mode is _Mode.ACTIVATING:
            return major is None
        if mode is _Mode.AUTO_RELEASE:
            return major is FaultCode.AUTO_RELEASE_IN_PROGRESS
        if mode is _Mode.READY:
            return self._motion.moving and major is None and not self._overheated
        return False

    def _idle(self) -> bool:
        """True when an update would change nothing but the comm-loss watchdog."""
        return not (self._dirty or self._motion.current_ma or self._can_move())

    def _update(self, now_s: float) -> None:
        if self._dirty:
            self._apply_command()
        if self._mode is _Mode.RESET:
            self._major = None  # a fault raised in reset is cleared by the reset in force
        if now_s - self._last_request_s >= self.timing.comm_loss_s - _EPS_S:
            self._comm_lost = True
        motion, dt_s = self._motion, self._dt_s
        if not self._can_move():
            motion.rest(dt_s)
        elif self._mode is _Mode.READY:
            motion.go(dt_s, self._applied.rSP, self._applied.rFR)
        elif self._mode is _Mode.AUTO_RELEASE:
            if motion.release(dt_s):
                self._major = FaultCode.AUTO_RELEASE_COMPLETED
        else:
            result = motion.sweep(dt_s)
            if result is Step.BLOCKED:
                self._major = FaultCode.ACTIVATION_FAULT  # something holds the jaws closed
            elif result is Step.REACHED:
                self._mode = _Mode.READY
                if self._applied.rGTO:
                    motion.start_go(self._applied.rPR)  # the go delayed by 0x05

    def _apply_command(self) -> None:
        command = self._applied = self.command()
        activate_edge, go_edge = self._activate_edge, self._go_edge
        reset_request = self._reset_request
        self._dirty = self._activate_edge = self._go_edge = self._reset_request = False
        motion = self._motion
        if not command.rACT or reset_request:
            # "Clear rACT to reset the Gripper and clear fault status", even if it was set again
            # before this update saw it. A fault raised after the last reset stays latched.
            self._major = None
        if self._major is None:
            # "The command was well received", before and without any go; a latched major
            # fault takes no command until a reset, so it echoes none.
            motion.requested = command.rPR
        if not command.rACT:
            self._mode = _Mode.RESET
            motion.halt()
            return
        if activate_edge or self._mode is _Mode.RESET:
            self._mode = _Mode.ACTIVATING
            motion.start_sweep()
        if command.rATR:
            if self._mode is not _Mode.AUTO_RELEASE:
                self._mode = _Mode.AUTO_RELEASE
                self._major = FaultCode.AUTO_RELEASE_IN_PROGRESS
                motion.start_release(opening=bool(command.rARD))
            return
        if self._mode is not _Mode.READY:
            return
        if not command.rGTO:
            motion.moving = False  # stop and hold where the jaws are
        elif go_edge:
            motion.start_go(command.rPR)
        else:
            motion.push_on(command.rFR)

    def _fault_code(self) -> int:
        if self._major is not None:
            return self._major
        command = self._applied
        if command.rGTO and not command.rACT:
            return FaultCode.ACTIVATION_BIT_NOT_SET
        if self._overheated:
            return FaultCode.OVERTEMPERATURE
        if self._comm_lost:
            return FaultCode.COMMUNICATION_LOST
        if self._mode is _Mode.ACTIVATING and command.rGTO:
            return FaultCode.ACTION_DELAYED
        return FaultCode.NONE


def robotiq_bus(
    models_by_slave: Mapping[int, str] | str = "2F-85",
    *,
    plant: GripperPlant | Mapping[int, GripperPlant] | None = None,
    timing: str | RobotiqTiming = "reference",
    exceptions: bool = False,
    baud: int = DEFAULT_BAUD,
    wire_timing: bool = False,
    start_s: float = 0.0,
) -> ModbusRtuServer[RobotiqFirmware]:
    """One RS-485 line of grippers: ``{slave id: model}``, or one model name for slave 9.

    ``plant`` is shared by every gripper, or given per slave id (missing ids see no object).
    """
    if isinstance(models_by_slave, str):
        models = {DEFAULT_SLAVE_ID: models_by_slave}
    else:
        models = dict(models_by_slave)

    def plant_for(slave_id: int) -> GripperPlant | None:
        if isinstance(plant, Mapping):
            return plant.get(slave_id)
        return plant

    grippers = {
        slave_id: RobotiqFirmware(model, plant_for(slave_id), timing, start_s)
        for slave_id, model in models.items()
    }
    return ModbusRtuServer(grippers, exceptions=exceptions, baud=baud, wire_timing=wire_timing)
