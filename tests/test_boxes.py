"""dexlang.boxes: the 2^k corners of force-area and error boxes, in one order."""

import itertools

import numpy as np
import pytest

from dexlang.boxes import box_corners, wide_axes

LO = np.array([0.0, -1.0, 2.0, 0.0, -0.5, 3.0])
HI = np.array([1.0, 1.0, 2.0, 0.0, 0.5, 3.0])


def test_all_axes_give_64_distinct_corners_in_lexicographic_order():
    corners = box_corners(np.zeros(6), np.arange(1.0, 7.0))
    assert corners.shape == (64, 6)
    np.testing.assert_array_equal(corners, np.unique(corners, axis=0))  # sorted, no duplicates


def test_wide_axes_and_their_corners():
    axes = wide_axes(LO, HI)
    np.testing.assert_array_equal(axes, [0, 1, 4])
    corners = box_corners(LO, HI, axes)
    expected = np.tile(LO, (8, 1))  # written out: itertools' order, hi where the bit is set
    for row, bits in enumerate(itertools.product((0, 1), repeat=3)):
        for axis, bit in zip(axes, bits, strict=True):
            expected[row, axis] = LO[axis] + bit * (HI[axis] - LO[axis])
    np.testing.assert_array_equal(corners, expected)
    # a coordinate at hi is lo + (hi - lo), the arithmetic the plans were made with
    np.testing.assert_array_equal(box_corners([0.1], [0.7]), [[0.1], [0.1 + (0.7 - 0.1)]])


def test_no_wide_axis_is_the_one_point():
    np.testing.assert_array_equal(box_corners(LO, LO, wide_axes(LO, LO)), LO[None])


def test_batched_boxes_share_the_axes_wide_at_any_step():
    lo = np.stack([LO, LO - 1.0])
    hi = np.stack([HI, HI - 1.0 + np.eye(6)[3] * 0.2])  # axis 3 is wide at the second step only
    axes = wide_axes(lo, hi)
    np.testing.assert_array_equal(axes, [0, 1, 3, 4])
    corners = box_corners(lo, hi, axes)
    assert corners.shape == (2, 16, 6)
    for s in range(2):
        np.testing.assert_array_equal(corners[s], box_corners(lo[s], hi[s], axes))
    assert set(corners[0, :, 3]) == {0.0}


@pytest.mark.parametrize("tol", [0.0, 1e-9])
def test_tolerance_leaves_narrow_axes_at_lo(tol):
    hi = LO + np.array([1.0, 1e-10, 0.0, 0.0, 0.0, 0.0])
    assert wide_axes(LO, hi, tol).tolist() == ([0, 1] if tol == 0.0 else [0])
