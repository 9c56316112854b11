"""Stateful test of the Robotiq firmware: random commands, time and faults; the manual's rules hold.

Commands go in as bytes (FC16, FC06, FC23), time advances by explicit amounts, faults are
injected; after every step a status read checks the rules of specs/README.md (Robotiq) and
robotiq-modbus.md §4 as invariants.
"""

from __future__ import annotations

from graspio.emulators.firmware.modbus_server import ModbusRtuServer
from graspio.emulators.firmware.robotiq import RobotiqFirmware, robotiq_bus
from graspio.emulators.firmware.robotiq_motion import timing_profile
from graspio.emulators.plants import AnalyticGripperPlant
from graspio.protocols.modbus_pdu import (
    FunctionCode,
    ReadRegisters,
    ReadWriteRegisters,
    RegistersResponse,
    Request,
    WriteMultipleRegisters,
    WriteSingleRegister,
    parse_response,
)
from graspio.protocols.modbus_rtu import Role, RtuDecoder, RtuFrame, encode_request_frame
from graspio.protocols.robotiq import (
    COMMAND_ADDRESS,
    MODELS,
    STATUS_ADDRESS,
    UPDATE_RATE_HZ,
    RobotiqCommand,
    RobotiqStatus,
    model_spec,
    registers_to_block,
)
from hypothesis import assume, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, invariant, rule

DT = 1.0 / UPDATE_RATE_HZ
EPS = 1e-9

bytes_ = st.one_of(st.sampled_from([0, 3, 128, 230, 255]), st.integers(0, 255))
commands = st.builds(
    RobotiqCommand,
    rACT=st.sampled_from([1] * 9 + [0]),
    rGTO=st.integers(0, 1),
    rATR=st.sampled_from([0] * 19 + [1]),
    rARD=st.integers(0, 1),
    rPR=bytes_,
    rSP=bytes_,
    rFR=bytes_,
)


class RobotiqRules(RuleBasedStateMachine):
    timing = "fast"

    server: ModbusRtuServer[RobotiqFirmware]

    @initialize(
        model=st.sampled_from(sorted(MODELS)),
        width_mm=st.one_of(st.none(), st.floats(1.0, 150.0)),
        stiffness=st.sampled_from([5.0, 50.0, 500.0]),
    )
    def start(self, model: str, width_mm: float | None, stiffness: float) -> None:
        plant = None if width_mm is None else AnalyticGripperPlant(width_mm, stiffness)
        self.server = robotiq_bus({9: model}, plant=plant, timing=self.timing)
        self.spec = model_spec(model)
        self.profile = timing_profile(self.timing)
        self.max_counts_s = (
            self.spec.speed_to_mm_s(255) * self.profile.speed_scale / self.spec.mm_per_count
        )
        self.now = 0.0
        self.mirror = [0] * 8
        self.last_change_s = -1.0  # last write, injection or cooling
        self.last_request_s = 0.0
        self.edge_s: float | None = None  # last rACT rising edge, None once rACT is 0 again
        self.ract_zero_seen = True
        self.prev: tuple[float, RobotiqStatus, bool] | None = None

    # -- the host side ---------------------------------------------------------------------

    def command(self) -> RobotiqCommand:
        return RobotiqCommand.from_block(registers_to_block(self.mirror))

    def request(self, pdu: Request) -> RegistersResponse | None:
        frame = encode_request_frame(9, pdu)
        # A frame holding a chance CRC match for slave 9 inside it (odds about 1 in 65536 per
        # inner "09 <function>" pair) would be taken for a shorter frame; this machine checks
        # the firmware, not the framing, so it skips such frames.
        assume(RtuDecoder(Role.REQUESTS, slave_ids=(9,)).feed(frame) == [RtuFrame(9, frame[1:-2])])
        self.server.advance_to(self.now)
        self.server.receive(frame, self.now)
        # Read as a master does: only the addressed slave's frames (an unfiltered decoder would
        # take a chance CRC match inside a reply, e.g. "17 06 ..." in an FC23 reply, as a frame).
        replies = RtuDecoder(Role.RESPONSES, slave_ids=(9,))
        frames = replies.feed(self.server.read_output(self.now))
        assert len(frames) == 1 and frames[0].slave_id == 9
        self.last_request_s = self.now
        reply = parse_response(frames[0].pdu)
        return reply if isinstance(reply, RegistersResponse) else None

    def wrote(self, offset: int, values: tuple[int, ...]) -> None:
        before = self.command()
        self.mirror[offset : offset + len(values)] = values
        after = self.command()
        if after.rACT and not before.rACT:
            self.edge_s = self.now
        if not after.rACT:
            self.edge_s = None
            self.ract_zero_seen = True
        self.last_change_s = self.now

    # -- rules -----------------------------------------------------------------------------

    @rule(command=commands)
    def write_fc16(self, command: RobotiqCommand) -> None:
        self.request(WriteMultipleRegisters(COMMAND_ADDRESS, command.to_registers()))
        self.wrote(0, command.to_registers())

    @rule()
    def activate(self) -> None:
        """The manual's handshake: all zeros, then rACT (reference §4.2)."""
        self.write_fc16(RobotiqCommand())
        self.write_fc16(RobotiqCommand(rACT=1))

    @rule(position=bytes_, speed=bytes_, force=bytes_)
    def go(self, position: int, speed: int, force: int) -> None:
        self.write_fc16(RobotiqCommand(rACT=1, rGTO=1, rPR=position, rSP=speed, rFR=force))

    @rule(command=commands, index=st.integers(0, 2))
    def write_fc06(self, command: RobotiqCommand, index: int) -> None:
        value = command.to_registers()[index]
        self.request(WriteSingleRegister(COMMAND_ADDRESS + index, value))
        self.wrote(index, (value,))

    @rule(command=commands)
    def exchange_fc23(self, command: RobotiqCommand) -> None:
        pdu = ReadWriteRegisters(STATUS_ADDRESS, 3, COMMAND_ADDRESS, command.to_registers())
        reply = self.request(pdu)
        assert reply is not None and reply.function == FunctionCode.READ_WRITE_MULTIPLE_REGISTERS
        assert len(reply.values) == 3
        self.wrote(0, command.to_registers())
        status = RobotiqStatus.from_registers(reply.values)
        # Write first, then one cycle: the activation bit is echoed at once.
        assert status.gACT == command.rACT

    # Time passes in units of the profile's activation duration; auto-release needs about 4.3.
    @rule(fraction=st.floats(0.0, 0.3))
    def advance_a_little(self, fraction: float) -> None:
        self.now += fraction * self.profile.activation_s

    @rule(fraction=st.floats(0.3, 1.5))
    def advance_an_activation(self, fraction: float) -> None:
        self.now += fraction * self.profile.activation_s

    @rule(fraction=st.sampled_from([1.05, 2.0, 5.0, 15.0]))
    def advance_a_lot(self, fraction: float) -> None:
        self.now += fraction * self.profile.activation_s

    @rule(ticks=st.integers(1, 3))
    def advance_ticks(self, ticks: int) -> None:
        self.now += ticks * DT

    @rule(code=st.sampled_from([0x08, 0x08, 0x0A, 0x0E, *[None] * 6]))
    def inject(self, code: int | None) -> None:
        """A fault, now and then (a latched major would otherwise stop most runs)."""
        if code is None:
            return
        self.server.slaves[9].inject_fault(code, now_s=self.now)
        self.last_change_s = self.now

    @rule()
    def cool_down(self) -> None:
        self.server.slaves[9].clear_fault(now_s=self.now)
        self.last_change_s = self.now

    # -- the manual's rules ----------------------------------------------------------------

    @invariant()
    def rules_hold(self) -> None:
        since_request_s = self.now - self.last_request_s
        reply = self.request(ReadRegisters(FunctionCode.READ_HOLDING_REGISTERS, STATUS_ADDRESS, 3))
        assert reply is not None
        status = RobotiqStatus.from_registers(reply.values)
        command = self.command()
        spec, now = self.spec, self.now
        ticked = now - self.last_change_s >= DT + EPS  # the firmware has seen the last change

        assert spec.open_count <= status.gPO <= spec.closed_count
        if status.gOBJ == 3 and status.gGTO:
            # At the target of the go in force; with rGTO 0, gPR echoes a newer rPR that no go
            # has taken (reference §3.2), while gOBJ still reports the last go.
            assert status.gPO == spec.target_count(status.gPR)
        if status.gSTA == 3 and ticked:
            # Only after a rising edge plus the activation, with no reset since (one update of
            # slack: the first update after the edge counts a whole tick).
            assert self.edge_s is not None
            assert now - self.edge_s >= self.profile.activation_s - DT - EPS
        if status.gGTO:
            assert status.gSTA == 3
        if status.gFLT == 0x09:
            assert since_request_s >= self.profile.comm_loss_s - EPS
        if ticked:
            assert status.gACT == command.rACT
            assert (status.gFLT == 0x07) == bool(command.rGTO and not command.rACT)
            if status.gSTA == 1 and command.rGTO:
                assert status.gFLT in (0x05, 0x08, 0x09) or status.gFLT >= 0x0A
            if status.gACT and status.gSTA == 0:
                assert status.gFLT >= 0x0A  # auto-release, or a fault injected during it

        if self.prev is not None:
            prev_s, prev, prev_settled = self.prev
            elapsed = now - prev_s
            moved = abs(status.gPO - prev.gPO)
            assert moved <= self.max_counts_s * (elapsed + DT) + 1
            unchanged = self.last_change_s <= prev_s
            if prev_settled and unchanged:
                stopped = (
                    prev.gACT == 0
                    or (prev.gFLT >= 0x0A and prev.gFLT != 0x0B)
                    or (prev.gSTA == 3 and (prev.gGTO == 0 or prev.gFLT == 0x08))
                )
                if stopped:
                    assert status.gPO == prev.gPO
            if prev.gFLT >= 0x0A and not self.ract_zero_seen:
                assert status.gFLT >= 0x0A  # latched until an rACT reset

        self.prev = (now, status, ticked)
        # A reset the firmware has not yet seen still counts against the next read.
        self.ract_zero_seen = command.rACT == 0 or (self.ract_zero_seen and not ticked)


RobotiqRules.TestCase.settings = settings(max_examples=60, stateful_step_count=40, deadline=None)
TestFastProfile = RobotiqRules.TestCase


class RobotiqReferenceRules(RobotiqRules):
    timing = "reference"


RobotiqReferenceRules.TestCase.settings = settings(
    max_examples=40, stateful_step_count=50, deadline=None
)
TestReferenceProfile = RobotiqReferenceRules.TestCase
