"""The whole plant period — motors, encoder edges, body kinematics — as one compiled loop.

Same model and numerics as the numpy implementation (motor.py, encoder.py, kinematics.py,
which stay the reference and the fallback when numba is missing), written as plain loops
and compiled by numba: for the paper's four robots a period costs a few microseconds
instead of a few dozen numpy calls. tests/sim/test_kernel.py checks the two agree.
"""
from __future__ import annotations

import math

import numpy as np

try:
    from numba import njit
except ImportError:          # pragma: no cover - numba is a dependency; numpy path otherwise
    njit = None

GRAY = (0, 1, 3, 2)


def _period(x, duty, battery_v, phi, gam, decay1, r_ohm, coulomb, k_over_r, k_steps,
            pose, travel_scale, noise, half_base_inv, scale, t0_us, h_us, phase,
            path, states):
    """Advance all wheels k_steps sub-steps in place (x (nw, 3), pose (n, 3)) with the
    signed duties (nw,) clipped to [-1, 1] times the battery voltage; fill
    path (K+1, n, 3) and states (K+1, nw, 3); return the edges as uint32 (m, 2) rows
    [t_us, wheel | ab << 8], sorted by robot then time, and the robot of each edge."""
    nw = x.shape[0]
    n = nw // 2
    # Motors: exact zero-order-hold sub-steps with stick-slip friction.
    for w in range(nw):
        i, om, q = x[w, 0], x[w, 1], x[w, 2]
        v = min(max(duty[w], -1.0), 1.0) * battery_v
        drive = v * k_over_r
        states[0, w, 0], states[0, w, 1], states[0, w, 2] = i, om, q
        for j in range(k_steps):
            if om > 0.0:
                d = 1.0
            elif om < 0.0:
                d = -1.0
            elif abs(drive) > coulomb:
                d = 1.0 if drive > 0.0 else -1.0
            else:
                d = 0.0
            if d == 0.0:           # held by static friction: only the current moves
                iss = v / r_ohm
                i = iss + (i - iss) * decay1
            else:
                tf = -coulomb * d
                ni = i * phi[0, 0] + om * phi[1, 0] + q * phi[2, 0] + v * gam[0, 0] + tf * gam[1, 0]
                no = i * phi[0, 1] + om * phi[1, 1] + q * phi[2, 1] + v * gam[0, 1] + tf * gam[1, 1]
                nq = i * phi[0, 2] + om * phi[1, 2] + q * phi[2, 2] + v * gam[0, 2] + tf * gam[1, 2]
                if no * d < 0.0:   # met zero speed: stops there
                    no = 0.0
                i, om, q = ni, no, nq
            states[j + 1, w, 0], states[j + 1, w, 1], states[j + 1, w, 2] = i, om, q
        x[w, 0], x[w, 1], x[w, 2] = i, om, q
    # Body: exact arcs per sub-step from the wheels' ground travel.
    for r in range(n):
        px, py, th = pose[r, 0], pose[r, 1], pose[r, 2]
        path[0, r, 0], path[0, r, 1], path[0, r, 2] = px, py, th
        for j in range(k_steps):
            dl = (states[j + 1, 2 * r, 2] - states[j, 2 * r, 2]) * travel_scale * noise[j, 2 * r]
            dr = (states[j + 1, 2 * r + 1, 2] - states[j, 2 * r + 1, 2]) * travel_scale * noise[j, 2 * r + 1]
            ds = 0.5 * (dl + dr)
            half = (dr - dl) * half_base_inv
            chord = ds if half == 0.0 else ds * math.sin(half) / half
            px += chord * math.cos(th + half)
            py += chord * math.sin(th + half)
            th += 2.0 * half
            path[j + 1, r, 0], path[j + 1, r, 1], path[j + 1, r, 2] = px, py, th
        pose[r, 0], pose[r, 1] = px, py
        pose[r, 2] = math.pi - ((math.pi - th) % (2.0 * math.pi))
    # Encoders: one edge per count boundary crossed, timed within its sub-step.
    total = 0
    for w in range(nw):
        for j in range(k_steps):
            total += abs(int(math.floor(states[j + 1, w, 2] * scale)) - int(math.floor(states[j, w, 2] * scale)))
    out = np.empty((total, 2), dtype=np.uint32)
    robot_of = np.empty(total, dtype=np.intp)
    tmp_t = np.empty(total)
    tmp_v = np.empty(total, dtype=np.uint32)
    m = 0
    for r in range(n):
        start = m
        split = m
        for side in range(2):
            w = 2 * r + side
            for j in range(k_steps):
                q0, q1 = states[j, w, 2], states[j + 1, w, 2]
                c0, c1 = int(math.floor(q0 * scale)), int(math.floor(q1 * scale))
                step = 1 if c1 > c0 else -1
                for c in range(c0, c1, step):
                    b = c + 1 if step > 0 else c          # boundary crossed
                    frac = (b / scale - q0) / (q1 - q0)
                    frac = min(max(frac, 0.0), 1.0)
                    tmp_t[m] = (j + frac) * h_us
                    new_count = (b if step > 0 else b - 1) - phase[w]
                    tmp_v[m] = side | (GRAY[new_count & 3] << 8)
                    m += 1
            if side == 0:
                split = m
        # Merge the robot's two wheels by time (each is already in time order).
        a, b, k = start, split, start
        while a < split or b < m:
            if b >= m or (a < split and tmp_t[a] <= tmp_t[b]):
                src = a
                a += 1
            else:
                src = b
                b += 1
            out[k, 0] = np.uint32((t0_us + int(tmp_t[src])) & 0xFFFFFFFF)
            out[k, 1] = tmp_v[src]
            robot_of[k] = r
            k += 1
    return out, robot_of


period = njit(cache=True, nogil=True)(_period) if njit is not None else None
