"""The safety filter's QP when the barriers ask for more than the wheels reach
(control/safety_qp.py, docs/safety.md "When the QP is infeasible"): an infeasibility certificate is
only ever believed when it proves infeasibility, and the filter answers what an exact
solver of the same two problems (the strict one, then "nothing worse") answers."""
from __future__ import annotations

import copy

import numpy as np
import osqp
import scipy.sparse as sp
from hypothesis import assume, given, settings, strategies as st
from scipy.optimize import linprog

from mitotiani.control import safety, safety_qp
from mitotiani.control.ddr import DdrGeometry, unicycle_from_point_velocity
from mitotiani.control.safety import SafetyFilter

G = DdrGeometry.from_robot()
FPS = 30.0
SLEW = G.wheel_radius_m * 40.0 / FPS


def feasible(A: sp.csc_matrix, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether any x has lower ≤ A x ≤ upper, by HiGHS (an LP with no cost)."""
    fu, fl = np.isfinite(upper), np.isfinite(lower)
    A = A.tocsr()
    res = linprog(np.zeros(A.shape[1]), A_ub=sp.vstack([A[fu], -A[fl]]),
                  b_ub=np.concatenate([upper[fu], -lower[fl]]), bounds=(None, None),
                  method="highs")
    assert res.status in (0, 2), res.message
    return res.status == 0


def random_problem(rng, k: int, m: int):
    """m random barrier rows on k robots' commands, then each robot's two wheel rows
    (rims = W x, W a random invertible 2×2) in random intervals: the filter's layout."""
    W = rng.normal(0, 1, (k, 2, 2)) + 2.0 * np.eye(2)
    rows = sp.random(m, 2 * k, density=0.5, random_state=rng, format="csr")
    A = sp.vstack([rows, sp.block_diag(list(W))], format="csc")
    lo = rng.uniform(-1.0, 0.5, 2 * k)
    hi = lo + rng.uniform(0.0, 1.0, 2 * k)
    lower = np.concatenate([np.where(rng.random(m) < 0.3, rng.uniform(-2, 1, m), -np.inf), lo])
    upper = np.concatenate([np.maximum(lower[:m], rng.uniform(-1.0, 1.5, m)), hi])
    return A, lower, upper, np.linalg.inv(W)


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 5), st.integers(1, 12), st.integers(0, 2**31 - 1), st.booleans())
def test_a_certificate_is_believed_only_when_the_rows_are_infeasible(k, m, seed, osqps):
    """Any multipliers, OSQP's loose certificate or random ones: whenever infeasible() says
    so, HiGHS finds no x either."""
    rng = np.random.default_rng(seed)
    A, lower, upper, jac = random_problem(rng, k, m)
    if osqps:
        s = osqp.OSQP(algebra="builtin")
        s.setup(sp.identity(2 * k, format="csc"), rng.normal(0, 1, 2 * k), A, lower, upper,
                verbose=False, eps_prim_inf=1.0)
        res = s.solve(raise_error=False)
        y = res.prim_inf_cert if res.prim_inf_cert is not None else np.zeros(len(lower))
        y = np.nan_to_num(np.asarray(y, float))
    else:
        y = rng.normal(0, 1, len(lower)) * (rng.random(len(lower)) < 0.5)
    if safety_qp.infeasible(A, lower, upper, y, jac):
        assert not feasible(A, lower, upper)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 5), st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_the_qp_is_feasible_exactly_when_highs_says_so(k, m, seed):
    """solve_qp's verdict (early ones included) is the LP's; its answer keeps the rows."""
    rng = np.random.default_rng(seed)
    A, lower, upper, jac = random_problem(rng, k, m)
    x, ok = safety_qp.solve_qp(rng.normal(0, 1, 2 * k), A, [(lower, upper)],
                               np.zeros(2 * k), jac)
    assert ok == feasible(A, lower, upper)
    if ok:
        ax = A @ x
        assert (ax <= upper + 1e-5).all() and (ax >= lower - 1e-5).all()


MARGIN = 1e-3      # OSQP's tolerance: a problem infeasible by less is neither here nor there
TOL = 1e-6


def exact_qp(target, A, bounds, x0, jac, seen: dict):
    """The filter's two problems in its order: the first that HiGHS finds feasible,
    solved by OSQP's public setup at tight tolerances from scratch (no early verdicts, no
    reuse of the setup); notes it in `seen`, and a problem it passes over that HiGHS
    finds feasible once its rows are loosened by MARGIN."""
    for lower, upper in bounds:
        if not feasible(A, lower, upper):
            seen["marginal"] |= feasible(A, lower - MARGIN, upper + MARGIN)
            continue
        s = osqp.OSQP(algebra="builtin")
        s.setup(sp.identity(len(target), format="csc"), -target, A, lower, upper,
                verbose=False, eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=200000)
        x = s.solve(raise_error=False).x
        seen["problem"] = (target, A, lower, upper, x)
        return x, True
    return x0, False


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 16), st.integers(0, 2**31 - 1), st.integers(0, 12),
       st.floats(1.0, 4.0))
def test_the_filter_answers_what_an_exact_solver_answers(n, seed, frames, gamma):
    """A crowd pulled to its centre, as the benchmark's, with the turn allowance (its
    strict QPs are often infeasible): after some frames, the filter's answer and verdict
    are those of the exact solver on the same frame, feasible or not (unless a problem
    is infeasible by less than OSQP's tolerance: then either verdict is right)."""
    rng = np.random.default_rng(seed)
    side = int(np.ceil(np.sqrt(n)))
    grid = np.stack(np.meshgrid(np.arange(side), np.arange(side)), -1).reshape(-1, 2)[:n]
    pose = np.c_[(grid - (side - 1) / 2) * 0.38 + rng.uniform(-0.004, 0.004, (n, 2)),
                 rng.uniform(-np.pi, np.pi, n)]
    speed = rng.uniform(0.1, 0.3, (n, 1))
    f = SafetyFilter(0.06, np.full(n, G.control_point_m), G.wheel_radius_m, G.wheel_base_m,
                     G.max_wheel_speed_rad_s, workspace=(4.0, 4.0), margin=0.05, gamma=gamma,
                     lead_s=0.04 + 1 / FPS, slew_per_frame=SLEW, period_s=1 / FPS)

    def points(p):
        return p[:, :2] + G.control_point_m * np.c_[np.cos(p[:, 2]), np.sin(p[:, 2])]

    def command(p):
        pt = points(p)
        return -pt / np.maximum(np.hypot(*pt.T), 1e-9)[:, None] * speed

    for _ in range(frames):
        f(pose, points(pose), command(pose))
        v, w = unicycle_from_point_velocity(f.point_velocity(pose, f.rim), pose[:, 2],
                                            G.control_point_m)
        pose = pose + np.c_[v * np.cos(pose[:, 2]), v * np.sin(pose[:, 2]), w] / FPS
    g = copy.deepcopy(f)
    real, seen, mine = safety.solve_qp, {"marginal": False}, []

    def recorded(*a):
        mine.append(real(*a))
        return mine[-1]

    safety.solve_qp = recorded
    try:
        ours = f(pose, points(pose), command(pose))
        safety.solve_qp = lambda *a: exact_qp(*a, seen)
        ref = g(pose, points(pose), command(pose))
    finally:
        safety.solve_qp = real
    assume(not seen["marginal"])
    assert ours.solved == ref.solved
    if "problem" in seen:
        # On degenerate problems (more rows active than a robot has coordinates) two
        # solvers' answers can differ by up to their tolerance; what must hold is that ours
        # keeps the same rows and costs no more.
        target, A, lower, upper, x_ref = seen["problem"]
        x = mine[-1][0]
        ax = A @ x
        assert (ax <= upper + TOL).all() and (ax >= lower - TOL).all()
        assert ((x - target) ** 2).sum() <= ((x_ref - target) ** 2).sum() + TOL
