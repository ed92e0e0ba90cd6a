"""Which reference and which gain apply at time t: the two stages of an experiment.

Stage 1 (t < converge_s) brings the robots from wherever they start to the formation, with
its own gain ``converge_alpha``: at the tracking gain α = 0.25 the common error mode needs
4/α = 16 s to fall by e⁻⁴ (eq. 9), so a 5 s stage would not converge and the tracking
stage would measure the start. Stage 2 tracks with α. ``mode="track"`` follows the moving
formation in both stages; ``mode="held"`` holds it still in stage 1 at the pose it has at
t = converge_s (ξ̇_D = 0). One clock for both: from converge_s on the reference is ξ_D(t)
as written, so the held pose is where the formation starts moving (no jump in ξ_D, a step
in ξ̇_D) and the tracking stage, perturbations included, is the same in every mode.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from mitotiani.control.consensus import ConsensusController, apply_perturbations
from mitotiani.control.errors import ConfigError
from mitotiani.control.stability import check_stability

MODES = ("track", "held")


class StagedReference:
    """``at(t)`` → (ξ_D, ξ̇_D, gain) of the controller's formation, perturbations, graph."""

    def __init__(self, controller: ConsensusController, converge_s: float, mode: str,
                 converge_alpha: float, key: str = "stages"):
        if mode not in MODES:
            raise ConfigError(f"{key}.converge_mode", f"unknown value {mode!r} "
                                                      f"(choose one of: {', '.join(MODES)})")
        self.controller = controller
        self.converge_s = float(converge_s)
        self.held = mode == "held"
        n, d = controller.formation.n, controller.formation.d
        lap = sp.csr_array((n, n)) if controller.laplacian is None else controller.laplacian
        self.converge_alpha = check_stability(lap, converge_alpha, d,
                                              alpha_key=f"{key}.converge_alpha").alpha
        pose, rate = controller.formation.reference(self.converge_s)
        self._pose, self._still = pose, np.zeros_like(rate)

    def tracking(self, t: float) -> bool:
        return t >= self.converge_s

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, float]:
        if self.tracking(t):
            return (*self.controller.reference(t), self.controller.alpha)
        if not self.held:
            return (*self.controller.reference(t), self.converge_alpha)
        # A perturbation inside the held stage still forces its agent (run time).
        xi_d, xi_d_dot = apply_perturbations(t, self._pose, self._still,
                                             self.controller.perturbations)
        return xi_d, xi_d_dot, self.converge_alpha
