"""A world stepped in real time keeps its firmware in step with the physics
(emulators/world/realtime.py): a late loop must never run several firmware ticks against
physics that was not stepped between them.

This is what threw the demo's box under load: the pty loop stepped the world to the present,
then ran the Robotiq firmware's overdue 200 Hz ticks one after another against jaws that had not
moved, and the firmware took the growing lag for a stall on the object.
"""

from __future__ import annotations

from graspio.emulators.world.build import build_world
from graspio.emulators.world.realtime import MAX_STEPS_PER_TICK, RealtimeStepper
from graspio.emulators.world.scene import load_scene


class RecordingDevice:
    """A `ByteDevice` that records the times it is advanced to."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.received: list[float] = []

    def advance_to(self, now_s: float) -> None:
        self.times.append(now_s)

    def receive(self, data: bytes, now_s: float) -> None:
        self.received.append(now_s)

    def read_output(self, now_s: float) -> bytes:
        self.times.append(now_s)  # some firmware advances itself here (SLCAN, REMODEL)
        return b""

    def next_event_s(self) -> float | None:
        return None


class LateClock:
    """A host clock that a busy machine makes jump: 50 ms between two turns of the loop."""

    def __init__(self, start_s: float) -> None:
        self.t = start_s

    def __call__(self) -> float:
        return self.t


def test_a_synced_device_is_advanced_before_every_step_and_never_past_the_world() -> None:
    with build_world(load_scene("calibration-card"), start_s=100.0, settle_s=0.0) as built:
        world = built.world
        clock = LateClock(100.0)
        stepper = RealtimeStepper(world, clock=clock)
        device = RecordingDevice()
        served = stepper.sync(device)
        seen: list[tuple[float, float]] = []  # (world time, device time) as each step runs
        world.add_step_hook(lambda t, dt: seen.append((t, device.times[-1])))
        stepper.tick()
        for _ in range(20):
            clock.t += 0.05  # the loop was late: 12 steps are due at once
            stepper.tick()
            # What the host then does with the device: advance it to its own (late) clock.
            served.advance_to(clock.t)
            served.receive(b"x", clock.t)
            served.read_output(clock.t)
            assert device.times[-1] <= world.t_s + 1e-12
            assert device.received[-1] <= world.t_s + 1e-12
        # Before every physics step the device was brought to that step's time, as in lock-step.
        assert seen and all(abs(t - dev_t) < 1e-12 for t, dev_t in seen)
        # The world catches up a few steps per turn, serving the ports between.
        assert stepper.lag.max_behind_s > 0.0


def test_catch_up_is_bounded_per_tick_and_the_lag_is_reported() -> None:
    with build_world(load_scene("calibration-card"), start_s=10.0, settle_s=0.0) as built:
        world = built.world
        clock = LateClock(10.0)
        stepper = RealtimeStepper(world, clock=clock)
        stepper.tick()
        clock.t += 0.5  # 120 steps due
        before = world.steps
        wait = stepper.tick()
        assert world.steps - before == MAX_STEPS_PER_TICK
        assert wait == 0.0  # behind: come straight back
        lag = stepper.lag.as_dict()
        assert 400 <= lag["world_max_behind_ms"] <= 500
        assert lag["world_skipped_steps"] == 0
        while stepper.tick() == 0.0:
            pass
        assert abs(world.t_s - clock.t) <= world.dt_s


def test_the_first_tick_starts_the_world_at_the_present_without_counting_a_lag() -> None:
    with build_world(load_scene("calibration-card"), start_s=5.0) as built:  # settles 0.25 s
        clock = LateClock(9.0)  # the build took long: real time is ahead of the world
        stepper = RealtimeStepper(built.world, clock=clock)
        steps = built.world.steps
        stepper.tick()
        assert built.world.steps - steps <= 1
        assert stepper.lag.max_behind_s == 0.0
