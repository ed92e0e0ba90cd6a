"""The marker placement's two transforms (vision/marker_placement.py) as compiled loops
(numba, as the latency predictor's): the same operations in the same order as the numpy
expressions they replace (tests/vision/test_placement_kernel.py holds them equal bit for
bit), so that a frame's poses are what they were; one call costs about a microsecond, where
numpy paid ~0.5 µs for each of some twenty calls on arrays of a few robots."""
from __future__ import annotations

import math

from mitotiani.compiled import compiled, wrap_angle


@compiled
def marker_poses(axle, placement, out):
    """out (n, 3) <- where each marker is for axle-centre poses (n, 3) and placements
    (n, 3: dx, dy, rotation): p + R(θ) d, θ + rotation wrapped."""
    for i in range(axle.shape[0]):
        th = axle[i, 2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = placement[i, 0], placement[i, 1]
        out[i, 0] = axle[i, 0] + c * dx - s * dy
        out[i, 1] = axle[i, 1] + s * dx + c * dy
        out[i, 2] = wrap_angle(th + placement[i, 2])


@compiled
def axle_poses(marker, placement, out):
    """out (n, 3) <- the axle centres of marker poses (n, 3) with placements (n, 3):
    θ = θm - rotation, p - R(θ) d, θ wrapped (NaN stays NaN)."""
    for i in range(marker.shape[0]):
        th = marker[i, 2] - placement[i, 2]
        c, s = math.cos(th), math.sin(th)
        dx, dy = placement[i, 0], placement[i, 1]
        out[i, 0] = marker[i, 0] - c * dx + s * dy
        out[i, 1] = marker[i, 1] - s * dx - c * dy
        out[i, 2] = wrap_angle(th)
