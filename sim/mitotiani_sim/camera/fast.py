"""Fast pose mode's camera as two compiled loops, a call each per frame instead of some
twenty numpy calls: what the camera sees of the true poses (each marker where it was
glued, each plate's parallax) and the noisy poses the host gets. The same numbers, bit for
bit, as the numpy they replace (tests/sim/test_fast_camera.py holds them to it): the same
operations in the same order, and numpy's float64 cos, sin and atan2 are the C library's,
as the compiled loops' are."""
from __future__ import annotations

import math

import numpy as np

from mitotiani.compiled import compiled, wrap_angle

from ..plant.kernel import pose_between

# No marker offsets, no parallax (no rows: nothing to apply). Read only.
NO_OFFSETS, NO_FACTOR, NO_CENTRE = np.zeros((0, 3)), np.zeros(0), np.zeros(2)
for _a in (NO_OFFSETS, NO_FACTOR, NO_CENTRE):
    _a.flags.writeable = False


@compiled
def seen(poses, offsets, centre, factor, out):
    """out (n, 3): where the camera sees the markers of bodies at poses (n, 3). offsets
    (n, 3) body-frame dx, dy, rotation of each marker (fleet.marker_poses; no rows: on the
    axle centre); factor (n,) and centre (2,) the parallax of each plate
    (CameraModel.plane_projector; no rows: none)."""
    for r in range(poses.shape[0]):
        x, y, th = poses[r, 0], poses[r, 1], poses[r, 2]
        if offsets.shape[0]:
            c, s = math.cos(th), math.sin(th)
            dx, dy = offsets[r, 0], offsets[r, 1]
            x, y = x + c * dx - s * dy, y + s * dx + c * dy
            th = wrap_angle(th + offsets[r, 2])
        if factor.shape[0]:
            x = centre[0] + (x - centre[0]) * factor[r]
            y = centre[1] + (y - centre[1]) * factor[r]
        out[r, 0], out[r, 1], out[r, 2] = x, y, th


@compiled
def seen_between(path, j, f, offsets, centre, factor, out):
    """seen() of the poses plant.kernel.pose_between interpolates (path, j, f): the
    camera's view at a time inside the plant's last step, in one call."""
    pose_between(path, j, f, out)
    seen(out, offsets, centre, factor, out)


@compiled
def noisy(truth, draws, sigma, hidden, out):
    """out (n, 3): truth + draws * sigma (n, 3; sigma (3,)), headings back in (-pi, pi] as
    numpy's angle(exp(1j * heading)) gives them, NaN rows where hidden (n,)."""
    for r in range(truth.shape[0]):
        if hidden[r]:
            out[r, 0] = out[r, 1] = out[r, 2] = np.nan
            continue
        out[r, 0] = truth[r, 0] + draws[r, 0] * sigma[0]
        out[r, 1] = truth[r, 1] + draws[r, 1] * sigma[1]
        th = truth[r, 2] + draws[r, 2] * sigma[2]
        if th == 0.0:        # numpy's 1j * -0.0 has imaginary part +0.0: so does this
            th = 0.0
        out[r, 2] = math.atan2(math.sin(th), math.cos(th))
