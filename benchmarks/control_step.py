"""Controller + DDR mapping step time (reference, consensus command, wheel speeds with
saturation) for n = 4 … 10,000 robots on a ring (sparse Laplacian above 100):
control.ControlStep (the formation's reference, by one compiled call since
Formation.compile, then the compiled loops of control/step_kernel.py in one call); the run
loop's step (runner/experiment.py `_control`: the stages' reference and gain, then the same
call); the compiled call alone (the reference given); and the reference alone, compiled
and by the signals' Python functions (Formation.python_reference, the path before).

Baselines, measured in this run: the same step written as a naive per-robot Python loop
(math module, adjacency lists) up to n = 100, and the vectorised numpy formulas
(ConsensusController.control, then DdrMapper.wheels); batches of all take turns and all
give the same wheel speeds (checked). Targets: the step and the run loop's step at n = 4
no slower than the loop; ≤ 2 ms at n = 10,000.

    .venv/bin/python benchmarks/control_step.py
"""
from __future__ import annotations

import math
import statistics
import time

import numpy as np

from mitotiani.control import (ConsensusController, ControlStep, DdrGeometry, DdrMapper,
                               paper_circle)
from mitotiani.control import topology
from mitotiani.control.stages import StagedReference
from mitotiani.control.formation import (PAPER_CENTRE_RADIUS_M, PAPER_CENTRE_RATE_RAD_S,
                                         PAPER_RADIUS_M, PAPER_ROTATION_RATE_RAD_S)

ALPHA = 0.25
TARGET_10K_S = 2e-3


def naive_step(neighbours: list[list[int]], geom: DdrGeometry, t: float, pose: list):
    """Eq. 2–4, 11, 12 and saturation, one robot at a time."""
    n, ell = len(pose), geom.control_point_m
    cx = PAPER_CENTRE_RADIUS_M * math.cos(PAPER_CENTRE_RATE_RAD_S * t)
    cy = PAPER_CENTRE_RADIUS_M * math.sin(PAPER_CENTRE_RATE_RAD_S * t)
    cx_dot = -PAPER_CENTRE_RADIUS_M * PAPER_CENTRE_RATE_RAD_S * math.sin(PAPER_CENTRE_RATE_RAD_S * t)
    cy_dot = PAPER_CENTRE_RADIUS_M * PAPER_CENTRE_RATE_RAD_S * math.cos(PAPER_CENTRE_RATE_RAD_S * t)
    err, ref_dot = [], []
    for i, (x, y, th) in enumerate(pose):
        ang = PAPER_ROTATION_RATE_RAD_S * t + 2 * math.pi * i / n
        rx, ry = cx + PAPER_RADIUS_M * math.cos(ang), cy + PAPER_RADIUS_M * math.sin(ang)
        ref_dot.append((cx_dot - PAPER_RADIUS_M * PAPER_ROTATION_RATE_RAD_S * math.sin(ang),
                        cy_dot + PAPER_RADIUS_M * PAPER_ROTATION_RATE_RAD_S * math.cos(ang)))
        err.append((x + ell * math.cos(th) - rx, y + ell * math.sin(th) - ry))
    left, right = [], []
    for i, (_, _, th) in enumerate(pose):
        ux = ref_dot[i][0] - ALPHA * err[i][0]
        uy = ref_dot[i][1] - ALPHA * err[i][1]
        for j in neighbours[i]:
            ux -= err[i][0] - err[j][0]
            uy -= err[i][1] - err[j][1]
        c, s = math.cos(th), math.sin(th)
        v, w = c * ux + s * uy, (c * uy - s * ux) / ell
        wl = (2 * v - w * geom.wheel_base_m) / (2 * geom.wheel_radius_m)
        wr = (2 * v + w * geom.wheel_base_m) / (2 * geom.wheel_radius_m)
        peak = max(abs(wl), abs(wr))
        if peak > geom.max_wheel_speed_rad_s:
            k = geom.max_wheel_speed_rad_s / peak
            wl, wr = wl * k, wr * k
        left.append(wl), right.append(wr)
    return left, right


def _calls_per_batch(fn, batch_s: float) -> int:
    fn()
    calls = 1
    while True:
        start = time.perf_counter()
        for _ in range(calls):
            fn()
        if time.perf_counter() - start > batch_s:
            return calls
        calls *= 2


def per_step_seconds(*fns, budget_s: float = 1.5, repeats: int = 15) -> list[float]:
    """Median over ``repeats`` batches of the mean time per call, one per function; the
    functions' batches take turns, so that other processes on a shared machine slow them
    alike and their ratio stays meaningful."""
    calls = [_calls_per_batch(fn, budget_s / repeats / len(fns)) for fn in fns]
    batches: list[list[float]] = [[] for _ in fns]
    for _ in range(repeats):
        for fn, k, out in zip(fns, calls, batches):
            start = time.perf_counter()
            for _ in range(k):
                fn()
            out.append((time.perf_counter() - start) / k)
    return [statistics.median(b) for b in batches]


def main() -> None:
    geom = DdrGeometry.from_robot()
    mapper = DdrMapper(geom)
    rng = np.random.default_rng(0)
    t = 7.3
    print("control step = formation reference + consensus command + DDR wheel mapping "
          "with saturation; ring topology")
    print(f"{'n':>7} {'laplacian':>9} {'step':>11} {'run loop':>11} {'compiled':>11} "
          f"{'reference':>11} {'py ref':>11} {'vectorised':>11} {'naive loop':>11} "
          f"{'loop/step':>10} {'loop/run':>9} {'vect/step':>10}")
    crossover = None
    for n in (4, 16, 64, 100, 1000, 10_000):
        ring = topology.ring(n)
        controller = ConsensusController(paper_circle(n), ring, ALPHA, sparse=n > 100)
        pose = np.column_stack([rng.uniform(-2, 2, (n, 2)), rng.uniform(-np.pi, np.pi, n)])
        step = ControlStep(controller, geom)       # compiles the formation's reference
        formation = controller.formation
        stages = StagedReference(controller, t - 2.0, "track", 1.0)   # t is in stage 2
        xi_d, xi_d_dot = controller.reference(t)

        def vectorised():
            return mapper.wheels(pose, controller.control(t, mapper.control_point(pose)))

        def run_loop():
            return step.run(pose, *stages.at(t))

        got, want = step(t, pose), vectorised()
        assert np.allclose(got.left, want.left, atol=1e-9) and \
            np.allclose(got.right, want.right, atol=1e-9)
        assert np.array_equal(run_loop()[2], np.column_stack([got.left, got.right]))
        assert all(np.array_equal(a, b) for a, b in zip(formation.reference(t),
                                                        formation.python_reference(t)))
        steps = [lambda: step(t, pose), run_loop, lambda: step.run(pose, xi_d, xi_d_dot, ALPHA),
                 lambda: formation.reference(t), lambda: formation.python_reference(t),
                 vectorised]
        if n <= 100:
            neighbours = [list(ring.adjacency.indices[ring.adjacency.indptr[i]:
                                                      ring.adjacency.indptr[i + 1]])
                          for i in range(n)]
            pose_list = pose.tolist()
            ref_l, ref_r = naive_step(neighbours, geom, t, pose_list)
            assert np.allclose(got.left, ref_l, atol=1e-9) and \
                np.allclose(got.right, ref_r, atol=1e-9)
            steps.append(lambda: naive_step(neighbours, geom, t, pose_list))
        times = per_step_seconds(*steps)
        f_s, r_s, c_s, ref_s, py_s, v_s = times[:6]
        if crossover is None and v_s < f_s:
            crossover = n
        loop = (f"{times[6] * 1e6:>8.1f} µs" if n <= 100 else f"{'—':>11}")
        loop_ratio = f"{times[6] / f_s:>9.2f}x" if n <= 100 else f"{'—':>10}"
        run_ratio = f"{times[6] / r_s:>8.2f}x" if n <= 100 else f"{'—':>9}"
        note = ""
        if n == 4:
            note = "   loop ≥ " + ", ".join(
                f"{name}: {'met' if times[6] >= x else 'NOT met'}"
                for name, x in (("step", f_s), ("run loop", r_s), ("compiled", c_s)))
        if n == 10_000:
            note = (f"   target ≤ {TARGET_10K_S * 1e3:g} ms: {f_s / TARGET_10K_S:.2f} of it "
                    f"({'met' if f_s <= TARGET_10K_S else 'NOT met'})")
        print(f"{n:>7} {'sparse' if n > 100 else 'dense':>9} {f_s * 1e6:>8.1f} µs "
              f"{r_s * 1e6:>8.1f} µs {c_s * 1e6:>8.1f} µs {ref_s * 1e6:>8.1f} µs "
              f"{py_s * 1e6:>8.1f} µs {v_s * 1e6:>8.1f} µs {loop} {loop_ratio} {run_ratio} "
              f"{v_s / f_s:>9.2f}x{note}")
    print("step = ControlStep(t, pose): compiled reference + compiled call; run loop = "
          "stages.at(t) then step.run; compiled = the call alone (reference given); "
          "reference / py ref = Formation.reference compiled / by the signals' Python "
          "functions; ratios = baseline time / step time (same run, same inputs, same "
          "results); "
          + ("the vectorised formulas were slower at every n" if crossover is None
             else f"the vectorised formulas are faster from n = {crossover} on"))


if __name__ == "__main__":
    main()
