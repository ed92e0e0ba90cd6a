"""The safety filter's QP (control/safety.py): min ½‖x − target‖² subject to barrier rows
and the wheel rows, solved by OSQP 1.x set up through its extension, with an exact test of
OSQP's early infeasibility verdicts (docs/safety.md, "How it is solved" and "When the QP
is infeasible").

The problem's last 2k rows are the k robots' wheel rows: the rim speeds r = W x of each
robot's command, each in an interval (the wheel box). `jac` (k, 2, 2) is W⁻¹ per robot:
u_i = jac_i r_i, columns ∂u/∂r₊ and ∂u/∂r₋.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import osqp
import scipy.sparse as sp

from mitotiani.control.safety_kernel import components

# OSQP's infeasibility thresholds, loosest first: a verdict at one that its certificate
# does not prove sends the iterations on at the next; at the last (OSQP's default) its
# verdict is taken as it is, as the filter took it before the early ones.
_PRIM_INF = (1e-1, 1e-2, 1e-3, 1e-4)
# ADMM iterations a frame's QP may take on each of its stages (the strict rows, then each
# fallback), all its solves together: on a crowd pressed together the problems are
# degenerate or infeasible by a hair, where OSQP took up to 60,000 iterations (0.7 s at
# n = 100) to say either; 1,000 cut ordinary exact answers short (a crowd of 10 needed
# 1,470). Out of budget, a stage keeps its last answer within OSQP's
# tolerance, else its groups move on as for an unproven verdict (docs/safety.md, "The
# budget"). Counted in iterations, not time: a run's answers do not depend on the machine.
_BUDGET = 5000
# OSQP may change rho every _RHO_INTERVAL iterations (its default, named: see _cycled()).
_RHO_INTERVAL = 50
_SETTINGS = dict(verbose=False, eps_abs=1e-3, eps_rel=1e-3, polishing=True, max_iter=_BUDGET,
                 rho=1.0, check_termination=10, eps_prim_inf=_PRIM_INF[0],
                 adaptive_rho_interval=_RHO_INTERVAL)
# When polishing fails: on from the iterates at tighter tolerances, polishing again at
# each, down to 1e-7 (where the iterations alone are as exact as the filter needs).
_REFINE = (1e-4, 1e-5, 1e-6, 1e-7)
# Polishing is kept by OSQP whenever it beats the iterate, which on degenerate problems
# (more rows active than a robot has coordinates) can leave rows off by 3e-4: it counts
# as exact here only when no row is off by more than this.
_POLISHED = 1e-7
_SOLVED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_INFEASIBLE = osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE
_RESET = ("eps_abs", "eps_rel", "eps_prim_inf", "max_iter")     # what solving changes
# A solve with groups on their later bounds ("nothing worse": many rows active at once)
# takes fewer iterations at a larger rho (docs/safety.md, "When the QP is infeasible").
# The strict stage stays at 1: at 10 a jammed crowd's strict QPs took half the
# iterations, but OSQP's polish then met iterates with no row active and printed so on
# stdout, whatever `verbose` says (osqp/osqp#785, open).
_RHO_RELAXED = 10.0
_CERT_TOL = 1e-9          # relative to the certificate's terms: far above rounding


def solve_qp(target: np.ndarray, A: sp.csc_matrix, bounds: list[tuple[np.ndarray, np.ndarray]],
             x0: np.ndarray, jac: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min ½‖x − target‖² s.t. lower ≤ A x ≤ upper, group by group: the robots linked by
    rows (groups()) are separate problems, and each gets the first (lower, upper) of
    `bounds` that admits any x for it. Returns x and, per robot, the index of its group's
    bounds (len(bounds): none admits any x; x is then x0 there, for the caller to brake).
    Warm-started at x0 (the executed nominal command: mostly feasible, and the solution
    where no row binds).
    The set of rows changes from frame to frame with the neighbours, so each frame sets
    OSQP up anew (its update needs a fixed sparsity pattern); every later solve reuses
    that setup and its factorisation, only bounds change: a group moved on to its next
    bounds gets them, the others keep theirs (a group with none left has its barrier rows
    lifted, so it constrains nothing). Loose tolerances, then polishing: OSQP guesses the
    active set and solves its KKT system exactly, so the answer is exact once the guess
    is right; when polishing fails, the iterations go on at tighter tolerances.
    OSQP is let call a problem infeasible early (eps_prim_inf 0.1, not its default 1e-4)
    and that verdict is kept only where its certificate proves it (infeasible()), for
    the groups it proves it for; otherwise the iterations go on from where they are at a
    tighter threshold, down to OSQP's own, whose verdict moves every group on."""
    k = len(target) // 2
    group, row_group, stage = np.zeros(k, int), None, np.zeros(1, int)
    lower, upper = bounds[0]
    solver = _setup(_identity(len(target)), -target, A, lower, upper)
    while True:
        solver.warm_start(x=x0, y=np.zeros(len(lower)))
        res = solver.solve(raise_error=False)
        left = _BUDGET - res.info.iter
        if res.info.status_val == _INFEASIBLE and row_group is None:
            group, row_group, stage = _split(A)
        for tighter in _PRIM_INF[1:]:
            if left <= 0 or res.info.status_val != _INFEASIBLE or infeasible_groups(
                    A, lower, upper, res.prim_inf_cert, jac, group, row_group).any():
                break
            solver.update_settings(eps_prim_inf=tighter, max_iter=left)
            res = solver.solve(raise_error=False)   # on from its iterates
            left -= res.info.iter
        answer = res
        for eps in _REFINE:
            if left <= 0 or res.info.status_val not in _SOLVED or _exact(res):
                break
            # (at OSQP's own infeasibility threshold: there the early one is unchecked)
            solver.update_settings(eps_abs=eps, eps_rel=eps, eps_prim_inf=_PRIM_INF[-1],
                                   max_iter=left)
            solver.warm_start(x=res.x, y=res.y)
            res = solver.solve(raise_error=False)
            left -= res.info.iter
            if res.info.status_val in _SOLVED:
                answer = res        # out of budget before the next: this one stands
        if left <= 0 and answer.info.status_val in _SOLVED and answer.info.status_polish != 1 \
                and _cycled(res):
            answer = _on_fixed_rho(target, A, lower, upper, answer)
        if answer.info.status_val in _SOLVED:
            return answer.x, stage[group]
        if row_group is None:
            group, row_group, stage = _split(A)
        # The groups the certificate proves infeasible move on. Without such a proof
        # (OSQP's own verdict unproven, or its iteration limit) those whose rows the last
        # iterate misses by more than the solver's tolerance do: a group infeasible by
        # more misses them at any x, and the groups apart converge on their own. Failing
        # that, every group does, as the whole problem did before it was split.
        move = stage < 0
        if res.info.status_val == _INFEASIBLE:
            move = infeasible_groups(A, lower, upper, res.prim_inf_cert, jac, group, row_group)
        if not move.any() and res.x is not None and np.isfinite(res.x).all():
            ax = A @ res.x
            miss = np.zeros(len(stage))
            np.maximum.at(miss, row_group, np.maximum(ax - upper, lower - ax))
            move = (miss > _SETTINGS["eps_abs"]) & (stage < len(bounds))
        robotless = np.ones(len(stage), bool)
        robotless[group] = False        # rows without entries: they bind every group
        if not move.any() or (move & robotless).any():
            move = stage < len(bounds)
        stage[move] += 1
        if (stage[group] >= len(bounds)).all():
            return x0, np.minimum(stage[group], len(bounds))
        lower, upper = _bounds(bounds, np.minimum(stage[row_group], len(bounds)),
                               A.shape[0] - A.shape[1])
        inf = solver.constant("OSQP_INFTY")
        solver._solver.update_data_vec(q=None, l=np.maximum(lower, -inf),
                                       u=np.minimum(upper, inf))
        solver.update_settings(**{key: _SETTINGS[key] for key in _RESET},
                               rho=_RHO_RELAXED)


def _cycled(res) -> bool:
    """Whether OSQP's adaptive rho changed at most of its chances in this solve: on some
    problems it flips between two values at every update and the iterations never
    converge (osqp/osqp#151, open), where on the problems it suits it changes a few times
    at most (0-4 in thousands of iterations on a jammed crowd)."""
    return 2 * res.info.rho_updates * _RHO_INTERVAL > res.info.iter


def _on_fixed_rho(target, A: sp.csc_matrix, lower, upper, start):
    """A stage whose budget went on a cycling rho (_cycled), solved once more from where
    it ended with rho fixed, to the refinement's last tolerance, on a budget of its own.
    A new setup, since OSQP fixes adaptive rho at setup (update_settings takes the setting
    and the solver ignores it). Its answer is taken only if polished exactly; else the
    stage keeps `start`, as before."""
    solver = _setup(_identity(len(target)), -target, A, lower, upper, adaptive_rho=False,
                    eps_abs=_REFINE[-1], eps_rel=_REFINE[-1], eps_prim_inf=_PRIM_INF[-1])
    solver.warm_start(x=start.x, y=start.y)
    res = solver.solve(raise_error=False)
    return res if res.info.status_val in _SOLVED and _exact(res) else start


def _exact(res) -> bool:
    """Whether a solve's answer is exact: polished, and no row off by more than _POLISHED."""
    return res.info.status_polish == 1 and res.info.prim_res <= _POLISHED


def groups(A: sp.csc_matrix) -> tuple[np.ndarray, np.ndarray]:
    """The robots (pairs of columns) that A's rows link, as connected components: each
    robot's group and each row's. The objective is a sum over robots, so the QP is one
    separate problem per group."""
    m, k = A.shape[0], A.shape[1] // 2
    # A robot × row graph: an edge for each entry (the rows' nodes after the robots').
    robot = np.repeat(np.arange(A.shape[1]) // 2, np.diff(A.indptr))
    label = np.empty(k + m, np.int64)
    components(k + m, robot, k + A.indices.astype(np.int64), label)
    return label[:k], label[k:]


def _split(A: sp.csc_matrix) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """groups(A), and every group's stage at 0 (robotless rows are groups of their own)."""
    group, row_group = groups(A)
    return group, row_group, np.zeros(max(group.max(), row_group.max()) + 1, int)


def _bounds(bounds, row_stage: np.ndarray, mb: int) -> tuple[np.ndarray, np.ndarray]:
    """Each row's bounds at its group's stage; past the last, the barrier rows lifted and
    the wheel rows (the last rows) those of the first stage."""
    rows = np.arange(len(row_stage))
    lifted = (np.where(rows < mb, -np.inf, bounds[0][0]), np.where(rows < mb, np.inf, bounds[0][1]))
    lower = np.stack([lo for lo, _ in bounds] + [lifted[0]])[row_stage, rows]
    upper = np.stack([up for _, up in bounds] + [lifted[1]])[row_stage, rows]
    return lower, upper


def infeasible(A: sp.csc_matrix, lower: np.ndarray, upper: np.ndarray, y: np.ndarray,
               jac: np.ndarray) -> bool:
    """True if multipliers y on the barrier rows prove that no command in the wheel boxes
    meets them all (Farkas, with the wheel rows kept exact): every feasible x has
    yᵀA_B x ≤ β = Σ_{y>0} y·upper + Σ_{y<0} y·lower, so if the least value of
    cᵀx = (A_Bᵀy)ᵀx over the wheel boxes exceeds β, no x is feasible. x is linear in the
    rims (x_i = jac_i r_i) and each rim lies in an interval, so that least value is at the
    intervals' ends, term by term. Sound for any y (a y that proves nothing gives False):
    OSQP's δy certificate at a loose threshold, or a unit vector (one row alone)."""
    k = A.shape[1] // 2
    return bool(infeasible_groups(A, lower, upper, y, jac, np.zeros(k, int),
                                  np.zeros(A.shape[0], int))[0])


def infeasible_groups(A: sp.csc_matrix, lower: np.ndarray, upper: np.ndarray,
                      y: np.ndarray, jac: np.ndarray, group: np.ndarray,
                      row_group: np.ndarray) -> np.ndarray:
    """infeasible() for each group of robots (group (k,), row_group (m,): groups()) on
    its own: y restricted to a group's rows is a certificate for that group alone, and
    the whole test is the sum of the groups' (least − β), so a y that proves the whole
    problem infeasible proves at least one group infeasible, the ones it names."""
    k2 = A.shape[1]
    mb = A.shape[0] - k2                     # the barrier rows; the wheel rows follow
    n_groups = int(max(group.max(initial=0), row_group.max(initial=0))) + 1
    if y is None:
        return np.zeros(n_groups, bool)
    y = np.asarray(y, float)
    y = np.where(np.isfinite(y), y, 0.0)
    lo_b, up_b = lower[:mb], upper[:mb]
    y = np.where(np.isfinite(up_b), np.maximum(y[:mb], 0.0), 0.0) \
        + np.where(np.isfinite(lo_b), np.minimum(y[:mb], 0.0), 0.0)
    if not y.any():
        return np.zeros(n_groups, bool)
    bound = np.where(y > 0, up_b, 0.0) + np.where(y < 0, lo_b, 0.0)   # the rows' sides y takes
    # Aᵀy per robot on (u_x, u_y), from A's CSC arrays (y is 0 on the wheel rows)
    col = np.repeat(np.arange(k2), np.diff(A.indptr))
    c = np.bincount(col, A.data * np.concatenate([y, np.zeros(k2)])[A.indices],
                    k2).reshape(-1, 2)
    g = np.einsum("kij,ki->kj", jac, c).ravel()     # on the rims (r₊, r₋)
    w_lo, w_hi = lower[mb:], upper[mb:]
    rim_group = np.repeat(group, 2)
    per = lambda w, at: np.bincount(at, w, n_groups)    # noqa: E731
    margin = per(np.minimum(g * w_lo, g * w_hi), rim_group) - per(y * bound, row_group[:mb])
    scale = per(np.abs(y * bound), row_group[:mb]) \
        + per(np.abs(g) * np.maximum(np.abs(w_lo), np.abs(w_hi)), rim_group)
    return margin > _CERT_TOL * scale


@lru_cache(maxsize=8)
def _identity(n: int) -> sp.csc_matrix:
    return sp.identity(n, format="csc")


def _setup(P: sp.csc_matrix, q, A: sp.csc_matrix, lower, upper, **changed) -> osqp.OSQP:
    """OSQP set up for the problem. Its setup() first checks and copies P and A with scipy
    (P's lower triangle, a CSC copy, the dtypes), which took twice as long as OSQP's own
    setup at n = 100; both are already in OSQP's form here (CSC, sorted, float64, int32
    indices, P upper triangular), so they go to the extension directly, with the wrapper's
    own setup() where the extension is not the one this was written for. `changed`: settings
    other than _SETTINGS."""
    chosen = {**_SETTINGS, **changed}
    solver = osqp.OSQP(algebra="builtin")   # named: the default probes for CUDA each time
    ext = solver.ext
    try:
        settings = ext.OSQPSettings()
        ext.osqp_set_default_settings(settings)
        for key, value in chosen.items():
            setattr(settings, key, value)
        inf = ext.OSQP_INFTY
        solver.m, solver.n, solver.settings = A.shape[0], A.shape[1], settings
        solver._solver = ext.OSQPSolver(ext.CSC(P), q, ext.CSC(A), np.maximum(lower, -inf),
                                        np.minimum(upper, inf), A.shape[0], A.shape[1],
                                        settings)
    except (AttributeError, TypeError):
        solver = osqp.OSQP(algebra="builtin")
        solver.setup(P, q, A, lower, upper, **chosen)
    return solver
