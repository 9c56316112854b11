"""Robotiq 2F-85, 2F-140 and Hand-E grippers over Modbus RTU.

`RobotiqGripper` follows the graspio lifecycle: ``open`` checks that the gripper answers and
moves nothing; ``activate`` runs the manual's activation handshake (reset, rACT, wait for gSTA 3)
unless the gripper is already activated (activation survives a host restart, and re-running it
would sweep the jaws and drop a held object); ``close`` leaves the gripper stopped (rGTO
cleared). Every motion command is built from a status read just before it, never from a cached
one, and is refused when that status says the gripper is not activated or is faulted.

Several grippers on one RS-485 line share one `ModbusRtuClient`:
``bus = ModbusRtuClient("/dev/ttyUSB0"); a = RobotiqGripper(bus, slave_id=9); b = ...(bus, 10)``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

from graspio.drivers import checks
from graspio.drivers.clock import REAL_CLOCK
from graspio.drivers.errors import (
    DeviceTimeoutError,
    GraspioError,
    LifecycleError,
    NotActiveError,
    ProtocolError,
)
from graspio.drivers.interfaces import (
    Clock,
    GripperState,
    LifecycleState,
    MoveOutcome,
    MoveResult,
)
from graspio.drivers.lifecycle import LifecycleMachine
from graspio.drivers.modbus_client import MAX_BAUD, ModbusRtuClient
from graspio.drivers.robotiq_state import (
    checked_force_n,
    checked_speed_mm_s,
    fault_error,
    gripper_state,
    move_outcome,
)
from graspio.protocols.modbus_rtu import MAX_SLAVE_ID
from graspio.protocols.robotiq import (
    COMMAND_ADDRESS,
    DEFAULT_BAUD,
    DEFAULT_SLAVE_ID,
    STATUS_ADDRESS,
    ActivationStatus,
    FaultCode,
    ModelSpec,
    RobotiqCommand,
    RobotiqStatus,
    model_spec,
    registers_to_block,
)

__all__ = ["FaultCode", "RobotiqGripper"]

POLL_INTERVAL_S = 0.005
"""The gripper updates its registers at 200 Hz; polling faster only repeats the same status."""


class RobotiqGripper:
    """One Robotiq gripper (a slave id) on a serial line."""

    def __init__(
        self,
        port: str | ModbusRtuClient,
        *,
        slave_id: int = DEFAULT_SLAVE_ID,
        model: str = "2F-85",
        baudrate: int = DEFAULT_BAUD,
        clock: Clock | None = None,
        response_timeout_s: float = 0.2,
        retries: int = 1,
        activation_timeout_s: float = 5.0,
        speed_mm_s: float | None = None,
        force_n: float | None = None,
    ) -> None:
        self.model: ModelSpec = model_spec(model)
        self.slave_id = checks.integral_in_range("slave_id", slave_id, 1, MAX_SLAVE_ID)
        # Checked even when a shared client makes them unused: a NaN is a mistake either way.
        checks.timeout_s("response_timeout_s", response_timeout_s)
        checks.integral_in_range("baudrate", baudrate, 1, MAX_BAUD)
        self.activation_timeout_s = checks.timeout_s("activation_timeout_s", activation_timeout_s)
        speed, force = self.model.speed_mm_s, self.model.force_n
        self.default_speed_mm_s = checked_speed_mm_s(self.model, speed_mm_s, speed[1])
        self.default_force_n = checked_force_n(self.model, force_n, (force[0] + force[1]) / 2)
        if isinstance(port, ModbusRtuClient):
            self._client, self._owns_client = port, False
            self._clock: Clock = clock or port._clock
        else:
            self._clock = clock or REAL_CLOCK
            self._client = ModbusRtuClient(
                port,
                baudrate=baudrate,
                clock=self._clock,
                response_timeout_s=response_timeout_s,
                retries=retries,
            )
            self._owns_client = True
        self._default_rSP = self.model.mm_s_to_speed(self.default_speed_mm_s)
        self._default_rFR = self.model.n_to_force(self.default_force_n)
        self._life = LifecycleMachine(f"gripper {self.slave_id}")
        self._last: tuple[RobotiqStatus, GripperState] | None = None
        self._command = RobotiqCommand()

    # -- lifecycle ---------------------------------------------------------------------------

    @property
    def lifecycle_state(self) -> LifecycleState:
        return self._life.state

    @property
    def stroke_mm(self) -> float:
        return self.model.stroke_mm

    def open(self) -> None:
        """Open the port and check the gripper answers. Nothing moves."""
        if not self._life.is_(LifecycleState.CLOSED):
            return
        self._client.open()
        try:
            self._read_status()
            # Adopt what the gripper is doing so a later stop() keeps rACT and the target.
            self._command = self._read_command()
        except GraspioError:
            if self._owns_client:
                self._client.close()
            raise
        self._life.advance(LifecycleState.OPEN)

    def configure(self) -> None:
        self._life.advance(LifecycleState.CONFIGURED)

    def activate(self, *, reset: bool = False, timeout_s: float | None = None) -> GripperState:
        """Make the gripper accept motion commands (the manual's activation handshake).

        An already activated gripper without a major fault is kept as it is, unless ``reset``
        asks for a fresh activation (which sweeps the jaws). Waits at most ``timeout_s``
        (default ``activation_timeout_s``) for gSTA 3.
        """
        if self._life.is_(LifecycleState.OPEN):
            self.configure()
        self._life.check_advance(LifecycleState.ACTIVE)
        bound = checks.timeout_s_or_none("timeout_s", timeout_s) or self.activation_timeout_s
        status, state = self._read_status()
        already = status.gSTA == ActivationStatus.COMPLETED and not (
            state.fault and state.fault.major
        )
        if reset or not already:
            state = self._run_activation(bound)
        self._life.advance(LifecycleState.ACTIVE)
        return state

    def deactivate(self) -> None:
        """Stop motion; the gripper stays activated and readable."""
        if self._life.is_(LifecycleState.ACTIVE):
            self.stop()
            self._life.advance(LifecycleState.CONFIGURED)

    def close(self) -> None:
        """Stop the gripper (rGTO cleared) and close the port. Safe to call twice."""
        if self._life.is_(LifecycleState.CLOSED):
            return
        try:
            self._write(replace(self._command, rGTO=0, rATR=0))
        except GraspioError:
            pass  # the link is gone; nothing more can be told to the gripper
        finally:
            self._life.advance(LifecycleState.CLOSED)
            if self._owns_client:
                self._client.close()

    def __enter__(self) -> RobotiqGripper:
        self.open()
        return self

    def __exit__(self, *_: object) -> None:
        self.close()

    # -- reading -----------------------------------------------------------------------------

    def update(self) -> GripperState:
        """Read the status block (one FC04 transaction) and return the snapshot."""
        self._life.require_open("update()")
        return self._read_status()[1]

    @property
    def state(self) -> GripperState | None:
        """The last snapshot read (no I/O)."""
        return self._last[1] if self._last else None

    # -- motion ------------------------------------------------------------------------------

    def move_counts(
        self,
        position: int,
        speed: int | None = None,
        force: int | None = None,
        *,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> MoveResult | None:
        """Go to ``position`` (rPR 0 = open .. 255 = closed) at ``speed`` and ``force`` (0..255)."""
        # Every value is checked before the status read that precedes the command.
        byte = checks.integral_in_range
        rPR = byte("position", position, 0, 255)
        rSP = self._default_rSP if speed is None else byte("speed", speed, 0, 255)
        rFR = self._default_rFR if force is None else byte("force", force, 0, 255)
        timeout_s = checks.timeout_s_or_none("timeout_s", timeout_s)
        command = RobotiqCommand(rACT=1, rGTO=1, rPR=rPR, rSP=rSP, rFR=rFR)
        self._go(command)
        return self.wait_for_motion(timeout_s) if wait else None

    def move_mm(
        self,
        opening_mm: float,
        speed_mm_s: float | None = None,
        force_n: float | None = None,
        *,
        wait: bool = True,
        timeout_s: float | None = None,
    ) -> MoveResult | None:
        """Go to a jaw opening in mm at ``speed_mm_s`` with the force limit ``force_n``."""
        opening_mm = checks.finite_in_range(
            f"opening ({self.model.name})", opening_mm, 0.0, self.model.stroke_mm, unit="mm"
        )
        speed_mm_s = checked_speed_mm_s(self.model, speed_mm_s, self.default_speed_mm_s)
        force_n = checked_force_n(self.model, force_n, self.default_force_n)
        count = round(self.model.mm_to_count(opening_mm))
        return self.move_counts(
            count,
            self.model.mm_s_to_speed(speed_mm_s),
            self.model.n_to_force(force_n),
            wait=wait,
            timeout_s=timeout_s,
        )

    def open_jaws(
        self, speed_mm_s: float | None = None, force_n: float | None = None, *, wait: bool = True
    ) -> MoveResult | None:
        return self.move_mm(self.model.stroke_mm, speed_mm_s, force_n, wait=wait)

    def close_jaws(
        self, speed_mm_s: float | None = None, force_n: float | None = None, *, wait: bool = True
    ) -> MoveResult | None:
        return self.move_mm(0.0, speed_mm_s, force_n, wait=wait)

    def tighten(self, force_n: float) -> GripperState:
        """Raise the force limit on a held object: the jaws push on (rFR rises, rPR kept).
        ``force_n`` has no default (None is refused): the default could loosen a firm grip."""
        rFR = self.model.n_to_force(checked_force_n(self.model, force_n, None))
        status, _ = self._fresh_status_for_motion()
        if not status.gGTO or status.gPR != self._command.rPR:
            raise LifecycleError("tighten() needs a move in progress or finished on an object")
        self._write(replace(self._command, rFR=rFR))
        return self.update()

    def stop(self) -> None:
        """Stop and hold where the jaws are (rGTO cleared; activation kept)."""
        self._life.require_open("stop()")
        self._write(replace(self._command, rGTO=0, rATR=0))

    def wait_for_motion(self, timeout_s: float | None = None) -> MoveResult:
        """Poll until the commanded move ends and say how it ended.

        The gripper first echoes the request (gPR == rPR with gGTO set, which "tells that the
        command was well received and that the status is valid", manual §4.4); only then is
        gOBJ read as the outcome. The bound defaults to the stroke's duration at the commanded
        speed, plus a second.
        """
        timeout_s = checks.timeout_s_or_none("timeout_s", timeout_s)
        self._life.require_open("wait_for_motion()")
        command = self._command
        if not command.rGTO:
            raise LifecycleError("no move has been commanded")
        if timeout_s is None:
            timeout_s = self.model.stroke_mm / self.model.speed_to_mm_s(command.rSP) + 1.0

        def outcome(status: RobotiqStatus) -> MoveOutcome | None:
            if status.gFLT >= 0x0A:  # a major fault ends any move
                return MoveOutcome.FAULT
            acknowledged = status.gGTO and status.gPR == command.rPR
            return move_outcome(status) if acknowledged else None

        status, state = self._wait_until(
            lambda s: outcome(s) is not None, timeout_s, "finish its move"
        )
        return MoveResult(outcome(status) or MoveOutcome.FAULT, state)

    # -- faults ------------------------------------------------------------------------------

    def auto_release(self, *, opening: bool = True, timeout_s: float = 30.0) -> GripperState:
        """Emergency auto-release: open (or close) slowly to the mechanical limit.

        Ends in the major fault 0x0F, as on the gripper; `recover` reactivates it.
        """
        timeout_s = checks.timeout_s("timeout_s", timeout_s)
        self._life.require_open("auto_release()")
        self._write(RobotiqCommand(rACT=1, rATR=1, rARD=int(opening)))
        code = FaultCode.AUTO_RELEASE_COMPLETED
        return self._wait_until(lambda s: s.gFLT == code, timeout_s, f"report {code.name}")[1]

    def recover(self, *, timeout_s: float | None = None) -> GripperState:
        """Clear a latched major fault: reset (rACT 0), then reactivate. The jaws sweep."""
        bound = checks.timeout_s_or_none("timeout_s", timeout_s) or self.activation_timeout_s
        self._life.require_open("recover()")
        state = self._run_activation(bound)
        if self._life.is_(LifecycleState.OPEN):
            self._life.advance(LifecycleState.CONFIGURED)
        self._life.advance(LifecycleState.ACTIVE)
        return state

    # -- internals ---------------------------------------------------------------------------

    def _read_status(self) -> tuple[RobotiqStatus, GripperState]:
        registers = self._client.read_registers(self.slave_id, STATUS_ADDRESS, 3)
        status = RobotiqStatus.from_registers(registers)
        if status.gSTA == 2:
            raise ProtocolError(f"gripper {self.slave_id} reported gSTA 2, which is not used")
        state = gripper_state(status, self.model, self._clock.now())
        self._last = (status, state)
        return status, state

    def _read_command(self) -> RobotiqCommand:
        registers = self._client.read_registers(self.slave_id, COMMAND_ADDRESS, 3)
        return RobotiqCommand.from_block(registers_to_block(registers))

    def _write(self, command: RobotiqCommand) -> None:
        self._client.write_registers(self.slave_id, COMMAND_ADDRESS, command.to_registers())
        self._command = command

    def _fresh_status_for_motion(self) -> tuple[RobotiqStatus, GripperState]:
        """A status read now, checked fit for a motion command; raises instead of moving."""
        self._life.require_active("moving it")
        status, state = self._read_status()
        fault = state.fault
        if fault is not None and (fault.major or fault.code == FaultCode.OVERTEMPERATURE):
            raise fault_error(self.slave_id, fault.code, "refuses to move")
        if status.gSTA != ActivationStatus.COMPLETED:
            raise NotActiveError(
                f"gripper {self.slave_id} reports activation status {status.gSTA}, not completed"
            )
        return status, state

    def _go(self, command: RobotiqCommand) -> None:
        status, _ = self._fresh_status_for_motion()
        previous = self._command
        if status.gGTO and previous.rGTO and previous.rPR == command.rPR:
            # Same target again: the gripper would not move after a contact (manual §4.3),
            # and its gOBJ could be the last move's. Clear rGTO and see it cleared first.
            self._write(replace(previous, rGTO=0))
            self._wait_until(lambda s: not s.gGTO, 1.0, "acknowledge the stop")
        self._write(command)

    def _wait_until(
        self, done: Callable[[RobotiqStatus], bool], timeout_s: float, what: str
    ) -> tuple[RobotiqStatus, GripperState]:
        """Poll the status until ``done`` says so; a bounded wait (``done`` may raise)."""
        deadline = self._clock.now() + timeout_s
        while True:
            status, state = self._read_status()
            if done(status):
                return status, state
            if self._clock.now() >= deadline:
                raise DeviceTimeoutError(
                    f"gripper {self.slave_id} did not {what} within {timeout_s:.3g} s "
                    f"(gSTA {status.gSTA}, gPR {status.gPR}, gPO {status.gPO}, gOBJ {status.gOBJ})"
                )
            self._clock.sleep(POLL_INTERVAL_S)

    def _run_activation(self, timeout_s: float) -> GripperState:
        # The manual's handshake: clear everything, see gACT drop, then set rACT and wait for
        # gSTA 3 (§4.2). Clearing first makes the rACT edge that starts the sweep.
        self._write(RobotiqCommand())
        self._wait_until(lambda s: not s.gACT, timeout_s, "acknowledge the reset")
        self._write(RobotiqCommand(rACT=1))

        def activated(status: RobotiqStatus) -> bool:
            if status.gFLT >= 0x0A:
                raise fault_error(self.slave_id, status.gFLT, "activation failed")
            return status.gSTA == ActivationStatus.COMPLETED

        return self._wait_until(activated, timeout_s, "complete activation")[1]
