"""One control step, pose to wheels: the formation reference (perturbations applied), the
consensus command u = ξ̇_D − α e − L e (DESIGN eq. 2–4) and the DDR mapping with
saturation (eq. 10–12), for robots sharing one geometry.

Two paths give the same wheel speeds (tests/control/test_control_step.py holds them to it):
the vectorised one (ConsensusController.control, then DdrMapper) for any formation, and a
fused compiled loop (control/step_kernel.py) for planar formations turned and scaled by
signals, the paper's kind. A handful of robots pays numpy's per-call overhead, not its
arithmetic: ~40 calls of ~0.5 µs each, more than a plain Python loop over four robots.
benchmarks/control_step.py measures both paths for n = 4 … 10,000: the fused one was
the faster at every n (no crossover: 0.16x the vectorised time at n = 4, 0.4x at 10,000),
so it is taken for every formation it can compute.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from mitotiani.control.consensus import ConsensusController
from mitotiani.control.ddr import DdrMapper, WheelCommand

_NOTHING_HELD = np.zeros((0, 3))


class ControlStep:
    """``step(t, pose)`` → WheelCommand for poses (n, 3) = (x, y, θ) of the axle centres.

    ``fused``: None takes the fused path when the formation allows it (planar, turned by
    an orientation and scaled, not moved by a transform), True insists on it, False takes
    numpy's."""

    def __init__(self, controller: ConsensusController, mapper: DdrMapper | None = None,
                 fused: bool | None = None):
        self.controller = controller
        self.mapper = mapper or DdrMapper()
        f = controller.formation
        planar = f.transform is None and f.orientation is not None     # d = 2, M = s R(θ)
        if fused and not planar:
            raise ValueError("the fused control step needs a planar formation given by "
                             "orientation and scale (not a transform); use fused=None")
        self.fused = planar and fused is not False
        if self.fused:
            self._prepare()

    def __call__(self, t: float, pose: np.ndarray) -> WheelCommand:
        if not self.fused:
            mapper = self.mapper
            return mapper.wheels(pose, self.controller.control(t, mapper.control_point(pose)))
        return self._fused(float(t), np.asarray(pose, dtype=np.float64))

    def _prepare(self) -> None:
        from mitotiani.control.step_kernel import wheel_step    # compiled on first use only
        self._kernel = wheel_step
        c, g = self.controller, self.mapper.geometry
        n = c.formation.n
        offsets = np.ascontiguousarray(c.formation.offsets, dtype=np.float64)
        lap = sp.csr_array((n, n)) if c.laplacian is None else sp.csr_array(c.laplacian)
        diagonal = np.ascontiguousarray(lap.diagonal(), dtype=np.float64)
        off = sp.csr_array(lap - sp.diags_array(lap.diagonal()))
        off.eliminate_zeros()
        off.sort_indices()
        self._graph = (offsets, diagonal, off.indptr.astype(np.int64),
                       off.indices.astype(np.int64), off.data.astype(np.float64))
        self._geometry = (g.control_point_m, g.wheel_radius_m, 0.5 * g.wheel_base_m,
                          g.max_wheel_speed_rad_s)

    def _fused(self, t: float, pose: np.ndarray) -> WheelCommand:
        c = self.controller
        f = c.formation
        n = f.n
        if pose.shape != (n, 3):
            raise ValueError(f"poses must have shape ({n}, 3) (x, y, θ per robot), "
                             f"got {pose.shape}")
        # ξ_iD = c + s e^{iθ} o_i, ξ̇_iD = ċ + (ṡ + i s θ̇) e^{iθ} o_i (formation.py)
        cv, cr = f.centre.value(t), f.centre.rate(t)
        held = _NOTHING_HELD
        if c.perturbations:
            active = [(p.agent, *p.value) for p in c.perturbations if p.active(t)]
            held = np.array(active, dtype=np.float64) if active else held
        out = np.empty((3, n))
        self._kernel(pose, *self._graph, held, float(cv[0]), float(cv[1]), float(cr[0]),
                     float(cr[1]), float(f.scale.value(t)), float(f.scale.rate(t)),
                     float(f.orientation.value(t)), float(f.orientation.rate(t)),
                     float(c.alpha), *self._geometry, out)
        return WheelCommand(out[0], out[1], out[2])
