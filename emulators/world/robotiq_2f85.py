"""The Robotiq 2F-85 with paper 003's 11 x 11 tactile pads, on the wrist.

Our own primitive model (sim-pybullet.md §1.2, specs README "The world"): a 0.9 kg body and two
fingers on prismatic joints, 0..42.5 mm each (85 mm stroke), held centred by a gear constraint
(ratio -1, §2.5). The real fingertips move on a four-bar linkage and rise a few mm as they close
(§1.2 [S19]); in parallel-grip mode that rise is the only difference from a prismatic pair, and
it is left out: the pads stay parallel and at one height.

Each fingertip carries one of paper 003's pads (003_13855e38aa0055aa.txt §II): 11 x 11 taxels at
2 mm pitch, a 22 x 22 mm sensing area on a 24 x 24 x 5 mm compliant pad whose edges are rounded
(2.5 mm radius). Frames (the tool frame of drivers.interfaces.arm): the origin between the two pad
centres, +z from the palm toward the fingertips, +x from the left pad (pad 0) to the right pad
(pad 1), +y = z x x. Pad rows run along -z (row 0 at the fingertip), columns along +y (column 0 at
the gripper's front, -y): framed-sensor-streams.md §4.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from graspio.emulators.world.engine import GROUP_ALL, GROUP_HAND, World
from graspio.emulators.world.objects import quaternion
from graspio.emulators.world.robotiq_2f85_plants import JawPlant, PadPlant
from graspio.emulators.world.scene import HandSpec, SceneError
from graspio.emulators.world.wrist import SimWrist

STROKE_MM = 85.0
BODY_MASS_KG = 0.9
FINGER_MASS_KG = 0.5
"""The fingers' effective mass: 0.06 kg of links (PickNik's URDF) plus the drive's rotor inertia
reflected through the lead screw, which dominates; a light finger under a 235 N force limit
chatters against the object in the solver."""
PAD_THICKNESS_MM = 5.0
PAD_SIZE_MM = 24.0
PAD_EDGE_RADIUS_MM = PAD_THICKNESS_MM / 2
SENSING_MM = 22.0
FINGER_LENGTH_MM = 70.0
"""From the palm face to the pad centre (the tool frame's origin)."""
BODY_SIZE_MM = (90.0, 65.0, 90.0)
PAD_FRICTION = 1.0
"""Silicone-like pad (sim-pybullet.md §1.3: mu 1.0 on the Hand-E's pads)."""
LEFT, RIGHT = 0, 1
PAD_OPTIONS = {"pad_compliance_mm": "compliance_mm", "pad_shear_strength_kpa": "shear_strength_kpa"}
"""[hand.options] keys of the pads' model (`PadPlant`) and the arguments they set."""
SQUEEZE_CREEP_MM_S = 20.0
"""How fast stalled jaws close on if the object slips from between them (the slowest rSP)."""
BRAKE_FACTOR = 5.0
"""Pressing jaws moving faster than this many times the creep speed have lost the object: the
motor's speed loop takes over (hysteresis, so solver jitter does not toggle the modes)."""


@dataclass(frozen=True, slots=True)
class GripperGeometry:
    """Where things are in the finger links' frames (m): a finger link's origin sits at its
    pad's centre, on the pad's face, so the face is the link's x = 0 plane and the inward normal
    is +x for the left finger and -x for the right one."""

    stroke_m: float = STROKE_MM / 1000
    pad_half_m: float = PAD_SIZE_MM / 2000
    pad_thickness_m: float = PAD_THICKNESS_MM / 1000
    edge_radius_m: float = PAD_EDGE_RADIUS_MM / 1000
    finger_length_m: float = FINGER_LENGTH_MM / 1000

    def joint_for_opening(self, opening_mm: float) -> float:
        """Each finger's joint value (m, 0 = open, closing positive) for an opening in mm."""
        opening = min(max(opening_mm, 0.0), STROKE_MM)
        return (STROKE_MM - opening) / 2000.0

    def opening_for_joint(self, q_left: float, q_right: float) -> float:
        return STROKE_MM - (q_left + q_right) * 1000.0


GEOMETRY = GripperGeometry()


def _pad_shapes(sign: float) -> list[dict[str, Any]]:
    """The rounded pad in its finger link's frame, face at x = 0, body behind it (away from the
    other finger): a core box for the flat face and four edge cylinders that round its rim. The
    cylinders sit 0.2 mm behind the face plane, so a flat object pressed on the pad touches the
    core box only (four contact points, not a dozen: the solver's cost grows with them)."""
    t = PAD_THICKNESS_MM / 1000
    r = PAD_EDGE_RADIUS_MM / 1000
    recess = 0.0002
    core = PAD_SIZE_MM / 2000 - r
    cx = sign * t / 2  # pad centre plane, behind the face (away from the other finger)
    shapes: list[dict[str, Any]] = [
        {"type": 3, "half": [t / 2, core, core], "pos": [cx, 0, 0], "rpy": (0, 0, 0)},
    ]
    for s in (-1, 1):
        # edges along y (top and fingertip), along z (front and back)
        shapes.append(
            {
                "type": 4,
                "radius": r - recess,
                "length": 2 * core,
                "pos": [cx, 0, s * core],
                "rpy": (90, 0, 0),
            }
        )
        shapes.append(
            {
                "type": 4,
                "radius": r - recess,
                "length": 2 * core,
                "pos": [cx, s * core, 0],
                "rpy": (0, 0, 0),
            }
        )
    # The finger's rigid back: a bar from the pad up to the palm (toward tool -z).
    bar_len = FINGER_LENGTH_MM / 1000
    shapes.append(
        {
            "type": 3,
            "half": [0.004, 0.010, bar_len / 2],
            "pos": [cx + sign * (t / 2 + 0.004), 0, -bar_len / 2 + PAD_SIZE_MM / 2000],
            "rpy": (0, 0, 0),
        }
    )
    return shapes


def _finger_shape(world: World, sign: float) -> tuple[int, int]:
    p = world.p
    shapes = _pad_shapes(sign)
    kw: dict[str, Any] = {
        "shapeTypes": [s["type"] for s in shapes],
        "halfExtents": [s.get("half", [0, 0, 0]) for s in shapes],
        "radii": [s.get("radius", 0.0) for s in shapes],
        "lengths": [s.get("length", 0.0) for s in shapes],
    }
    collision = p.createCollisionShapeArray(
        **kw,
        collisionFramePositions=[s["pos"] for s in shapes],
        collisionFrameOrientations=[quaternion(world, s["rpy"]) for s in shapes],
    )
    visual = p.createVisualShapeArray(
        **kw,
        rgbaColors=[[0.15, 0.15, 0.15, 1]] * len(shapes),
        visualFramePositions=[s["pos"] for s in shapes],
        visualFrameOrientations=[quaternion(world, s["rpy"]) for s in shapes],
    )
    return int(collision), int(visual)


class Robotiq2F85:
    """The gripper in ``world`` with its tool frame at ``spec``'s pose; feeds ``robotiq`` (the
    jaws) and ``tactile-pads`` (paper 003's pads)."""

    name = "2f-85"

    def __init__(self, world: World, spec: HandSpec) -> None:
        self.world = world
        self.spec = spec
        p = world.p
        half = [v / 2000 for v in BODY_SIZE_MM]
        # Base frame: the tool frame (pad centres). The body sits behind the fingers (-z).
        body_z = -(FINGER_LENGTH_MM / 1000 + half[2])
        body_col = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=half, collisionFramePosition=[0, 0, body_z]
        )
        body_vis = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=half,
            rgbaColor=[0.3, 0.3, 0.35, 1],
            visualFramePosition=[0, 0, body_z],
        )
        left_col, left_vis = _finger_shape(world, -1.0)
        right_col, right_vis = _finger_shape(world, +1.0)
        open_half = STROKE_MM / 2000
        tool_pos = [v / 1000 for v in spec.position_mm]
        tool_orn = quaternion(world, spec.rpy_deg)
        self.body = int(
            p.createMultiBody(
                baseMass=BODY_MASS_KG,
                baseCollisionShapeIndex=body_col,
                baseVisualShapeIndex=body_vis,
                basePosition=tool_pos,
                baseOrientation=tool_orn,
                baseInertialFramePosition=[0, 0, body_z],
                linkMasses=[FINGER_MASS_KG, FINGER_MASS_KG],
                linkCollisionShapeIndices=[left_col, right_col],
                linkVisualShapeIndices=[left_vis, right_vis],
                linkPositions=[[-open_half, 0, 0], [open_half, 0, 0]],
                linkOrientations=[[0, 0, 0, 1], [0, 0, 0, 1]],
                linkInertialFramePositions=[[0, 0, 0], [0, 0, 0]],
                linkInertialFrameOrientations=[[0, 0, 0, 1], [0, 0, 0, 1]],
                linkParentIndices=[0, 0],
                linkJointTypes=[p.JOINT_PRISMATIC, p.JOINT_PRISMATIC],
                linkJointAxis=[[1, 0, 0], [-1, 0, 0]],
            )
        )
        for link in (-1, LEFT, RIGHT):
            p.setCollisionFilterGroupMask(self.body, link, GROUP_HAND, GROUP_ALL)
        for link in (LEFT, RIGHT):
            p.changeDynamics(
                self.body,
                link,
                lateralFriction=PAD_FRICTION,
                spinningFriction=1.0,
                jointLowerLimit=0.0,
                jointUpperLimit=STROKE_MM / 2000,
                jointDamping=0.0,
            )
        p.setCollisionFilterPair(self.body, self.body, LEFT, RIGHT, 0)
        gear = p.createConstraint(
            self.body, LEFT, self.body, RIGHT, p.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0]
        )
        p.changeConstraint(gear, gearRatio=-1, maxForce=1000, erp=0.2)
        self.gear = int(gear)
        self.wrist = SimWrist(world, self.body)
        # The jaws' command, set by the gripper plant (the firmware's present motion).
        self.command_opening_mm = STROKE_MM
        self.command_force_n = 20.0
        self.squeezing = False
        self.grip_limit_n: float | None = None
        """Set by the pads' grip model: the most the fingers press with (N)."""
        self._force_mode = False
        world.add_step_hook(self._drive)
        unknown = sorted(set(spec.options) - set(PAD_OPTIONS))
        if unknown:
            raise SceneError(
                f"2F-85 hand options: unknown {', '.join(unknown)}; known: {', '.join(PAD_OPTIONS)}"
            )
        # The pads are part of the fingers whether or not their controller is emulated: their
        # grip bound acts on every grasp (PadGrip), their maps are read by `tactile-pads`.
        try:
            self.pads = PadPlant(
                self, **{PAD_OPTIONS[k]: float(v) for k, v in spec.options.items()}
            )
        except (TypeError, ValueError) as err:
            raise SceneError(f"2F-85 hand options: {err}") from err
        self.jaws = JawPlant(self)

    # -- jaws ---------------------------------------------------------------------------------

    def contacts(self, link: int) -> list[Any]:
        """pybullet's contact points between finger ``link`` and anything but the gripper."""
        return [
            c
            for c in self.world.p.getContactPoints(bodyA=self.body, linkIndexA=link)
            if c[2] != self.body
        ]

    def joint_positions(self) -> tuple[float, float]:
        states = self.world.p.getJointStates(self.body, [LEFT, RIGHT])
        return float(states[0][0]), float(states[1][0])

    def opening_mm(self) -> float:
        """The physical distance between the pad faces (mm)."""
        q_left, q_right = self.joint_positions()
        return GEOMETRY.opening_for_joint(q_left, q_right)

    def command(self, opening_mm: float, force_n: float) -> None:
        """Follow ``opening_mm`` under the force limit (the firmware's motion, tick by tick)."""
        self.command_opening_mm = min(max(opening_mm, 0.0), STROKE_MM)
        self.command_force_n = max(force_n, 0.0)
        self.squeezing = False

    def squeeze(self, force_n: float) -> None:
        """Press on what stopped the jaws with ``force_n`` per finger (the motor at its current
        limit) until the next `command`."""
        self.command_force_n = max(force_n, 0.0)
        self.squeezing = True

    def _drive(self, t_s: float, dt_s: float) -> None:
        p = self.world.p
        if self.squeezing:
            # A current-limited motor stalled on the object: each finger presses with the force
            # limit (pure force control); if the object goes, the jaws close on no faster than
            # the creep speed (velocity control with the same force limit brakes them).
            force = self.command_force_n
            if self.grip_limit_n is not None:
                force = min(force, self.grip_limit_n)
            creep = SQUEEZE_CREEP_MM_S / 1000
            speeds = [float(state[1]) for state in p.getJointStates(self.body, [LEFT, RIGHT])]
            closing = max(speeds)
            if self.opening_mm() <= 0.5:  # closed on nothing: hold at the end of the stroke
                self.squeezing = False
                self.command_opening_mm = 0.0
            elif closing > BRAKE_FACTOR * creep or (not self._force_mode and closing > creep):
                self._force_mode = False
                p.setJointMotorControlArray(
                    self.body,
                    [LEFT, RIGHT],
                    p.VELOCITY_CONTROL,
                    targetVelocities=[creep, creep],
                    forces=[force, force],
                )
                return
            else:
                if not self._force_mode:
                    p.setJointMotorControlArray(
                        self.body, [LEFT, RIGHT], p.VELOCITY_CONTROL, forces=[0.0, 0.0]
                    )
                    self._force_mode = True
                p.setJointMotorControlArray(
                    self.body, [LEFT, RIGHT], p.TORQUE_CONTROL, forces=[force, force]
                )
                return
        self._force_mode = False
        target = (STROKE_MM - self.command_opening_mm) / 2000
        p.setJointMotorControlArray(
            self.body,
            [LEFT, RIGHT],
            p.POSITION_CONTROL,
            targetPositions=[target, target],
            forces=[self.command_force_n, self.command_force_n],
            positionGains=[1.0, 1.0],
            velocityGains=[1.0, 1.0],
        )

    # -- HandModel ----------------------------------------------------------------------------

    def devices(self) -> tuple[str, ...]:
        return ("robotiq", "tactile-pads")

    def plant(self, device: str, options: Mapping[str, Any]) -> Any:
        if device == "robotiq":
            return self.jaws
        if device == "tactile-pads":
            return self.pads
        raise SceneError(f"the 2F-85 feeds {', '.join(self.devices())}, not {device!r}")


def build_2f85(world: World, spec: HandSpec) -> Robotiq2F85:
    return Robotiq2F85(world, spec)
