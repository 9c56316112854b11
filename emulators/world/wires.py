"""Wires on the workbench: chains of capsules joined by point-to-point constraints
(sim-pybullet.md §2.7: 30 capsules settle on a table for about 0.5 ms a step, where multibody
chains and soft bodies blow up or cost 5-30 times more).

A wire of ``length_mm`` and ``diameter_mm`` is ``segments`` capsules (fewer if a segment would be
shorter than 5 radii: shorter ones make the chain jitter), laid straight from ``start_mm`` along
``yaw_deg`` in the table plane, neighbours joined at their ends and not colliding with each other.
Each capsule gets a little linear and angular damping, and rolling and spinning friction: a lone
1 mm capsule otherwise starts to spin about its own axis on the table after half a second and
rolls away (measured), which a wire, being one piece, never does.

``start_mm`` is the wire's first end, its z the height of the wire's underside (0: on the bench).
A lifted wire (``lifted_mm`` > 0, paper 002: 32 mm) has its centre line at that height, clamped
at both ends on two small fixed supports (5 mm x 10 mm posts under its end segments). The
supports' clamps alone cannot hold the span: pybullet's solver does not converge on a straight
chain carrying its weight (a 20-segment span sagged 35 mm whatever the mass or the constraint's
erp, and still 20 mm with fixed joints, measured). So each inner segment is also tied to its rest
position by a point-to-point constraint whose force is capped at a few times the segment's
weight: the tension of a wire stretched between clamps, which lets a finger push it or a grasp
lift it and pulls it back straight when let go.

Segments weigh at least `MIN_SEGMENT_MASS_KG`, whatever ``mass_kg`` says: pybullet's solver lets
a much lighter body squeezed between two heavy fingers pass through them.

Every segment is registered in the world as ``NAME[i]`` with the wire's surface (reflectivity
for the ToF rays), the supports as ``NAME.support[j]`` (grey plastic).
"""

from __future__ import annotations

import math
from collections.abc import Callable

from graspio.emulators.world.engine import GROUP_ALL, GROUP_OBJECT, GROUP_STATIC, Surface, World
from graspio.emulators.world.scene import WireSpec

MIN_SEGMENT_RADII = 5.0
MIN_SEGMENT_MASS_KG = 0.004
"""The solver's floor: a lighter segment squeezed between the 44 g fingers is pushed through them
(measured: 0.4 g segments gave way at 2 N, 2 g ones at 50 N; 4 g ones held 185 N)."""
JOINT_MAX_FORCE_N = 100.0
CLAMP_MAX_FORCE_N = 100.0
TETHER_WEIGHTS = 3.0
"""A lifted wire's inner segments are held with up to this many times their own weight."""
LINEAR_DAMPING = 0.1
ANGULAR_DAMPING = 0.1
ROLLING_FRICTION = 0.001
SPINNING_FRICTION = 0.001
SUPPORT_HALF_M = (0.0025, 0.005)
SUPPORT_REFLECTIVITY = 0.5


def segment_count(spec: WireSpec) -> int:
    """The capsules used for ``spec``: its ``segments``, fewer if they would be under 5 radii."""
    radius = spec.diameter_mm / 2.0
    longest = max(1, math.floor(spec.length_mm / (MIN_SEGMENT_RADII * radius)))
    return max(1, min(spec.segments, longest))


def spawn_wire(
    world: World, spec: WireSpec, *, between: Callable[[], None] | None = None
) -> list[int]:
    """Create ``spec`` in ``world``; returns the segments' body ids, first end first (the
    supports of a lifted wire are not in the list). ``between`` runs before each segment (a
    build's cancel check: it raises to stop)."""
    p = world.p
    n = segment_count(spec)
    radius = spec.diameter_mm / 2000.0
    seg = spec.length_mm / 1000.0 / n
    mass = max(spec.mass_kg / n, MIN_SEGMENT_MASS_KG)
    yaw = math.radians(spec.yaw_deg)
    heading = (math.cos(yaw), math.sin(yaw))
    x0, y0 = spec.start_mm[0] / 1000.0, spec.start_mm[1] / 1000.0
    z = spec.lifted_mm / 1000.0 if spec.lifted_mm > 0 else spec.start_mm[2] / 1000.0 + radius
    orientation = p.getQuaternionFromEuler([0.0, math.pi / 2, yaw])  # capsule z along heading
    shape = p.createCollisionShape(p.GEOM_CAPSULE, radius=radius, height=max(seg - 2 * radius, 0))
    visual = p.createVisualShape(
        p.GEOM_CAPSULE,
        radius=radius,
        length=max(seg - 2 * radius, 0),
        rgbaColor=[0.1 + 0.8 * spec.reflectivity] * 3 + [1.0],
    )
    surface = Surface(spec.material, spec.reflectivity)
    bodies: list[int] = []
    for i in range(n):
        if between is not None:
            between()
        s = (i + 0.5) * seg
        centre = [x0 + heading[0] * s, y0 + heading[1] * s, z]
        body = int(
            p.createMultiBody(mass, shape, visual, basePosition=centre, baseOrientation=orientation)
        )
        p.changeDynamics(
            body,
            -1,
            lateralFriction=spec.friction,
            rollingFriction=ROLLING_FRICTION,
            spinningFriction=SPINNING_FRICTION,
            restitution=0.0,
            linearDamping=LINEAR_DAMPING,
            angularDamping=ANGULAR_DAMPING,
        )
        p.setCollisionFilterGroupMask(body, -1, GROUP_OBJECT, GROUP_ALL)
        if spec.lifted_mm <= 0:
            # A wire at rest on the bench sleeps (about 0.6 ms a step for 20 segments awake,
            # measured) until something touches it.
            p.changeDynamics(body, -1, activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING)
        world.register(f"{spec.name}[{i}]", body, surface)
        if bodies:
            joint = p.createConstraint(
                bodies[-1],
                -1,
                body,
                -1,
                p.JOINT_POINT2POINT,
                [0, 0, 0],
                [0, 0, seg / 2],
                [0, 0, -seg / 2],
            )
            p.changeConstraint(joint, maxForce=JOINT_MAX_FORCE_N)
            p.setCollisionFilterPair(bodies[-1], body, -1, -1, 0)
        bodies.append(body)
    if spec.lifted_mm > 0:
        _lift(
            world, spec, bodies=bodies, radius=radius, seg=seg, heading=heading, start=(x0, y0), z=z
        )
    return bodies


def _lift(
    world: World,
    spec: WireSpec,
    *,
    bodies: list[int],
    radius: float,
    seg: float,
    heading: tuple[float, float],
    start: tuple[float, float],
    z: float,
) -> None:
    p = world.p
    top = z - radius
    half = [SUPPORT_HALF_M[0], SUPPORT_HALF_M[1], top / 2]
    shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half)
    visual = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=[0.5, 0.5, 0.55, 1])
    yaw = math.atan2(heading[1], heading[0])
    orn = p.getQuaternionFromEuler([0.0, 0.0, yaw])
    for j, s in enumerate((seg / 2, spec.length_mm / 1000.0 - seg / 2)):
        position = [start[0] + heading[0] * s, start[1] + heading[1] * s, top / 2]
        support = int(
            p.createMultiBody(0.0, shape, visual, basePosition=position, baseOrientation=orn)
        )
        p.setCollisionFilterGroupMask(support, -1, GROUP_STATIC, GROUP_ALL)
        world.register(
            f"{spec.name}.support[{j}]", support, Surface("support", SUPPORT_REFLECTIVITY)
        )
    weight = max(spec.mass_kg / len(bodies), MIN_SEGMENT_MASS_KG) * world.config.gravity_m_s2
    for i, body in enumerate(bodies):
        position, _ = p.getBasePositionAndOrientation(body)
        tether = p.createConstraint(
            body, -1, -1, -1, p.JOINT_POINT2POINT, [0, 0, 0], [0, 0, 0], list(position)
        )
        end = i in (0, len(bodies) - 1)
        p.changeConstraint(tether, maxForce=CLAMP_MAX_FORCE_N if end else TETHER_WEIGHTS * weight)
