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
from graspio.emulators.world.build import BuiltWorld
from graspio.emulators.world.objects import ObjectSpec
from graspio.emulators.world.robotiq_2f85 import Robotiq2F85
from graspio.emulators.world.robotiq_2f85_coverage import contact_coverage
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


def _coverage_at(rig: LockstepRig, pose: Pose) -> tuple[float, float]:
    hand = rig.built.hand
    assert isinstance(hand, Robotiq2F85)
    hand.wrist.teleport(pose.position_m, hand.wrist.quaternion(pose.rpy_rad))
    return contact_coverage(hand)


def _search(coverage: Callable[[float], float], target: float, far_mm: float) -> float:
    """The smallest shift (mm, 0..far) at which ``coverage`` falls to ``target`` (it falls as
    the shift grows); bisection to 0.1 mm."""
    if coverage(0.0) <= target:
        return 0.0
    lo, hi = 0.0, far_mm
    while hi - lo > 0.1:
        mid = (lo + hi) / 2
        if coverage(mid) > target:
            lo = mid
        else:
            hi = mid
    return hi


CoverageFn = Callable[[Pose], tuple[float, float]]
"""(coverage in z, coverage in y) of the sensing area with the gripper at a pose."""


def trial_pose(
    obj: ObjectSpec, config: Config, rng: random.Random, coverage: CoverageFn | None = None
) -> tuple[Pose, float, float, float]:
    """The shifted grasp pose (tool frame, world base) and the (y, z, beta) shifts applied.

    z: the gripper is raised until the object's contact band (``contact_z_mm``) covers the
    configuration's fraction of the 22 mm sensing area at the fingertip end; y: moved sideways
    (to a side drawn from ``rng``) until the band ``contact_y_mm`` covers that fraction at one
    edge; yz: each by what alone gives that coverage. beta: turned about the vertical through the
    object's grasp centre; y-beta: turned so, then moved along the turned pads: by the y shift
    for a round object (``round = true``: turning it changes nothing), while a turned box's
    band no longer lines up with the pads, so the shift is searched until the less covered pad
    has that coverage where it would touch (``coverage``, `contact_coverage`). An object without
    bands is always probed that way."""
    extra: Mapping[str, Any] = obj.extra
    ox, oy, oz = (v / 1000 for v in obj.position_mm)
    z0 = float(extra["grasp_z_mm"])
    side = rng.choice((-1.0, 1.0))
    beta = rng.choice((-1.0, 1.0)) * config.beta_deg if config.beta_deg else 0.0
    yaw = math.radians(beta)

    def pose_at(shift_y_mm: float, shift_z_mm: float) -> Pose:
        dx = -math.sin(yaw) * shift_y_mm / 1000
        dy = math.cos(yaw) * shift_y_mm / 1000
        return Pose((ox + dx, oy + dy, (z0 + shift_z_mm) / 1000), (math.pi, 0.0, yaw))

    def probe() -> CoverageFn:
        if coverage is None:
            raise ValueError(f"object {obj.name!r} has no contact bands and no coverage probe")
        return coverage

    shift_z = 0.0
    if config.z and "contact_z_mm" in extra:
        top = oz * 1000 + float(extra["contact_z_mm"][1])
        shift_z = top - SENSING_MM * config.z + SENSING_MM / 2 - z0
    elif config.z:
        fn = probe()
        shift_z = _search(lambda s: fn(pose_at(0.0, s))[0], config.z, 80.0)
    shift_y = 0.0
    turned_box = bool(beta) and not extra.get("round", False)
    if config.y and "contact_y_mm" in extra and not turned_box:
        band = [float(v) for v in extra["contact_y_mm"]]
        edge = band[1] if side > 0 else -band[0]
        shift_y = side * (edge - SENSING_MM * config.y + SENSING_MM / 2)
    elif config.y:
        fn = probe()
        shift_y = side * _search(lambda s: fn(pose_at(side * s, 0.0))[1], config.y, 250.0)
    return pose_at(shift_y, shift_z), shift_y, shift_z, beta


def bring_up(gripper: Gripper, pads: TactilePadSensor, arm: Arm) -> None:
    """Activate the gripper (its activation sweep), start the pads' stream, ready the arm."""
    gripper.open()
    gripper.activate()
    pads.open()
    pads.configure()
    pads.activate()
    arm.open()
    arm.activate()


GraspFn = Callable[[Gripper, TactilePadSensor, Arm, Clock, bool], Any]
"""Runs one grasp (reactive or not) ending with the lift; returns the controller's report."""


def run_trial(
    scene: Scene, spec: TrialSpec, grasp: GraspFn, *, timing: str = "reference"
) -> TrialResult:
    rng = random.Random(spec.trial_seed)
    obj = scene.object(spec.obj)
    with lockstep_rig(
        scene,
        devices=("robotiq", "tactile-pads"),
        objects=[spec.obj],
        timing=timing,
        seed=spec.trial_seed % (2**31),
    ) as rig:
        pose, shift_y, shift_z, beta = trial_pose(
            obj, CONFIG_BY_NAME[spec.config], rng, lambda pose: _coverage_at(rig, pose)
        )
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
    start_z = place_above(rig.built, obj.name, pose)
    started = rig.clock.now()
    gripper = RobotiqGripper(rig.url("robotiq"), clock=rig.clock)
    pads = TactilePads(rig.url("tactile-pads"), clock=rig.clock, rate_hz=TACTILE_RATE_HZ)
    arm = rig.arm()
    try:
        bring_up(gripper, pads, arm)
        arm.move_to(pose)
        report = grasp(gripper, pads, arm, rig.clock, spec.reactive)
        rig.clock.sleep(HOLD_S)
        success, lift_mm, between = judge(rig.built, obj.name, start_z)
    finally:
        pads.close()
        gripper.close()
        arm.close()
    return TrialResult(
        spec,
        success,
        lift_mm,
        between,
        shifts[0],
        shifts[1],
        shifts[2],
        report,
        rig.clock.now() - started,
    )


def place_above(built: BuiltWorld, name: str, pose: Pose) -> float:
    """Put the open gripper `APPROACH_MM` above ``pose`` (scene setup); returns the height (m)
    the object starts at."""
    hand = built.hand
    assert hand is not None
    wrist = hand.wrist
    x, y, z = pose.position_m
    wrist.teleport((x, y, z + APPROACH_MM / 1000), wrist.quaternion(pose.rpy_rad))
    return built.world.position_m(name)[2]


def judge(built: BuiltWorld, name: str, start_z_m: float) -> tuple[bool, float, bool]:
    """World truth after the hold: (success, lift in mm, still between the pads). Success is
    a lift of at least `SUCCESS_LIFT_MM` with the object touching both pads."""
    lift_mm = (built.world.position_m(name)[2] - start_z_m) * 1000
    between = between_pads(built, name)
    return lift_mm >= SUCCESS_LIFT_MM and between, lift_mm, between


def between_pads(built: BuiltWorld, name: str) -> bool:
    """World truth: the object touches both fingers."""
    hand = built.hand
    assert hand is not None
    body = built.world.body(name)
    p = built.world.p
    return all(
        bool(p.getContactPoints(bodyA=hand.body, bodyB=body, linkIndexA=link)) for link in (0, 1)
    )
