"""Physics blow-ups told apart from grasp outcomes.

A rigid-body solver can resolve a deep penetration with an impulse no real contact gives, and
then an object leaves at a speed nothing in the scene could have pushed it to, or ends up under
the floor or far outside the room. A judge that reads world truth after such a step would report
a failed grasp ("dropped", "not lifted") for what is a fault of the simulation. `BlowUpWatch`
watches the scene's free objects (its ``objects``, by name) at a fixed rate and keeps the first
`WorldFault`, so the caller reports it as a world fault.

What counts as a blow-up, for each watched object:
- a position or velocity that is not finite;
- a horizontal speed above ``max_speed_m_s``: more than the fastest thing in the scene can give it
  (gravity acts vertically, so a falling object does not trip it; a push can give no more than
  the pusher's speed, and the wrist and the jaws of the shipped hands move at most 0.25 m/s
  each, `DEFAULT_MAX_SPEED_M_S` is twice their sum);
- a position more than `ROOM_HALF_WIDTH_M` from the origin, or under the floor.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from graspio.emulators.world.engine import World

DEFAULT_MAX_SPEED_M_S = 1.0
ROOM_HALF_WIDTH_M = 5.0
FLOOR_SLACK_M = 0.05
"""How far under the floor an object's centre may be (its collision margin and half its size)
before it has fallen through."""
WATCH_HZ = 60


@dataclass(frozen=True, slots=True)
class WorldFault:
    """The first blow-up seen: when, which body, and what it did."""

    t_s: float
    body: str
    what: str

    def __str__(self) -> str:
        return f"world fault at t = {self.t_s:.3f} s: {self.body} {self.what}"


class BlowUpWatch:
    """Watch ``objects`` (name -> pybullet body id) of ``world`` for blow-ups."""

    def __init__(
        self,
        world: World,
        objects: Mapping[str, int],
        *,
        floor_z_m: float,
        max_speed_m_s: float = DEFAULT_MAX_SPEED_M_S,
    ) -> None:
        if not (math.isfinite(max_speed_m_s) and max_speed_m_s > 0):
            raise ValueError(f"max_speed_m_s {max_speed_m_s} must be finite and positive")
        self.world = world
        self.objects = dict(objects)
        self.floor_z_m = floor_z_m
        self.max_speed_m_s = max_speed_m_s
        self.fault: WorldFault | None = None
        self.max_horizontal_speed_m_s = 0.0
        """The fastest horizontal speed seen on any watched object (m/s)."""
        self._every = max(1, round(1.0 / (world.dt_s * WATCH_HZ)))
        self._count = 0
        world.add_step_hook(self._on_step)

    def close(self) -> None:
        if not self.world.closed:
            self.world.remove_step_hook(self._on_step)

    def check(self) -> WorldFault | None:
        """Look at every watched object now; returns (and keeps) the first fault."""
        if self.fault is not None:
            return self.fault
        p = self.world.p
        for name, body in self.objects.items():
            position, _ = p.getBasePositionAndOrientation(body)
            velocity, _ = p.getBaseVelocity(body)
            what = self._judge(position, velocity)
            if what is not None:
                self.fault = WorldFault(self.world.t_s, name, what)
                return self.fault
        return None

    def _on_step(self, t_s: float, dt_s: float) -> None:
        self._count += 1
        if self._count % self._every == 0 and self.fault is None:
            self.check()

    def _judge(self, position: tuple[float, ...], velocity: tuple[float, ...]) -> str | None:
        if not all(math.isfinite(v) for v in (*position, *velocity)):
            return "has a position or velocity that is not finite"
        x, y, z = position
        horizontal = math.hypot(velocity[0], velocity[1])
        self.max_horizontal_speed_m_s = max(self.max_horizontal_speed_m_s, horizontal)
        if horizontal > self.max_speed_m_s:
            return (
                f"moved at {horizontal:.2f} m/s sideways, faster than anything in the scene "
                f"can push it ({self.max_speed_m_s:.2f} m/s): the solver threw it"
            )
        if math.hypot(x, y) > ROOM_HALF_WIDTH_M:
            return f"is {math.hypot(x, y):.1f} m from the origin, outside the room"
        if z < self.floor_z_m - FLOOR_SLACK_M:
            return f"is {(self.floor_z_m - z) * 1000:.0f} mm under the floor"
        return None
