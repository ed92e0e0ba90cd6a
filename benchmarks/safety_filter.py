"""Safety filter step time (control/safety.py) for n = 100 and 1,000 robots in a crowd.

The crowd: robots on a jittered grid 0.32 m apart (the pair distance D is 0.25 m), random
headings, every command pulling towards the centre at up to 0.3 m/s, so that most
neighbour pairs and many robots are constrained.
Baseline: the dense per-step QP: every robot and every pair in one problem, same solver
(OSQP, same settings), same inputs, measured in this run; the two answers are compared.
Targets: ≤ 2 ms at n = 100 and ≤ 20 ms at n = 1,000 (medians). With the default γ and with
γ = 4 (a smaller sensing radius: fewer pair rows).

    .venv/bin/python benchmarks/safety_filter.py
"""
from __future__ import annotations

import os
import statistics
import time

import numpy as np

from mitotiani.control.ddr import DdrGeometry
from mitotiani.config.safety import SafetyConfig
from mitotiani.control.safety import SafetyFilter

G = DdrGeometry.from_robot()
TARGETS_S = {100: 2e-3, 1000: 20e-3}


def crowd(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n]
    xy = (grid - (side - 1) / 2) * 0.32 + rng.uniform(-0.02, 0.02, (n, 2))
    pose = np.c_[xy, rng.uniform(-np.pi, np.pi, n)]
    point = pose[:, :2] + G.control_point_m * np.c_[np.cos(pose[:, 2]), np.sin(pose[:, 2])]
    u = -point / np.maximum(np.hypot(*point.T), 1e-9)[:, None] * rng.uniform(0.1, 0.3, (n, 1))
    return pose, point, u


def make(n: int, side_m: float, gamma: float) -> SafetyFilter:
    return SafetyFilter(0.06, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                        G.max_wheel_speed_rad_s, workspace=(side_m, side_m),
                        margin=SafetyConfig().margin_m, gamma=gamma)


def dense(f: SafetyFilter, pose, point, u):
    """Every robot and every pair in one QP."""
    n = len(u)
    pairs = np.column_stack(np.triu_indices(n, 1))
    d, h = f.pair_terms(point, pairs)
    lo, hi = f.wall_bounds(point)
    return f.solve(pose, u, np.arange(n), pairs, d, h, lo, hi)[0]


def timed(fn, reps: int) -> float:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t0)
    return statistics.median(out)


def main() -> None:
    print(f"load: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores")
    for gamma, n, reps, dense_reps in ((SafetyConfig().gamma_per_s, 100, 50, 10),
                                        (SafetyConfig().gamma_per_s, 1000, 10, 1),
                                        (4.0, 100, 50, 10), (4.0, 1000, 10, 1)):
        pose, point, u = crowd(n)
        f = make(n, 0.32 * np.sqrt(n) + 1.0, gamma)
        res = f(pose, point, u)
        ref = dense(f, pose, point, u)
        ours = timed(lambda: f(pose, point, u), reps)
        base = timed(lambda: dense(f, pose, point, u), dense_reps)
        print(f"γ = {gamma:g} (sensing radius {f.sensing_radius:.2f} m), n = {n:5d}: filter {ours * 1e3:7.2f} ms ({int(res.changed.sum())} robots "
              f"changed, {len(f.pairs(point))} candidate pairs); dense QP "
              f"{base * 1e3:8.1f} ms ({n * (n - 1) // 2} pairs): {base / ours:6.1f}x; "
              f"max |u - u_dense| {np.abs(res.u - ref).max():.1e} m/s; target "
              f"{TARGETS_S[n] * 1e3:g} ms: {'met' if ours <= TARGETS_S[n] else 'MISSED'}")


if __name__ == "__main__":
    main()
