"""The fused control step as one compiled loop (numba, as the simulator's plant): the
reference of a planar formation, u = ξ̇_D − α e − L e and the saturated DDR wheels, robot
by robot, for control/step.py. Called with ~20 arguments it costs about a microsecond
whatever the fleet, where numpy pays ~0.5 µs per call for each of some forty calls.
Without numba the same function runs interpreted (slowly, and still right)."""
from __future__ import annotations

import math

import numpy as np

try:
    from numba import njit
except ImportError:          # pragma: no cover - numba is a dependency
    def njit(**_options):
        return lambda f: f


@njit(cache=True, nogil=True)
def wheel_step(pose, offsets, diagonal, indptr, indices, weights, held, centre_x, centre_y,
               centre_dx, centre_dy, scale, scale_rate, angle, angle_rate, alpha, ell, radius,
               half_base, limit, out):
    """out (3, n) ← (ω_l, ω_r, k) for poses (n, 3). The reference of robot i is
    c + z o_i with velocity ċ + ż o_i, z = s e^{iθ}, ż = (ṡ + i s θ̇) e^{iθ} (complex
    numbers written as (re, im) pairs), or held[h] = (i, x, y) at rest; L is its
    diagonal and the CSR arrays (indptr, indices, weights) of its other entries."""
    n = pose.shape[0]
    turn_re, turn_im = math.cos(angle), math.sin(angle)
    z_re, z_im = scale * turn_re, scale * turn_im
    zd_re = scale_rate * turn_re - scale * angle_rate * turn_im
    zd_im = scale_rate * turn_im + scale * angle_rate * turn_re
    ex, ey, rdx, rdy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    cos, sin = np.empty(n), np.empty(n)
    for i in range(n):
        ox, oy = offsets[i, 0], offsets[i, 1]
        rx, ry = centre_x + z_re * ox - z_im * oy, centre_y + z_re * oy + z_im * ox
        rdx[i], rdy[i] = centre_dx + zd_re * ox - zd_im * oy, centre_dy + zd_re * oy + zd_im * ox
        for h in range(held.shape[0]):         # perturbations in force, the last one wins
            if int(held[h, 0]) == i:
                rx, ry, rdx[i], rdy[i] = held[h, 1], held[h, 2], 0.0, 0.0
        cos[i], sin[i] = math.cos(pose[i, 2]), math.sin(pose[i, 2])
        ex[i] = pose[i, 0] + ell * cos[i] - rx
        ey[i] = pose[i, 1] + ell * sin[i] - ry
    for i in range(n):
        gain = alpha + diagonal[i]
        ux, uy = rdx[i] - gain * ex[i], rdy[i] - gain * ey[i]
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            ux -= weights[p] * ex[j]
            uy -= weights[p] * ey[j]
        c, s = cos[i], sin[i]
        v = c * ux + s * uy                        # eq. 11 inverted: (v, ℓ ω)
        half = (c * uy - s * ux) / ell * half_base
        w_l, w_r = (v - half) / radius, (v + half) / radius
        peak = max(abs(w_l), abs(w_r))
        k = limit / peak if peak > limit else 1.0  # both wheels alike (ddr.saturate_wheels)
        out[0, i], out[1, i], out[2, i] = w_l * k, w_r * k, k
