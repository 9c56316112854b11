"""The correction arithmetic of paper 003 (003_13855e38aa0055aa.txt §III-B, Figs. 5-6) on
hand-made maps with known answers, its mapping onto a tool-frame arm move, and properties.

Pad frame: +z toward row 10 (the palm), +y toward column 10; pitch 2 mm.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from graspio.control.regrasp import (
    Correction,
    CorrectionLimits,
    Tolerances,
    analyse,
    compute_correction,
    is_stable,
    pad_grids,
    tool_move,
)
from graspio.control.regrasp.correction import active_cells, grid
from graspio.drivers.interfaces import Frame
from hypothesis import given
from hypothesis import strategies as st
from numpy.typing import NDArray

SHAPE = (11, 11)


def patch(rows: range, cols: range, value: float = 100.0) -> NDArray[np.float64]:
    values = np.zeros(SHAPE)
    values[rows.start : rows.stop, cols.start : cols.stop] = value
    return values


CENTRE = range(3, 8)  # five cells around the centre (row / column 5)


# ---- grids ---------------------------------------------------------------------------------


def test_grid_counts_the_non_active_runs_from_each_end() -> None:
    g = grid(np.array([0, 0, 5, 9, 1, 8, 0, 0, 0, 0, 0], dtype=np.float64))
    # mean 23/11 ~ 2.09: cells 2, 3 and 5 are active; cell 4 (1.0) is not, inside the region.
    assert g.active == (False, False, True, True, False, True, False, False, False, False, False)
    assert (g.inactive_low, g.inactive_high) == (2, 5)
    assert g.shift_cells == pytest.approx(-1.5)


def test_an_empty_map_has_no_active_cell_and_no_shift() -> None:
    assert not active_cells(np.zeros(11)).any()
    grids = pad_grids(np.zeros(SHAPE))
    assert not any(grids.rows.active) and not any(grids.columns.active)
    assert grids.shift_y_mm == 0.0 and grids.shift_z_mm == 0.0
    assert compute_correction(np.zeros(SHAPE), np.zeros(SHAPE), 40.0) == Correction(0.0, 0.0, 0.0)


@pytest.mark.parametrize("value", [0.1, 1.0, 37.3, 4095.0])
def test_full_coverage_gives_no_correction(value: float) -> None:
    full = np.full(SHAPE, value)
    grids = pad_grids(full)
    assert all(grids.rows.active) and all(grids.columns.active), "rounding in the mean"
    assert compute_correction(full, full, 50.0) == Correction(0.0, 0.0, 0.0)


def test_a_centred_patch_gives_no_correction() -> None:
    centred = patch(CENTRE, CENTRE)
    assert compute_correction(centred, centred, 50.0) == Correction(0.0, 0.0, 0.0)


# ---- shifts in z and y, both signs ------------------------------------------------------------


@pytest.mark.parametrize("k", [-3, -2, -1, 1, 2, 3])
def test_a_patch_shifted_by_k_rows_gives_k_times_2_mm_in_z(k: int) -> None:
    shifted = patch(range(3 + k, 8 + k), CENTRE)
    grids = pad_grids(shifted)
    assert grids.shift_z_mm == pytest.approx(2.0 * k)
    assert grids.shift_y_mm == 0.0
    c = compute_correction(shifted, shifted, 50.0)
    assert (c.dz_mm, c.dy_mm, c.beta_rad) == pytest.approx((2.0 * k, 0.0, 0.0), abs=1e-12)


@pytest.mark.parametrize("k", [-3, -2, -1, 1, 2, 3])
def test_a_patch_shifted_by_k_columns_gives_k_times_2_mm_in_y(k: int) -> None:
    shifted = patch(CENTRE, range(3 + k, 8 + k))
    c = compute_correction(shifted, shifted, 50.0)
    assert (c.dy_mm, c.dz_mm, c.beta_rad) == pytest.approx((2.0 * k, 0.0, 0.0), abs=1e-12)


def test_contact_at_the_fingertip_rows_gives_a_negative_z_shift() -> None:
    tip = patch(range(0, 2), range(0, 11))
    c = compute_correction(tip, tip, 50.0)
    assert c.dz_mm == pytest.approx(-9.0)  # (0 - 9) / 2 cells x 2 mm
    assert c.dy_mm == 0.0


def test_the_correction_is_the_mean_of_both_pads() -> None:
    left = patch(range(0, 5), CENTRE)  # z shift -6 mm
    right = patch(range(2, 7), range(5, 10))  # z shift -2 mm, y shift +4 mm
    c = compute_correction(left, right, 50.0)
    assert c.dz_mm == pytest.approx(-4.0)
    assert c.dy_mm == pytest.approx(2.0)


def test_a_tolerance_keeps_a_noisy_uniform_band_from_shifting_y() -> None:
    """Rows 0-1 at 300 counts across the whole pad, plus noise: with the exact ">= 1" the
    column grid is left to the noise; with 5 % every column is active and y is not shifted."""
    rng = np.random.default_rng(21)
    for _ in range(50):
        band = np.clip(patch(range(0, 2), range(0, 11), 300.0) + rng.normal(0, 2.1, SHAPE), 0, None)
        c = compute_correction(band, band, 50.0, active_rtol=0.05)
        assert (c.dy_mm, c.dz_mm, c.beta_rad) == pytest.approx((0.0, -9.0, 0.0), abs=1e-12)


# ---- beta ------------------------------------------------------------------------------------


@pytest.mark.parametrize("d_mm", [20.0, 40.0, 80.0])
def test_the_diagonal_pattern_of_a_rotated_object_gives_beta(d_mm: float) -> None:
    left = patch(range(0, 11), range(0, 7))  # active columns 0..6: y shift -4 mm
    right = patch(range(0, 11), range(4, 11))  # active columns 4..10: y shift +4 mm
    analysis = analyse(left, right, d_mm)
    assert analysis.left.columns.inactive_high == 4 and analysis.right.columns.inactive_low == 4
    assert analysis.l_mm == pytest.approx(8.0)  # 4 non-active cells x 2 mm
    c = analysis.correction
    assert c.beta_rad == pytest.approx(math.atan(8.0 / d_mm))
    assert c.dy_mm == pytest.approx(0.0) and c.dz_mm == 0.0
    # Swapping the fingers turns the other way.
    assert compute_correction(right, left, d_mm).beta_rad == pytest.approx(-c.beta_rad)


def test_beta_needs_a_positive_distance() -> None:
    with pytest.raises(ValueError):
        analyse(np.zeros(SHAPE), np.zeros(SHAPE), 0.0)


# ---- stability -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("correction", "stable"),
    [
        (Correction(0.0, 0.0, 0.0), True),
        (Correction(1.5, -1.5, math.radians(2.9)), True),
        (Correction(2.0, 0.0, 0.0), False),  # one whole pitch
        (Correction(0.0, -2.0, 0.0), False),
        (Correction(0.0, 0.0, math.radians(-3.0)), False),
        (Correction(-9.0, 0.0, 0.0), False),
    ],
)
def test_stability_tolerances(correction: Correction, stable: bool) -> None:
    assert is_stable(correction) is stable
    assert is_stable(correction, Tolerances(max_shift_mm=10.0, max_beta_rad=1.0))


# ---- the tool-frame move -------------------------------------------------------------------


def test_fingertip_contact_moves_the_tool_deeper_along_plus_z() -> None:
    tip = patch(range(0, 2), range(0, 11))
    move = tool_move(compute_correction(tip, tip, 50.0))
    assert move.frame is Frame.TOOL
    assert move.translation_m == pytest.approx((0.0, 0.0, 0.009))
    assert move.rotation_rpy_rad == (0.0, 0.0, 0.0)
    assert not move.clamped


def test_front_column_contact_moves_the_tool_along_minus_y() -> None:
    front = patch(CENTRE, range(0, 2))
    move = tool_move(compute_correction(front, front, 50.0))
    assert move.translation_m == pytest.approx((0.0, -0.009, 0.0))


def test_beta_is_a_rotation_about_tool_z_that_undoes_the_diagonal() -> None:
    # l > 0: the right pad touches further toward column 10 (tool +y); the pads line up with
    # the object's face by turning tool +x toward tool -y, a negative turn about tool +z.
    move = tool_move(Correction(0.0, 0.0, 0.2))
    assert move.rotation_rpy_rad == (0.0, 0.0, -0.2)
    assert move.translation_m == (0.0, 0.0, 0.0)
    assert all(math.copysign(1.0, v) == 1.0 for v in move.translation_m), "no -0.0"


def test_the_move_is_limited() -> None:
    limits = CorrectionLimits(max_translation_mm=15.0, max_rotation_rad=math.radians(35.0))
    move = tool_move(Correction(30.0, 40.0, math.radians(-60.0)), limits)
    assert move.clamped
    _, y, z = move.translation_m
    assert math.hypot(y, z) == pytest.approx(0.015)
    assert (y, z) == pytest.approx((0.009, -0.012))  # direction kept: (30, -40) / 50 x 15 mm
    assert move.rotation_rpy_rad[2] == pytest.approx(math.radians(35.0))


# ---- properties ------------------------------------------------------------------------------

taxel_values = st.integers(min_value=1, max_value=4095)


@st.composite
def patches(draw: st.DrawFn) -> tuple[NDArray[np.float64], int, int, int, int]:
    """A patch of random positive counts: (map, first row, rows, first column, columns)."""
    h = draw(st.integers(1, 11))
    w = draw(st.integers(1, 11))
    r0 = draw(st.integers(0, 11 - h))
    c0 = draw(st.integers(0, 11 - w))
    cells = draw(st.lists(taxel_values, min_size=h * w, max_size=h * w))
    values = np.zeros(SHAPE)
    values[r0 : r0 + h, c0 : c0 + w] = np.array(cells, dtype=np.float64).reshape(h, w)
    return values, r0, h, c0, w


@given(patches(), st.data())
def test_shifting_a_patch_by_k_columns_changes_dy_by_2k_mm(
    drawn: tuple[NDArray[np.float64], int, int, int, int], data: st.DataObject
) -> None:
    values, _, _, c0, w = drawn
    k = data.draw(st.integers(-c0, 11 - w - c0), label="k")  # the patch stays on the pad
    moved = np.roll(values, k, axis=1)
    before = compute_correction(values, values, 50.0)
    after = compute_correction(moved, moved, 50.0)
    assert after.dy_mm == pytest.approx(before.dy_mm + 2.0 * k)
    assert after.dz_mm == pytest.approx(before.dz_mm)


@given(patches(), st.data())
def test_shifting_a_patch_by_k_rows_changes_dz_by_2k_mm(
    drawn: tuple[NDArray[np.float64], int, int, int, int], data: st.DataObject
) -> None:
    values, r0, h, _, _ = drawn
    k = data.draw(st.integers(-r0, 11 - h - r0), label="k")
    moved = np.roll(values, k, axis=0)
    before = compute_correction(values, values, 50.0)
    after = compute_correction(moved, moved, 50.0)
    assert after.dz_mm == pytest.approx(before.dz_mm + 2.0 * k)
    assert after.dy_mm == pytest.approx(before.dy_mm)


@given(patches(), patches(), st.floats(5.0, 85.0))
def test_mirroring_flips_the_signs(
    left_drawn: tuple[NDArray[np.float64], int, int, int, int],
    right_drawn: tuple[NDArray[np.float64], int, int, int, int],
    d_mm: float,
) -> None:
    left, right = left_drawn[0], right_drawn[0]
    c = compute_correction(left, right, d_mm)
    columns = compute_correction(np.flip(left, 1), np.flip(right, 1), d_mm)
    assert (columns.dy_mm, columns.dz_mm) == pytest.approx((-c.dy_mm, c.dz_mm))
    assert columns.beta_rad == pytest.approx(-c.beta_rad)
    rows = compute_correction(np.flip(left, 0), np.flip(right, 0), d_mm)
    assert (rows.dy_mm, rows.dz_mm, rows.beta_rad) == pytest.approx((c.dy_mm, -c.dz_mm, c.beta_rad))
    swapped = compute_correction(right, left, d_mm)
    assert swapped.beta_rad == pytest.approx(-c.beta_rad)
    assert (swapped.dy_mm, swapped.dz_mm) == pytest.approx((c.dy_mm, c.dz_mm))


@given(patches())
def test_shifts_stay_on_the_half_cell_grid_and_inside_the_pad(
    drawn: tuple[NDArray[np.float64], int, int, int, int],
) -> None:
    grids = pad_grids(drawn[0])
    for shift in (grids.shift_y_mm, grids.shift_z_mm):
        assert abs(shift) <= 10.0
        assert shift == pytest.approx(round(shift))  # half cells of 2 mm are whole mm
