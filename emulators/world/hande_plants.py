"""What the Hand-E's devices read from the world: jaw stops, taxel pressures and ToF ranges.

`JawPlant` (a `GripperPlant`) is called by the Robotiq firmware at every 200 Hz update with that
update's travel. It records the travel's end as the fingers' target, one update ahead (the world
steps between two updates, so without the lead the fingers would trail the firmware by a tick;
the lead falls back to the travel's end two updates later if no update follows), under the
update's force limit, and returns the physical opening once both fingers are stopped on
something: contacts pushing each finger back against the motion (0.5 N or more), the jaws not
closing (opening) faster than 15 mm/s, and the update's travel reaching the fingers. The opening
returned adds back the contact penetration, so the firmware reports the object's width, not the
few tenths of a millimetre the solver lets a squeezed box sink in. The fingers then keep
squeezing (target 3 mm past the object) until the firmware moves them again. Otherwise it returns
None and the firmware moves on. Measured through the real driver in lock-step: boxes 14-40 mm at
20-150 mm/s and 20-185 N report within 0.8 mm of their width (0 at 20 mm/s).

`PadTaxelPlant` (a `TaxelPlant`): pressure is the contact normal force spread over the touching
taxels through a compliant-layer model. The physics normal force F of each body touching the pad
(getContactPoints, after the last step) is shared out as if that body sank a depth d0 into a
layer of stiffness k (kPa per mm of indentation): taxel i, whose centre is g_i from the body along
the pad's normal, carries p_i = k max(0, d0 - g_i), and d0 is chosen so that sum(p_i) x taxel
area = F. The gaps come from one batch of 25 short rays in the pad's frame, each from 2 mm inside
the pad (the hand is masked out, so no ray starts within the 1 mm that reads short, §2.2) to 3 mm
in front of it (25 closest-point queries cost about 5 us each, the batch about 2 us a ray). A
flat face loads every taxel it covers evenly, a wire the row under it; rigid contact alone has
no area (0.01 mm of penetration at 20 N, §2.3).

`finger_range_plant`: the finger's four VL6180X as one `RayRangePlant` in the finger's frame.
"""

from __future__ import annotations

import itertools
from typing import TYPE_CHECKING

import numpy as np
from graspio.emulators.world.engine import GROUP_OBJECT, GROUP_STATIC
from graspio.emulators.world.hande_parts import (
    LINKS,
    TAXEL_COLS,
    TAXEL_PITCH_M,
    TAXEL_ROWS,
    TOF_SENSORS_M,
    taxel_points_m,
)
from graspio.emulators.world.range_world import RayRangePlant, RaySensor
from graspio.protocols.robotiq import UPDATE_RATE_HZ

if TYPE_CHECKING:
    from graspio.emulators.world.hande import HandE

SQUEEZE_MM = 3.0
"""After a stop the fingers aim this far past the object, so the motor pushes at its limit."""
SQUEEZE_SPEED_MM_S = 10.0
STALL_MM_S = 15.0
"""The jaws count as stopped below this closing rate (the fingers settle on a contact at 10)."""
BLOCKED_N = 0.5
"""A finger counts as blocked when contacts push it back with this much force (N)."""
PATH_TOLERANCE_MM = 0.05
LEAD_TICKS = 2.0
"""How long the one-update lead holds without a new update before the target falls back (ticks)."""

TAXEL_AREA_MM2 = (TAXEL_PITCH_M * 1000.0) ** 2
LAYER_MM = 3.0
"""Compliant layer: a body farther than this in front of a taxel does not load it."""
RAY_BEHIND_MM = 2.0
"""Taxel rays start this far behind the pad face."""
DEFAULT_STIFFNESS_KPA_PER_MM = 250.0
"""A 2 mm silicone skin (E about 0.5 MPa): 0.25 MPa per mm of indentation."""


class JawPlant:
    """The Hand-E's jaws for the Robotiq firmware (model "Hand-E"); see the module docstring."""

    def __init__(self, hand: HandE) -> None:
        self.hand = hand
        self.stops = 0

    def jaw_stop_mm(self, from_mm: float, to_mm: float, force_n: float) -> float | None:
        hand, world = self.hand, self.hand.world
        closing = to_mm < from_mm
        here = hand.opening_mm()
        if self._stopped(here, to_mm, closing):
            self.stops += 1
            past = here - SQUEEZE_MM if closing else here + SQUEEZE_MM
            hand.command(past, force_n, SQUEEZE_SPEED_MM_S)
            # The jaws' place on the object: what numerical penetration took off put back.
            sink = sum(hand.penetration_mm(name) for name in LINKS)
            return here + sink if closing else here - sink
        travel = to_mm - from_mm
        speed = 1.5 * abs(travel) * UPDATE_RATE_HZ + 5.0
        hand.command(
            to_mm + travel,
            force_n,
            speed,
            then_mm=to_mm,
            then_at_s=world.t_s + LEAD_TICKS / UPDATE_RATE_HZ,
        )
        return None

    def _stopped(self, here: float, to_mm: float, closing: bool) -> bool:
        reached = (
            to_mm <= here + PATH_TOLERANCE_MM if closing else to_mm >= here - PATH_TOLERANCE_MM
        )
        rate = self.hand.opening_rate_mm_s()
        if not reached or (rate < -STALL_MM_S if closing else rate > STALL_MM_S):
            return False  # still moving the way the firmware drives (a bounce back is a stop)
        pushes = [self.hand.push_back_n(name) for name in LINKS]
        if closing:
            return all(f >= BLOCKED_N for f in pushes)
        return all(-f >= BLOCKED_N for f in pushes)


class PadTaxelPlant:
    """The 5 x 5 pad of one finger as a `TaxelPlant` (kPa, row 0 nearest the fingertip)."""

    def __init__(
        self,
        hand: HandE,
        finger: str = "left",
        *,
        stiffness_kpa_per_mm: float = DEFAULT_STIFFNESS_KPA_PER_MM,
    ) -> None:
        if stiffness_kpa_per_mm <= 0:
            raise ValueError(f"stiffness {stiffness_kpa_per_mm} kPa/mm must be positive")
        self.hand = hand
        self.link = LINKS[finger].pad
        self.stiffness_kpa_per_mm = stiffness_kpa_per_mm
        # Pad frame: the face is y = 0, +y into the finger. Each ray starts inside the pad
        # (the hand is not in the ray mask), clear of the 1 mm that reads short (§2.2).
        back, front = RAY_BEHIND_MM / 1000.0, LAYER_MM / 1000.0
        self._from = [[x, back, z] for x, _, z in taxel_points_m()]
        self._to = [[x, -front, z] for x, _, z in taxel_points_m()]
        self._cache: tuple[int, tuple[tuple[float, ...], ...]] | None = None
        self.samples = 0

    def invalidate(self) -> None:
        """Forget the last sample: call after moving bodies without stepping (a teleport)."""
        self._cache = None

    def taxel_pressure_kpa(self, t_s: float) -> tuple[tuple[float, ...], ...]:
        world = self.hand.world
        if self._cache is not None and self._cache[0] == world.steps:
            return self._cache[1]
        self.samples += 1
        pressure = self.pressure_kpa()
        rows = tuple(
            tuple(float(v) for v in pressure[r * TAXEL_COLS : (r + 1) * TAXEL_COLS])
            for r in range(TAXEL_ROWS)
        )
        self._cache = (world.steps, rows)
        return rows

    def contact_forces_n(self) -> dict[int, float]:
        """Normal force on the pad (N) from each body touching it, after the last step."""
        hand = self.hand
        forces: dict[int, float] = {}
        for c in hand.world.p.getContactPoints(bodyA=hand.body, linkIndexA=self.link):
            body = int(c[2])
            if body != hand.body and float(c[9]) > 0.0:
                forces[body] = forces.get(body, 0.0) + float(c[9])
        return forces

    def gaps_mm(self) -> tuple[np.ndarray, np.ndarray]:
        """(body in front of each taxel or -1, its distance from the pad face in mm, negative
        when it sinks in), from one batch of 25 short rays along the pad's normal."""
        hand = self.hand
        hits = hand.world.p.rayTestBatch(
            self._from,
            self._to,
            numThreads=1,
            parentObjectUniqueId=hand.body,
            parentLinkIndex=self.link,
            collisionFilterMask=GROUP_OBJECT | GROUP_STATIC,
        )
        length = RAY_BEHIND_MM + LAYER_MM
        bodies = np.array([int(h[0]) for h in hits])
        gaps = np.array([float(h[2]) * length - RAY_BEHIND_MM for h in hits])
        return bodies, np.where(bodies >= 0, gaps, np.inf)

    def pressure_kpa(self) -> np.ndarray:
        """The 25 pressures, row-major (kPa)."""
        out = np.zeros(TAXEL_ROWS * TAXEL_COLS)
        forces = self.contact_forces_n()
        if not forces:
            return out
        bodies, gaps = self.gaps_mm()
        for body, force_n in sorted(forces.items()):
            out += self.spread_kpa(np.where(bodies == body, gaps, np.inf), force_n)
        return out

    def spread_kpa(self, gaps_mm: np.ndarray, force_n: float) -> np.ndarray:
        """Pressures (kPa) that carry ``force_n`` over taxels ``gaps_mm`` from the body: the
        indentation d0 with sum(k max(0, d0 - g_i)) x area = F."""
        k = self.stiffness_kpa_per_mm
        need = force_n / (k * TAXEL_AREA_MM2 * 1e-3)  # sum of indentations, mm
        near = sorted(float(g) for g in gaps_mm if g < LAYER_MM)
        if not near or need <= 0:
            return np.zeros_like(gaps_mm)
        sums = list(itertools.accumulate(near))
        for n in range(1, len(near) + 1):
            # The n nearest taxels loaded: d0 = (need + the sum of their gaps) / n, valid while
            # it stays short of the next taxel's gap.
            depth = (need + sums[n - 1]) / n
            if n == len(near) or depth <= near[n]:
                break
        return k * np.clip(depth - gaps_mm, 0.0, None)


def finger_range_plant(hand: HandE, finger: str = "left") -> RayRangePlant:
    """The finger's four ToF sensors (CE index 0..3, see `hande_parts.TOF_SENSORS_M`)."""
    sensors = [RaySensor(origin, direction) for origin, direction in TOF_SENSORS_M]
    return RayRangePlant(hand.world, sensors, parent=(hand.body, LINKS[finger].finger))
