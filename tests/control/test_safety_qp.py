"""The safety filter's QP plumbing (control/safety.py): the direct OSQP setup gives the
public setup's answer, and the per-frame radius leaves out only pairs that cannot bind."""
from __future__ import annotations

import copy

import numpy as np
import osqp
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from mitotiani.control import safety_qp
from mitotiani.control.ddr import DdrGeometry
from mitotiani.control.safety import SafetyFilter

G = DdrGeometry.from_robot()
SLEW = G.wheel_radius_m * 40.0 / 30.0


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 6), st.integers(1, 30), st.integers(0, 2**31 - 1))
def test_the_direct_setup_solves_what_the_public_one_solves(k: int, m: int, seed: int):
    """Random barrier rows over k robots whose wheel rows are their commands' two
    coordinates (jac = I): feasible or not, the filter's QP says what OSQP's public setup
    at tight tolerances says, and finds its answer."""
    n = 2 * k
    rng = np.random.default_rng(seed)
    A = sp.random(m, n, density=0.4, random_state=rng, format="csr").tocsc()
    A = sp.vstack([A, sp.identity(n)], format="csc")        # bounded: always a box
    lower = np.concatenate([np.full(m, -np.inf), -np.ones(n)])
    upper = np.concatenate([rng.uniform(-0.5, 1.0, m), np.ones(n)])
    target = rng.normal(0, 2, n)
    x, stage = safety_qp.solve_qp(target, A, [(lower, upper)], np.zeros(n),
                                  np.tile(np.eye(2), (k, 1, 1)))
    ok = not stage.any()
    ref = osqp.OSQP(algebra="builtin")
    ref.setup(sp.identity(n, format="csc"), -target, A, lower, upper, verbose=False,
              eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=200000)
    res = ref.solve(raise_error=False)
    assert ok == (res.info.status_val in safety_qp._SOLVED)
    if ok:
        assert np.allclose(x, res.x, atol=1e-5)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**31 - 1), st.floats(0.5, 8.0))
def test_no_pair_beyond_the_frame_radius_can_bind(seed: int, gamma: float):
    """Any wheel state, any commands the slew reaches: a pair at the frame's radius keeps
    its row (with its allowance)."""
    rng = np.random.default_rng(seed)
    f = SafetyFilter(0.06, np.full(2, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                     G.max_wheel_speed_rad_s, workspace=None, margin=0.05, gamma=gamma,
                     lead_s=0.073, slew_per_frame=SLEW, period_s=1 / 30)
    top = f.speed[:, None]
    pose = np.c_[rng.uniform(-1, 1, (2, 2)), rng.uniform(-np.pi, np.pi, 2)]
    # A reachable state: wheels anywhere, then a frame's slew from there.
    f.set_wheels(rng.uniform(-1, 1, (2, 2)) * top)
    f._last_rim = f.rim
    lo, hi = f.reach()
    f.set_wheels(rng.uniform(lo, hi))
    e = f.allowance(pose).bound
    r = f.frame_radius(pose, e, np.ones(2, bool))
    assert r <= f.sensing_radius
    angle = rng.uniform(-np.pi, np.pi)
    point = np.array([[0.0, 0.0], [np.cos(angle), np.sin(angle)]]) * r
    d, h = f.pair_terms(point, np.array([[0, 1]]))
    lo, hi = f.reach()
    for _ in range(20):
        pick = rng.integers(0, 2, (2, 2)).astype(bool)       # a corner of each box
        u = f.point_velocity(pose, np.where(pick, hi, lo))
        row = -2 * d[0] @ (u[0] - u[1]) + 2 * np.linalg.norm(d[0]) * e.sum()
        assert row <= gamma * h[0] * (1 + 1e-9) + 1e-12


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 12), st.integers(0, 2**31 - 1), st.floats(1.0, 6.0),
       st.integers(0, 4), st.booleans())
def test_the_frame_radius_changes_no_answer(n: int, seed: int, gamma: float, frames: int,
                                            allowance: bool):
    """The filter answers as it does with every pair within the sensing radius in its rows
    and its groups (the frame radius switched off), after any history, in crowds whose
    groups do and do not split."""
    rng = np.random.default_rng(seed)
    f = SafetyFilter(0.06, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                     G.max_wheel_speed_rad_s, workspace=(6.0, 6.0), margin=0.05, gamma=gamma,
                     lead_s=0.073, slew_per_frame=SLEW, period_s=1 / 30 if allowance else 0.0)
    spacing, _ = f.start_clearance()
    pose = np.c_[np.arange(n)[:, None] * [spacing, 0.0] + rng.uniform(0, 0.4, (n, 2))
                 + [[-2.5, rng.uniform(-2, 2)]], rng.uniform(-np.pi, np.pi, n)]
    point = pose[:, :2] + G.control_point_m * np.c_[np.cos(pose[:, 2]), np.sin(pose[:, 2])]
    for _ in range(frames):
        f(pose, point, rng.normal(0, 0.2, (n, 2)))
    u_nom = rng.normal(0, 0.3, (n, 2))
    active = rng.random(n) < 0.9
    g = copy.deepcopy(f)
    g.frame_radius = lambda *_: g.sensing_radius
    ours, ref = f(pose, point, u_nom, active), g(pose, point, u_nom, active)
    assert np.array_equal(ours.changed, ref.changed) and ours.solved == ref.solved
    assert np.allclose(ours.u, ref.u, atol=1e-9)
    assert np.array_equal(ours.u[~ours.changed], u_nom[~ours.changed])


def test_a_jammed_crowd_keeps_each_stage_within_its_budget(monkeypatch):
    """A crowd pulled into its centre until it jams: its QPs turn degenerate (more rows
    active than a robot has coordinates), where OSQP took thousands of iterations to
    refine or to decide feasibility. Each stage of a frame's QP takes at most its budget,
    and what the filter answers still keeps the rows within OSQP's tolerance."""
    from mitotiani.control import safety
    from mitotiani.control.ddr import unicycle_from_point_velocity
    n, fps = 36, 30.0
    rng = np.random.default_rng(0)
    grid = np.stack(np.meshgrid(np.arange(6), np.arange(6)), -1).reshape(-1, 2)
    pose = np.c_[(grid - 2.5) * 0.38 + rng.uniform(-0.004, 0.004, (n, 2)),
                 rng.uniform(-np.pi, np.pi, n)]
    speed = rng.uniform(0.1, 0.3, (n, 1))
    f = SafetyFilter(0.06, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                     G.max_wheel_speed_rad_s, workspace=(4.0, 4.0), margin=0.05, gamma=2.0,
                     lead_s=0.04 + 1 / fps, slew_per_frame=SLEW, period_s=1 / fps)
    iterations, calls = [], []
    solve = osqp.OSQP.solve

    def counted(self, *a, **kw):
        res = solve(self, *a, **kw)
        iterations.append(res.info.iter)
        return res

    def qp(target, A, bounds, x0, jac):
        iterations.clear()
        x, stage = safety_qp.solve_qp(target, A, bounds, x0, jac)
        calls.append((sum(iterations), int(stage.max()), A @ x, bounds[0]))
        return x, stage

    monkeypatch.setattr(osqp.OSQP, "solve", counted)
    monkeypatch.setattr(safety, "solve_qp", qp)
    for _ in range(120):
        point = pose[:, :2] + G.control_point_m * np.c_[np.cos(pose[:, 2]), np.sin(pose[:, 2])]
        f(pose, point, -point / np.maximum(np.hypot(*point.T), 1e-9)[:, None] * speed)
        v, w = unicycle_from_point_velocity(f.point_velocity(pose, f.rim), pose[:, 2],
                                            G.control_point_m)
        pose = pose + np.c_[v * np.cos(pose[:, 2]), v * np.sin(pose[:, 2]), w] / fps
    assert max(total for total, *_ in calls) >= safety_qp._BUDGET // 2   # it did jam
    for total, top, ax, (lower, upper) in calls:
        assert total <= safety_qp._BUDGET * (min(top, 1) + 1)       # strict, then fallback
        if top == 0:        # every group strict: its rows hold to OSQP's tolerance
            scale = np.maximum(np.abs(np.where(np.isfinite(upper), upper, 0.0)), 1.0)
            assert (ax <= upper + 2e-3 * scale).all() and (ax >= lower - 2e-3 * scale).all()
