"""The formation-tracking controller (DESIGN eq. 2–4), vectorised over robots:

    u = ξ̇_D − α e − (L ⊗ I_d) e,   e = ξ − ξ_D

(L ⊗ I_d) e on the stacked vector is ``L @ e`` on the (n, d) array, so a dense or a
scipy.sparse Laplacian serves any n. ``consensus=False`` drops the last term (u_ic = 0,
the paper's ablation); perturbations override one agent's reference over an interval.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from mitotiani.control.errors import ConfigError
from mitotiani.control.formation import Formation
from mitotiani.control.stability import Stability, check_stability
from mitotiani.control.topology import Topology


def consensus_control(xi: np.ndarray, xi_d: np.ndarray, xi_d_dot: np.ndarray, alpha: float,
                      laplacian: np.ndarray | sp.sparray | None = None,
                      shown: np.ndarray | None = None) -> np.ndarray:
    """u = ξ̇_D − α e − L e for (n, d) arrays; ``laplacian=None`` means u_ic = 0.

    ``shown`` (n,) in [0, 1]: how much of each robot's error its neighbours see, so that
    u_ic,i = −Σ_j a_ij (e_i − shown_j e_j); 0 takes a robot out of its neighbours' term
    (it still sees theirs), None (the paper) shows every error whole.
    """
    e = xi - xi_d
    u = xi_d_dot - alpha * e
    if laplacian is not None:
        u -= laplacian @ e
        if shown is not None:
            # the part hidden from the neighbours: −L e − A (1 − shown) e, with A = diag(L) − L
            hidden = (1.0 - np.asarray(shown, float))[:, None] * e
            u -= laplacian.diagonal()[:, None] * hidden - laplacian @ hidden
    return u


@dataclass(frozen=True)
class Perturbation:
    """Agent ``agent`` (0-based) gets the reference ``value`` with zero velocity while
    t_start < t < t_end. The paper: Perturbation(2, 18.0, 19.0, (0.0, 0.0)) forces ξ_3D."""

    agent: int
    t_start: float
    t_end: float
    value: tuple[float, ...] = field(default=(0.0, 0.0))

    def active(self, t: float) -> bool:
        return self.t_start < t < self.t_end


def apply_perturbations(t: float, xi_d: np.ndarray, xi_d_dot: np.ndarray,
                        perturbations: Sequence[Perturbation]) -> tuple[np.ndarray, np.ndarray]:
    """The references with every active perturbation applied (copies; inputs untouched)."""
    if not perturbations:          # the usual case, every frame: not even the loop below
        return xi_d, xi_d_dot
    active = [p for p in perturbations if p.active(t)]
    if not active:
        return xi_d, xi_d_dot
    xi_d, xi_d_dot = xi_d.copy(), xi_d_dot.copy()
    for p in active:
        xi_d[p.agent] = p.value
        xi_d_dot[p.agent] = 0.0
    return xi_d, xi_d_dot


class ConsensusController:
    """Formation + topology + gain α, checked once at construction (sizes, α > 0, Hurwitz
    closed loop, perturbations in range), then ``control(t, xi)`` per step."""

    def __init__(self, formation: Formation, topology: Topology, alpha: Any,
                 consensus: bool = True, perturbations: Sequence[Perturbation] = (),
                 sparse: bool | None = None, key: str = "controller"):
        if topology.n != formation.n:
            raise ConfigError("topology", f"has {topology.n} agents but the formation has "
                                          f"{formation.n}; they must match")
        self.formation = formation
        self.topology = topology
        self.consensus = bool(consensus)
        n, d = formation.n, formation.d
        # Without consensus the loop is −αI ⊗ I_d: only α needs checking.
        lap_for_check = topology if self.consensus else sp.csr_array((n, n))
        self.stability: Stability = check_stability(lap_for_check, alpha, d,
                                                    alpha_key=f"{key}.alpha")
        self.alpha = self.stability.alpha
        self.laplacian = topology.laplacian(sparse) if self.consensus else None
        self.perturbations = tuple(self._check(p, k, n, d, f"{key}.perturbations")
                                   for k, p in enumerate(perturbations))

    @staticmethod
    def _check(p: Perturbation, k: int, n: int, d: int, key: str) -> Perturbation:
        where = f"{key}[{k}]"
        if isinstance(p.agent, bool) or not isinstance(p.agent, (int, np.integer)) \
                or not 0 <= p.agent < n:
            raise ConfigError(f"{where}.agent", f"must be an agent index in 0..{n - 1} "
                                                f"(0-based), got {p.agent!r}")
        if not (np.isfinite(p.t_start) and np.isfinite(p.t_end) and p.t_start < p.t_end):
            raise ConfigError(where, f"needs finite t_start < t_end, got {p.t_start!r}, "
                                     f"{p.t_end!r}")
        value = np.asarray(p.value, dtype=float)
        if value.shape != (d,) or not np.all(np.isfinite(value)):
            raise ConfigError(f"{where}.value", f"must be {d} finite numbers, got {p.value!r}")
        return Perturbation(int(p.agent), float(p.t_start), float(p.t_end), tuple(value))

    def reference(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """(ξ_D, ξ̇_D) at t with the perturbations applied."""
        xi_d, xi_d_dot = self.formation.reference(t)
        return apply_perturbations(t, xi_d, xi_d_dot, self.perturbations)

    def control(self, t: float, xi: np.ndarray) -> np.ndarray:
        """u (n, d) for the controlled points ξ (n, d) at time t."""
        xi_d, xi_d_dot = self.reference(t)
        return consensus_control(xi, xi_d, xi_d_dot, self.alpha, self.laplacian)

    def closed_loop_matrix(self) -> np.ndarray:
        """(−αI − L) ⊗ I_d as a dense (n d)×(n d) array, for analysis and tests."""
        n, d = self.formation.n, self.formation.d
        lap = np.zeros((n, n)) if self.laplacian is None else self.topology.laplacian(False)
        return np.kron(-self.alpha * np.eye(n) - lap, np.eye(d))
