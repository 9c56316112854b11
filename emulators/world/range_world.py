"""Time-of-flight sensors in the world: a `RangePlant` answered by rays (sim-pybullet.md §2.2).

Each sensor is one ray from its window along its axis, in the frame of the link that carries it
(``parent`` = (body, link), link -1 for a base) or in the world frame (``parent`` None: a bare
VL6180X on a stand over the calibration card). One `rayTestBatch` answers every sensor of the
plant at once; the answer is kept until the world steps again, so the chips of one board (sampled
a few hundred microseconds apart, on the same world state) cost one batch. Rays test only
``GROUP_OBJECT | GROUP_STATIC``, so a sensor never sees the hand it is mounted on.

A hit gives the distance along the ray (mm) and the reflectivity of the body hit
(`World.surface_of`); a miss within ``max_range_mm`` gives (None, 0). One ray per sensor: the
VL6180X's ~25 degree cone is not modelled, so a thin wire is seen only when the axis crosses it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from graspio.emulators.world.engine import GROUP_OBJECT, GROUP_STATIC, World

Vec3 = tuple[float, float, float]

DEFAULT_MAX_RANGE_MM = 250.0
"""Rays are cast this far: past the chip's 200 mm no-target limit, so it decides."""


@dataclass(frozen=True, slots=True)
class RaySensor:
    """One ToF sensor: its window ``origin_m`` and axis ``direction`` (normalised here) in the
    parent frame."""

    origin_m: Vec3
    direction: Vec3

    def ray(self, length_m: float) -> tuple[Vec3, Vec3]:
        dx, dy, dz = self.direction
        norm = (dx * dx + dy * dy + dz * dz) ** 0.5
        if norm <= 0:
            raise ValueError("a sensor direction must not be zero")
        ox, oy, oz = self.origin_m
        k = length_m / norm
        return self.origin_m, (ox + dx * k, oy + dy * k, oz + dz * k)


class RayRangePlant:
    """A `RangePlant` for sensors 0..n-1 (``sensor_id`` is the board's CE index); a sensor the
    plant does not have sees nothing."""

    def __init__(
        self,
        world: World,
        sensors: Sequence[RaySensor],
        *,
        parent: tuple[int, int] | None = None,
        max_range_mm: float = DEFAULT_MAX_RANGE_MM,
    ) -> None:
        if not 1 <= len(sensors) <= 16383:
            raise ValueError(f"{len(sensors)} sensors: a ray batch takes 1..16383")
        if max_range_mm <= 0:
            raise ValueError(f"max range {max_range_mm} mm must be positive")
        self.world = world
        self.sensors = tuple(sensors)
        self.parent = parent
        self.max_range_mm = float(max_range_mm)
        rays = [s.ray(self.max_range_mm / 1000.0) for s in self.sensors]
        self._from = [list(a) for a, _ in rays]
        self._to = [list(b) for _, b in rays]
        self._cache: tuple[int, tuple[tuple[float | None, float], ...]] | None = None
        self.batches = 0

    def invalidate(self) -> None:
        """Forget the last batch: call after moving bodies without stepping (a teleport)."""
        self._cache = None

    def targets(self) -> tuple[tuple[float | None, float], ...]:
        """(distance mm or None, reflectivity) of every sensor, for the world as it is now."""
        world = self.world
        if self._cache is not None and self._cache[0] == world.steps:
            return self._cache[1]
        kwargs: dict[str, int] = {"collisionFilterMask": GROUP_OBJECT | GROUP_STATIC}
        if self.parent is not None:
            kwargs["parentObjectUniqueId"] = self.parent[0]
            kwargs["parentLinkIndex"] = self.parent[1]
        hits = world.p.rayTestBatch(self._from, self._to, numThreads=1, **kwargs)
        self.batches += 1
        out: list[tuple[float | None, float]] = []
        for hit in hits:
            body, fraction = int(hit[0]), float(hit[2])
            if body < 0:
                out.append((None, 0.0))
                continue
            surface = world.surface_of(body)
            out.append((fraction * self.max_range_mm, surface.reflectivity))
        result = tuple(out)
        self._cache = (world.steps, result)
        return result

    def target(self, sensor_id: int, t_s: float) -> tuple[float | None, float]:
        """The `RangePlant` call: the world is read as it is (the host keeps it at ``t_s``)."""
        if not 0 <= sensor_id < len(self.sensors):
            return None, 0.0
        return self.targets()[sensor_id]


def fixed_range_plant(
    world: World, position_mm: Vec3, direction: Vec3 = (0.0, 0.0, -1.0)
) -> RayRangePlant:
    """A bare VL6180X fixed in the world (a bridge's chip over the calibration card): one sensor
    at ``position_mm`` looking along ``direction`` (default straight down)."""
    origin = (position_mm[0] / 1000.0, position_mm[1] / 1000.0, position_mm[2] / 1000.0)
    return RayRangePlant(world, [RaySensor(origin, direction)])
