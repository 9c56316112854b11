"""The grasp sequences of paper 003 (003_13855e38aa0055aa.txt Fig. 3; §IV baseline), in order.

Gripper, pads, arm and clock are small in-memory STAND-INS (the lock-step world test lives
elsewhere). They log every command, and model only what the sequence reads: jaws that stop on an
object, pads that feel it (pre-strain + 10 counts/kPa + noise sigma 2) from a per-pad force
limit on, over rows that follow the arm's tool-frame z offset."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import pytest
from graspio.control.regrasp import GraspConfig, NonReactiveGrasp, Outcome, ReactiveGrasp
from graspio.control.regrasp.errors import RegraspTimeoutError
from graspio.drivers.errors import DeviceFaultError, DeviceTimeoutError
from graspio.drivers.interfaces import (
    ArmLimits,
    ArmState,
    FaultInfo,
    Frame,
    GripperMotion,
    GripperState,
    LifecycleState,
    MoveOutcome,
    MoveResult,
    Pose,
    StreamStats,
    TactileSample,
)
from numpy.typing import NDArray

Vector3 = tuple[float, float, float]
PREGRASP_MM = 60.0


@dataclass
class FakeClock:
    t: float = 0.0

    def now(self) -> float:
        return self.t

    def sleep(self, seconds: float) -> None:
        self.t += max(seconds, 0.0)


@dataclass
class World:  # what the stand-ins share: the clock, the command log and the object
    clock: FakeClock = field(default_factory=FakeClock)
    log: list[tuple[object, ...]] = field(default_factory=list)
    object_width_mm: float | None = 50.0
    feel_force_n: tuple[float, float] = (20.0, 40.0)  # from which pad 0 / pad 1 feel it
    rows_felt: int = 2  # rows from the fingertip felt at the start: the object barely under them
    tool_z_mm: float = 0.0
    drop_on_correction: bool = False


class Lifecycled:
    lifecycle_state = LifecycleState.ACTIVE

    def open(self) -> None: ...
    def configure(self) -> None: ...
    def activate(self) -> None: ...
    def deactivate(self) -> None: ...
    def close(self) -> None: ...


class FakeGripper(Lifecycled):
    """Jaws at their target at once (or on the object); ``moving_updates`` reads say MOVING."""

    stroke_mm = 85.0

    def __init__(self, world: World, *, moving_updates: int = 1, fault: bool = False) -> None:
        self.world = world
        self.position_mm = PREGRASP_MM
        self.force_n = 20.0
        self.motion = GripperMotion.AT_TARGET
        self.moving_updates = moving_updates
        self._pending = 0
        self.fault = fault

    def resting_on_object(self) -> bool:
        return self.motion is GripperMotion.OBJECT_CLOSING

    def update(self) -> GripperState:
        self._pending -= 1
        return self._state(GripperMotion.MOVING if self._pending >= 0 else self.motion)

    def _state(self, motion: GripperMotion, fault: FaultInfo | None = None) -> GripperState:
        now, opening = self.world.clock.now(), self.position_mm
        return GripperState(now, True, False, motion, 0, 0, opening, 0.0, fault)

    def move_mm(
        self,
        opening_mm: float,
        speed_mm_s: float | None = None,
        force_n: float | None = None,
        *,
        wait: bool = True,
    ) -> MoveResult | None:
        assert not wait, "the sequence bounds its own waits"
        assert force_n is not None and 20.0 <= force_n <= 235.0
        assert speed_mm_s is not None and 20.0 <= speed_mm_s <= 150.0
        self.world.log.append(("gripper.move_mm", opening_mm, force_n))
        self.force_n = force_n
        width = self.world.object_width_mm
        if width is not None and opening_mm < width <= self.position_mm:
            self.position_mm, self.motion = width, GripperMotion.OBJECT_CLOSING
        else:
            self.position_mm, self.motion = opening_mm, GripperMotion.AT_TARGET
        self._pending = self.moving_updates
        return None

    def wait_for_motion(self, timeout_s: float | None = None) -> MoveResult:
        assert timeout_s is not None
        self.world.log.append(("gripper.wait_for_motion",))
        self._pending = 0
        if self.fault:
            info = FaultInfo(0x0E, "OVERCURRENT", "injected", True)
            return MoveResult(MoveOutcome.FAULT, self._state(self.motion, info))
        on_object = self.resting_on_object()
        outcome = MoveOutcome.OBJECT_CLOSING if on_object else MoveOutcome.AT_TARGET
        return MoveResult(outcome, self._state(self.motion))

    def open_jaws(
        self, speed_mm_s: float | None = None, force_n: float | None = None, *, wait: bool = True
    ) -> MoveResult | None:
        raise AssertionError("the sequence opens to the pre-grasp opening with move_mm")

    def close_jaws(
        self, speed_mm_s: float | None = None, force_n: float | None = None, *, wait: bool = True
    ) -> MoveResult | None:
        raise AssertionError("the sequence closes with move_mm (it sets the force)")

    def stop(self) -> None: ...


class FakePads(Lifecycled):
    """Frames on demand, pad 0 then pad 1, one every 10 ms of the fake clock (50 Hz cycles)."""

    def __init__(self, world: World, gripper: FakeGripper, *, pads: tuple[int, ...] = (0, 1)):
        self.world = world
        self.gripper = gripper
        self.pads = pads
        rng = np.random.default_rng(11)
        self.offsets = np.clip(rng.normal(200.0, 40.0, (2, 11, 11)), 0.0, None)
        self._rng = np.random.default_rng(12)
        self._seq = 0
        self.latest: Mapping[int, TactileSample] = MappingProxyType({})
        self.stats = StreamStats(*([0] * 13))

    def kpa(self, pad: int) -> NDArray[np.float64]:
        pressure = np.zeros((11, 11))
        felt = self.gripper.resting_on_object() and (
            self.gripper.force_n >= self.world.feel_force_n[pad]
        )
        if felt:
            rows = int(np.clip(self.world.rows_felt + self.world.tool_z_mm / 2.0, 0, 11))
            # A bar narrower than the pad with soft shoulders: no column sits near the mean, so
            # the noise cannot tip the column grid (a uniform band would leave it to the noise).
            pressure[:rows, :] = 10.0
            pressure[:rows, 2:9] = 30.0
        return pressure

    def read(self, timeout_s: float | None = None) -> TactileSample:
        assert timeout_s is not None and timeout_s > 0.0, "every read is bounded"
        self.world.clock.sleep(0.01)
        pad = self.pads[self._seq % len(self.pads)]
        self._seq += 1
        counts = self.offsets[pad] + 10.0 * self.kpa(pad) + self._rng.normal(0, 2.0, (11, 11))
        taxels = np.clip(np.rint(counts), 0, 4095).astype(np.uint16)
        taxels.setflags(write=False)
        self.world.log.append(("pads.read", pad))
        now = self.world.clock.now()
        t_us = round(now * 1e6) & 0xFFFFFFFF  # the board's cycle time follows the clock
        return TactileSample(pad, taxels, t_us, now, self._seq, 0, False)

    def read_all(self) -> list[TactileSample]:
        return []

    def poll(self) -> Mapping[int, TactileSample]:
        return self.latest


class FakeArm(Lifecycled):
    limits = ArmLimits(1.0, 1.0, (-2.0, -2.0, -2.0), (2.0, 2.0, 2.0))

    def __init__(self, world: World) -> None:
        self.world = world

    def update(self) -> ArmState:
        return ArmState(self.world.clock.now(), Pose(), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), False)

    def move_to(
        self,
        pose: Pose,
        *,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        timeout_s: float | None = None,
    ) -> ArmState:
        raise AssertionError("the sequence only moves relatively")

    def move_relative(
        self,
        translation_m: Vector3 = (0.0, 0.0, 0.0),
        rotation_rpy_rad: Vector3 = (0.0, 0.0, 0.0),
        *,
        frame: Frame = Frame.TOOL,
        speed_m_s: float | None = None,
        angular_speed_rad_s: float | None = None,
        timeout_s: float | None = None,
    ) -> ArmState:
        assert timeout_s is not None and speed_m_s is not None
        self.world.log.append(("arm.move_relative", frame, translation_m, rotation_rpy_rad))
        if frame is Frame.TOOL:
            self.world.tool_z_mm += translation_m[2] * 1000.0
            if self.world.drop_on_correction:
                self.world.object_width_mm = None
        return self.update()

    def move_velocity(
        self,
        linear_m_s: Vector3,
        angular_rad_s: Vector3 = (0.0, 0.0, 0.0),
        *,
        duration_s: float,
        frame: Frame = Frame.BASE,
    ) -> ArmState:
        raise AssertionError("no velocity moves in this sequence")

    def stop(self) -> None: ...


def rig(world: World, **gripper_kw: int | bool) -> tuple[FakeGripper, FakePads, FakeArm]:
    gripper = FakeGripper(world, **gripper_kw)  # type: ignore[arg-type]
    return gripper, FakePads(world, gripper), FakeArm(world)


BASELINE: list[tuple[object, ...]] = [
    ("gripper.move_mm", 0.0, 235.0),
    ("gripper.wait_for_motion",),
    ("arm.move_relative", Frame.BASE, (0.0, 0.0, 0.2), (0.0, 0.0, 0.0)),
]


def commands(world: World) -> list[tuple[object, ...]]:
    return [entry for entry in world.log if entry[0] != "pads.read"]


# ---- the reactive sequence -----------------------------------------------------------------


def test_reactive_grasp_runs_the_steps_of_fig_3_in_order() -> None:
    world = World()
    report = ReactiveGrasp(*rig(world), world.clock).run()

    # (a) the reference: ten frames of each pad before the first gripper command.
    first_move = next(i for i, e in enumerate(world.log) if e[0] == "gripper.move_mm")
    before = [e[1] for e in world.log[:first_move] if e[0] == "pads.read"]
    assert before.count(0) >= 10 and before.count(1) >= 10

    # (b) the force rises in 10 N steps until the right pad feels the object at 40 N; then the
    # release to the pre-grasp opening, ONE tool-frame correction, the full-force close, the lift.
    assert commands(world) == [
        ("gripper.move_mm", 0.0, 20.0),
        ("gripper.move_mm", 0.0, 30.0),
        ("gripper.move_mm", 0.0, 40.0),
        ("gripper.move_mm", PREGRASP_MM, 20.0),
        ("gripper.wait_for_motion",),
        ("arm.move_relative", Frame.TOOL, pytest.approx((0.0, 0.0, 0.009)), (0.0, 0.0, 0.0)),
        ("gripper.move_mm", 0.0, 235.0),
        ("gripper.wait_for_motion",),
        ("arm.move_relative", Frame.BASE, (0.0, 0.0, 0.2), (0.0, 0.0, 0.0)),
    ]

    assert report.reactive and report.outcome is Outcome.LIFTED
    assert report.stable is False and report.corrected
    c = report.correction
    assert c is not None and (c.dy_mm, c.dz_mm, c.beta_rad) == pytest.approx(
        (0, -9.0, 0), abs=1e-12
    )
    assert report.forces_n == (20.0, 30.0, 40.0, 235.0)
    assert report.contact_force_n == 40.0
    assert report.contact_opening_mm == 50.0 and report.final_opening_mm == 50.0
    assert report.analysis is not None and report.analysis.d_mm == 50.0


def test_the_report_keeps_filtered_maps_and_the_timeline() -> None:
    world = World()
    report = ReactiveGrasp(*rig(world), world.clock).run()
    glance, final = report.contact_maps, report.final_maps
    assert glance is not None and final is not None
    # The pre-strain (~200 counts) is gone; the felt rows read 30 kPa x 10 counts/kPa.
    np.testing.assert_allclose(glance.left[:2, 2:9], 300.0, atol=12.0)
    np.testing.assert_allclose(glance.right[:2, :2], 100.0, atol=12.0)
    assert glance.left[2:].max() < 15.0 and glance.right[2:].max() < 15.0
    # After moving 9 mm deeper, 6 of the 11 rows are felt (the stand-in's geometry).
    assert final.left[:6, 2:9].min() > 250.0 and final.left[6:].max() < 15.0
    events = [s.event for s in report.timeline]
    order = ["start", "reference", "close", "contact", "glance", "stability_check", "release"]
    order += ["correction", "final_close", "lift", "done"]
    assert [e for e in events if e in order] == order
    times = [s.t_s for s in report.timeline]
    assert times == sorted(times) and times[-1] > times[0]
    assert events.count("force_step") == 2
    stamp = report.stamp("contact")
    assert stamp is not None and glance.timestamp_s >= stamp


def test_a_stable_first_contact_needs_no_correction() -> None:
    world = World(rows_felt=11, feel_force_n=(20.0, 20.0))
    gripper, pads, arm = rig(world, moving_updates=3)
    report = ReactiveGrasp(gripper, pads, arm, world.clock).run()
    assert commands(world) == [
        ("gripper.move_mm", 0.0, 20.0),  # no force step: both pads feel it at once
        ("gripper.move_mm", 0.0, 235.0),
        ("gripper.wait_for_motion",),
        ("arm.move_relative", Frame.BASE, (0.0, 0.0, 0.2), (0.0, 0.0, 0.0)),
    ]
    assert report.stable is True and not report.corrected and report.move is None
    assert report.outcome is Outcome.LIFTED


@pytest.mark.parametrize(
    ("sequence", "sent"),
    [(ReactiveGrasp, [("gripper.move_mm", 0.0, 20.0)]), (NonReactiveGrasp, BASELINE[:2])],
)
def test_no_object_ends_after_the_close(
    sequence: type[ReactiveGrasp | NonReactiveGrasp], sent: list[tuple[object, ...]]
) -> None:
    world = World(object_width_mm=None)
    report = sequence(*rig(world), world.clock).run()
    assert commands(world) == sent, "no arm move"
    assert report.outcome is Outcome.NO_OBJECT and report.reactive is (sequence is ReactiveGrasp)
    assert report.correction is None and report.contact_maps is None
    assert report.contact_force_n is None and report.forces_n[:1] in ((20.0,), (235.0,))


def test_contact_on_one_pad_only_stops_at_the_force_cap() -> None:
    world = World(feel_force_n=(20.0, 1000.0))
    config = GraspConfig(contact_force_cap_n=60.0)
    report = ReactiveGrasp(*rig(world), world.clock, config).run()
    assert report.outcome is Outcome.ONE_SIDED_CONTACT
    assert report.forces_n == (20.0, 30.0, 40.0, 50.0, 60.0)
    assert not any(e[0] == "arm.move_relative" for e in world.log)


def test_losing_the_object_in_the_correction_skips_the_lift() -> None:
    world = World(drop_on_correction=True)
    report = ReactiveGrasp(*rig(world), world.clock).run()
    assert report.outcome is Outcome.LOST_AT_FINAL_CLOSE
    moves = [e for e in world.log if e[0] == "arm.move_relative"]
    assert [m[1] for m in moves] == [Frame.TOOL]


# ---- the non-reactive baseline -------------------------------------------------------------


def test_non_reactive_closes_at_full_force_and_lifts() -> None:
    world = World()
    report = NonReactiveGrasp(*rig(world), world.clock).run()
    assert commands(world) == BASELINE
    assert not report.reactive and report.outcome is Outcome.LIFTED
    assert report.correction is None and report.move is None and report.stable is None
    assert report.forces_n == (235.0,) and report.final_opening_mm == 50.0
    assert report.final_maps is not None and report.final_maps.left[:2, 2:9].min() > 250.0


# ---- bounded waits and faults ----------------------------------------------------------------


def test_a_silent_pad_times_out_the_reference() -> None:
    world = World()
    gripper = FakeGripper(world)
    pads = FakePads(world, gripper, pads=(0,))
    config = GraspConfig(reference_timeout_s=1.0)
    with pytest.raises(RegraspTimeoutError) as caught:
        ReactiveGrasp(gripper, pads, FakeArm(world), world.clock, config).run()
    assert isinstance(caught.value, DeviceTimeoutError) and isinstance(caught.value, TimeoutError)
    assert 1.0 <= world.clock.now() <= 1.0 + config.frame_timeout_s
    assert commands(world) == [], "nothing moved"


def test_jaws_that_never_stop_time_out_the_ramp() -> None:
    world = World(feel_force_n=(1000.0, 1000.0))
    config = GraspConfig(contact_timeout_s=2.0)
    with pytest.raises(RegraspTimeoutError):
        ReactiveGrasp(*rig(world, moving_updates=10**9), world.clock, config).run()
    assert commands(world) == [("gripper.move_mm", 0.0, 20.0)], "no force step while moving"


def test_a_gripper_fault_is_raised_with_its_code() -> None:
    world = World()
    with pytest.raises(DeviceFaultError) as caught:
        NonReactiveGrasp(*rig(world, fault=True), world.clock).run()
    assert caught.value.code == 0x0E
    assert not any(e[0] == "arm.move_relative" for e in world.log)
