"""The compiled marker placement transforms (vision/placement_kernel.py) give, bit for
bit (a NaN's sign bit aside), what the numpy expressions they replaced give, for any poses (NaN,
infinities and the edges of the heading's wrap included) and finite placements; bad shapes are refused by name."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays
from bitwise import bits

from mitotiani.vision import VisionError
from mitotiani.vision.marker_placement import axle_poses, marker_poses_from_axles
from mitotiani.vision.track import wrap


def reference_markers(axle: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """marker_poses_from_axles as numpy computed it."""
    c, s = np.cos(axle[:, 2]), np.sin(axle[:, 2])
    out = np.empty_like(axle)
    out[:, 0] = axle[:, 0] + c * placement[:, 0] - s * placement[:, 1]
    out[:, 1] = axle[:, 1] + s * placement[:, 0] + c * placement[:, 1]
    out[:, 2] = wrap(axle[:, 2] + placement[:, 2])
    return out


def reference_axles(m: np.ndarray, placement: np.ndarray) -> np.ndarray:
    """axle_poses as numpy computed it."""
    dx, dy, rot = placement.T
    theta = m[:, 2] - rot
    c, s = np.cos(theta), np.sin(theta)
    out = np.empty_like(m)
    out[:, 0] = m[:, 0] - c * dx + s * dy
    out[:, 1] = m[:, 1] - s * dx - c * dy
    out[:, 2] = wrap(theta)
    return out


edges = st.sampled_from([math.pi, -math.pi, 3 * math.pi, -3 * math.pi, 0.0, -0.0, 1e-300,
                         -1e-300, 2 * math.pi, math.nextafter(math.pi, 0),
                         math.nextafter(-math.pi, 0), math.nan, math.inf, -math.inf])
values = st.one_of(st.floats(-5.0, 5.0), st.floats(-1e6, 1e6), edges)


@st.composite
def cases(draw):
    n = draw(st.integers(1, 8))
    poses = draw(arrays(float, (n, 3), elements=values))
    # placements are finite (the config's and the simulator's); poses may be anything
    placement = draw(arrays(float, (n, 3), elements=st.one_of(
        st.floats(-0.05, 0.05), st.floats(-10.0, 10.0), edges.filter(math.isfinite))))
    return poses, placement


@settings(max_examples=400, deadline=None)
@given(cases())
def test_compiled_transforms_are_the_numpy_ones_bit_for_bit(case):
    poses, placement = case
    with np.errstate(invalid="ignore"):
        markers, axles = reference_markers(poses, placement), reference_axles(poses, placement)
    assert bits(marker_poses_from_axles(poses, placement)) == bits(markers)
    assert bits(axle_poses(poses, placement)) == bits(axles)


@settings(max_examples=50, deadline=None)
@given(cases())
def test_views_lists_and_one_shared_placement_are_taken(case):
    poses, placement = case
    wide = np.zeros((len(poses), 5))
    wide[:, 1:4] = poses                       # a strided view, as a table's columns are
    with np.errstate(invalid="ignore"):
        expected = reference_markers(poses, np.tile(placement[0], (len(poses), 1)))
    got = marker_poses_from_axles(wide[:, 1:4], placement[0].tolist())
    assert bits(got) == bits(expected)


@pytest.mark.parametrize("poses, placement, what", [
    (np.zeros((3, 2)), np.zeros((3, 3)), "shape (3, 2)"),
    (np.zeros(3), np.zeros(3), "shape (3,)"),
    (np.zeros((3, 3)), np.zeros((2, 3)), "(2, 3) do not fit (3, 3)"),
])
def test_bad_shapes_are_refused_by_name(poses, placement, what):
    for f in (marker_poses_from_axles, axle_poses):
        with pytest.raises(VisionError, match=re.escape(what)):
            f(poses, placement)
