"""The compiled fill of a frame's log row (runner/frame_kernel.py) writes, bit for bit, what
the numpy views of runner/experiment.py's _record wrote, for any frame: robots seen or not,
any points, speeds and commands (NaN and infinities included)."""
from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays
from bitwise import bits

from mitotiani.runner import frame_kernel

K = len(frame_kernel.COLUMNS)
C = {name: i for i, name in enumerate(frame_kernel.COLUMNS)}


def reference(row, t, stage, xi_d, xi_d_dot, xi, pose, seen, u, wheels, stopped):
    """_record's numpy version, on the kernel's columns."""
    if seen.all():
        e, theta, meas = xi - xi_d, pose[:, 2], xi
    else:
        e = np.where(seen[:, None], xi - xi_d, np.nan)
        meas = np.where(seen[:, None], xi, np.nan)
        theta = np.where(seen, pose[:, 2], np.nan)
    row[:, C["t"]] = t
    row[:, C["stage"]] = stage
    row[:, C["xd"]:C["yd"] + 1] = xi_d
    row[:, C["vxd"]:C["vyd"] + 1] = xi_d_dot
    row[:, C["x"]:C["y"] + 1] = meas
    row[:, C["theta"]] = theta
    row[:, C["seen"]] = seen
    row[:, C["ex"]:C["ey"] + 1] = e
    row[:, C["err"]] = np.hypot(e[:, 0], e[:, 1])
    row[:, C["ux"]:C["uy"] + 1] = u
    row[:, C["wl_cmd"]:C["wr_cmd"] + 1] = wheels
    row[:, C["stopped"]] = stopped


values = st.one_of(st.floats(-3.0, 3.0), st.floats(allow_nan=True, allow_infinity=True),
                   st.sampled_from([0.0, -0.0, 1e-300, 1e300, math.pi]))


@st.composite
def frames(draw):
    n = draw(st.integers(1, 8))
    pair = arrays(float, (n, 2), elements=values)
    flags = arrays(bool, n)
    return (draw(values), draw(st.sampled_from([0, 1])), draw(pair), draw(pair), draw(pair),
            draw(arrays(float, (n, 3), elements=values)), draw(flags), draw(pair), draw(pair),
            draw(flags))


@settings(max_examples=400, deadline=None)
@given(frames())
def test_the_compiled_row_is_the_numpy_one_bit_for_bit(frame):
    n = len(frame[2])
    expected, got = np.full((n, K + 3), 7.0), np.full((n, K + 3), 7.0)
    with np.errstate(invalid="ignore", over="ignore"):
        reference(expected, *frame)
    frame_kernel.fill(got, *frame)
    expected[:, C["robot"]] = got[:, C["robot"]]       # the log's to write
    assert bits(got) == bits(expected)
