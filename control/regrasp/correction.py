"""The re-grasp correction from two filtered pad maps (003_13855e38aa0055aa.txt §III-B, Figs. 5-6).

Pure arithmetic on (rows, cols) float maps of counts above the offset (`filters`), 11 x 11 on the
paper's pads, pad 0 the left finger and pad 1 the right.

Grids (Fig. 5). The ROW grid averages each row; a row is ACTIVE when its average divided by the
mean of all row averages is >= 1 - ``active_rtol``. The default tolerance, 1e-9, only absorbs
rounding in the mean (a uniform map's rows are then all active); it is the paper's ">= 1". A
map with no pressure (mean 0) has no active row. The COLUMN grid does the same with column
averages. Note that with the exact reading a contact band of uniform pressure across the whole
pad leaves the other grid to the noise (each line's average is the mean, give or take noise);
a larger ``active_rtol`` (0.05 is about 4 sigma of a 2 x 300-count band's column averages)
makes such lines all active, and changes nothing where the contact is partial (ratios ~0 or >1).

Shift (Fig. 5). From each end of a grid count the run of non-active cells up to the first active
one; ``shift_cells = (run at the low-index end - run at the high-index end) / 2``, times the 2 mm
pitch. It is the shift of the active region's centre from the grid's centre, so a grid with no
active cell shifts 0. In the PAD frame, +z points toward row 10 (the palm) and +y toward column 10.
The row grid gives a pad's ``shift_z_mm``, the column grid its ``shift_y_mm``.

Correction. ``dy_mm`` and ``dz_mm`` are the means of the two pads' shifts. For beta (Fig. 6),
``l = shift_y_right - shift_y_left`` (pad 1 minus pad 0), the differential of the two column
grids; for the diagonal pattern a rotated object gives (left active columns 0..6, right 4..10)
it equals the non-active cells of a column grid (4) times the pitch, 8 mm. ``d`` is the distance
between the pads, the gripper's reported opening, and ``beta = arctan(l / d)``.

`is_stable` is the paper's stability assumption as tolerances: the contact is centred when each
shift is under one pitch (so at most 1.5 mm: the half-cell steps 0.5 and 1 cell pass, a whole
cell does not) and beta is under 3 degrees (at d = 50 mm, l of 2 mm is 2.3 degrees and passes, l of
3 mm is 3.4 degrees and does not).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from graspio.control.regrasp.filters import FloatMap
from numpy.typing import NDArray

PITCH_MM = 2.0
"""The pads' spatial resolution (§II): 2 mm between taxel centres."""
ACTIVE_RTOL = 1e-9
"""The default relative tolerance of ">= mean" (rounding only)."""


@dataclass(frozen=True, slots=True)
class Grid:
    """One grid of Fig. 5: the line averages, which cells are active, and the shift."""

    averages: tuple[float, ...]
    """Counts, one per row (row grid) or column (column grid)."""
    active: tuple[bool, ...]
    inactive_low: int
    """Non-active cells from index 0 up to the first active one (all cells when none is)."""
    inactive_high: int
    """Non-active cells from the last index back to the last active one."""
    shift_cells: float
    """``(inactive_low - inactive_high) / 2``; 0 when no cell is active."""


@dataclass(frozen=True, slots=True)
class PadGrids:
    """Both grids of one pad and its shifts in the pad frame (mm)."""

    rows: Grid
    columns: Grid
    shift_z_mm: float
    """Row grid: + toward row 10 (the palm)."""
    shift_y_mm: float
    """Column grid: + toward column 10."""


@dataclass(frozen=True, slots=True)
class Correction:
    """The correction of §III-B in the pad frame: mm along pad y and z, and beta in rad."""

    dy_mm: float
    dz_mm: float
    beta_rad: float


@dataclass(frozen=True, slots=True)
class CorrectionAnalysis:
    """A correction with the grids and geometry it came from (for reports and figures)."""

    correction: Correction
    left: PadGrids
    right: PadGrids
    l_mm: float
    """``right.shift_y_mm - left.shift_y_mm``."""
    d_mm: float
    """The distance between the pads used for beta."""


@dataclass(frozen=True, slots=True)
class Tolerances:
    """When a grasp counts as stable (strict bounds); see the module docstring."""

    max_shift_mm: float = PITCH_MM
    max_beta_rad: float = math.radians(3.0)


def active_cells(
    averages: NDArray[np.float64], active_rtol: float = ACTIVE_RTOL
) -> NDArray[np.bool_]:
    """Cells whose average / mean(all averages) >= 1 - ``active_rtol``; none when the mean is
    not positive."""
    mean = float(np.mean(averages)) if averages.size else 0.0
    if not mean > 0.0:
        return np.zeros(averages.shape, dtype=np.bool_)
    flags: NDArray[np.bool_] = averages / mean >= 1.0 - active_rtol
    return flags


def grid(averages: NDArray[np.float64], active_rtol: float = ACTIVE_RTOL) -> Grid:
    """The grid of one set of line averages (row or column) and its shift in cells."""
    active = active_cells(averages, active_rtol)
    indices = np.flatnonzero(active)
    size = int(active.size)
    if indices.size == 0:
        low = high = size
        shift = 0.0
    else:
        low = int(indices[0])
        high = size - 1 - int(indices[-1])
        shift = (low - high) / 2.0
    return Grid(
        averages=tuple(float(a) for a in averages),
        active=tuple(bool(a) for a in active),
        inactive_low=low,
        inactive_high=high,
        shift_cells=shift,
    )


def pad_grids(
    filtered: FloatMap, pitch_mm: float = PITCH_MM, active_rtol: float = ACTIVE_RTOL
) -> PadGrids:
    """Row and column grids of one filtered pad map, and its shifts in mm (pad frame)."""
    values = np.asarray(filtered, dtype=np.float64)
    if values.ndim != 2:
        raise ValueError(f"a pad map must be 2-D, got shape {values.shape}")
    rows = grid(values.mean(axis=1), active_rtol)
    columns = grid(values.mean(axis=0), active_rtol)
    return PadGrids(
        rows=rows,
        columns=columns,
        shift_z_mm=rows.shift_cells * pitch_mm,
        shift_y_mm=columns.shift_cells * pitch_mm,
    )


def analyse(
    left: FloatMap,
    right: FloatMap,
    distance_mm: float,
    pitch_mm: float = PITCH_MM,
    active_rtol: float = ACTIVE_RTOL,
) -> CorrectionAnalysis:
    """The correction for the left (pad 0) and right (pad 1) maps with the pads ``distance_mm``
    apart (the gripper's opening); raises ValueError unless ``distance_mm`` > 0."""
    if not distance_mm > 0.0:
        raise ValueError(f"the distance between the pads must be > 0 mm, got {distance_mm}")
    left_grids = pad_grids(left, pitch_mm, active_rtol)
    right_grids = pad_grids(right, pitch_mm, active_rtol)
    l_mm = right_grids.shift_y_mm - left_grids.shift_y_mm
    correction = Correction(
        dy_mm=(left_grids.shift_y_mm + right_grids.shift_y_mm) / 2.0,
        dz_mm=(left_grids.shift_z_mm + right_grids.shift_z_mm) / 2.0,
        beta_rad=math.atan(l_mm / distance_mm),
    )
    return CorrectionAnalysis(correction, left_grids, right_grids, l_mm, distance_mm)


def compute_correction(
    left: FloatMap,
    right: FloatMap,
    distance_mm: float,
    pitch_mm: float = PITCH_MM,
    active_rtol: float = ACTIVE_RTOL,
) -> Correction:
    """`analyse`, keeping only the correction."""
    return analyse(left, right, distance_mm, pitch_mm, active_rtol).correction


def is_stable(correction: Correction, tolerances: Tolerances | None = None) -> bool:
    """The stability assumption: |dy| and |dz| under ``max_shift_mm``, |beta| under
    ``max_beta_rad`` (strict)."""
    tol = tolerances or Tolerances()
    return (
        abs(correction.dy_mm) < tol.max_shift_mm
        and abs(correction.dz_mm) < tol.max_shift_mm
        and abs(correction.beta_rad) < tol.max_beta_rad
    )
