"""The forward prediction of runner/latency.py as one compiled loop (numba, as the control
step's): the same operations, in the same order, on the same numbers as the numpy
expression it replaces (tests/runner/test_latency_kernel.py holds that one), so that a
frame's poses are bit for bit what they were; a call costs about a microsecond, where
numpy paid ~0.5 µs for each of some thirty calls on arrays of a few robots. Without numba
the same function runs interpreted (slowly, and still right)."""
from __future__ import annotations

import math

from mitotiani.compiled import compiled, wrap_angle


@compiled
def predict(stamp, now, pose, times, v, w, start, stop, out):
    """out (n, 3) <- poses (n, 3) captured at `stamp` moved to `now` by the commands
    times[start:stop] (in effect from each time on), v and w (rows (n,) by command).

    Cuts: the command times inside (stamp, now), from the newest back to the first at or
    before stamp; on each part the command in effect is the latest at or before its start
    (none: standing still). Per part: mid = θ + (ω/2) dt, x += (v dt) cos(mid),
    y += (v dt) sin(mid), θ = θ + ω dt; then θ is wrapped."""
    n = pose.shape[0]
    first = stop
    while first > start and times[first - 1] > stamp:
        first -= 1
    for i in range(n):
        out[i, 0], out[i, 1], out[i, 2] = pose[i, 0], pose[i, 1], pose[i, 2]
    a = stamp
    k = first
    while True:
        while k < stop and not times[k] < now:     # cuts are the times before now
            k += 1
        b = times[k] if k < stop else now
        j = stop - 1                               # the command in effect at a
        while j >= start and not times[j] <= a:
            j -= 1
        dt = b - a
        for i in range(n):
            vi = v[j, i] if j >= start else 0.0
            wi = w[j, i] if j >= start else 0.0
            th = out[i, 2]
            mid = th + (0.5 * wi) * dt
            step = vi * dt
            out[i, 0] += step * math.cos(mid)
            out[i, 1] += step * math.sin(mid)
            out[i, 2] = th + wi * dt
        if k >= stop:
            break
        a = b
        k += 1
    for i in range(n):
        out[i, 2] = wrap_angle(out[i, 2])
