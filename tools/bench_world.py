"""``graspio bench world``: how fast the pybullet world runs, with and without its sensors, and how
much faster than real time a lock-step grasp through the real drivers goes.

- ``steps_per_s``, keyed by device: physics steps per second of the world of each hand model
  while that device's plant is sampled at the device's own rate from a step hook, as its
  firmware would sample it; ``steps_per_s_bare`` the same world with no sampling and
  ``sensing_cost_ratio`` bare / sampled (1.0: sensing is free). Worlds: the 2F-85 in
  ``paper003`` with its jaws closed on o0 at its grasp pose (``robotiq``, ``tactile-pads``), the
  BH8-280 in ``paper000`` (``barrett``, ``proximity``) and the Hand-E in ``paper002-bench``
  (``remodel-tactile``, ``remodel-proximity``). A scene or hand model missing from this
  installation reads null, with the reason under ``skipped``.
- Device rates and what a sample is: ``robotiq`` 200 Hz, the firmware's jaw query as a push-on
  tick (`GripperPlant.jaw_stop_mm` from the present opening one tick closer at the force
  limit: on held jaws it re-affirms the squeeze, so the physics is the bare run's);
  ``tactile-pads`` 50 Hz (the driver's default), both pads' pressure maps; ``barrett`` 125 Hz
  (paper 001's polling), four tactile pads, three fingertip forces and the wrench;
  ``proximity`` 100 Hz (the board's default), the 12 rays and the ambient light;
  ``remodel-tactile`` / ``remodel-proximity`` 50 Hz (the host's poll), the 5 x 5 map / four ToF
  targets.
- ``lockstep_speedup``: simulated seconds over wall seconds of a ``--grasp-s`` (5 s) grasp on
  the lock-step rig (`tools.lockstep`): a 2F-85 and its two 11 x 11 pads at 50 Hz in
  ``paper003`` with o0, the wrist teleported to o0's grasp pose, then, timed: the real
  `RobotiqGripper` activates, `TactilePads` stream at 50 Hz, the jaws close on o0 at 40 N
  while every frame is read, the arm lifts 100 mm, and frames are read until the grasp's
  simulated time is up. The median of ``--repeats`` runs; a ratio, so it moves with the
  machine less than the rates do. Nothing here is asserted: the figures are measured only.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from graspio.drivers.interfaces import Frame, GripperMotion, Pose
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.emulators.registry import KINDS, JawQuery
from graspio.emulators.world.build import BuiltWorld, build_world
from graspio.emulators.world.engine import World
from graspio.emulators.world.hands import HAND_MODELS
from graspio.emulators.world.objects import ObjectSpec
from graspio.emulators.world.scene import SceneError, load_scene
from graspio.tools.console import progress
from graspio.tools.lockstep import lockstep_rig
from graspio.tools.regrasp_trials import bring_up

DEVICE_RATES_HZ: dict[str, float] = {name: kind.rate_hz for name, kind in KINDS.items()}
"""Each device's sampling rate, the registry's (how often its firmware reads its plant)."""
JAW_SPEED_MM_S = 150.0
GRIP_FORCE_N = 40.0
"""The "moderate" force of the timed grasp and of the closed-jaws world (2F-85: 20..235 N)."""
CLOSE_S = 1.0
"""Simulated time the closed-jaws world is given to close on its object before measuring."""
LIFT_MM = 100.0
GRASP_OBJECT = "o0"
TACTILE_RATE_HZ = 50
STATUS_EVERY_FRAMES = 10
"""While holding, the gripper's status is read once every this many tactile frames."""

Sample = Callable[[float], object]
"""One sample of a device's plant at host time t (s); what it returns is dropped."""


@dataclass(frozen=True, slots=True)
class WorldCase:
    """A world to measure: a shipped scene, the hand model it must have, the devices sampled,
    the objects kept (all: None) and the object the jaws close on at its grasp pose."""

    scene: str
    model: str
    devices: tuple[str, ...]
    objects: tuple[str, ...] | None = None
    grasp: str | None = None


CASES = (
    WorldCase("paper003", "2f-85", ("robotiq", "tactile-pads"), (GRASP_OBJECT,), GRASP_OBJECT),
    WorldCase("paper000", "bh8-280", ("barrett", "proximity")),
    WorldCase("paper002-bench", "hand-e", ("remodel-tactile", "remodel-proximity")),
)


# -- sampling the plants ----------------------------------------------------------------------


JawTicks = JawQuery
"""The Robotiq firmware's jaw query (the registry's `JawQuery`), here for the closed-jaws case."""


def sampler(device: str, plant: Any, jaws: JawTicks | None = None) -> Sample:
    """What one sample of ``device``'s firmware reads from ``plant``: the registry's sample of
    its plant protocol; ``jaws`` replaces the Robotiq's (the closed-jaws world's query)."""
    if device == "robotiq" and jaws is not None:
        return jaws
    found = KINDS.get(device)
    if found is None or found.sample is None:
        raise ValueError(f"no sampler for device {device!r}")
    return found.sample(plant)


class Periodic:
    """A step hook calling ``sample`` at ``rate_hz`` on a fixed grid from ``start_s`` (every
    sample time a step reaches, as firmware catching up to the step's time)."""

    def __init__(self, sample: Sample, rate_hz: float, start_s: float) -> None:
        self.sample = sample
        self.period_s = 1.0 / rate_hz
        self.next_s = start_s
        self.samples = 0

    def __call__(self, t_s: float, dt_s: float) -> None:
        while self.next_s <= t_s + 1e-9:
            self.sample(self.next_s)
            self.samples += 1
            self.next_s += self.period_s


def run_steps(world: World, steps: int, hook: Periodic | None = None) -> float:
    """Steps per second (wall) over ``steps`` physics steps, with ``hook`` sampling if given."""
    if hook is not None:
        hook.next_s = world.t_s
        world.add_step_hook(hook)
    try:
        start = time.perf_counter()
        for _ in range(steps):
            world.step()
        return steps / (time.perf_counter() - start)
    finally:
        if hook is not None:
            world.remove_step_hook(hook)


# -- the worlds -------------------------------------------------------------------------------


def build_case(case: WorldCase) -> tuple[BuiltWorld, dict[str, Sample]]:
    """The case's world, its jaws closed on the grasp object if it names one, and a sampler per
    device. Raises SceneError when the scene or the hand model is not installed."""
    if case.model not in HAND_MODELS:
        raise SceneError(f"hand model {case.model!r} is not in HAND_MODELS")
    scene = load_scene(case.scene)
    if scene.hand is None or scene.hand.model.lower() != case.model:
        raise SceneError(f"scene {case.scene!r} has no {case.model} hand")
    built = build_world(scene, objects=case.objects)
    try:
        plants = {device: built.plant(device) for device in case.devices}
        jaws = None
        if case.grasp is not None:
            jaws = _close_on(built, case.grasp)
        samplers = {d: sampler(d, plants[d], jaws) for d in case.devices}
        return built, samplers
    except BaseException:
        built.close()
        raise


def grasp_pose(obj: ObjectSpec) -> Pose:
    """The object's optimal grasp (paper003's ``grasp_z_mm``, as `regrasp_trials` uses it with
    no shift): the pads' centre over the object's origin at that height, pointing down."""
    x, y, _z = (v / 1000 for v in obj.position_mm)
    return Pose((x, y, float(obj.extra["grasp_z_mm"]) / 1000), (math.pi, 0.0, 0.0))


def _close_on(built: BuiltWorld, name: str) -> JawTicks:
    """Teleport the wrist to ``name``'s grasp pose and close the jaws on it (firmware ticks)."""
    hand = built.hand
    assert hand is not None
    pose = grasp_pose(built.scene.object(name))
    hand.wrist.teleport(pose.position_m, hand.wrist.quaternion(pose.rpy_rad))
    jaws = JawTicks(built.plant("robotiq"), 85.0, JAW_SPEED_MM_S, GRIP_FORCE_N)
    world = built.world
    ticks = Periodic(jaws, DEVICE_RATES_HZ["robotiq"], world.t_s)
    world.add_step_hook(ticks)
    world.advance_to(world.t_s + CLOSE_S)
    world.remove_step_hook(ticks)
    return jaws


def measure_worlds(steps: int, repeats: int) -> dict[str, Any]:
    rates: dict[str, list[float]] = {}
    bare: dict[str, list[float]] = {}
    skipped: dict[str, str] = {}
    for case in CASES:
        try:
            built, samplers = build_case(case)
        except (SceneError, ImportError) as err:
            for device in case.devices:
                skipped[device] = str(err)
            progress(f"{case.model} in {case.scene}: skipped ({err})")
            continue
        with built:
            world = built.world
            for r in range(repeats):
                plain = run_steps(world, steps)
                for device in case.devices:
                    bare.setdefault(device, []).append(plain)
                    hook = Periodic(samplers[device], DEVICE_RATES_HZ[device], world.t_s)
                    rates.setdefault(device, []).append(run_steps(world, steps, hook))
                shown = ", ".join(f"{d} {rates[d][-1]:.0f}" for d in case.devices)
                progress(
                    f"{case.model} in {case.scene}, repeat {r + 1}/{repeats}: "
                    f"bare {plain:.0f} steps/s, sampled {shown}"
                )
    devices = [d for case in CASES for d in case.devices]
    median = {d: statistics.median(rates[d]) if d in rates else None for d in devices}
    median_bare = {d: statistics.median(bare[d]) if d in bare else None for d in devices}
    ratio: dict[str, float | None] = {}
    for d in devices:
        sampled, unsampled = median[d], median_bare[d]
        ratio[d] = unsampled / sampled if sampled and unsampled else None
    return {
        "steps_per_s": median,
        "steps_per_s_bare": median_bare,
        "sensing_cost_ratio": ratio,
        "device_rate_hz": {d: DEVICE_RATES_HZ[d] for d in devices},
        "skipped": skipped,
    }


# -- the lock-step grasp ----------------------------------------------------------------------


def lockstep_grasp(grasp_s: float, lift_mm: float = LIFT_MM) -> dict[str, float]:
    """One timed grasp on a fresh rig (see the module docstring): wall and simulated seconds,
    tactile frames read, the object's lift and the jaws' opening at the end."""
    scene = load_scene("paper003")
    pose = grasp_pose(scene.object(GRASP_OBJECT))
    with lockstep_rig(scene, devices=("robotiq", "tactile-pads"), objects=[GRASP_OBJECT]) as rig:
        hand = rig.built.hand
        assert hand is not None
        world = rig.built.world
        hand.wrist.teleport(pose.position_m, hand.wrist.quaternion(pose.rpy_rad))
        start_z = world.position_m(GRASP_OBJECT)[2]
        clock = rig.clock
        gripper = RobotiqGripper(rig.url("robotiq"), clock=clock)
        pads = TactilePads(rig.url("tactile-pads"), clock=clock, rate_hz=TACTILE_RATE_HZ)
        arm = rig.arm()
        frames = 0
        try:
            wall0, sim0 = time.perf_counter(), clock.now()
            bring_up(gripper, pads, arm)
            gripper.move_mm(0.0, JAW_SPEED_MM_S, GRIP_FORCE_N, wait=False)
            closed = round(gripper.model.mm_to_count(0.0))
            while _moving(gripper, closed) and clock.now() - sim0 < grasp_s:
                pads.read()
                frames += 1
            arm.move_relative((0.0, 0.0, lift_mm / 1000), frame=Frame.BASE)
            frames += len(pads.read_all())
            while clock.now() - sim0 < grasp_s:
                pads.read()
                frames += 1
                if frames % STATUS_EVERY_FRAMES == 0:
                    gripper.update()
            wall, sim = time.perf_counter() - wall0, clock.now() - sim0
            opening = gripper.update().position_mm
        finally:
            pads.close()
            gripper.close()
            arm.close()
        lift = (world.position_m(GRASP_OBJECT)[2] - start_z) * 1000
    return {"wall_s": wall, "sim_s": sim, "frames": frames, "lift_mm": lift, "opening_mm": opening}


def _moving(gripper: RobotiqGripper, target_count: int) -> bool:
    """One status read: is the move to ``target_count`` (rPR) not yet acknowledged or still
    under way?"""
    state = gripper.update()
    return state.requested_count != target_count or state.motion not in _ENDED


_ENDED = (GripperMotion.AT_TARGET, GripperMotion.OBJECT_CLOSING, GripperMotion.OBJECT_OPENING)


def measure_lockstep(grasp_s: float, repeats: int, lift_mm: float) -> dict[str, Any]:
    runs = []
    for r in range(repeats):
        run = lockstep_grasp(grasp_s, lift_mm)
        runs.append(run)
        progress(
            f"lock-step grasp {r + 1}/{repeats}: {run['sim_s']:.2f} s simulated in "
            f"{run['wall_s']:.3f} s wall ({run['sim_s'] / run['wall_s']:.1f}x), "
            f"{run['frames']:.0f} frames, lift {run['lift_mm']:.1f} mm"
        )
    runs.sort(key=lambda run: run["sim_s"] / run["wall_s"])
    mid = runs[len(runs) // 2]
    return {
        "lockstep_speedup": mid["sim_s"] / mid["wall_s"],
        "lockstep_wall_s": mid["wall_s"],
        "lockstep_sim_s": mid["sim_s"],
        "tactile_frames": int(mid["frames"]),
        "lockstep_lift_mm": mid["lift_mm"],
        "lockstep_opening_mm": mid["opening_mm"],
        "lockstep_speedups": [run["sim_s"] / run["wall_s"] for run in runs],
    }


def measure(args: argparse.Namespace) -> dict[str, Any]:
    steps, repeats, grasp_s, lift_mm = args.steps, args.repeats, args.grasp_s, LIFT_MM
    if args.quick:
        steps, repeats, grasp_s, lift_mm = 24, 1, 2.0, 10.0
    result = measure_worlds(steps, repeats)
    result.update(measure_lockstep(grasp_s, repeats, lift_mm))
    result.update({"steps": steps, "repeats": repeats, "grasp_s": grasp_s, "lift_mm": lift_mm})
    result["targets"] = {"lockstep_speedup": {"at_least": 20}}
    return result
