"""Stability of the loop as it really runs: sampled at the camera rate, with delay.

The continuous-time check (control.stability) passes every α > 0 and every non-negative
graph, yet the host only acts once per camera frame T = 1/fps, on a pose that is the
camera latency old, through a command that acts one frame later. With d frames of delay
the error obeys

    e[k+1] = e[k] − T (αI + L) e[k−d]

which decouples along the eigenvalues μ of αI + L into scalar recursions with the
characteristic polynomial z^(d+1) − z^d + Tμ. A mode is stable when every root, i.e. every
eigenvalue of the recursion's companion matrix, lies inside the unit circle. For real μ
this holds for 0 < Tμ < 2 sin(π / (2 (2d + 1))): gains beyond it chatter and grow.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mitotiani.control.errors import ConfigError

EXACT_LIMIT = 500           # up to this many agents, use every eigenvalue of αI + L
_DISC_POINTS = 64           # above it: points on the boundary of the Gershgorin disc
_BISECTIONS = 40


@dataclass(frozen=True)
class SampledStability:
    radius: float           # largest spectral radius over the modes (< 1: stable)
    delay_frames: int
    period_s: float


def delay_frames(latency_s: float, period_s: float) -> int:
    """Frames between exposure and the command acting: the latency rounded up to whole
    frames, plus the frame the command is held for."""
    return math.ceil(latency_s / period_s - 1e-9) + 1


def companion(t_mu: complex, d: int) -> np.ndarray:
    """The state matrix of x[k+1] = x[k] − Tμ x[k−d] on the state (x[k], ..., x[k−d])."""
    a = np.zeros((d + 1, d + 1), dtype=complex)
    a[0, 0] += 1.0
    a[0, d] -= t_mu
    a[1:, :-1] += np.eye(d)
    return a


def mode_radius(mu: np.ndarray, period_s: float, d: int) -> float:
    """The largest spectral radius over the modes μ."""
    mu = np.asarray(mu, complex)
    with np.errstate(over="ignore", invalid="ignore"):   # rounding a huge μ overflows
        near = np.round(mu, 12)                          # equal modes, solved once
    return max(_radius(period_s * m, d) for m in np.unique(np.where(np.isfinite(near), near, mu)))


def _radius(t_mu: complex, d: int) -> float:
    # The d + 1 roots of z^(d+1) − z^d + Tμ multiply to ±Tμ, so the largest is at least
    # |Tμ|^(1/(d+1)): past |Tμ| = 2 the mode is unstable whatever d, and this bound says so
    # without an eigensolver that overflows on a huge gain.
    if abs(t_mu) > 2.0:
        return abs(t_mu) ** (1.0 / (d + 1))
    return float(np.max(np.abs(np.linalg.eigvals(companion(t_mu, d)))))


def graph_modes(laplacian: np.ndarray) -> np.ndarray:
    """Eigenvalues of L, or for a large graph the boundary of a disc that holds them all
    (Gershgorin: every row disc of L lies in |z − D| ≤ D, D the largest degree)."""
    lap = np.asarray(laplacian, float)
    if lap.shape[0] <= EXACT_LIMIT:
        return np.linalg.eigvalsh(lap) if np.array_equal(lap, lap.T) else np.linalg.eigvals(lap)
    deg = float(np.max(np.diag(lap)))
    phi = np.linspace(0.0, 2 * np.pi, _DISC_POINTS, endpoint=False)
    return np.concatenate([[0.0], deg * (1 + np.exp(1j * phi))])


def _largest(stable, hi: float) -> float:
    """The largest x in (0, hi) with stable(x), by bisection (stable near 0 assumed), rounded
    down to 3 significant digits so that the value printed is itself stable."""
    lo = 0.0
    for _ in range(_BISECTIONS):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if stable(mid) else (lo, mid)
    if lo <= 0.0:
        return 0.0
    step = 10.0 ** (math.floor(math.log10(lo)) - 2)
    return math.floor(lo / step) * step


def check_sampled(laplacian: np.ndarray | None, alpha: float, period_s: float, latency_s: float,
                  alpha_key: str = "controller.alpha", graph_key: str = "controller.topology"
                  ) -> SampledStability:
    """Refuse a gain or graph whose sampled, delayed loop is unstable; the error names
    `alpha_key` when α alone is too large, else `graph_key`, with the largest stable value.
    `laplacian` is None when consensus is off (the loop is then αI alone)."""
    d = delay_frames(latency_s, period_s)
    lam = np.zeros(1) if laplacian is None else graph_modes(laplacian)
    stable = lambda a, s=1.0: mode_radius(a + s * lam, period_s, d) < 1.0   # noqa: E731
    radius = mode_radius(alpha + lam, period_s, d)
    if radius < 1.0:
        return SampledStability(radius, d, period_s)
    where = (f"the {1 / period_s:.4g} Hz camera loop with {d} frame(s) of delay "
             f"({latency_s * 1e3:.0f} ms latency + one frame) is unstable (spectral radius "
             f"{radius:.3g} >= 1)")
    if not stable(alpha, 0.0):
        # The mode μ = α (L has λ = 0) is unstable past Tα = 2 (_radius): search below that.
        hi = min(alpha, 2.0 / period_s)
        best = _largest(stable, hi)
        if best <= 0.0:                      # the graph alone is too heavy as well
            best = _largest(lambda a: stable(a, 0.0), hi)
            raise ConfigError(alpha_key, f"{where} for α = {alpha:g}; the largest stable α "
                              f"without consensus is {best:.3g}, and the graph's weights must "
                              "shrink too")
        raise ConfigError(alpha_key, f"{where} for α = {alpha:g}; the largest stable α with "
                          f"this graph is {best:.3g}")
    scale = _largest(lambda s: stable(alpha, s), 1.0)
    heaviest = float(np.max(np.abs(np.diag(laplacian))))
    raise ConfigError(graph_key, f"{where} with these weights (largest degree {heaviest:g}) "
                      f"and α = {alpha:g}; the largest stable scale of the weights is "
                      f"{scale:.3g} (largest stable degree {scale * heaviest:.3g})")
