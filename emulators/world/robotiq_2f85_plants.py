"""What the 2F-85's firmware and paper 003's pad controller read from the world.

`JawPlant` (a `GripperPlant`): each 200 Hz firmware tick hands it the jaws' travel and force
limit; the world's fingers follow that command under that force, and a tick whose commanded
opening runs ahead of the physical jaws while a finger touches something is where the object
stopped them (the motor stalls on it: gOBJ 2 / 1). Once stopped, the fingers press with the
force limit (pure force control), as the real motor holds its current on an object.

`PadPlant` (a `ContactPlant`): the two 11 x 11 pads. Every taxel casts one short ray along the
pad's inward normal (both pads in one `rayTestBatch`, in the finger links' frames, only against
objects and the table). A compliant layer turns geometry into pressure: a taxel whose surface
lies within `COMPLIANCE_MM` of an object is loaded in proportion to how far inside that band
the object is, and the finger's contact normal force (pybullet's contact points) is shared out
over the loaded taxels: rigid contact alone has no pressure area (sim-pybullet.md §2.3).

The soft pads' grip (`PadGrip`, a world step hook): a compliant pad transmits at most
``min(mu N, tau A)`` along its face, A the area in contact: our model of a soft skin, in which
a grasp on a sliver of the pad slips where a well-covered one holds (the premise of
003_13855e38aa0055aa.txt §III). The bound is
applied as the force the fingers physically press with (see `PadGrip`).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt
from graspio.emulators.world.engine import GROUP_OBJECT, GROUP_STATIC

if TYPE_CHECKING:
    from graspio.emulators.world.robotiq_2f85 import Robotiq2F85

ROWS = COLS = 11
PITCH_MM = 2.0
TAXEL_AREA_MM2 = PITCH_MM * PITCH_MM
RAY_START_MM = 2.5
"""Rays start this far behind the pad face (inside the pad, which they do not see), so their
start is never within pybullet's 1 mm collision margin of an object (sim-pybullet.md §2.2)."""
RAY_REACH_MM = 3.0
COMPLIANCE_MM = 1.5
"""Depth of the pad's compliant layer: a surface this close to a taxel loads it."""
LAG_MM = 0.5
"""Commanded opening ahead of the physical jaws by more than this, with a finger touching:
the jaws are stopped on an object."""
PAD_SHEAR_STRENGTH_KPA = 40.0
"""tau: the shear the pads' elastomer skin holds per unit of contact area. Ours, not measured
on paper 003's sensors: the constant a user with real pads should calibrate (EXPERIMENTS.md)."""
PAD_MU = 1.0
GRIP_HZ = 30
MIN_PRESS_N = 2.0


EDGE_RINGS = 2
"""The outer taxel ring carries no shear, and the grip ramps up over this many rings (2: the
second ring from the rim counts half)."""


def _grip_weight() -> FloatArray:
    """Which taxels' area carries shear: all but the outer rings. At a compliant pad's free edge
    the skin bulges and rolls instead of holding, so a contact there slips (the edge effect of
    soft pads; ours, not measured on paper 003's sensors)."""
    rows = np.minimum(np.arange(ROWS), np.arange(ROWS)[::-1])  # rings from the rim: 0, 1, ...
    ring = np.minimum.outer(rows, np.minimum(np.arange(COLS), np.arange(COLS)[::-1]))
    weight: FloatArray = np.clip(ring / EDGE_RINGS, 0.0, 1.0)
    return weight


GRIP_WEIGHT = _grip_weight()

FloatArray = npt.NDArray[np.float64]


def taxel_grid_mm() -> tuple[FloatArray, FloatArray]:
    """(y, z) of every taxel centre in the tool frame (mm), shape (11, 11) each: row 0 at the
    fingertip (+z), column 0 at the front (-y)."""
    rows = (ROWS - 1) / 2 - np.arange(ROWS)  # +5 .. -5
    cols = np.arange(COLS) - (COLS - 1) / 2  # -5 .. +5
    z, y = np.meshgrid(rows * PITCH_MM, cols * PITCH_MM, indexing="ij")
    return y, z


class JawPlant:
    """The jaws' `GripperPlant` on a `Robotiq2F85`."""

    def __init__(self, gripper: Robotiq2F85) -> None:
        self.gripper = gripper

    def jaw_stop_mm(self, from_mm: float, to_mm: float, force_n: float) -> float | None:
        g = self.gripper
        physical = g.opening_mm()
        if to_mm < from_mm and physical > to_mm + LAG_MM and self._touching():
            g.squeeze(force_n)
            return physical
        g.command(to_mm, force_n)
        return None

    def _touching(self) -> bool:
        g = self.gripper
        return any(c[9] > 0.0 for finger in (0, 1) for c in g.contacts(finger))


class PadPlant:
    """Both pads' pressure maps (kPa), computed once per physics step whoever asks."""

    def __init__(
        self,
        gripper: Robotiq2F85,
        *,
        compliance_mm: float = COMPLIANCE_MM,
        shear_strength_kpa: float = PAD_SHEAR_STRENGTH_KPA,
    ) -> None:
        if compliance_mm <= 0 or shear_strength_kpa < 0:
            raise ValueError("compliance must be positive and shear strength not negative")
        self.gripper = gripper
        self.compliance_mm = compliance_mm
        y, z = taxel_grid_mm()
        starts: list[list[float]] = []
        ends: list[list[float]] = []
        for inward in (1.0, -1.0):  # left pad (link 0) faces +x, right pad (link 1) -x
            for yy, zz in zip(y.ravel() / 1000, z.ravel() / 1000, strict=True):
                starts.append([-inward * RAY_START_MM / 1000, float(yy), float(zz)])
                ends.append([inward * RAY_REACH_MM / 1000, float(yy), float(zz)])
        self._starts = starts
        self._ends = ends
        self._span_mm = RAY_START_MM + RAY_REACH_MM
        self._step = -1
        self._poses: list[tuple[float, ...] | None] = [None, None]
        self._gaps = np.full((2, ROWS, COLS), np.inf)
        self._pressure = np.zeros((2, ROWS, COLS))
        self.grip = PadGrip(self, shear_strength_kpa)
        gripper.world.add_step_hook(self.grip.on_step)

    def contact_area_mm2(self, pad: int, max_age_steps: int = 0) -> float:
        """The pad's gripping area in contact: each taxel counts by how far into the compliant
        layer the object reaches (a taxel the object only grazes counts a little), the pad's
        outer ring of taxels not at all (`GRIP_WEIGHT`); from a measurement at most
        ``max_age_steps`` old."""
        self._refresh(max_age_steps)
        load = np.clip(1.0 - self._gaps[pad] / self.compliance_mm, 0.0, 1.0)
        return float((load * GRIP_WEIGHT).sum()) * TAXEL_AREA_MM2

    def pad_pressure_kpa(self, pad_id: int, t_s: float) -> FloatArray:
        if pad_id not in (0, 1):
            raise ValueError(f"pad {pad_id}: the 2F-85 has pads 0 (left) and 1 (right)")
        self._refresh()
        pressure: FloatArray = self._pressure[pad_id].copy()
        return pressure

    def normal_force_n(self, link: int) -> float:
        return float(sum(c[9] for c in self.gripper.contacts(link)))

    def _refresh(self, max_age_steps: int = 0) -> None:
        """Measure both pads, unless that was done at most ``max_age_steps`` steps ago. A pad
        that touches nothing (no contact force) casts no rays: its gaps read inf."""
        world = self.gripper.world
        if 0 <= world.steps - self._step <= max_age_steps:
            return
        self._step = world.steps
        g = self.gripper
        scale = 1.0
        if g.squeezing and g.grip_limit_n is not None and g.grip_limit_n < g.command_force_n:
            scale = g.command_force_n / g.grip_limit_n  # the motor's force, not the solver's
        for pad in (0, 1):
            contacts = g.contacts(pad)
            force = sum(c[9] for c in contacts) * scale
            if force <= 0:
                self._gaps[pad] = np.inf
                self._pressure[pad] = 0.0
                self._poses[pad] = None
                continue
            pose = self._relative_pose(pad, {c[2] for c in contacts})
            if pose is None or not _same_pose(pose, self._poses[pad]):
                seen = self._cast(pad)
                # Reusable only while the rays saw nothing but the body whose pose is kept.
                self._poses[pad] = pose if pose is not None and seen <= {int(pose[0])} else None
            load = np.clip(self.compliance_mm - self._gaps[pad], 0.0, self.compliance_mm)
            total = float(load.sum())
            # N over mm^2 is MPa: x 1000 for kPa.
            self._pressure[pad] = (
                0.0 if total <= 0 else force * load / total / TAXEL_AREA_MM2 * 1000.0
            )

    def _relative_pose(self, pad: int, bodies: set[int]) -> tuple[float, ...] | None:
        """Where the one body the pad touches sits in the pad's frame (None: several bodies,
        or the table, whose pose says nothing about where along it the pad is)."""
        if len(bodies) != 1:
            return None
        (body,) = bodies
        p = self.gripper.world.p
        if p.getDynamicsInfo(body, -1)[0] == 0.0:
            return None
        link = p.getLinkState(self.gripper.body, pad)
        inv_pos, inv_orn = p.invertTransform(link[4], link[5])
        pos, orn = p.getBasePositionAndOrientation(body)
        rel_pos, rel_orn = p.multiplyTransforms(inv_pos, inv_orn, pos, orn)
        return (float(body), *rel_pos, *rel_orn)

    def _cast(self, pad: int) -> set[int]:
        """One ray per taxel of ``pad``: the gap from each taxel's face to what it looks at;
        returns the bodies the rays met."""
        half = ROWS * COLS
        results = self.gripper.world.p.rayTestBatch(
            self._starts[pad * half : (pad + 1) * half],
            self._ends[pad * half : (pad + 1) * half],
            parentObjectUniqueId=self.gripper.body,
            parentLinkIndex=pad,
            collisionFilterMask=GROUP_OBJECT | GROUP_STATIC,
            numThreads=0,
        )
        fractions = np.array([r[2] if r[0] >= 0 else np.inf for r in results])
        self._gaps[pad] = (fractions * self._span_mm - RAY_START_MM).reshape(ROWS, COLS)
        return {int(r[0]) for r in results if r[0] >= 0}


POSE_TOLERANCE_M = 2e-5
POSE_TOLERANCE_QUAT = 2e-5
"""A touched body that moved less than this against the pad since its last cast (20 um, about
0.002 degrees) reuses that cast: a held object's gaps do not change, and casting them again
is most of what a held grasp costs."""


def _same_pose(a: tuple[float, ...], b: tuple[float, ...] | None) -> bool:
    if b is None or a[0] != b[0]:
        return False
    return (
        max(abs(x - y) for x, y in zip(a[1:4], b[1:4], strict=True)) <= POSE_TOLERANCE_M
        and max(abs(x - y) for x, y in zip(a[4:], b[4:], strict=True)) <= POSE_TOLERANCE_QUAT
    )


class PadGrip:
    """The soft pads' grip bound, applied to the jaws at `GRIP_HZ` while they press.

    A pad transmits at most ``min(mu N, tau A)`` along its face. Rather than shrink the friction
    coefficient under a 235 N squeeze (the solver then lets objects creep at any load), the
    bound is applied as the physical pressing force: the fingers press with ``tau A / mu`` at
    most, so that the nominal friction gives exactly the bound, while the pads' pressure maps
    still carry the motor's commanded force (`PadPlant`). A pad pressed only on its rim (no
    taxel inside the compliant band) grips with `MIN_PRESS_N`."""

    def __init__(self, pads: PadPlant, shear_strength_kpa: float) -> None:
        self.pads = pads
        self.tau_n_mm2 = shear_strength_kpa / 1000.0
        self._every = max(1, round(pads.gripper.world.config.physics_hz / GRIP_HZ))
        self._mu_cache: dict[int, float] = {}

    def _object_friction(self, body: int) -> float:
        cached = self._mu_cache.get(body)
        if cached is None:
            info = self.pads.gripper.world.p.getDynamicsInfo(body, -1)
            cached = max(float(info[1]), 1e-3)
            self._mu_cache[body] = cached
        return cached

    def bound_n(self) -> float | None:
        """The pressing force (N) the pads' grip bound allows now, or None (no object)."""
        g = self.pads.gripper
        bounds = []
        for link in (0, 1):
            contacts = g.contacts(link)
            if not contacts:
                continue
            body = max(contacts, key=lambda c: c[9])[2]
            mu = PAD_MU * self._object_friction(body)
            area_mm2 = self.pads.contact_area_mm2(link, max_age_steps=self._every)
            bounds.append(self.tau_n_mm2 * area_mm2 / mu)
        return None if not bounds else max(min(bounds), MIN_PRESS_N)

    def on_step(self, t_s: float, dt_s: float) -> None:
        g = self.pads.gripper
        if not g.squeezing:
            g.grip_limit_n = None
            return
        if g.world.steps % self._every and g.grip_limit_n is not None:
            return
        g.grip_limit_n = self.bound_n()
