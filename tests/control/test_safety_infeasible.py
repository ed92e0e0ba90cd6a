"""The safety filter's QP when the barriers ask for more than the wheels reach
(control/safety_qp.py, docs/safety.md "When the QP is infeasible"): an infeasibility certificate is
only ever believed when it proves infeasibility, and the filter answers what an exact
solver of the same two problems (the strict one, then "nothing worse") answers."""
from __future__ import annotations

import copy

import numpy as np
import osqp
import scipy.sparse as sp
from hypothesis import assume, example, given, reject, settings, strategies as st
from scipy.optimize import linprog, minimize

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
    for method in ("highs", "highs-ds", "highs-ipm"):     # on until one has a verdict
        res = linprog(np.zeros(A.shape[1]), A_ub=sp.vstack([A[fu], -A[fl]]),
                      b_ub=np.concatenate([upper[fu], -lower[fl]]), bounds=(None, None),
                      method=method)
        if res.status in (0, 2):
            return res.status == 0
    reject()        # HiGHS has no verdict on this one: neither has the test


def random_problem(rng, k: int, m: int):
    """m random barrier rows on k robots' commands, then each robot's two wheel rows
    (rims = W x, W a random invertible 2×2) in random intervals: the filter's layout.
    W is a rotation times singular values in [0.5, 2], conditioned as the filter's rim
    map is (a near-singular W asks for |x| in the hundreds, where OSQP's own
    infeasibility threshold misjudges feasible problems, here and before)."""
    angle = rng.uniform(-np.pi, np.pi, k)
    rot = np.stack([np.stack([np.cos(angle), -np.sin(angle)], -1),
                    np.stack([np.sin(angle), np.cos(angle)], -1)], 1)
    W = rot * rng.uniform(0.5, 2.0, (k, 1, 2))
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


def group_rows(row_group, group, g):
    """The rows of group g, and the rows without entries (they bind every group)."""
    return (row_group == g) | ~np.isin(row_group, group)


@settings(max_examples=100, deadline=None)
@given(st.integers(1, 5), st.integers(1, 12), st.integers(0, 2**31 - 1))
def test_the_qp_is_feasible_exactly_when_highs_says_so(k, m, seed):
    """solve_qp's verdict (early ones included) is the LP's, group by group; its answer
    keeps the rows of the groups it calls feasible."""
    rng = np.random.default_rng(seed)
    A, lower, upper, jac = random_problem(rng, k, m)
    x, stage = safety_qp.solve_qp(rng.normal(0, 1, 2 * k), A, [(lower, upper)],
                                  np.zeros(2 * k), jac)
    group, row_group = safety_qp.groups(A)
    ax = A @ x
    for g in np.unique(group):
        rows, cols = group_rows(row_group, group, g), np.repeat(group == g, 2)
        ok = feasible(A[rows][:, cols], lower[rows], upper[rows])
        assert (stage[group == g] == 0).all() == ok
        if ok:
            assert (ax[rows] <= upper[rows] + 1e-5).all()
            assert (ax[rows] >= lower[rows] - 1e-5).all()


MARGIN = 1e-3      # OSQP's tolerance: a problem infeasible by less is neither here nor there
TOL = 1e-6


def exact_qp(target, A, bounds, x0, jac, seen: dict):
    """The filter's problems group by group, each in the filter's order: the first that
    HiGHS finds feasible for the group, solved by OSQP's public setup at tight tolerances
    from scratch (no early verdicts, no reuse of the setup); x and the stage per robot,
    as solve_qp returns them. Notes in `seen` each group's problem, and a problem it
    passes over that HiGHS finds feasible once its rows are loosened by MARGIN. The
    groups are the connected components of A's rows over the robots."""
    group, row_group = safety_qp.groups(A)
    x, stage = np.asarray(x0, float).copy(), np.full(len(group), len(bounds))
    seen.setdefault("problems", [])
    for g in np.unique(group):
        rows, cols = group_rows(row_group, group, g), np.repeat(group == g, 2)
        sub = A[rows][:, cols].tocsc()
        for s, (lower, upper) in enumerate(bounds):
            lo, up = lower[rows], upper[rows]
            if not feasible(sub, lo, up):
                seen["marginal"] |= feasible(sub, lo - MARGIN, up + MARGIN)
                continue
            x[cols] = tight_qp(target[cols], sub, lo, up)
            stage[group == g] = s
            seen["problems"].append((rows, cols, lower, upper))
            break
    return x, stage


def tight_qp(target, A, lower, upper) -> np.ndarray:
    """min ‖x − target‖² s.t. lower ≤ A x ≤ upper (feasible), from scratch: OSQP's public
    setup at tight tolerances; where that stops short (degenerate problems can take it to
    its iteration limit with rows off by 1e-2), SLSQP, an active-set method, from it."""
    solver = osqp.OSQP(algebra="builtin")
    solver.setup(sp.identity(A.shape[1], format="csc"), -target, A, lower, upper,
                 verbose=False, eps_abs=1e-9, eps_rel=1e-9, polishing=True, max_iter=200000)
    res = solver.solve(raise_error=False)
    if res.info.status_val == osqp.SolverStatus.OSQP_SOLVED:
        return res.x
    A = A.toarray()
    fu, fl = np.isfinite(upper), np.isfinite(lower)
    rows = [{"type": "ineq", "fun": lambda x: upper[fu] - A[fu] @ x, "jac": lambda x: -A[fu]},
            {"type": "ineq", "fun": lambda x: A[fl] @ x - lower[fl], "jac": lambda x: A[fl]}]
    out = minimize(lambda x: ((x - target) ** 2).sum(), res.x, jac=lambda x: 2 * (x - target),
                   constraints=rows, method="SLSQP", options={"ftol": 1e-14, "maxiter": 1000})
    return out.x


def several_groups(rng, sizes: list[int], m: int):
    """Separate random problems (random_problem) as one: a block per group, the barrier
    rows first and the wheel rows last, as the filter lays them out; with a relaxed copy of
    the bounds (each barrier row's bounds widened to take 0, the filter's fallback)."""
    blocks = [random_problem(rng, k, m) for k in sizes]
    mb = [len(lo) - 2 * k for (_, lo, _, _), k in zip(blocks, sizes)]
    barrier = sp.block_diag([A[:b] for (A, *_), b in zip(blocks, mb)])
    wheel = sp.block_diag([A[b:] for (A, *_), b in zip(blocks, mb)])
    A = sp.vstack([barrier, wheel], format="csc")
    part = lambda i, f: np.concatenate([f(blk[i], b) for blk, b in zip(blocks, mb)])  # noqa: E731
    lower = np.concatenate([part(1, lambda v, b: v[:b]), part(1, lambda v, b: v[b:])])
    upper = np.concatenate([part(2, lambda v, b: v[:b]), part(2, lambda v, b: v[b:])])
    nb = sum(mb)
    relaxed = (np.where(np.arange(len(lower)) < nb, np.minimum(lower, 0.0), lower),
               np.where(np.arange(len(upper)) < nb, np.maximum(upper, 0.0), upper))
    return A, [(lower, upper), relaxed], np.concatenate([blk[3] for blk in blocks])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 4), min_size=1, max_size=5), st.integers(1, 8),
       st.integers(0, 2**31 - 1))
def test_each_group_gets_its_own_answer(sizes, m, seed):
    """Several separate problems in one QP: each group gets the stage (strict, "nothing
    worse", none) an exact solver gives it alone and, where it has one, that stage's
    answer (its rows kept, no higher cost), whatever the other groups get."""
    rng = np.random.default_rng(seed)
    A, bounds, jac = several_groups(rng, sizes, m)
    target = rng.normal(0, 1, A.shape[1])
    seen = {"marginal": False}
    x_ref, stage_ref = exact_qp(target, A, bounds, np.zeros(A.shape[1]), jac, seen)
    assume(not seen["marginal"])
    x, stage = safety_qp.solve_qp(target, A, bounds, np.zeros(A.shape[1]), jac)
    assert np.array_equal(stage, stage_ref)
    ax = A @ x
    for rows, cols, lower, upper in seen["problems"]:
        assert (ax[rows] <= upper[rows] + TOL).all() and (ax[rows] >= lower[rows] - TOL).all()
        # (1e-5: where polishing fails on a degenerate fallback the refinement stops at
        # 1e-7 unpolished, its cost then up to ~1e-6 above the exact one)
        assert ((x[cols] - target[cols]) ** 2).sum() \
            <= ((x_ref[cols] - target[cols]) ** 2).sum() + 10 * TOL


@settings(max_examples=40, deadline=None)
@given(st.integers(4, 16), st.integers(0, 2**31 - 1), st.integers(0, 12),
       st.floats(1.0, 4.0))
# OSQP's adaptive rho cycles on this one's strict QP (osqp/osqp#151): without the fixed-rho
# solve (safety_qp._on_fixed_rho) its answer cost 1.6e-4 (m/s)² more than the optimum.
@example(4, 1488, 0, 1.0)
def test_the_filter_answers_what_an_exact_solver_answers(n, seed, frames, gamma):
    """A crowd pulled to its centre, as the benchmark's, with the lag allowance (its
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

    def recorded(*a, **kw):
        mine.append(real(*a, **kw))
        return mine[-1]

    safety.solve_qp = recorded
    try:
        ours = f(pose, points(pose), command(pose))
        def reference(target, A, bounds, x0, jac):
            seen["problems"] = []
            x, stage = exact_qp(target, A, bounds, x0, jac, seen)
            seen.update(A=A, x=x, stage=stage, target=target)
            return x, stage

        safety.solve_qp = reference
        ref = g(pose, points(pose), command(pose))
    finally:
        safety.solve_qp = real
    assume(not seen["marginal"])
    assert ours.solved == ref.solved
    if mine:
        # On degenerate problems (more rows active than a robot has coordinates) two
        # solvers' answers can differ by up to their tolerance; what must hold is that each
        # group gets the exact solver's stage, and where it has an answer ours keeps the
        # same rows and costs no more.
        x, stage = mine[-1]
        A, x_ref = seen["A"], seen["x"]
        assert np.array_equal(stage, seen["stage"])
        ax = A @ x
        for rows, cols, lower, upper in seen["problems"]:
            assert (ax[rows] <= upper[rows] + TOL).all()
            assert (ax[rows] >= lower[rows] - TOL).all()
            assert ((x[cols] - seen["target"][cols]) ** 2).sum() \
                <= ((x_ref[cols] - seen["target"][cols]) ** 2).sum() + TOL
