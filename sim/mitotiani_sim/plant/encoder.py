"""Quadrature encoder: counts from the motor-shaft angle, and the A/B edge events that the
firmware backends consume (numpy structured array laid out as the C `mt_sil_edge`).

Convention (shared with the firmware): a positive shaft angle drives the robot forward and
increases the count; the A/B levels for count c are GRAY[c mod 4] with bit0 = A, bit1 = B,
i.e. 00 -> 01 -> 11 -> 10 when counting up (A leads B). Count 0 (A = B = 0) is the shaft
angle 0, the state at power-up.
"""
from __future__ import annotations

import numpy as np

# Matches `typedef struct { uint32_t t_us; uint8_t wheel; uint8_t ab; uint8_t pad[2]; } mt_sil_edge;`
EDGE_DTYPE = np.dtype([("t_us", "<u4"), ("wheel", "u1"), ("ab", "u1"), ("pad", "u1", (2,))])
assert EDGE_DTYPE.itemsize == 8

GRAY = np.array([0b00, 0b01, 0b11, 0b10], dtype=np.uint8)


def counts(shaft_angle: np.ndarray, counts_per_rev: int) -> np.ndarray:
    """Encoder count for each shaft angle [rad] (floor: a count changes exactly at an edge)."""
    return np.floor(np.asarray(shaft_angle) * (counts_per_rev / (2 * np.pi))).astype(np.int64)


def ab_levels(count: np.ndarray) -> np.ndarray:
    return GRAY[np.asarray(count) % 4]


def edges_between(angles: np.ndarray, t0_us: int, h_us: float, counts_per_rev: int,
                  wheels_per_robot: int = 2, phase: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Edge events from shaft angles sampled every h_us microseconds.

    angles: (K+1, n_wheels) shaft angles at t0_us + j*h_us (row 0 = start of the step).
    Wheel w belongs to robot w // wheels_per_robot and is wheel w % wheels_per_robot there.
    phase (n_wheels,) counts: the A/B levels are those of count - phase (a firmware reset
    starts its decoder at 00, see Plant.rezero_encoders).
    Returns (edges, robot_index): edges sorted by robot then time, each edge's time
    interpolated linearly within its sample interval; robot_index per edge."""
    scale = counts_per_rev / (2 * np.pi)
    nw = angles.shape[1]
    c = np.floor(angles * scale)                                 # counts (exact in float64)
    delta = c[1:] - c[:-1]                                       # (K, n_wheels)
    nz = np.flatnonzero(delta)                                   # sample intervals with edges
    if nz.size == 0:
        return np.zeros(0, dtype=EDGE_DTYPE), np.zeros(0, dtype=np.intp)
    d = delta.ravel()[nz]
    n_per = np.abs(d).astype(np.intp)
    total = int(n_per.sum())
    j, wheel = np.divmod(nz, nw)
    q0 = angles[:-1].ravel()[nz]
    sign = np.sign(d)
    # Per interval: first boundary crossed, direction, start angle, dq, sample index, wheel
    # (rows of one array, so that one np.repeat spreads them over the edges).
    per = np.empty((6, nz.size))
    np.add(c[:-1].ravel()[nz], sign > 0, out=per[0])
    per[1] = sign
    per[2] = q0
    np.subtract(angles[1:].ravel()[nz], q0, out=per[3])
    per[4] = j
    per[5] = wheel
    b0, s, q0, dq, j, wheel = np.repeat(per, n_per, axis=1)
    first = np.cumsum(n_per) - n_per
    rank = np.arange(total) - np.repeat(first, n_per)           # 0, 1, 2.. within an interval
    boundary = b0 + s * rank
    # dq != 0 where a boundary was crossed; rounding can put the boundary a hair outside.
    frac = boundary * (1.0 / scale)
    frac -= q0
    frac /= dq
    np.minimum(np.maximum(frac, 0.0, out=frac), 1.0, out=frac)
    t = (j + frac) * h_us
    wheel = wheel.astype(np.intp)
    robot = wheel // wheels_per_robot
    # Sort by robot, then time (t < span by construction).
    order = np.argsort(robot * (h_us * (len(angles) + 1)) + t, kind="stable")
    # The count after the edge is the boundary going up, one less going down.
    new_count = (boundary - (s < 0)).astype(np.int64)
    if phase is not None:
        new_count -= phase[wheel]
    edges = np.zeros(total, dtype=EDGE_DTYPE)
    edges["t_us"] = ((t[order] + t0_us).astype(np.int64) & 0xFFFFFFFF)
    edges["wheel"] = wheel[order] % wheels_per_robot
    edges["ab"] = GRAY[new_count[order] & 3]
    return edges, robot[order]
