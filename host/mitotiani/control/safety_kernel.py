"""The safety filter's per-pair arithmetic and its grouping of robots as compiled loops
(mitotiani.compiled): one pass over a frame's candidate pairs where numpy made a dozen
passes and paid its per-call cost on each (about 1 ms a frame at n = 100; docs/safety.md,
"Speed"). control/safety.py calls them; what they compute is written out there."""
from __future__ import annotations

import math

import numpy as np

from mitotiani.compiled import compiled


@compiled
def pair_rows(point, jac, pairs, rho, margin, gamma, turn, lag, u_exec, lo, hi,
              d, h, b, bad, supp):
    """For each pair k = (i, j) of `pairs` (m, 2), into the (m, ...) outputs:
    d = P_i − P_j, h = ‖d‖² − D², D = ρ_i + ρ_j + margin;
    b = γh − the row's allowance: 2‖d‖(t_i + t_j) (turn (n,)) plus the most the wheels'
    lag boxes (lag (n, 2): each rim anywhere within −Δr of its model) raise the row;
    bad: the row −2dᵀ(u_i − u_j) at u_exec (n, 2) above b;
    supp: the row's largest value over the rim boxes [lo, hi] (n, 2) of both robots.
    jac (n, 2, 2): the rim Jacobians (SafetyFilter.rim_jacobian); the row is
    a_i·r_i − a_j·r_j with a = −2dᵀJ on each robot's rims."""
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        dx = point[i, 0] - point[j, 0]
        dy = point[i, 1] - point[j, 1]
        dist = rho[i] + rho[j] + margin
        hk = (dx * dx + dy * dy) - dist * dist
        give = 2.0 * math.hypot(dx, dy) * (turn[i] + turn[j])
        top = 0.0
        for w in range(2):
            ai = -2.0 * dx * jac[i, 0, w] + -2.0 * dy * jac[i, 1, w]
            aj = -2.0 * dx * jac[j, 0, w] + -2.0 * dy * jac[j, 1, w]
            give += max(-ai * lag[i, w], 0.0) + max(aj * lag[j, w], 0.0)
            top += max(ai * hi[i, w], ai * lo[i, w]) - min(aj * hi[j, w], aj * lo[j, w])
        d[k, 0], d[k, 1], h[k] = dx, dy, hk
        b[k] = gamma * hk - give
        row = -2.0 * (dx * (u_exec[i, 0] - u_exec[j, 0]) + dy * (u_exec[i, 1] - u_exec[j, 1]))
        bad[k] = row > b[k]
        supp[k] = top


@compiled
def components(n, a, b, label):
    """Connected components of the graph on nodes 0..n−1 with edges (a[k], b[k]), by
    union-find: label (n,) <- each node's component, numbered from 0 in the order of the
    components' first nodes. Returns the number of components."""
    parent = np.arange(n)
    for k in range(a.shape[0]):
        x, y = a[k], b[k]
        while parent[x] != x:           # find, halving the path on the way
            parent[x] = parent[parent[x]]
            x = parent[x]
        while parent[y] != y:
            parent[y] = parent[parent[y]]
            y = parent[y]
        if x != y:
            parent[max(x, y)] = min(x, y)   # the smaller root stays: first node first
    count = 0
    for x in range(n):
        root = x
        while parent[root] != root:
            root = parent[root]
        if root == x:
            label[x] = count
            count += 1
        else:
            label[x] = label[root]      # a root is its component's smallest node: seen
    return count


@compiled
def qp_matrix(ci, cj, d, wall, c, s, kap, indptr, indices, data):
    """The QP's constraint matrix in OSQP's CSC form (rows ascending within each column),
    into indptr (2k + 1,), indices and data (4m + w + 4k,): the m pair rows, −2dᵀ on
    robot i's columns ci, ci + 1 and +2dᵀ on j's cj, cj + 1; a row of 1 for each of the
    w wall-bound columns `wall`; then each robot's two wheel rows v ± κ·lat, with
    v = c u_x + s u_y and lat = −s u_x + c u_y (c, s: its heading's cos and sin)."""
    m, w, k2 = ci.shape[0], wall.shape[0], indptr.shape[0] - 1
    count = np.full(k2, 2)              # every column: its robot's two wheel rows
    for p in range(m):
        count[ci[p]] += 1
        count[ci[p] + 1] += 1
        count[cj[p]] += 1
        count[cj[p] + 1] += 1
    for q in range(w):
        count[wall[q]] += 1
    indptr[0] = 0
    for col in range(k2):
        indptr[col + 1] = indptr[col] + count[col]
    at = indptr[:-1].copy()             # the next free entry of each column

    def put(col, row, value):
        indices[at[col]] = row
        data[at[col]] = value
        at[col] += 1

    for p in range(m):                  # rows in order: ascending in every column
        put(ci[p], p, -2.0 * d[p, 0])
        put(ci[p] + 1, p, -2.0 * d[p, 1])
        put(cj[p], p, 2.0 * d[p, 0])
        put(cj[p] + 1, p, 2.0 * d[p, 1])
    for q in range(w):
        put(wall[q], m + q, 1.0)
    for r in range(k2 // 2):
        plus, minus = m + w + 2 * r, m + w + 2 * r + 1
        put(2 * r, plus, c[r] - kap[r] * s[r])
        put(2 * r + 1, plus, s[r] + kap[r] * c[r])
        put(2 * r, minus, c[r] + kap[r] * s[r])
        put(2 * r + 1, minus, s[r] - kap[r] * c[r])


# Per robot (SafetyFilter's methods of the same names are these loops): heading θ, κ = L/2ℓ,
# the command u = Ṗ of the control point, the rim speeds (r₊, r₋) = v ± κ·lat in the body
# frame (v = c u_x + s u_y, lat = −s u_x + c u_y), R ω_max = speed.

@compiled
def _rims(c, s, kap, ux, uy):
    """The rim speeds (r₊, r₋) that give P the velocity (ux, uy)."""
    v = c * ux + s * uy
    lat = kap * (-s * ux + c * uy)
    return v + lat, v - lat


@compiled
def _velocity(c, s, kap, plus, minus):
    """Ṗ for the rim speeds (plus, minus): _rims() inverted."""
    v = 0.5 * (plus + minus)
    lat = 0.5 * (plus - minus) / kap
    return c * v - s * lat, s * v + c * lat


@compiled
def _saturated(c, s, kap, speed, ux, uy):
    """(ux, uy) scaled by k ≤ 1 so that the faster wheel is within speed (the mapping's)."""
    v = c * ux + s * uy
    lat = -s * ux + c * uy
    peak = abs(v) + abs(kap * lat)                       # R × the faster wheel
    k = speed / max(peak, speed)
    return ux * k, uy * k


@compiled
def saturated(theta, kappa, speed, u, out):
    """out <- u as the mapping's wheel saturation leaves it."""
    for r in range(u.shape[0]):
        c, s = math.cos(theta[r]), math.sin(theta[r])
        out[r, 0], out[r, 1] = _saturated(c, s, kappa[r], speed[r], u[r, 0], u[r, 1])


@compiled
def rims(theta, kappa, u, out):
    """out <- the rim speeds (r₊, r₋) that give P the velocity u."""
    for r in range(u.shape[0]):
        c, s = math.cos(theta[r]), math.sin(theta[r])
        out[r, 0], out[r, 1] = _rims(c, s, kappa[r], u[r, 0], u[r, 1])


@compiled
def point_velocity(theta, kappa, rim, out):
    """out <- Ṗ for rim speeds: rims() inverted."""
    for r in range(rim.shape[0]):
        c, s = math.cos(theta[r]), math.sin(theta[r])
        out[r, 0], out[r, 1] = _velocity(c, s, kappa[r], rim[r, 0], rim[r, 1])


@compiled
def rim_jacobian(theta, kappa, out):
    """out (k, 2, 2) <- ∂Ṗ/∂(r₊, r₋): rows Ṗ_x, Ṗ_y, columns the two wheels."""
    for r in range(theta.shape[0]):
        c, s = math.cos(theta[r]), math.sin(theta[r])
        k = 0.5 / kappa[r]
        out[r, 0, 0], out[r, 0, 1] = 0.5 * c - s * k, 0.5 * c + s * k
        out[r, 1, 0], out[r, 1, 1] = 0.5 * s + c * k, 0.5 * s - c * k


@compiled
def executed(theta, kappa, speed, lo, hi, u, out):
    """out <- what u gets by the frame's end: saturated, then each rim clipped to [lo, hi]
    (what the slew reaches); exactly the saturated u where both rims are within."""
    for r in range(u.shape[0]):
        c, s = math.cos(theta[r]), math.sin(theta[r])
        ux, uy = _saturated(c, s, kappa[r], speed[r], u[r, 0], u[r, 1])
        plus, minus = _rims(c, s, kappa[r], ux, uy)
        if not (lo[r, 0] <= plus <= hi[r, 0] and lo[r, 1] <= minus <= hi[r, 1]):
            ux, uy = _velocity(c, s, kappa[r], min(max(plus, lo[r, 0]), hi[r, 0]),
                               min(max(minus, lo[r, 1]), hi[r, 1]))
        out[r, 0], out[r, 1] = ux, uy
