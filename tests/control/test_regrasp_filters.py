"""The pre-filters and contact detection of paper 003 (003_13855e38aa0055aa.txt §III-A):
offset (pre-strain) reference, the 3 x 3 isolated-taxel filter, the contact threshold.

The pad model matches the emulated front end: counts = offset (about 200 +- 40, the pre-strain)
+ 10 counts/kPa + noise sigma 2.
"""

from __future__ import annotations

import numpy as np
import pytest
from graspio.control.regrasp import (
    FilterConfig,
    filter_frame,
    in_contact,
    reference_offset,
    remove_isolated_taxels,
    subtract_offset,
)
from numpy.typing import NDArray

SHAPE = (11, 11)
GAIN = 10.0  # counts per kPa
CONFIG = FilterConfig()


def prestrain(seed: int = 1) -> NDArray[np.float64]:
    rng = np.random.default_rng(seed)
    return np.clip(rng.normal(200.0, 40.0, SHAPE), 0.0, None)


def raw_frame(
    offset: NDArray[np.float64], kpa: NDArray[np.float64], rng: np.random.Generator
) -> NDArray[np.uint16]:
    counts = offset + GAIN * kpa + rng.normal(0.0, 2.0, SHAPE)
    return np.clip(np.rint(counts), 0, 4095).astype(np.uint16)


# ---- offset (pre-strain) reference --------------------------------------------------------


def test_reference_is_the_per_taxel_mean() -> None:
    frames = [np.full(SHAPE, v, dtype=np.uint16) for v in (100, 110, 120)]
    frames[1][3, 4] = 400
    offset = reference_offset(frames)
    assert offset.dtype == np.float64
    assert offset[0, 0] == pytest.approx(110.0)
    assert offset[3, 4] == pytest.approx((100 + 400 + 120) / 3)


def test_reference_needs_frames_of_one_shape() -> None:
    with pytest.raises(ValueError):
        reference_offset([])
    with pytest.raises(ValueError):
        reference_offset([np.zeros(SHAPE), np.zeros((11, 10))])


def test_subtraction_removes_the_prestrain_and_clips_at_zero() -> None:
    offset = prestrain()
    rng = np.random.default_rng(2)
    reference = reference_offset(raw_frame(offset, np.zeros(SHAPE), rng) for _ in range(10))
    kpa = np.zeros(SHAPE)
    kpa[4:7, 2:6] = 20.0  # 200 counts above the pre-strain
    above = subtract_offset(raw_frame(offset, kpa, rng), reference)
    assert above.dtype == np.float64
    assert above.min() >= 0.0
    # Where there is no pressure only noise is left (not the ~200 counts of pre-strain) ...
    assert above[kpa == 0].max() < 15.0
    # ... and the patch reads its pressure, within noise.
    np.testing.assert_allclose(above[4:7, 2:6], 200.0, atol=12.0)


def test_subtraction_checks_the_shape() -> None:
    with pytest.raises(ValueError):
        subtract_offset(np.zeros((11, 10)), np.zeros(SHAPE))


# ---- isolated-taxel filter (3 x 3 box) --------------------------------------------------------


@pytest.mark.parametrize("where", [(5, 5), (0, 0), (0, 10), (10, 0), (10, 10), (0, 4), (7, 10)])
def test_a_single_faulty_taxel_is_zeroed_anywhere_on_the_pad(where: tuple[int, int]) -> None:
    values = np.zeros(SHAPE)
    values[where] = 3000.0
    cleaned = remove_isolated_taxels(values, 10.0)
    assert not cleaned.any()
    assert values[where] == 3000.0, "the input is left alone"


def test_a_faulty_taxel_next_to_noise_below_the_level_is_zeroed() -> None:
    values = np.full(SHAPE, 4.0)  # noise floor under the 10-count level
    values[6, 3] = 900.0
    values[7, 4] = 10.0  # a neighbour exactly AT the level does not vouch for it
    cleaned = remove_isolated_taxels(values, 10.0)
    assert cleaned[6, 3] == 0.0
    assert cleaned[7, 4] == 10.0
    assert np.count_nonzero(cleaned == 4.0) == 119, "taxels at or below the level are kept"


@pytest.mark.parametrize(
    ("patch", "faulty"),
    [
        ((slice(3, 5), slice(3, 5)), (8, 1)),  # 2 x 2
        ((slice(0, 1), slice(0, 11)), (8, 1)),  # one row at the fingertip
        ((slice(5, 6), slice(5, 7)), (8, 1)),  # 1 x 2
        ((slice(2, 9), slice(0, 11)), (0, 5)),  # a wide band
        ((slice(9, 11), slice(9, 11)), (2, 2)),  # 2 x 2 in a corner
    ],
)
def test_real_patches_survive(patch: tuple[slice, slice], faulty: tuple[int, int]) -> None:
    values = np.zeros(SHAPE)
    values[patch] = 150.0
    values[faulty] = 2000.0  # plus one faulty taxel away from the patch
    cleaned = remove_isolated_taxels(values, 10.0)
    np.testing.assert_array_equal(cleaned[patch], 150.0)
    assert cleaned[faulty] == 0.0
    assert np.count_nonzero(cleaned) == np.count_nonzero(values) - 1


def test_a_diagonal_neighbour_above_the_level_keeps_a_taxel() -> None:
    values = np.zeros(SHAPE)
    values[4, 4] = 500.0
    values[5, 5] = 11.0
    cleaned = remove_isolated_taxels(values, 10.0)
    assert cleaned[4, 4] == 500.0 and cleaned[5, 5] == 11.0


# ---- contact threshold -----------------------------------------------------------------------


def test_the_threshold_sits_above_the_level() -> None:
    with pytest.raises(ValueError):
        FilterConfig(isolated_level_counts=40.0, contact_threshold_counts=30.0)
    with pytest.raises(ValueError):
        FilterConfig(reference_frames=0)


def test_noise_alone_never_reports_contact() -> None:
    offset = prestrain(3)
    rng = np.random.default_rng(4)
    reference = reference_offset(raw_frame(offset, np.zeros(SHAPE), rng) for _ in range(10))
    for _ in range(500):
        filtered = filter_frame(raw_frame(offset, np.zeros(SHAPE), rng), reference, CONFIG)
        assert not in_contact(filtered, CONFIG)


def test_a_faulty_saturated_taxel_does_not_report_contact() -> None:
    offset = prestrain(5)
    rng = np.random.default_rng(6)
    reference = reference_offset(raw_frame(offset, np.zeros(SHAPE), rng) for _ in range(10))
    raw = raw_frame(offset, np.zeros(SHAPE), rng)
    raw[2, 7] = 4095
    filtered = filter_frame(raw, reference, CONFIG)
    assert filtered[2, 7] == 0.0
    assert not in_contact(filtered, CONFIG)


def test_a_light_first_touch_reports_contact() -> None:
    """5 kPa on a 2 x 2 patch (0.02 N): far less than the minimum force makes anywhere."""
    offset = prestrain(7)
    rng = np.random.default_rng(8)
    reference = reference_offset(raw_frame(offset, np.zeros(SHAPE), rng) for _ in range(10))
    kpa = np.zeros(SHAPE)
    kpa[0:2, 5:7] = 5.0
    filtered = filter_frame(raw_frame(offset, kpa, rng), reference, CONFIG)
    assert in_contact(filtered, CONFIG)
    assert not filtered.flags.writeable


def test_an_empty_map_is_not_in_contact() -> None:
    assert not in_contact(np.zeros(SHAPE), CONFIG)
    assert not in_contact(np.zeros((0, 0)), CONFIG)
