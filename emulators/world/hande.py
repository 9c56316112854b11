"""Our own primitive Robotiq Hand-E with the REMODEL fingers of paper 002 (sim-pybullet.md §1.3).

The body: a 0.864 kg base box (90 x 50 x 99 mm) and two prismatic fingers, 0..25 mm each (a 50 mm
stroke), joined by a gear constraint of ratio -1 so they stay centred (§2.5: a gear keeps them
within 0.01 mm; force-limited targets alone drift). Each finger is one REMODEL finger: a 22 mm wide
plate with the proximity housing on its rear side (four VL6180X looking down the finger, out the
back and to both sides), a 5 x 5 taxel pad at 3.55 mm pitch on its inner face (row 0 nearest the
tip), and a fingernail at the tip: two inclined teeth that reach 4 mm past the pad face, offset
between the fingers so they interleave at closure (paper 002 §II-A; links of one body never collide
with each other). Fingers are identical parts, the right one turned 180 degrees about the approach
axis, so "column 0" is at the same place of either part.

Frames (m): the base frame sits at the base box's centre, +z along the approach (toward the
fingertips), +y toward the left finger. A finger joint's value q is the distance of its pad face
from the centre plane, so the opening is qL + qR (0 = pads touching). The tool frame is the
midpoint between the fingertips, on the tips' plane, 99.5 mm along +z from the base frame; scenes
place it (`HandSpec.position_mm`) and the wrist holds it.

Motion: `command` sets an opening target, a force limit (N, per jaw: the squeeze on the object)
and a speed (mm/s of opening). Before every physics step each finger runs a velocity motor toward
its target, capped at the force. Once both fingers are blocked by what they close on (contacts
pushing each back against the motion) they slow to 5 mm/s, and when they are at rest the jaws push
with the force limit itself (a joint force): a pybullet velocity motor acts like a damper whose
force follows the speed, not the limit (measured: 0.7 N at 2 mm/s, 24 N at 100 mm/s under a
185 N limit), and a joint force applied before the fingers rest on the object throws them through
it. The Robotiq firmware drives the jaws through `hande_plants.JawPlant`.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from graspio.emulators.world import hande_plants
from graspio.emulators.world.engine import GROUP_ALL, GROUP_HAND, World
from graspio.emulators.world.hande_parts import (  # the hand's parts, also read from here
    BASE_HALF_M,
    BASE_MASS_KG,
    CONTACT_N,
    DEVICES,
    FINGER_MASS_KG,
    FINGERS,
    FOLLOW_GAIN,
    GEAR_MAX_FORCE_N,
    JOINT_Z_M,
    LINKS,
    MAX_FORCE_N,
    NAIL_FRICTION,
    NAIL_MASS_KG,
    NAIL_Z_M,
    PAD_FRICTION,
    PAD_HALF_M,
    PAD_MASS_KG,
    PAD_Z_M,
    REST_M_S,
    SETTLE_M_S,
    STROKE_M,
    TARGET_TOLERANCE_M,
    TAXEL_COLS,
    TAXEL_PITCH_M,
    TAXEL_ROWS,
    TEETH_X_M,
    TOF_SENSORS_M,
    TOOL_Z_M,
    TOOTH_HALF_M,
    TOOTH_PITCH_RAD,
    FingerLinks,
    taxel_points_m,
)
from graspio.emulators.world.scene import HandSpec, SceneError
from graspio.emulators.world.wrist import SimWrist

# Names that live in hande_parts and are re-exported here for callers that read them from hande.
_REEXPORTED = (TAXEL_COLS, TAXEL_PITCH_M, TAXEL_ROWS, TOF_SENSORS_M, FingerLinks, taxel_points_m)


class HandE:
    """A Hand-E with REMODEL fingers in ``world`` (build it with `build_hande`)."""

    name = "hand-e"

    def __init__(
        self,
        world: World,
        tool_position_m: Sequence[float],
        tool_orientation: Sequence[float],
        opening_mm: float = 2000 * STROKE_M,
    ) -> None:
        self.world = world
        self.body = _create_body(world, tool_position_m, tool_orientation)
        p = world.p
        q0 = _half_opening_m(opening_mm)
        self._joints = [LINKS["left"].finger, LINKS["right"].finger]
        for link in range(p.getNumJoints(self.body)):
            p.setCollisionFilterGroupMask(self.body, link, GROUP_HAND, GROUP_ALL)
        p.setCollisionFilterGroupMask(self.body, -1, GROUP_HAND, GROUP_ALL)
        for j in self._joints:
            p.changeDynamics(self.body, j, jointLowerLimit=0.0, jointUpperLimit=STROKE_M)
            p.resetJointState(self.body, j, q0)
        for f in LINKS.values():
            p.changeDynamics(
                self.body,
                f.pad,
                lateralFriction=PAD_FRICTION,
                spinningFriction=0.01,
                restitution=0.0,
            )
            p.changeDynamics(self.body, f.nail, lateralFriction=NAIL_FRICTION, restitution=0.0)
        left, right = self._joints
        gear = p.createConstraint(self.body, left, self.body, right, p.JOINT_GEAR, [0, 1, 0],
                                  [0, 0, 0], [0, 0, 0])  # fmt: skip
        self.gear = int(gear)
        p.changeConstraint(self.gear, gearRatio=-1, maxForce=GEAR_MAX_FORCE_N, erp=0.2)
        self.wrist = SimWrist(world, self.body, tool_offset_m=(0.0, 0.0, TOOL_Z_M))
        self._target_m = q0
        self._force_n = 20.0
        self._speed_m_s = 0.075
        self._then: tuple[float, float] | None = None  # (world time s, half-opening m)
        self._gripping = 0
        self._plants: dict[str, Any] = {}
        world.add_step_hook(self._on_step)

    # -- reading ------------------------------------------------------------------------------

    def joint_positions_m(self) -> tuple[float, float]:
        states = self.world.p.getJointStates(self.body, self._joints)
        return float(states[0][0]), float(states[1][0])

    def opening_mm(self) -> float:
        """Distance between the pad faces now (mm, >= 0)."""
        left, right = self.joint_positions_m()
        return max(0.0, 1000.0 * (left + right))

    def opening_rate_mm_s(self) -> float:
        states = self.world.p.getJointStates(self.body, self._joints)
        return 1000.0 * (float(states[0][1]) + float(states[1][1]))

    # -- commanding ---------------------------------------------------------------------------

    def command(
        self,
        opening_mm: float,
        force_n: float,
        speed_mm_s: float,
        *,
        then_mm: float | None = None,
        then_at_s: float | None = None,
    ) -> None:
        """Move the pads to ``opening_mm`` at up to ``speed_mm_s`` (of opening), pushing with at
        most ``force_n`` per jaw; from world time ``then_at_s`` on, aim at ``then_mm`` instead
        (the firmware plant's one-tick lead falls back to the tick's own end)."""
        self._target_m = _half_opening_m(opening_mm)
        self._force_n = min(max(float(force_n), 0.0), MAX_FORCE_N)
        self._speed_m_s = max(float(speed_mm_s), 1.0) / 2000.0
        self._then = None
        if then_mm is not None and then_at_s is not None:
            self._then = (then_at_s, _half_opening_m(then_mm))

    def _contacts(self, finger: str) -> Iterator[Any]:
        """Contact points (after the last step) of ``finger``'s links with other bodies."""
        p = self.world.p
        links = LINKS[finger]
        for link in (links.finger, links.pad, links.nail):
            for c in p.getContactPoints(bodyA=self.body, linkIndexA=link):
                if int(c[2]) != self.body:
                    yield c

    def push_back_n(self, finger: str) -> float:
        """Net contact force on ``finger`` along its opening direction (N), after the last step:
        positive when something between the fingers pushes it open, negative when something
        outside pushes it closed."""
        p = self.world.p
        orn = p.getLinkState(self.body, LINKS[finger].finger)[5]
        out = p.getMatrixFromQuaternion(orn)[1::3]
        return float(
            sum(
                float(c[9]) * (c[7][0] * out[0] + c[7][1] * out[1] + c[7][2] * out[2])
                for c in self._contacts(finger)
            )
        )

    def penetration_mm(self, finger: str) -> float:
        """How deep the deepest body sinks into ``finger`` now (mm, >= 0): rigid contact lets a
        squeezed object in by a few tenths of a millimetre, which a real jaw would not see."""
        return -1000.0 * min([0.0, *(float(c[8]) for c in self._contacts(finger))])

    def gripping(self) -> int:
        """-1 while the jaws squeeze something between them, +1 while they press outward on
        something around them (an internal grasp), 0 otherwise."""
        return self._gripping

    def _on_step(self, t_s: float, dt_s: float) -> None:
        if self._then is not None and t_s >= self._then[0]:
            self._target_m, self._then = self._then[1], None
        p = self.world.p
        states = p.getJointStates(self.body, self._joints)
        positions = [float(s[0]) for s in states]
        error = self._target_m - sum(positions) / 2
        want = 0 if abs(error) < TARGET_TOLERANCE_M else (1 if error > 0 else -1)
        gripping = 0
        speed = self._speed_m_s
        if want:
            pushes = [self.push_back_n(f) for f in FINGERS]
            if all(-want * f > CONTACT_N for f in pushes):
                # Blocked on both sides: settle slowly, then push at the force limit.
                speed = min(speed, SETTLE_M_S)
                at_rest = all(abs(float(s[1])) < REST_M_S for s in states)
                if at_rest or self._gripping == want:
                    gripping = want
        if gripping:
            # Blocked on both sides: push at the force limit (a velocity motor in pybullet is a
            # damper, so its force would follow the speed, not the limit; sim-pybullet §2.4).
            if not self._gripping:
                p.setJointMotorControlArray(
                    self.body,
                    self._joints,
                    p.VELOCITY_CONTROL,
                    targetVelocities=[0.0, 0.0],
                    forces=[0.0, 0.0],
                )
            p.setJointMotorControlArray(
                self.body, self._joints, p.TORQUE_CONTROL, forces=[gripping * self._force_n] * 2
            )
        else:
            velocities = []
            for q in positions:
                v = FOLLOW_GAIN * (self._target_m - q) / dt_s
                velocities.append(min(max(v, -speed), speed))
            p.setJointMotorControlArray(
                self.body,
                self._joints,
                p.VELOCITY_CONTROL,
                targetVelocities=velocities,
                forces=[self._force_n] * 2,
            )
        self._gripping = gripping

    # -- HandModel ------------------------------------------------------------------------------

    def devices(self) -> tuple[str, ...]:
        return DEVICES

    def plant(self, device: str, options: Mapping[str, Any]) -> Any:
        """``robotiq``: the one `JawPlant` of this hand (the firmware's model must be "Hand-E":
        set ``model = "Hand-E"`` in [devices.robotiq], whose default is the 2F-85).
        ``remodel-tactile``: a `PadTaxelPlant`,
        ``remodel-proximity``: the finger's ToF `RayRangePlant`; both take ``finger = "left" |
        "right"`` (default left) from the scene's [devices.NAME] table."""
        if device == "robotiq":
            model = str(options.get("model", "Hand-E"))
            if model != "Hand-E":
                raise SceneError(f"[devices.robotiq] model {model!r}: this hand is a Hand-E")
            if "robotiq" not in self._plants:
                self._plants["robotiq"] = hande_plants.JawPlant(self)
            return self._plants["robotiq"]
        if device not in DEVICES:
            raise SceneError(f"the Hand-E model feeds {', '.join(DEVICES)}, not {device!r}")
        finger = str(options.get("finger", "left"))
        if finger not in FINGERS:
            raise SceneError(f"{device}: finger must be one of {FINGERS}, got {finger!r}")
        if device == "remodel-tactile":
            kwargs = {}
            if "stiffness_kpa_per_mm" in options:
                kwargs["stiffness_kpa_per_mm"] = float(options["stiffness_kpa_per_mm"])
            return hande_plants.PadTaxelPlant(self, finger, **kwargs)
        return hande_plants.finger_range_plant(self, finger)


def _half_opening_m(opening_mm: float) -> float:
    return min(max(float(opening_mm), 0.0), 2000.0 * STROKE_M) / 2000.0


def _create_body(
    world: World, tool_position_m: Sequence[float], tool_orientation: Sequence[float]
) -> int:
    p = world.p
    base_pos, base_orn = p.multiplyTransforms(
        list(tool_position_m), list(tool_orientation), [0.0, 0.0, -TOOL_Z_M], [0, 0, 0, 1]
    )

    def boxes(
        parts: Sequence[tuple[Sequence[float], Sequence[float], Sequence[float]]],
        color: Sequence[float],
    ) -> tuple[int, int]:
        """One collision and one visual shape of boxes (half extents, centre, quaternion)."""
        args: dict[str, Any] = {
            "shapeTypes": [p.GEOM_BOX] * len(parts),
            "halfExtents": [list(h) for h, _, _ in parts],
        }
        collision = p.createCollisionShapeArray(
            **args,
            collisionFramePositions=[list(c) for _, c, _ in parts],
            collisionFrameOrientations=[list(q) for _, _, q in parts],
        )
        visual = p.createVisualShapeArray(
            **args,
            rgbaColors=[list(color)] * len(parts),
            visualFramePositions=[list(c) for _, c, _ in parts],
            visualFrameOrientations=[list(q) for _, _, q in parts],
        )
        return int(collision), int(visual)

    identity = (0.0, 0.0, 0.0, 1.0)
    base = boxes([(BASE_HALF_M, (0, 0, 0), identity)], (0.2, 0.2, 0.22, 1))
    finger = boxes(
        [
            ((0.011, 0.003, 0.0235), (0.0, 0.005, 0.0235), identity),  # plate, behind the pad
            ((0.011, 0.004, 0.0135), (0.0, 0.012, 0.0335), identity),  # proximity housing
            ((0.008, 0.006, 0.004), (0.0, 0.010, 0.004), identity),  # carriage on the jaw
        ],
        (0.75, 0.75, 0.78, 1),
    )
    pad = boxes([(PAD_HALF_M, (0.0, PAD_HALF_M[1], 0.0), identity)], (0.1, 0.1, 0.1, 1))
    tooth_q = tuple(p.getQuaternionFromEuler([TOOTH_PITCH_RAD, 0.0, 0.0]))
    nail = boxes([(TOOTH_HALF_M, (x, -0.001, 0.0), tooth_q) for x in TEETH_X_M], (0.9, 0.9, 0.9, 1))
    turned = tuple(p.getQuaternionFromEuler([0.0, 0.0, math.pi]))
    masses, shapes, visuals, positions, orientations, parents, types = [], [], [], [], [], [], []
    for index, orn in ((0, identity), (3, turned)):
        masses += [FINGER_MASS_KG, PAD_MASS_KG, NAIL_MASS_KG]
        shapes += [finger[0], pad[0], nail[0]]
        visuals += [finger[1], pad[1], nail[1]]
        positions += [[0.0, 0.0, JOINT_Z_M], [0.0, 0.0, PAD_Z_M], [0.0, 0.0, NAIL_Z_M]]
        orientations += [list(orn), list(identity), list(identity)]
        parents += [0, index + 1, index + 1]
        types += [p.JOINT_PRISMATIC, p.JOINT_FIXED, p.JOINT_FIXED]
    return int(
        p.createMultiBody(
            baseMass=BASE_MASS_KG,
            baseCollisionShapeIndex=base[0],
            baseVisualShapeIndex=base[1],
            basePosition=base_pos,
            baseOrientation=base_orn,
            linkMasses=masses,
            linkCollisionShapeIndices=shapes,
            linkVisualShapeIndices=visuals,
            linkPositions=positions,
            linkOrientations=orientations,
            linkInertialFramePositions=[[0.0, 0.0, 0.0]] * 6,
            linkInertialFrameOrientations=[list(identity)] * 6,
            linkParentIndices=parents,
            linkJointTypes=types,
            linkJointAxis=[[0.0, 1.0, 0.0]] * 6,
        )
    )


def build_hande(world: World, spec: HandSpec) -> HandE:
    """The Hand-E of a scene: its tool frame at ``spec.position_mm`` / ``spec.rpy_deg``.
    ``spec.options``: ``opening_mm`` (the jaws at power-up, default 50, fully open)."""
    p = world.p
    unknown = sorted(set(spec.options) - {"opening_mm"})
    if unknown:
        raise SceneError(f"hand-e: unknown option(s) {', '.join(unknown)}")
    position = [v / 1000.0 for v in spec.position_mm]
    orientation = p.getQuaternionFromEuler([math.radians(a) for a in spec.rpy_deg])
    opening = float(spec.options.get("opening_mm", 2000.0 * STROKE_M))
    return HandE(world, position, orientation, opening)
