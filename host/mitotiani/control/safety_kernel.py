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
