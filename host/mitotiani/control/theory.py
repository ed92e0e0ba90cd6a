"""What eq. 9 predicts for the steady error of each agent under per-robot disturbances.

With a disturbance d_i on each agent's velocity the closed loop (DESIGN eq. 9) is

    ė = −(αI + L) e + d,     d = b + w                                        (each floor axis alike)

b (n, d) a constant bias per robot, w white noise, independent between axes, of intensity
Q (n × n; a diagonal of per-robot intensities q_i when robots are independent):
E[w(t) w(s)ᵀ] = Q δ(t − s). With A = −(αI + L) Hurwitz (every α > 0) the error settles to a
Gaussian of mean and per-axis covariance

    m = (αI + L)⁻¹ b,        A P + P Aᵀ + Q = 0  (solve_continuous_lyapunov)

so agent i's error is Gaussian in R^d with mean m_i and covariance P_ii I_d, whose expected
norm is the report's per-agent error; the formation error is their mean over agents. A bias
or noise common to every robot (b_i = b, Q ∝ 11ᵀ) lies along 1, where L1 = 0: it meets α
alone, whatever the graph. docs/experiments.md ("Theory") gives the assumptions.
Pure numpy/scipy: the report can call it with the run's Laplacian.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import solve, solve_continuous_lyapunov
from scipy.special import gammaln, hyp1f1

# Beyond this squared mean-to-sigma ratio the norm is the mean's to 1e-9 relative; 1F1 would
# only lose digits there.
_LARGE_SNR = 1e6


@dataclass(frozen=True)
class SteadyError:
    mean: np.ndarray          # (n, d) steady mean error m = (αI + L)⁻¹ b [m]
    covariance: np.ndarray    # (n, n) stationary covariance P of one axis [m²]
    per_agent: np.ndarray     # (n,) expected error norm E|e_i| [m]
    rms: np.ndarray           # (n,) sqrt(E|e_i|²) [m]
    formation: float          # mean of per_agent over agents [m]


def expected_norm(mean: np.ndarray, variance: np.ndarray) -> np.ndarray:
    """E|x| for x ~ N(mean_i, variance_i I_d) in R^d, per row (the mean of a noncentral chi
    distribution): sigma sqrt(2) Γ((d+1)/2) / Γ(d/2) 1F1(−1/2; d/2; −|m|² / (2 sigma²))."""
    mean = np.atleast_2d(np.asarray(mean, dtype=float))
    var = np.asarray(variance, dtype=float)
    d = mean.shape[1]
    m2 = np.sum(mean ** 2, axis=1)
    out = np.sqrt(m2)                                   # no noise: the mean's norm
    noisy = var > 0
    sig = np.sqrt(var[noisy])
    lam = m2[noisy] / var[noisy]
    scale = np.sqrt(2.0) * np.exp(gammaln((d + 1) / 2) - gammaln(d / 2))
    exact = scale * sig * hyp1f1(-0.5, d / 2, -lam / 2)
    # far from the noise, |m| sqrt(1 + (d−1) / lam): the first terms of the same series
    far = np.sqrt(m2[noisy] + (d - 1) * var[noisy])
    out[noisy] = np.where(lam < _LARGE_SNR, exact, far)
    return out


def steady_error(laplacian: np.ndarray, alpha: float, *, noise: np.ndarray | None = None,
                 bias: np.ndarray | None = None, dims: int = 2) -> SteadyError:
    """The steady error of eq. 9 with per-robot disturbances.

    laplacian (n, n), directed or not; alpha > 0. noise: per-robot white-noise intensities
    (n,) [m²/s per axis], or a full (n, n) intensity matrix for noise shared between robots.
    bias: constant velocity disturbance per robot (n, dims) [m/s]. Either may be omitted."""
    lap = np.asarray(laplacian, dtype=float)
    n = lap.shape[0]
    if lap.shape != (n, n):
        raise ValueError(f"the Laplacian must be square, got shape {lap.shape}")
    if not alpha > 0:
        raise ValueError(f"alpha must be > 0, got {alpha!r}")
    gain = alpha * np.eye(n) + lap                      # the error's decay matrix, −A
    b = np.zeros((n, dims)) if bias is None else np.asarray(bias, dtype=float).reshape(n, dims)
    q = np.zeros((n, n)) if noise is None else np.asarray(noise, dtype=float)
    if q.ndim == 1:
        q = np.diag(q)
    if q.shape != (n, n) or np.any(np.diag(q) < 0):
        raise ValueError(f"noise must be (n,) non-negative intensities or an (n, n) matrix, got shape {q.shape}")
    mean = solve(gain, b)
    cov = solve_continuous_lyapunov(-gain, -q)          # A P + P Aᵀ = −Q
    cov = 0.5 * (cov + cov.T)
    var = np.clip(np.diag(cov), 0.0, None)
    per_agent = expected_norm(mean, var)
    rms = np.sqrt(np.sum(mean ** 2, axis=1) + dims * var)
    return SteadyError(mean=mean, covariance=cov, per_agent=per_agent, rms=rms,
                       formation=float(per_agent.mean()))


@dataclass(frozen=True)
class Disturbances:
    bias: np.ndarray          # (n, d) constant velocity disturbance b_i [m/s]
    noise: np.ndarray         # (n, n) white-noise intensity Q per axis [m²/s]


def disturbances_from_errors(errors: np.ndarray, alpha: float) -> Disturbances:
    """The per-robot disturbances that explain steady errors seen without consensus.

    Without consensus (L = 0, A = −αI) each agent is alone: ė_i = −α e_i + d_i settles to
    mean b_i / α and per-axis covariance P = Q / (2α), for any Q. So the steady errors'
    mean and cross-covariance between robots give b = α mean(e) and Q = 2α Cov(e) (the
    axes' covariances averaged: the model has one Q for both). Q keeps what robots share
    (a lag the same on every robot lies along 1, where consensus cannot reject it).
    errors: (T, n, d) error vectors of a steady window; a frame where any agent is not
    seen (NaN) is left out."""
    if not alpha > 0:
        raise ValueError(f"alpha must be > 0, got {alpha!r}")
    e = np.asarray(errors, dtype=float)
    if e.ndim != 3:
        raise ValueError(f"errors must be (T, n, d), got shape {e.shape}")
    e = e[np.isfinite(e).all(axis=(1, 2))]
    if len(e) < 2:
        raise ValueError("needs at least two frames where every agent is seen")
    mean = e.mean(axis=0)
    c = e - mean
    cov = np.einsum("tid,tjd->ij", c, c) / (len(e) * e.shape[2])
    return Disturbances(bias=alpha * mean, noise=2.0 * alpha * cov)
