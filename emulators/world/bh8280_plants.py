"""What the BH8-280's firmware reads from the world: the ``barrett`` bus's `HandPlant` and the
fingertip ``proximity`` board's `ProximityPlant` (ARCHITECTURE.md "Seams").

Both read pybullet state when their firmware samples (contacts and joint states are cached per
physics step, so a 1 kHz control loop costs one query per step, not per tick).

`BH8280HandPlant`:
- ``follow`` / ``follow_spread``: the firmware's drive train tells the world where it drives the
  links each control tick (the optional hooks `barrett_motor.HandPuck` calls); `bh8280_drive`
  makes the joints follow with the motor's torque limit.
- ``inner_contact_rad`` / ``outer_contact_rad``: where objects stop the physical links.
- ``fingertip_force_n``: the normal forces of the distal link's contacts (N), whatever motor
  torque the firmware names (the world pressed with it already).
- ``pad_pressure_n_cm2``: each contact point's normal force in the cell it falls in, over the
  cell's area (N/cm^2); points off the pad's cells are not felt.
- ``wrench``: the wrist constraint's force on the hand (`SimWrist.wrench_n`) less what it takes
  to carry the hand's own weight now (its links' masses at their present centres), moved from
  the tool frame to the wrist flange and turned into the hand's base frame: the load the world
  puts on the hand, 0 at rest (an object pushing the fingertips toward the palm reads -z).

`BH8280ProximityPlant`: one `rayTestBatch` per sample for the 12 sensors, each cast from its
place on the fingertip face along its axis for ``max_range_mm`` (100 by default), world frame,
only against objects and the table (never the hand). The distance is from the face (mm), the
incidence the angle between the axis and the surface normal hit, the reflectivity
`World.surface_of` the body hit. Ambient light is ``ambient_counts`` on every receiver (scene
option, 0 by default).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from graspio.emulators.barrett_plant import PAD_CELLS, PALM_PAD, Wrench
from graspio.emulators.sensor_plants import FINGERS, NO_SURFACE, SENSORS, SensorRay
from graspio.emulators.world.bh8280_geometry import (
    FINGERS as HAND_FINGERS,
)
from graspio.emulators.world.bh8280_geometry import (
    PAD_CELL_CM2,
    PALM_CELL_CM2,
    PALM_Z_M,
    SENSOR_AXES,
    SENSOR_ORIGINS_M,
    distal_link,
    finger_pad_cell,
    palm_pad_cell,
)
from graspio.emulators.world.engine import GROUP_OBJECT, GROUP_STATIC
from graspio.emulators.world.scene import SceneError

if TYPE_CHECKING:
    from graspio.emulators.world.bh8280 import BH8280

DEFAULT_RANGE_MM = 100.0
_PALM_SURFACE_TOLERANCE_M = 0.003
_SENSOR_MASK = GROUP_OBJECT | GROUP_STATIC


def _options(options: Mapping[str, Any], allowed: set[str], device: str) -> dict[str, float]:
    """The numeric options this plant takes; others in [devices.NAME] belong to the firmware."""
    out: dict[str, float] = {}
    for key in allowed & set(options):
        try:
            out[key] = float(options[key])
        except (TypeError, ValueError) as err:
            raise SceneError(f"[devices.{device}] {key} must be a number") from err
    return out


def _rotation(world_p: Any, quaternion: Sequence[float]) -> np.ndarray:
    return np.asarray(world_p.getMatrixFromQuaternion(quaternion), dtype=np.float64).reshape(3, 3)


class BH8280HandPlant:
    """The ``barrett`` plant of ``model`` (a `HandPlant`, plus the firmware's follow hooks). It
    takes no options: [devices.barrett]'s (firmware, tactile, ft) are the bus's."""

    def __init__(self, model: BH8280, options: Mapping[str, Any] | None = None) -> None:
        self.model = model
        self.world = model.world
        self.drive = model.drive
        p = self.world.p
        self._links = list(range(p.getNumJoints(model.body)))
        self._masses = [
            float(p.getDynamicsInfo(model.body, link)[0]) for link in [-1, *self._links]
        ]

    # -- the firmware's drive train ------------------------------------------------------------

    def follow(
        self, finger: int, inner_rad: float, outer_rad: float, torque_limit_nm: float
    ) -> None:
        self.drive.command(finger, inner_rad, outer_rad, torque_limit_nm)

    def follow_spread(self, spread_rad: float) -> None:
        self.drive.set_spread(spread_rad)

    # -- HandPlant ----------------------------------------------------------------------------

    def inner_contact_rad(self, finger: int) -> float | None:
        return self.drive.inner_contact_rad(finger)

    def outer_contact_rad(self, finger: int, inner_rad: float) -> float | None:
        return self.drive.outer_contact_rad(finger)

    def fingertip_force_n(self, finger: int, motor_torque_nm: float) -> float:
        return self.drive.normal_force_n(distal_link(finger))

    def pad_pressure_n_cm2(self, pad: int, fingertip_force_n: float) -> Sequence[float]:
        cells = [0.0] * PAD_CELLS
        link = -1 if pad == PALM_PAD else distal_link(pad)
        contacts = self.drive.contacts(link)
        if not contacts:
            return cells
        p = self.world.p
        if link < 0:
            origin, rotation = self.model.base_frame()
        else:
            state = p.getLinkState(self.model.body, link)
            origin, rotation = np.asarray(state[4], dtype=np.float64), _rotation(p, state[5])
        for contact in contacts:
            x, y, z = rotation.T @ (np.asarray(contact[5], dtype=np.float64) - origin)
            if link < 0:
                on_palm = abs(z - PALM_Z_M) <= _PALM_SURFACE_TOLERANCE_M
                cell = palm_pad_cell(x, y) if on_palm else None
                area = PALM_CELL_CM2
            else:
                cell = finger_pad_cell(x, z) if y < 0.0 else None
                area = PAD_CELL_CM2
            if cell is not None:
                cells[cell] += float(contact[9]) / area
        return cells

    def wrench(self) -> Wrench:
        p = self.world.p
        body = self.model.body
        fx, fy, fz, tx, ty, tz = self.model.wrist.wrench_n()
        tool = self.model.wrist.tool_pose()[0]
        # Add the weight back (at rest the arm holds exactly the hand's gravity wrench, turned
        # round): the weight M g acts at the hand's present centre of mass.
        masses = self._masses
        total = sum(masses)
        cx, cy, _ = (masses[0] * v for v in p.getBasePositionAndOrientation(body)[0])
        for mass, state in zip(masses[1:], p.getLinkStates(body, self._links), strict=True):
            x, y, _ = state[0]
            cx, cy = cx + mass * x, cy + mass * y
        g = -self.world.config.gravity_m_s2
        rx, ry = cx / total - tool[0], cy / total - tool[1]
        fz += total * g
        tx += ry * total * g  # (r x (0, 0, M g))
        ty -= rx * total * g
        flange, rotation = self.model.base_frame()
        # Move the torque from the tool frame to the flange: + (tool - flange) x F.
        dx, dy, dz = tool[0] - flange[0], tool[1] - flange[1], tool[2] - flange[2]
        tx, ty, tz = tx + dy * fz - dz * fy, ty + dz * fx - dx * fz, tz + dx * fy - dy * fx
        # The load on the hand is the opposite of what the arm adds to hold it.
        force = -(rotation.T @ np.array([fx, fy, fz]))
        torque = -(rotation.T @ np.array([tx, ty, tz]))
        return (
            float(force[0]), float(force[1]), float(force[2]),
            float(torque[0]), float(torque[1]), float(torque[2]),
        )  # fmt: skip


class BH8280ProximityPlant:
    """The ``proximity`` plant of ``model`` (a `ProximityPlant`): paper 000's four sensors on each
    fingertip. Options: ``max_range_mm`` (100), ``ambient_counts`` (0)."""

    def __init__(self, model: BH8280, options: Mapping[str, Any] | None = None) -> None:
        values = _options(options or {}, {"max_range_mm", "ambient_counts"}, "proximity")
        self.model = model
        self.world = model.world
        self.max_range_mm = values.get("max_range_mm", DEFAULT_RANGE_MM)
        if self.max_range_mm <= 0:
            raise SceneError("[devices.proximity] max_range_mm must be positive")
        self.ambient_counts = values.get("ambient_counts", 0.0)
        self._links = [distal_link(f) for f in HAND_FINGERS]
        self._step = -1
        self._rays: list[list[SensorRay]] = []

    def rays(self, t_s: float) -> Sequence[Sequence[SensorRay]]:
        if self._step == self.world.steps:
            return self._rays
        p = self.world.p
        reach = self.max_range_mm / 1000.0
        starts: list[list[float]] = []
        ends: list[list[float]] = []
        axes: list[tuple[float, float, float]] = []
        for state in p.getLinkStates(self.model.body, self._links, computeForwardKinematics=1):
            m = p.getMatrixFromQuaternion(state[5])  # row-major, link -> world
            ox, oy, oz = state[4]
            for (x, y, z), (u, v, w) in zip(SENSOR_ORIGINS_M, SENSOR_AXES, strict=True):
                sx = ox + m[0] * x + m[1] * y + m[2] * z
                sy = oy + m[3] * x + m[4] * y + m[5] * z
                sz = oz + m[6] * x + m[7] * y + m[8] * z
                ax = m[0] * u + m[1] * v + m[2] * w
                ay = m[3] * u + m[4] * v + m[5] * w
                az = m[6] * u + m[7] * v + m[8] * w
                starts.append([sx, sy, sz])
                ends.append([sx + reach * ax, sy + reach * ay, sz + reach * az])
                axes.append((ax, ay, az))
        hits = p.rayTestBatch(starts, ends, collisionFilterMask=_SENSOR_MASK)
        out: list[list[SensorRay]] = []
        for f in range(FINGERS):
            row: list[SensorRay] = []
            for s in range(SENSORS):
                i = f * SENSORS + s
                uid, _, fraction, _, normal = hits[i]
                if uid < 0:
                    row.append(NO_SURFACE)
                    continue
                ax, ay, az = axes[i]
                cos_incidence = min(abs(ax * normal[0] + ay * normal[1] + az * normal[2]), 1.0)
                reflectivity = self.world.surface_of(int(uid)).reflectivity
                row.append(
                    SensorRay(fraction * self.max_range_mm, math.acos(cos_incidence), reflectivity)
                )
            out.append(row)
        self._rays, self._step = out, self.world.steps
        return out

    def ambient(self, t_s: float) -> Sequence[Sequence[float]]:
        return [[self.ambient_counts] * SENSORS for _ in range(FINGERS)]
