"""Who takes part in the consensus term (DESIGN eq. 4) while robots come and go.

A robot out of the loop (its marker not seen, or its link lost) is stopped and shows its
neighbours no error: they must not chase a robot that cannot follow. When it is back its
error is typically large (it stood still while the formation moved on). Showing it at once
would pull every neighbour by a_ij e_j, a step in their commands; so it is let back in only
once its own tracking has brought its error near theirs, and then ramped in over `ramp_s`.
Meanwhile it sees their errors, which speeds its return (its own term is −Σ a_ij (e_i − e_j)).
"""
from __future__ import annotations

import numpy as np

RAMP_S = 1.0        # from hidden to whole once near: continuous, no step
NEAR_M = 0.02       # "near" is within this of the formation, or ...
NEAR_RATIO = 2.0    # ... within twice the members' mean error (while they converge)


class Membership:
    """`shown(t, active, err)` per control step: the weights for consensus_control."""

    def __init__(self, n: int, ramp_s: float = RAMP_S, near_m: float = NEAR_M,
                 near_ratio: float = NEAR_RATIO):
        self.weight = np.ones(n)           # everyone starts in the term, as in the paper
        self.ramp_s, self.near_m, self.near_ratio = ramp_s, near_m, near_ratio
        self._t: float | None = None

    @property
    def all_in(self) -> bool:
        return bool((self.weight == 1.0).all())

    def shown(self, t: float, active: np.ndarray, err: np.ndarray) -> np.ndarray | None:
        """active (n,): seen and link ready; err (n,): error norms (ignored where not active).
        Returns the weights, or None when every robot is wholly in (the usual step)."""
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        self._t = t
        if self.all_in and active.all():
            return None
        w = self.weight
        w[~active] = 0.0
        members = active & (w == 1.0)
        mean = float(err[members].mean()) if members.any() else 0.0
        near = err <= max(self.near_m, self.near_ratio * mean)
        # ramping robots keep ramping; a hidden one starts only once near
        rising = active & (w < 1.0) & ((w > 0.0) | near)
        w[rising] = np.minimum(w[rising] + dt / self.ramp_s, 1.0)
        # a robot that starts this step gets dt / ramp_s at once: at most one frame's share
        return None if self.all_in else w.copy()
