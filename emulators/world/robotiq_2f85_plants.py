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
``min(mu N, tau A)`` tangentially, A the area in contact. Far from a point load the adhesive
term tau A is the limit for elastomer skins, which is why a grasp on a sliver of the pad slips
where a well-covered one holds: the premise of 003_13855e38aa0055aa.txt §III. The hook sets the
pad's friction to that bound (and its torsional friction to a uniform patch's 2/3 mu_eff a)
from the taxels in contact, at `GRIP_HZ`.
"""

from __future__ import annotations

import math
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
COMPLIANCE_MM = 1.0
"""Depth of the pad's compliant layer: a surface this close to a taxel loads it."""
CONTACT_GAP_MM = 0.3
"""A taxel counts as in contact (for the grip area) within this of the object."""
LAG_MM = 0.5
"""Commanded opening ahead of the physical jaws by more than this, with a finger touching:
the jaws are stopped on an object."""
PAD_SHEAR_STRENGTH_KPA = 20.0
"""tau: the adhesive shear strength of the pads' elastomer skin (ours: soft silicone and
polyurethane skins are quoted in the 10-50 kPa range at low pressure)."""
PAD_MU = 1.0
GRIP_HZ = 60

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
        g.command(to_mm, force_n, 150.0)
        return None

    def _touching(self) -> bool:
        g = self.gripper
        p = g.world.p
        for finger in (0, 1):
            for c in p.getContactPoints(bodyA=g.body, linkIndexA=finger):
                if c[2] != g.body and c[9] > 0.0:
                    return True
        return False


class PadPlant:
    """Both pads' pressure maps (kPa), computed once per physics step whoever asks."""

    OPTIONS = frozenset({"compliance_mm", "shear_strength_kpa"})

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
        self._gaps = np.full((2, ROWS, COLS), np.inf)
        self._hit_body = np.full((2, ROWS, COLS), -1, dtype=np.int64)
        self._pressure = np.zeros((2, ROWS, COLS))
        self.grip = PadGrip(self, shear_strength_kpa)
        gripper.world.add_step_hook(self.grip.on_step)

    def gaps_mm(self) -> FloatArray:
        """(2, 11, 11): distance from each taxel's face to the nearest object (inf: none)."""
        self._refresh()
        gaps: FloatArray = self._gaps
        return gaps

    def pad_pressure_kpa(self, pad_id: int, t_s: float) -> FloatArray:
        if pad_id not in (0, 1):
            raise ValueError(f"pad {pad_id}: the 2F-85 has pads 0 (left) and 1 (right)")
        self._refresh()
        pressure: FloatArray = self._pressure[pad_id].copy()
        return pressure

    def normal_force_n(self, link: int) -> float:
        g = self.gripper
        return float(
            sum(
                c[9]
                for c in g.world.p.getContactPoints(bodyA=g.body, linkIndexA=link)
                if c[2] != g.body
            )
        )

    def _refresh(self) -> None:
        world = self.gripper.world
        if self._step == world.steps:
            return
        self._step = world.steps
        half = ROWS * COLS
        results = []
        for link in (0, 1):
            results.extend(
                world.p.rayTestBatch(
                    self._starts[link * half : (link + 1) * half],
                    self._ends[link * half : (link + 1) * half],
                    parentObjectUniqueId=self.gripper.body,
                    parentLinkIndex=link,
                    collisionFilterMask=GROUP_OBJECT | GROUP_STATIC,
                )
            )
        fractions = np.array([r[2] if r[0] >= 0 else np.inf for r in results])
        bodies = np.array([r[0] for r in results], dtype=np.int64)
        gaps = fractions * self._span_mm - RAY_START_MM
        self._gaps = gaps.reshape(2, ROWS, COLS)
        self._hit_body = bodies.reshape(2, ROWS, COLS)
        load = np.clip(self.compliance_mm - self._gaps, 0.0, self.compliance_mm)
        for pad in (0, 1):
            force = self.normal_force_n(pad)
            total = float(load[pad].sum())
            if force <= 0 or total <= 0:
                self._pressure[pad] = 0.0
                continue
            # N over mm^2 is MPa: x 1000 for kPa.
            self._pressure[pad] = force * load[pad] / total / TAXEL_AREA_MM2 * 1000.0


class PadGrip:
    """The soft pads' friction bound, applied to the finger links at `GRIP_HZ`."""

    def __init__(self, pads: PadPlant, shear_strength_kpa: float) -> None:
        self.pads = pads
        self.tau_n_mm2 = shear_strength_kpa / 1000.0
        self._every = max(1, round(pads.gripper.world.config.physics_hz / GRIP_HZ))
        self._mu_cache: dict[int, tuple[float, float]] = {}
        self.last_mu = [PAD_MU, PAD_MU]

    def _object_friction(self, body: int) -> tuple[float, float]:
        cached = self._mu_cache.get(body)
        if cached is None:
            info = self.pads.gripper.world.p.getDynamicsInfo(body, -1)
            cached = (max(float(info[1]), 1e-3), max(float(info[7]), 1e-6))
            self._mu_cache[body] = cached
        return cached

    def on_step(self, t_s: float, dt_s: float) -> None:
        g = self.pads.gripper
        if g.world.steps % self._every:
            return
        p = g.world.p
        for link in (0, 1):
            contacts = [
                c for c in p.getContactPoints(bodyA=g.body, linkIndexA=link) if c[2] != g.body
            ]
            if not contacts:
                if self.last_mu[link] != PAD_MU:
                    p.changeDynamics(g.body, link, lateralFriction=PAD_MU, spinningFriction=1.0)
                    self.last_mu[link] = PAD_MU
                continue
            normal = sum(c[9] for c in contacts)
            body = max(contacts, key=lambda c: c[9])[2]
            mu_obj, spin_obj = self._object_friction(body)
            gaps = self.pads.gaps_mm()[link]
            area_mm2 = float(np.count_nonzero(gaps <= CONTACT_GAP_MM)) * TAXEL_AREA_MM2
            mu_nominal = PAD_MU * mu_obj
            mu_eff = (
                mu_nominal if normal <= 0 else min(mu_nominal, self.tau_n_mm2 * area_mm2 / normal)
            )
            radius_m = math.sqrt(area_mm2 / math.pi) / 1000.0
            spin_eff = 2.0 / 3.0 * mu_eff * radius_m
            p.changeDynamics(
                g.body,
                link,
                lateralFriction=mu_eff / mu_obj,
                spinningFriction=min(spin_eff / spin_obj, 1e3),
            )
            self.last_mu[link] = mu_eff / mu_obj
