"""One control step, pose to wheels, as the run loop computes it (runner/experiment.py):
the control point ξ, the consensus command u = ξ̇_D − α e − L e with membership weights
(DESIGN eq. 2–4) and the DDR mapping with saturation (eq. 10–12), by the compiled loops of
control/step_kernel.py. The reference ξ_D, ξ̇_D and the gain come from the caller (the
stages, or the controller's formation for ``__call__``).

The vectorised formulas (consensus_control, DdrMapper.wheels) stay the documented
reference, which tests/control/test_control_step.py holds these loops to. A handful of
robots pays numpy's per-call overhead, not its arithmetic: ~40 calls of ~0.5 µs each, more
than a plain Python loop over four robots; benchmarks/control_step.py measures it.
"""
from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp

from mitotiani.control.consensus import ConsensusController
from mitotiani.control.ddr import DdrGeometry, WheelCommand


def _per_robot(geometry: DdrGeometry | Sequence[DdrGeometry] | None, n: int) -> np.ndarray:
    """(ℓ, R, L/2, ω_max) (4, n): one geometry for all robots, or one per robot."""
    if geometry is None or isinstance(geometry, DdrGeometry):
        geometry = [geometry or DdrGeometry.from_robot()] * n
    if len(geometry) != n:
        raise ValueError(f"need one robot geometry per robot ({n}), got {len(geometry)}")
    return np.array([[getattr(g, name) * f for g in geometry]
                     for name, f in (("control_point_m", 1.0), ("wheel_radius_m", 1.0),
                                     ("wheel_base_m", 0.5), ("max_wheel_speed_rad_s", 1.0))],
                    dtype=np.float64).reshape(4, n)


def _graph(laplacian: np.ndarray | sp.sparray | None, n: int) -> tuple[np.ndarray, np.ndarray]:
    """L as (diagonal, weights) and (indptr, indices), each pair one array: its diagonal
    and the CSR arrays of its other entries; None (no consensus term) is the zero matrix."""
    lap = sp.csr_array((n, n)) if laplacian is None else sp.csr_array(laplacian)
    if lap.shape != (n, n):
        raise ValueError(f"the Laplacian must be ({n}, {n}), got {lap.shape}")
    diagonal = lap.diagonal()
    off = sp.csr_array(lap - sp.diags_array(diagonal))
    off.eliminate_zeros()
    off.sort_indices()
    return (np.concatenate([diagonal, off.data]).astype(np.float64),
            np.concatenate([off.indptr, off.indices]).astype(np.int64))


class ControlStep:
    """The compiled control step for ``controller``'s graph and robots of ``geometry`` (one
    for all, or one per robot). Poses (n, 3) = (x, y, θ) of the axle centres; every
    array is float64 (n, ·). ``run(pose, xi_d, xi_d_dot, alpha)`` is the whole step;
    ``point``, ``command`` and ``wheels`` are its parts, for when something acts between
    them; ``__call__(t, pose)`` takes the reference from the controller."""

    def __init__(self, controller: ConsensusController,
                 geometry: DdrGeometry | Sequence[DdrGeometry] | None = None):
        from mitotiani.control import step_kernel    # numba: compiled (or cached) on first use
        self._k = step_kernel
        self.controller = controller
        self.n = n = controller.formation.n
        controller.formation.compile()    # its reference by one compiled call, where it can
        self._graph = _graph(controller.laplacian, n)
        self._geometry = _per_robot(geometry, n)
        self.ell, self.radius, self.half_base, self.limit = self._geometry
        self._everyone = np.ones(n)

    def _check(self, pose: np.ndarray) -> np.ndarray:
        pose = np.ascontiguousarray(pose, dtype=np.float64)
        if pose.shape != (self.n, 3):
            raise ValueError(f"poses must have shape ({self.n}, 3) (x, y, θ per robot), "
                             f"got {pose.shape}")
        return pose

    def _pair(self, a: np.ndarray, name: str) -> np.ndarray:
        a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape != (self.n, 2):      # the loops do not check their bounds
            raise ValueError(f"{name} must have shape ({self.n}, 2), got {a.shape}")
        return a

    def _shown(self, shown: np.ndarray | None) -> np.ndarray:
        if shown is None:
            return self._everyone
        shown = np.ascontiguousarray(shown, dtype=np.float64)
        if shown.shape != (self.n,):
            raise ValueError(f"shown must have shape ({self.n},), got {shown.shape}")
        return shown

    def point(self, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(ξ, heading), each (n, 2): the control points ℓ ahead of the axle centres, and
        (cos θ, sin θ), which ``wheels`` takes."""
        xi, heading = np.empty((self.n, 2)), np.empty((self.n, 2))
        self._k.control_point(self._check(pose), self._geometry, xi, heading)
        return xi, heading

    def command(self, xi: np.ndarray, xi_d: np.ndarray, xi_d_dot: np.ndarray, alpha: float,
                shown: np.ndarray | None = None) -> np.ndarray:
        """u (n, 2), as consensus_control(xi, xi_d, xi_d_dot, alpha, L, shown)."""
        u = np.empty((self.n, 2))
        self._k.command(self._pair(xi, "xi"), self._pair(xi_d, "xi_d"),
                        self._pair(xi_d_dot, "xi_d_dot"), float(alpha),
                        *self._graph, self._shown(shown), u)
        return u

    def wheels(self, heading: np.ndarray, u: np.ndarray) -> WheelCommand:
        """Saturated wheel speeds (rad/s) for robots heading (cos θ, sin θ) (n, 2), from
        ``point``, to move P with u (n, 2), as DdrMapper.wheels."""
        out, scale = np.empty((self.n, 2)), np.empty(self.n)
        self._k.wheels(self._pair(heading, "heading"), self._pair(u, "u"), self._geometry,
                       out, scale)
        return WheelCommand(out[:, 0], out[:, 1], scale)

    def run(self, pose: np.ndarray, xi_d: np.ndarray, xi_d_dot: np.ndarray, alpha: float,
            shown: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
        """point, command and wheels in one compiled call: (ξ, u, wheels (n, 2), k (n,))."""
        out, scale = np.empty((3, self.n, 2)), np.empty(self.n)
        self._k.step(self._check(pose), self._pair(xi_d, "xi_d"),
                     self._pair(xi_d_dot, "xi_d_dot"), float(alpha), *self._graph,
                     self._shown(shown), self._geometry, out, scale)
        return out[0], out[1], out[2], scale       # indexing: unpacking an array is slower

    def __call__(self, t: float, pose: np.ndarray) -> WheelCommand:
        """The step at t with the controller's reference (perturbations applied) and α."""
        xi_d, xi_d_dot = self.controller.reference(t)
        _, _, out, scale = self.run(pose, xi_d, xi_d_dot, self.controller.alpha)
        return WheelCommand(out[:, 0], out[:, 1], scale)
