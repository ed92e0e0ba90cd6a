"""The steady-error prediction of eq. 9 against a long linear simulation of the same
dynamics (Euler–Maruyama, no robots), and the facts docs/experiments.md draws from it."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mitotiani.control import topology
from mitotiani.control.theory import disturbances_from_errors, expected_norm, steady_error

ALPHA = 0.25
DT = 0.005          # Euler–Maruyama's stationary covariance is off by ~dt λ / 2: 1 % at λ = 4.25


def simulate(lap, alpha, intensity, bias, *, chains=200, settle_s=30.0, seconds=100.0, seed=0):
    """e' = −(αI + L) e + b + w in 2-D, many independent chains; returns (mean norm per
    agent over time and chains, per-axis covariance) after the start has decayed."""
    rng = np.random.default_rng(seed)
    n = len(lap)
    step = np.eye(n) - DT * (alpha * np.eye(n) + lap)     # e ← step e + dt b + sqrt(dt q) N
    kick = np.sqrt(DT * np.asarray(intensity))[None, :, None]
    e = np.zeros((chains, n, 2))
    norms, second = np.zeros(n), np.zeros((n, n))
    samples = 0
    every = 10
    for k in range(int((settle_s + seconds) / DT)):
        e = np.einsum("ij,cjd->cid", step, e) + DT * bias[None] + kick * rng.standard_normal(e.shape)
        if k * DT >= settle_s and k % every == 0:
            norms += np.linalg.norm(e, axis=2).sum(axis=0)
            c = e - e.mean(axis=0)      # per-axis covariance around the chains' mean
            second += np.einsum("cid,cjd->ij", c, c) / 2
            samples += 1
    return norms / (samples * chains), second / (samples * chains)


@pytest.mark.parametrize("graph", [topology.complete(4), topology.ring(4), topology.path(4)],
                         ids=lambda t: t.name)
def test_lyapunov_prediction_matches_a_long_linear_simulation(graph):
    lap = np.asarray(graph.laplacian(sparse=False))
    # Unequal robots: each its own noise intensity and its own bias [m/s].
    intensity = np.array([1.0, 2.5, 0.5, 4.0]) * 1e-5
    bias = np.array([[0.004, -0.002], [-0.003, 0.001], [0.0, 0.003], [0.002, 0.0]])
    pred = steady_error(lap, ALPHA, noise=intensity, bias=bias)
    measured, cov = simulate(lap, ALPHA, intensity, bias)
    np.testing.assert_allclose(measured, pred.per_agent, rtol=0.05)
    np.testing.assert_allclose(np.diag(cov), np.diag(pred.covariance), rtol=0.05)
    assert measured.mean() == pytest.approx(pred.formation, rel=0.05)


def test_a_common_disturbance_meets_alpha_alone_whatever_the_graph():
    """Identical robots: the same bias and fully shared noise give the same error on every
    topology, that of no consensus at all (L = 0)."""
    bias = np.tile([0.003, -0.001], (4, 1))
    shared = np.full((4, 4), 2e-5)
    graphs = [np.zeros((4, 4))] + [np.asarray(t.laplacian(sparse=False)) for t in
                                   (topology.complete(4), topology.ring(4), topology.path(4))]
    errors = [steady_error(lap, ALPHA, noise=shared, bias=bias) for lap in graphs]
    for e in errors:
        np.testing.assert_allclose(e.mean, bias / ALPHA, atol=1e-15)
        np.testing.assert_allclose(e.per_agent, errors[0].per_agent, rtol=1e-9)


def test_disagreement_is_what_a_denser_graph_rejects():
    """Robot-to-robot differences (zero-mean across the fleet) are rejected the more, the
    more connected the graph."""
    bias = np.array([[0.006, 0.0], [-0.002, 0.001], [-0.001, 0.0], [-0.003, -0.001]])
    none, path, ring, full = (steady_error(lap, ALPHA, bias=bias).formation for lap in (
        np.zeros((4, 4)), *(np.asarray(t.laplacian(sparse=False)) for t in
                            (topology.path(4), topology.ring(4), topology.complete(4)))))
    assert none > path > ring > full


def test_expected_norm_limits():
    # no noise: the mean's norm; no mean: the Rayleigh mean sigma sqrt(pi / 2) in 2-D
    np.testing.assert_allclose(expected_norm([[0.3, 0.4]], [0.0]), [0.5])
    np.testing.assert_allclose(expected_norm([[0.0, 0.0]], [4.0]), [2.0 * np.sqrt(np.pi / 2)])
    # far from the noise the two forms agree
    a = expected_norm([[1.0, 0.0]], [1.0 / 0.99e6])
    b = expected_norm([[1.0, 0.0]], [1.0 / 1.01e6])
    assert a == pytest.approx(b, rel=1e-6)


# Disturbances read back from errors seen without consensus (the report's estimate).
@settings(max_examples=40, deadline=None)
@given(st.integers(2, 6), st.floats(0.05, 3.0), st.floats(0.0, 1.0), st.integers(0, 2**31 - 1))
def test_disturbances_read_from_lone_agents_predict_every_graph(n, alpha, shared, seed):
    rng = np.random.default_rng(seed)
    bias = rng.uniform(-0.01, 0.01, (n, 2))
    own = rng.uniform(1e-7, 1e-4, n)
    # noise partly common to every robot (the same lag on each), partly each robot's own
    q = np.diag(own) + shared * 1e-4 * np.ones((n, n))
    alone = steady_error(np.zeros((n, n)), alpha, noise=q, bias=bias)
    # samples of the lone agents' stationary Gaussian: mean m, per-axis covariance P
    chol = np.linalg.cholesky(alone.covariance)
    z = rng.standard_normal((40000, 2, n))
    errors = alone.mean[None] + np.einsum("ij,tdj->tid", chol, z)
    d = disturbances_from_errors(errors, alpha)
    np.testing.assert_allclose(d.noise, q, atol=0.03 * q.max())
    lap = np.asarray(topology.complete(n).laplacian(sparse=False))
    want = steady_error(lap, alpha, noise=q, bias=bias).per_agent
    got = steady_error(lap, alpha, noise=d.noise, bias=d.bias).per_agent
    np.testing.assert_allclose(got, want, rtol=0.05)
    back = steady_error(np.zeros((n, n)), alpha, noise=d.noise, bias=d.bias)
    np.testing.assert_allclose(back.per_agent, np.linalg.norm(errors, axis=2).mean(axis=0),
                               rtol=0.03)


def test_disturbances_need_frames_with_every_agent_seen():
    errors = np.zeros((10, 3, 2))
    errors[:, 1] = np.nan
    with pytest.raises(ValueError, match="every agent is seen"):
        disturbances_from_errors(errors, 0.25)
