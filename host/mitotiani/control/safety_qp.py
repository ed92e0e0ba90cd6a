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

# OSQP's infeasibility thresholds, loosest first: a verdict at one that its certificate
# does not prove sends the iterations on at the next; at the last (OSQP's default) its
# verdict is taken as it is, as the filter took it before the early ones.
_PRIM_INF = (1e-1, 1e-2, 1e-3, 1e-4)
_SETTINGS = dict(verbose=False, eps_abs=1e-3, eps_rel=1e-3, polishing=True, max_iter=20000, rho=1.0,
                 check_termination=10, eps_prim_inf=_PRIM_INF[0])
# When polishing fails: on from the iterates at tighter tolerances, polishing again at
# each, down to 1e-7 (where the iterations alone are as exact as the filter needs).
_REFINE = (1e-4, 1e-5, 1e-6, 1e-7)
# Polishing is kept by OSQP whenever it beats the iterate, which on degenerate problems
# (more rows active than a robot has coordinates) can leave rows off by 3e-4: it counts
# as exact here only when no row is off by more than this.
_POLISHED = 1e-7
_SOLVED = (osqp.SolverStatus.OSQP_SOLVED, osqp.SolverStatus.OSQP_SOLVED_INACCURATE)
_INFEASIBLE = osqp.SolverStatus.OSQP_PRIMAL_INFEASIBLE
_RESET = ("eps_abs", "eps_rel", "eps_prim_inf")     # what solving changes
_CERT_TOL = 1e-9          # relative to the certificate's terms: far above rounding


def solve_qp(target: np.ndarray, A: sp.csc_matrix, bounds: list[tuple[np.ndarray, np.ndarray]],
             x0: np.ndarray, jac: np.ndarray) -> tuple[np.ndarray, bool]:
    """min ½‖x − target‖² s.t. lower ≤ A x ≤ upper for the first (lower, upper) of `bounds`
    that admits any x, warm-started at x0 (the executed nominal command: mostly feasible,
    and the solution where no row binds); (x, False) if none does.
    The set of rows changes from frame to frame with the neighbours, so each frame sets
    OSQP up anew (its update needs a fixed sparsity pattern); the bounds after the first
    reuse that setup and its factorisation. Loose tolerances, then polishing: OSQP
    guesses the active set and solves its KKT system exactly, so the answer is exact once
    the guess is right; when polishing fails, the iterations go on at tighter tolerances.
    OSQP is let call a problem infeasible early (eps_prim_inf 0.1, not its default 1e-4)
    and that verdict is kept only where its certificate proves it (infeasible());
    otherwise the iterations go on from where they are at a tighter threshold, down to
    OSQP's own."""
    solver = None
    for lower, upper in bounds:
        if solver is None:
            solver = _setup(_identity(len(target)), -target, A, lower, upper)
        else:
            inf = solver.constant("OSQP_INFTY")
            solver._solver.update_data_vec(q=None, l=np.maximum(lower, -inf),
                                           u=np.minimum(upper, inf))
            solver.update_settings(**{k: _SETTINGS[k] for k in _RESET})
        solver.warm_start(x=x0, y=np.zeros(len(lower)))
        res = solver.solve(raise_error=False)
        for tighter in _PRIM_INF[1:]:
            if res.info.status_val != _INFEASIBLE or infeasible(A, lower, upper,
                                                                res.prim_inf_cert, jac):
                break
            solver.update_settings(eps_prim_inf=tighter)
            res = solver.solve(raise_error=False)   # on from its iterates
        for eps in _REFINE:
            if res.info.status_val not in _SOLVED or (res.info.status_polish == 1
                                                      and res.info.prim_res <= _POLISHED):
                break
            # (at OSQP's own infeasibility threshold: there the early one is unchecked)
            solver.update_settings(eps_abs=eps, eps_rel=eps, eps_prim_inf=_PRIM_INF[-1])
            solver.warm_start(x=res.x, y=res.y)
            res = solver.solve(raise_error=False)
        if res.info.status_val in _SOLVED:
            return res.x, True
    return x0, False


def infeasible(A: sp.csc_matrix, lower: np.ndarray, upper: np.ndarray, y: np.ndarray,
               jac: np.ndarray) -> bool:
    """True if multipliers y on the barrier rows prove that no command in the wheel boxes
    meets them all (Farkas, with the wheel rows kept exact): every feasible x has
    yᵀA_B x ≤ β = Σ_{y>0} y·upper + Σ_{y<0} y·lower, so if the least value of
    cᵀx = (A_Bᵀy)ᵀx over the wheel boxes exceeds β, no x is feasible. x is linear in the
    rims (x_i = jac_i r_i) and each rim lies in an interval, so that least value is at the
    intervals' ends, term by term. Sound for any y (a y that proves nothing gives False):
    OSQP's δy certificate at a loose threshold, or a unit vector (one row alone)."""
    k2 = A.shape[1]
    mb = A.shape[0] - k2                     # the barrier rows; the wheel rows follow
    lo_b, up_b = lower[:mb], upper[:mb]
    y = np.where(np.isfinite(up_b), np.maximum(y[:mb], 0.0), 0.0) \
        + np.where(np.isfinite(lo_b), np.minimum(y[:mb], 0.0), 0.0)
    if not y.any():
        return False
    bound = np.where(y > 0, up_b, 0.0) + np.where(y < 0, lo_b, 0.0)   # the rows' sides y takes
    beta = y @ bound
    c = (A.T @ np.concatenate([y, np.zeros(k2)])).reshape(-1, 2)   # per robot, on (u_x, u_y)
    g = np.einsum("kij,ki->kj", jac, c).ravel()     # on the rims (r₊, r₋)
    w_lo, w_hi = lower[mb:], upper[mb:]
    least = np.minimum(g * w_lo, g * w_hi).sum()
    scale = np.abs(y) @ np.abs(bound) + np.abs(g) @ np.maximum(np.abs(w_lo), np.abs(w_hi))
    return bool(least - beta > _CERT_TOL * scale)


@lru_cache(maxsize=8)
def _identity(n: int) -> sp.csc_matrix:
    return sp.identity(n, format="csc")


def _setup(P: sp.csc_matrix, q, A: sp.csc_matrix, lower, upper) -> osqp.OSQP:
    """OSQP set up for the problem. Its setup() first checks and copies P and A with scipy
    (P's lower triangle, a CSC copy, the dtypes), which took twice as long as OSQP's own
    setup at n = 100; both are already in OSQP's form here (CSC, sorted, float64, int32
    indices, P upper triangular), so they go to the extension directly, with the wrapper's
    own setup() where the extension is not the one this was written for."""
    solver = osqp.OSQP(algebra="builtin")   # named: the default probes for CUDA each time
    ext = solver.ext
    try:
        settings = ext.OSQPSettings()
        ext.osqp_set_default_settings(settings)
        for key, value in _SETTINGS.items():
            setattr(settings, key, value)
        inf = ext.OSQP_INFTY
        solver.m, solver.n, solver.settings = A.shape[0], A.shape[1], settings
        solver._solver = ext.OSQPSolver(ext.CSC(P), q, ext.CSC(A), np.maximum(lower, -inf),
                                        np.minimum(upper, inf), A.shape[0], A.shape[1],
                                        settings)
    except (AttributeError, TypeError):
        solver = osqp.OSQP(algebra="builtin")
        solver.setup(P, q, A, lower, upper, **_SETTINGS)
    return solver
