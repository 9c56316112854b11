"""One trial of paper 003's experiment (003_13855e38aa0055aa.txt §IV), in lock-step.

A trial builds a fresh world with one of the `paper003` scene's objects, puts the gripper at the
optimal grasp pose shifted by the trial's configuration, runs a grasp (reactive or not) through
the real drivers on in-process ports, holds the lifted object for 2 s and judges success on world
truth: the object is at least 190 mm above where it started and still between the pads.

Configurations (the rows of Tables II-IV): the object covers 10, 20 or 30 % of the 22 mm sensing
area in z (the gripper too high), in y (to one side), in both (yz: each shifted by what alone gives
that coverage); the gripper turned 10, 20 or 30 degrees in beta (about the vertical); and y-beta
(the y shift plus as many degrees). Which side a shift or turn goes to is drawn from the trial's
seed. The trial counts per object and configuration are Table II's, with its n/a cells skipped
(417 grasps per arm).
"""

from __future__ import annotations

import hashlib
import math
import random
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from graspio.drivers.interfaces import Arm, Clock, Gripper, Pose, TactilePadSensor
from graspio.drivers.robotiq import RobotiqGripper
from graspio.drivers.tactile_pads import TactilePads
from graspio.emulators.world.objects import ObjectSpec
from graspio.emulators.world.scene import Scene
from graspio.tools.lockstep import LockstepRig, lockstep_rig

SENSING_MM = 22.0
APPROACH_MM = 80.0
LIFT_MM = 200.0
HOLD_S = 2.0
SUCCESS_LIFT_MM = 190.0
TACTILE_RATE_HZ = 50

OBJECTS = ("o0", "o1", "o2", "o3", "o4", "o5", "o6", "o7", "o8", "o9")


@dataclass(frozen=True, slots=True)
class Config:
    name: str
    z: float = 0.0
    y: float = 0.0
    beta_deg: float = 0.0


CONFIGS: tuple[Config, ...] = (
    Config("z 10 %", z=0.1),
    Config("z 20 %", z=0.2),
    Config("z 30 %", z=0.3),
    Config("y 10 %", y=0.1),
    Config("y 20 %", y=0.2),
    Config("y 30 %", y=0.3),
    Config("yz 10 %", y=0.1, z=0.1),
    Config("yz 20 %", y=0.2, z=0.2),
    Config("yz 30 %", y=0.3, z=0.3),
    Config("β 10°", beta_deg=10),
    Config("β 20°", beta_deg=20),
    Config("β 30°", beta_deg=30),
    Config("y β 10", y=0.1, beta_deg=10),
    Config("y β 20", y=0.2, beta_deg=20),
    Config("y β 30", y=0.3, beta_deg=30),
)
CONFIG_BY_NAME = {c.name: c for c in CONFIGS}


def _table_ii_counts() -> dict[tuple[str, str], int]:
    """Table II's grasps per object and configuration (0 = n/a)."""
    counts: dict[tuple[str, str], int] = {}
    for config in CONFIGS:
        kind = "beta" if config.beta_deg and not config.y else ("z" if not config.y else "y")
        for obj in OBJECTS:
            if obj in ("o0", "o1", "o8"):
                n = 5
            elif obj == "o2":
                n = 5 if kind == "z" else 2
            elif obj == "o3":
                n = 5 if kind == "z" else (2 if kind == "beta" else 0)
            elif obj == "o9":
                n = 0 if kind == "y" else 2
            else:
                n = 2
            counts[(obj, config.name)] = n
    return counts


TABLE_II_COUNTS = _table_ii_counts()


@dataclass(frozen=True, slots=True)
class TrialSpec:
    obj: str
    config: str
    index: int
    reactive: bool
    seed: int

    @property
    def trial_seed(self) -> int:
        """A seed of its own, from the run's seed and what the trial is (not from the order
        trials run in, so any number of workers gives the same results)."""
        key = f"{self.seed}:{self.obj}:{self.config}:{self.index}:{int(self.reactive)}"
        return int.from_bytes(hashlib.sha256(key.encode()).digest()[:4], "big")


@dataclass(frozen=True, slots=True)
class TrialResult:
    spec: TrialSpec
    success: bool
    lift_mm: float
    between_pads: bool
    shift_y_mm: float
    shift_z_mm: float
    beta_deg: float
    report: Any
    sim_s: float


def trial_pose(
    obj: ObjectSpec, config: Config, rng: random.Random
) -> tuple[Pose, float, float, float]:
    """The shifted grasp pose (tool frame, world base) and the (y, z, beta) shifts applied."""
    extra: Mapping[str, Any] = obj.extra
    ox, oy, _oz = (v / 1000 for v in obj.position_mm)
    z_mm = float(extra["grasp_z_mm"])
    band_z = [float(v) for v in extra["contact_z_mm"]]
    band_y = [float(v) for v in extra["contact_y_mm"]]
    shift_z = 0.0
    if config.z:
        top = obj.position_mm[2] + band_z[1]
        z_new = top - SENSING_MM * config.z + SENSING_MM / 2
        shift_z = z_new - z_mm
        z_mm = z_new
    shift_y = 0.0
    if config.y:
        side = rng.choice((-1.0, 1.0))
        edge = band_y[1] if side > 0 else -band_y[0]
        shift_y = side * (edge - SENSING_MM * config.y + SENSING_MM / 2)
    beta = 0.0
    if config.beta_deg:
        beta = rng.choice((-1.0, 1.0)) * config.beta_deg
    pose = Pose((ox, oy + shift_y / 1000, z_mm / 1000), (math.pi, 0.0, math.radians(beta)))
    return pose, shift_y, shift_z, beta


GraspFn = Callable[[Gripper, TactilePadSensor, Arm, Clock, bool], Any]
"""Runs one grasp (reactive or not) ending with the lift; returns the controller's report."""


def run_trial(
    scene: Scene, spec: TrialSpec, grasp: GraspFn, *, timing: str = "reference"
) -> TrialResult:
    rng = random.Random(spec.trial_seed)
    obj = scene.object(spec.obj)
    pose, shift_y, shift_z, beta = trial_pose(obj, CONFIG_BY_NAME[spec.config], rng)
    with lockstep_rig(
        scene,
        devices=("robotiq", "tactile-pads"),
        objects=[spec.obj],
        timing=timing,
        seed=spec.trial_seed % (2**31),
    ) as rig:
        return _run(rig, spec, obj, pose=pose, shifts=(shift_y, shift_z, beta), grasp=grasp)


def _run(
    rig: LockstepRig,
    spec: TrialSpec,
    obj: ObjectSpec,
    *,
    pose: Pose,
    shifts: tuple[float, float, float],
    grasp: GraspFn,
) -> TrialResult:
    world = rig.built.world
    hand = rig.built.hand
    assert hand is not None
    wrist = hand.wrist
    x, y, z = pose.position_m
    approach = Pose((x, y, z + APPROACH_MM / 1000), pose.rpy_rad)
    wrist.teleport(approach.position_m, wrist.quaternion(approach.rpy_rad))
    start_z = world.position_m(obj.name)[2]
    started = rig.clock.now()
    gripper = RobotiqGripper(rig.url("robotiq"), clock=rig.clock)
    pads = TactilePads(rig.url("tactile-pads"), clock=rig.clock, rate_hz=TACTILE_RATE_HZ)
    arm = rig.arm()
    try:
        gripper.open()
        gripper.activate()
        pads.open()
        pads.configure()
        pads.activate()
        arm.open()
        arm.activate()
        arm.move_to(pose)
        report = grasp(gripper, pads, arm, rig.clock, spec.reactive)
        rig.clock.sleep(HOLD_S)
        lift_mm = (world.position_m(obj.name)[2] - start_z) * 1000
        between = _between_pads(rig, obj.name)
    finally:
        pads.close()
        gripper.close()
        arm.close()
    return TrialResult(
        spec,
        lift_mm >= SUCCESS_LIFT_MM and between,
        lift_mm,
        between,
        shifts[0],
        shifts[1],
        shifts[2],
        report,
        rig.clock.now() - started,
    )


def _between_pads(rig: LockstepRig, name: str) -> bool:
    """World truth: the object touches both fingers."""
    world = rig.built.world
    hand = rig.built.hand
    assert hand is not None
    body = world.body(name)
    touching = [
        bool(world.p.getContactPoints(bodyA=hand.body, bodyB=body, linkIndexA=link))
        for link in (0, 1)
    ]
    return all(touching)
