"""Stability of the closed loop ė = ((−αI − L) ⊗ I_d) e (DESIGN eq. 9).

The spectrum of M ⊗ I_d is that of M, each eigenvalue repeated d times, so only
M = −αI − L is examined. For a Laplacian of non-negative weights, directed or not, every
Gershgorin row disc of −L lies in the closed left half-plane touching 0, so M is Hurwitz
for every α > 0; the check still tells the truth about any matrix it is given (a Laplacian
built elsewhere, signed weights) and reports the slowest decay rate.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from mitotiani.control.errors import ConfigError
from mitotiani.control.topology import Topology

EXACT_LIMIT = 500   # up to this many agents, use every eigenvalue


@dataclass(frozen=True)
class Stability:
    """Result of a passed check. ``abscissa`` is max Re λ(−αI − L) when ``exact``, else an
    upper bound (Gershgorin); every error mode decays at least as fast as exp(abscissa t)."""

    alpha: float
    abscissa: float
    method: str       # "eigenvalues", "gershgorin" or "arnoldi"
    exact: bool

    @property
    def decay_rate(self) -> float:
        return -self.abscissa


def check_alpha(alpha: Any, key: str = "controller.alpha") -> float:
    """The tracking gain α as a float; refuses anything but a finite number > 0."""
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float, np.floating, np.integer)):
        raise ConfigError(key, f"must be a number > 0 (tracking gain, 1/s), got {alpha!r}")
    try:
        value = float(alpha)
    except OverflowError:   # a Python int beyond float range
        value = math.inf
    if not math.isfinite(value):
        raise ConfigError(key, f"must be a finite number > 0, got {alpha!r}")
    if value <= 0:
        raise ConfigError(key, f"must be > 0: with α ≤ 0 the common error mode never decays "
                               f"(eigenvalue −α ≥ 0), got {alpha!r}")
    return value


def _gershgorin_bound(m: sp.csr_array) -> float:
    diag = m.diagonal()
    radius = np.asarray(abs(m).sum(axis=1)).ravel() - np.abs(diag)
    return float(np.max(diag.real + radius))


def check_stability(laplacian: Topology | np.ndarray | sp.sparray, alpha: Any, d: int = 2,
                    key: str = "topology", alpha_key: str = "controller.alpha") -> Stability:
    """Refuse α ≤ 0 (``alpha_key``) and a closed loop that is not Hurwitz (``key``).

    Up to ``EXACT_LIMIT`` agents every eigenvalue is computed; above it the Gershgorin bound
    is tried first (it always suffices for non-negative weights) and only if it cannot prove
    stability is the rightmost eigenvalue found with ARPACK.
    """
    alpha = check_alpha(alpha, alpha_key)
    if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or d < 1:
        raise ConfigError("formation.d", f"the dimension must be an integer ≥ 1, got {d!r}")
    lap = laplacian.laplacian(sparse=True) if isinstance(laplacian, Topology) else laplacian
    n = lap.shape[0]
    if lap.ndim != 2 or lap.shape != (n, n):
        raise ConfigError(key, f"the Laplacian must be square, got shape {lap.shape}")
    if n <= EXACT_LIMIT:
        dense = lap.toarray() if sp.issparse(lap) else np.asarray(lap, dtype=float)
        m = -alpha * np.eye(n) - dense
        eig = np.linalg.eigvalsh(m) if np.array_equal(m, m.T) else np.linalg.eigvals(m)
        worst = eig[np.argmax(eig.real)]
        result = Stability(alpha, float(worst.real), "eigenvalues", True)
    else:
        m = sp.csr_array(-alpha * sp.eye_array(n) - sp.csr_array(lap))
        bound = _gershgorin_bound(m)
        if bound < 0:
            return Stability(alpha, bound, "gershgorin", False)
        worst = spla.eigs(m, k=1, which="LR", return_eigenvectors=False, maxiter=20 * n)[0]
        result = Stability(alpha, float(worst.real), "arnoldi", True)
    if result.abscissa >= 0:
        raise ConfigError(key, f"the closed loop (−αI − L) ⊗ I_{d} is unstable for α = {alpha:g}: "
                               f"it has the eigenvalue {complex(worst):.4g} with real part ≥ 0; "
                               f"raise α above {alpha + result.abscissa:.4g} or change the "
                               "graph (negative weights are the usual cause)")
    return result
