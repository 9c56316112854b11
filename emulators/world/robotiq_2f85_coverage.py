"""How much of the 2F-85's sensing area an object would cover if the jaws closed now.

Paper 003's experiment places the gripper so that the object covers 10, 20 or 30 % of the sensor
in z or y (003_13855e38aa0055aa.txt §IV). With the jaws open, this casts a fine grid of rays
(0.5 mm) from each pad's sensing area along the closing direction and keeps the points within the
pad's compliant layer of the first surface each pad would meet: where that pad would touch once
closed on the object. The coverage in z is the fraction of the 22 mm along the pad's rows (z) with
a touching point, in y the fraction along its columns; each the smaller of the two pads'. The
object is assumed not to move while the jaws close (the gear keeps them centred on it).
"""

from __future__ import annotations

import numpy as np
from graspio.emulators.world.engine import GROUP_OBJECT
from graspio.emulators.world.robotiq_2f85 import SENSING_MM, STROKE_MM, Robotiq2F85
from graspio.emulators.world.robotiq_2f85_plants import COMPLIANCE_MM, RAY_START_MM

GRID_MM = 0.5


def _grid() -> tuple[np.ndarray, np.ndarray]:
    n = round(SENSING_MM / GRID_MM)
    offsets = (np.arange(n) + 0.5) * GRID_MM - SENSING_MM / 2
    z, y = np.meshgrid(offsets[::-1], offsets, indexing="ij")  # rows from the fingertip (+z)
    return y, z


def contact_coverage(gripper: Robotiq2F85) -> tuple[float, float]:
    """(coverage in z, coverage in y), fractions 0..1 of the sensing area's side."""
    p = gripper.world.p
    y, z = _grid()
    reach_mm = gripper.opening_mm() / 2 + STROKE_MM / 2 + 1.0  # past the midline
    coverages = []
    for link, inward in ((0, 1.0), (1, -1.0)):
        starts = [
            [-inward * RAY_START_MM / 1000, yy / 1000, zz / 1000]
            for yy, zz in zip(y.ravel(), z.ravel(), strict=True)
        ]
        ends = [
            [inward * reach_mm / 1000, yy / 1000, zz / 1000]
            for yy, zz in zip(y.ravel(), z.ravel(), strict=True)
        ]
        hits = p.rayTestBatch(
            starts,
            ends,
            parentObjectUniqueId=gripper.body,
            parentLinkIndex=link,
            collisionFilterMask=GROUP_OBJECT,
        )
        span = RAY_START_MM + reach_mm
        dist = np.array([h[2] * span - RAY_START_MM if h[0] >= 0 else np.inf for h in hits])
        dist = dist.reshape(y.shape)
        if not np.isfinite(dist).any():
            coverages.append((0.0, 0.0))
            continue
        touching = dist <= float(np.min(dist)) + COMPLIANCE_MM
        coverages.append((float(touching.any(axis=1).mean()), float(touching.any(axis=0).mean())))
    # The less covered pad: both pads must see the object for the grasp to be the configured one.
    return min(c[0] for c in coverages), min(c[1] for c in coverages)
