"""The run loop's per-frame log row (runner/experiment.py's _record) filled in one compiled
call (numba, as the latency predictor's): the numpy version wrote some twelve views of the
table and made its error columns with five more calls, ~0.5 µs each for a few robots. The
same values, bit for bit (tests/runner/test_frame_kernel.py holds it to the numpy one)."""
from __future__ import annotations

import math

from mitotiani.compiled import compiled

# The columns the kernel writes, in its positions (the rest: the robot's index and the link
# columns, written by the caller); runner/experiment.py checks them against log.COLUMNS.
COLUMNS = ("t", "stage", "robot", "xd", "yd", "vxd", "vyd", "x", "y", "theta", "seen",
           "ex", "ey", "err", "ux", "uy", "wl_cmd", "wr_cmd", "stopped")


@compiled
def fill(row, t, stage, xi_d, xi_d_dot, xi, pose, seen, u, wheels, stopped):
    """row[:, :19] but the robot column <- the frame's values; where a robot was not seen,
    its measured point, heading and error are NaN."""
    nan = math.nan
    for i in range(row.shape[0]):
        row[i, 0] = t
        row[i, 1] = stage
        row[i, 3], row[i, 4] = xi_d[i, 0], xi_d[i, 1]
        row[i, 5], row[i, 6] = xi_d_dot[i, 0], xi_d_dot[i, 1]
        if seen[i]:
            ex, ey = xi[i, 0] - xi_d[i, 0], xi[i, 1] - xi_d[i, 1]
            row[i, 7], row[i, 8], row[i, 9] = xi[i, 0], xi[i, 1], pose[i, 2]
            row[i, 10] = 1.0
            row[i, 11], row[i, 12], row[i, 13] = ex, ey, math.hypot(ex, ey)
        else:
            row[i, 7] = row[i, 8] = row[i, 9] = nan
            row[i, 10] = 0.0
            row[i, 11] = row[i, 12] = row[i, 13] = nan
        row[i, 14], row[i, 15] = u[i, 0], u[i, 1]
        row[i, 16], row[i, 17] = wheels[i, 0], wheels[i, 1]
        row[i, 18] = 1.0 if stopped[i] else 0.0
