"""Quadrature encoder: counts from the motor-shaft angle, and the A/B edge events that the
firmware backends consume (numpy structured array laid out as the C `mt_sil_edge`).

Convention (shared with the firmware): a positive shaft angle drives the robot forward and
increases the count; the A/B levels for count c are GRAY[c mod 4] with bit0 = A, bit1 = B,
i.e. 00 -> 01 -> 11 -> 10 when counting up (A leads B). Count 0 (A = B = 0) is the shaft
angle 0, the state at power-up.
"""
from __future__ import annotations

import numpy as np

from . import kernel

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
    """Edge events from shaft angles sampled every h_us microseconds (the plant's own edge
    loop, kernel.edges, for callers that have a shaft path of their own).

    angles: (K+1, n_wheels) shaft angles at t0_us + j*h_us (row 0 = start of the step).
    Wheel w belongs to robot w // wheels_per_robot and is wheel w % wheels_per_robot there.
    phase (n_wheels,) counts: the A/B levels are those of count - phase (a firmware reset
    starts its decoder at 00, see Plant.rezero_encoders).
    Returns (edges, robot_index): edges sorted by robot then time, each edge's time
    interpolated linearly within its sample interval; robot_index per edge."""
    angles = np.ascontiguousarray(angles, dtype=np.float64)
    if phase is None:
        phase = np.zeros(angles.shape[1], dtype=np.int64)
    starts = np.empty(angles.shape[1] // int(wheels_per_robot) + 1, dtype=np.intp)
    args = (angles, counts_per_rev / (2 * np.pi), int(t0_us), float(h_us),
            np.asarray(phase, dtype=np.int64), int(wheels_per_robot), starts)
    m = kernel.edges(*args, np.empty((0, 2), np.uint32), np.empty(0, np.intp))   # counts them
    rows, robot = np.empty((m, 2), np.uint32), np.empty(m, np.intp)
    kernel.edges(*args, rows, robot)
    return rows.view(EDGE_DTYPE).reshape(-1), robot
