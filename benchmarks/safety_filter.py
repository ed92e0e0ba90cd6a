"""Safety filter step time (control/safety.py) for n = 100 and 1,000 robots in a moving crowd.

The crowd: robots on a jittered grid 0.38 m apart (the pair distance D is 0.27 m: D + 2ℓ = 0.37 m, so every barrier holds at the
start, as in the runner's starts), random
headings, every command pulling towards the centre at 0.1-0.3 m/s, so that most neighbour
pairs and many robots are constrained. The filter is built as a run builds it (wheel slew
at 30 fps, 40 ms command latency), without and with the lag allowance (a run's default,
lag = true; its sensing radius is about twice as large), and the crowd moves frame after
frame with what it gets: each step starts from the last one's answer, as in a run. Timed
twice: over the first --frames frames, while the crowd closes in, and over --jammed
frames from frame JAM_FROM on, when it has jammed: every robot pressed against its
neighbours, the QPs degenerate (more rows active than a robot has coordinates), the hard
case for OSQP (docs/safety.md, "Speed").
Baseline: a Robotarium-style dense per-step QP: every robot and every pair in one problem,
set up anew each step through OSQP's own setup, same solver and settings (but OSQP's
default rho, the better one for it, and 20,000 iterations, not the filter's budget), no
refinement, same inputs and wheel state, measured
in this run on some of the same frames (every third at n = 100, the middle one at
n = 1,000, where one takes seconds), each of its problems stopped at BASE_LIMIT_S (then its
time is a lower bound, "≥"); the two answers are compared (objective, and every pair's
row at the filter's answer).
Targets: ≤ 2 ms at n = 100 and ≤ 20 ms at n = 1,000 on one core (medians over the frames),
with the default γ and with γ = 4 (a smaller sensing radius: fewer candidate pairs). Each
step is timed as wall time and as the process's CPU time: on a loaded machine the wall
time counts the time other processes held the core, the CPU time what the process spent
(all its threads: QPALM's binding, tried as the filter's solver, solves on a thread of
its own, which this thread's CPU time does not see).

    .venv/bin/python benchmarks/safety_filter.py [--frames 30] [--jammed 30]
        [--allowance both|on|off] [--sizes 100 1000]
"""
from __future__ import annotations

import argparse
import copy
import os
import statistics
import time

import numpy as np
import osqp
import scipy.sparse as sp

from mitotiani.control.ddr import DdrGeometry, unicycle_from_point_velocity
from mitotiani.config.safety import SafetyConfig
from mitotiani.control import safety, safety_qp
from mitotiani.control.safety import SafetyFilter
from mitotiani.robot import load_robot

G = DdrGeometry.from_robot()
BODY = load_robot().geometry.body_radius_m
FPS = 30.0
TARGETS_S = {100: 2e-3, 1000: 20e-3}


def crowd(n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n]
    xy = (grid - (side - 1) / 2) * 0.38 + rng.uniform(-0.004, 0.004, (n, 2))
    return np.c_[xy, rng.uniform(-np.pi, np.pi, n)], rng.uniform(0.1, 0.3, (n, 1))


def points(pose):
    return pose[:, :2] + G.control_point_m * np.c_[np.cos(pose[:, 2]), np.sin(pose[:, 2])]


def make(n: int, side_m: float, gamma: float, allowance: bool = False) -> SafetyFilter:
    slew = G.wheel_radius_m * load_robot().limits.max_wheel_accel_rad_s2 / FPS
    return SafetyFilter(BODY, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                        G.max_wheel_speed_rad_s, workspace=(side_m, side_m),
                        margin=SafetyConfig().margin_m, gamma=gamma,
                        lead_s=SafetyConfig().command_latency_s + 1 / FPS, slew_per_frame=slew,
                        period_s=1 / FPS if allowance else 0.0)


# The filter's OSQP settings but OSQP's default rho (0.1): the dense QP at n = 100 took
# 20-21 ms at 0.1, 23-40 ms at the filter's 1 and 23-28 ms at 10, and the baseline gets
# the best; OSQP's own infeasibility threshold (the filter's early one is sound only with
# its certificate check); and 20,000 iterations, not the filter's budget.
BASE_SETTINGS = {k: v for k, v in safety_qp._SETTINGS.items()
                 if k not in ("rho", "eps_prim_inf", "max_iter")} | {"max_iter": 20000}
# Where the dense QP is slow (n = 1,000 with the allowance: 312 s of CPU for one frame's two
# problems, its strict one infeasible, which OSQP's default threshold takes thousands of
# iterations to say) each of its problems stops at this wall time: its time is then a lower
# bound, printed with "≥", and the ratio one too.
BASE_LIMIT_S = 10.0
LIMITED: list[bool] = []        # per dense QP of the case: stopped at BASE_LIMIT_S
JAM_FROM = 100                  # frames: the crowd has jammed by then (3.3 s at 30 fps)


def _qp_once(target, A, bounds, x0, jac=None):
    """OSQP at the baseline's settings, through OSQP's own setup, for each of the bounds
    until one is solved (the filter's fallback order), without the filter's refinement
    when polishing fails: refined, the dense QP of n = 1,000 ran for many minutes (to the
    baseline's advantage: it is timed at the loose tolerance)."""
    for stage, (lower, upper) in enumerate(bounds):
        solver = osqp.OSQP(algebra="builtin")
        solver.setup(sp.identity(len(target), format="csc"), -target, A, lower, upper,
                     time_limit=BASE_LIMIT_S, **BASE_SETTINGS)
        solver.warm_start(x=x0)
        res = solver.solve(raise_error=False)
        if res.info.status_val == osqp.SolverStatus.OSQP_TIME_LIMIT_REACHED:
            LIMITED.append(True)
        if res.info.status_val in safety_qp._SOLVED:
            return res.x, np.full(len(target) // 2, stage)
    return x0, np.full(len(target) // 2, len(bounds))


def dense(f: SafetyFilter, pose, point, u):
    """Every robot and every pair in one QP, on the filter's (predicted) points."""
    n = len(u)
    point = point + f.lead_s * f.point_velocity(pose, f.rim)
    pairs = np.column_stack(np.triu_indices(n, 1))
    rows = f.rows(pose, point, pairs)
    d, b = rows.d, rows.b
    lo, hi = f.wall_bounds(point)
    f._fixed = np.zeros(n, bool)
    qp, safety.solve_qp = safety.solve_qp, _qp_once
    try:
        return f.solve(pose, u, np.arange(n), pairs, d, b, lo, hi)[0]
    finally:
        safety.solve_qp = qp


def step(f: SafetyFilter, pose, speed):
    """One frame of the crowd: the filter's answer to commands pulling to the centre, timed
    (CPU of the process, wall), and the poses the modelled wheels take the robots to."""
    point = points(pose)
    u = -point / np.maximum(np.hypot(*point.T), 1e-9)[:, None] * speed
    state = (pose.copy(), point, u, f.rim.copy(), f._last_rim.copy())
    t0, c0 = time.perf_counter(), time.process_time()
    res = f(pose, point, u)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    v, w = unicycle_from_point_velocity(f.point_velocity(pose, f.rim), pose[:, 2],
                                        G.control_point_m)
    pose = pose + np.c_[v * np.cos(pose[:, 2]), v * np.sin(pose[:, 2]), w] / FPS
    return pose, state, res, cpu, wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--frames", type=int, default=30, help="frames of the crowd closing in")
    ap.add_argument("--jammed", type=int, default=30,
                    help=f"frames timed once the crowd has jammed (from frame {JAM_FROM} on)")
    ap.add_argument("--allowance", choices=("both", "on", "off"), default="both",
                    help="with the lag allowance (on: the filter as a run with the defaults "
                         "builds it; its sensing radius is larger), without it, or both")
    ap.add_argument("--sizes", type=int, nargs="+", default=sorted(TARGETS_S),
                    choices=sorted(TARGETS_S), help="crowd sizes to run")
    args = ap.parse_args()
    print(f"load: {os.getloadavg()[0]:.2f} (1 min), {os.cpu_count()} cores")
    modes = {"both": (False, True), "on": (True,), "off": (False,)}[args.allowance]
    cases = [(a, g, n) for a in modes for g in (SafetyConfig().gamma_per_s, 4.0)
             for n in args.sizes]
    for allowance, gamma, n in cases:
        pose, speed = crowd(n)
        f = make(n, 0.38 * np.sqrt(n) + 1.0, gamma, allowance)
        times, cpu, frames, changed = [], [], [], 0
        for _ in range(args.frames):
            pose, state, res, c, t = step(f, pose, speed)
            frames.append(state)
            times.append(t)
            cpu.append(c)
            changed += int(res.changed.sum())
        # The baseline on the middle frame (n = 1,000: one dense QP takes seconds) and on
        # more where it is quick; our answer on the same frame, from the same wheel state.
        picks = [len(frames) // 2] if n > 200 else list(range(0, len(frames), 3))
        base, base_cpu, err, worse = [], [], -np.inf, -np.inf
        LIMITED.clear()
        for k in picks:
            p, pt, u, rim, last = frames[k]
            g = copy.deepcopy(f)
            g.set_wheels(rim.copy())
            g._last_rim = last.copy()
            t0, c0 = time.perf_counter(), time.process_time()
            ref = dense(g, p, pt, u)
            base.append(time.perf_counter() - t0)
            base_cpu.append(time.process_time() - c0)
            g.set_wheels(rim.copy())
            g._last_rim = last.copy()
            # Both answers: the objective ‖u − u_nom‖² (OSQP stops at its tolerance, so
            # the two differ; lower is better) and the worst row over every pair.
            ours_u = g(p, pt, u).u
            g.set_wheels(rim.copy())
            g._last_rim = last.copy()
            if not LIMITED:     # a stopped dense QP has no answer to compare
                worse = max(worse, float(((ours_u - u) ** 2).sum() - ((ref - u) ** 2).sum()))
            point_ahead = pt + g.lead_s * g.point_velocity(p, rim)
            allp = np.column_stack(np.triu_indices(n, 1))
            rows = g.rows(p, point_ahead, allp)
            d = rows.d
            moved = g.executed(p, ours_u)
            row = -2 * np.einsum("ij,ij->i", d, moved[allp[:, 0]] - moved[allp[:, 1]])
            err = max(err, float((row - rows.b).max()))
        ours, theirs = statistics.median(cpu[1:]), statistics.median(base_cpu)
        at_least = "≥" if LIMITED else ""
        print(f"allowance {'on ' if allowance else 'off'}, γ = {gamma:g} (sensing radius {f.sensing_radius:.2f} m), n = {n:5d}: filter "
              f"{ours * 1e3:7.2f} ms CPU ({statistics.median(times[1:]) * 1e3:.2f} ms wall), "
              f"median over {len(times) - 1} frames ({changed / len(times):.0f} robots "
              f"changed per frame); dense QP {at_least}{theirs * 1e3:8.1f} ms CPU "
              f"({at_least}{statistics.median(base) * 1e3:.1f} ms wall) over {len(base)} "
              f"of the frames ({picks}; {n * (n - 1) // 2} pairs"
              f"{f', stopped at its {BASE_LIMIT_S:g} s limit' if LIMITED else ''}): "
              f"{at_least}{theirs / ours:6.1f}x; objective minus the dense "
              f"one {'n/a' if LIMITED else f'{worse:+.1e}'} (m/s)², worst row over all pairs "
              f"{err:+.1e}; target {TARGETS_S[n] * 1e3:g} ms: "
              f"{'met' if ours <= TARGETS_S[n] else 'MISSED'}", flush=True)
        # On until the crowd has jammed: robots pressed together on every side, its QPs
        # degenerate (more rows active than a robot has coordinates).
        jam, braking = [], 0
        for k in range(args.frames, JAM_FROM + args.jammed):
            pose, _, res, c, _ = step(f, pose, speed)
            if k >= JAM_FROM:
                jam.append(c * 1e3)
                braking += not res.solved
        if jam:
            print(f"    jammed, frames {JAM_FROM}-{JAM_FROM + len(jam) - 1}: filter "
                  f"{statistics.median(jam):7.2f} ms CPU median, p90 "
                  f"{np.percentile(jam, 90):.2f}, max {max(jam):.2f} ms; frames with a group "
                  f"braking {braking}; target {TARGETS_S[n] * 1e3:g} ms: "
                  f"{'met' if statistics.median(jam) <= TARGETS_S[n] * 1e3 else 'MISSED'}",
                  flush=True)
    print(f"load: {os.getloadavg()[0]:.2f} (1 min)")


if __name__ == "__main__":
    main()
