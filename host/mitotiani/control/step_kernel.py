"""The per-frame control arithmetic as compiled loops (numba, as the simulator's plant),
robot by robot, for control/step.py: the control point ξ (eq. 11), the consensus command
u = ξ̇_D − α e − L e with membership weights (eq. 2–4) and the saturated DDR wheels
(eq. 10–12). ``step`` is the three in one call, the usual frame; the run loop calls the
halves when the membership or the safety filter must act between them. A call costs about
a microsecond whatever the fleet, where numpy pays ~0.5 µs for each of some forty calls.
Each argument costs a call ~0.1 µs, so arrays travel packed: the geometry as one (4, n)
array (ℓ, R, L/2, ω_max), the graph as one float and one int array (see ``command``).
Without numba the same functions run interpreted (slowly, and still right)."""
from __future__ import annotations

import math

import numpy as np

from mitotiani.compiled import compiled



@compiled
def control_point(pose, geometry, xi, heading):
    """xi (n, 2) ← P = (x + ℓ cos θ, y + ℓ sin θ) for poses (n, 3), ℓ = geometry[0];
    heading (n, 2) ← (cos θ, sin θ), which ``wheels`` needs again."""
    for i in range(pose.shape[0]):
        c, s = math.cos(pose[i, 2]), math.sin(pose[i, 2])
        heading[i, 0], heading[i, 1] = c, s
        xi[i, 0] = pose[i, 0] + geometry[0, i] * c
        xi[i, 1] = pose[i, 1] + geometry[0, i] * s


@compiled
def command(xi, xi_d, xi_d_dot, alpha, graph_f, graph_i, shown, u):
    """u (n, 2) ← ξ̇_D − α e − Σ_j a_ij (e_i − shown_j e_j), e = ξ − ξ_D: with L = D − A
    given as its diagonal and the CSR arrays of its other entries (−a_ij), row i is
    ξ̇_D,i − (α + L_ii) e_i − Σ_{j≠i} L_ij shown_j e_j (consensus.consensus_control).
    graph_f = (diagonal (n), weights), graph_i = (indptr (n + 1), indices)."""
    n = xi.shape[0]
    e = np.empty((n, 2))          # once per robot: each is read by all its neighbours
    for i in range(n):
        e[i, 0], e[i, 1] = xi[i, 0] - xi_d[i, 0], xi[i, 1] - xi_d[i, 1]
    for i in range(n):
        gain = alpha + graph_f[i]
        ux = xi_d_dot[i, 0] - gain * e[i, 0]
        uy = xi_d_dot[i, 1] - gain * e[i, 1]
        for p in range(graph_i[i], graph_i[i + 1]):
            j = graph_i[n + 1 + p]
            w = graph_f[n + p] * shown[j]
            ux -= w * e[j, 0]
            uy -= w * e[j, 1]
        u[i, 0], u[i, 1] = ux, uy


@compiled
def wheels(heading, u, geometry, out, scale):
    """out (n, 2) ← saturated (ω_l, ω_r), scale (n,) ← k ≤ 1, for robots heading
    (cos θ, sin θ) (n, 2) moving P with u (n, 2); geometry (4, n) = (ℓ, R, L/2, ω_max)
    per robot (ddr.DdrMapper.wheels)."""
    for i in range(u.shape[0]):
        ell, radius, half_base, limit = geometry[0, i], geometry[1, i], geometry[2, i], \
            geometry[3, i]
        c, s = heading[i, 0], heading[i, 1]
        v = c * u[i, 0] + s * u[i, 1]                 # eq. 11 inverted: (v, ℓ ω)
        half = (c * u[i, 1] - s * u[i, 0]) / ell * half_base
        w_l, w_r = (v - half) / radius, (v + half) / radius
        peak = max(abs(w_l), abs(w_r))
        k = limit / peak if peak > limit else 1.0     # both wheels alike (saturate_wheels)
        out[i, 0], out[i, 1], scale[i] = w_l * k, w_r * k, k


@compiled
def step(pose, xi_d, xi_d_dot, alpha, graph_f, graph_i, shown, geometry, out, scale):
    """control_point, command and wheels in one call: out (3, n, 2) ← (ξ, u, wheels),
    scale (n,) ← k."""
    heading = np.empty((pose.shape[0], 2))
    control_point(pose, geometry, out[0], heading)
    command(out[0], xi_d, xi_d_dot, alpha, graph_f, graph_i, shown, out[1])
    wheels(heading, out[1], geometry, out[2], scale)
