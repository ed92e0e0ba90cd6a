"""The consensus controller on ideal single integrators: the error obeys eq. 9 exactly."""
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from mitotiani.control import formation as F, signals as S, topology as T
from mitotiani.control.consensus import (ConsensusController, Perturbation,
                                         apply_perturbations, consensus_control)
from mitotiani.control.errors import ConfigError


def integrate(controller, xi0, t_end, t_eval):
    n, d = xi0.shape
    rhs = lambda t, x: controller.control(t, x.reshape(n, d)).ravel()
    sol = solve_ivp(rhs, (0.0, t_end), xi0.ravel(), t_eval=t_eval, rtol=1e-11, atol=1e-12,
                    method="DOP853")
    assert sol.success
    return sol.y.T.reshape(len(t_eval), n, d)


GRAPHS = {
    "complete": lambda: T.complete(4),
    "ring": lambda: T.ring(4),
    "path": lambda: T.path(4),
    "star": lambda: T.star(4, centre=2),
    "directed weighted": lambda: T.from_adjacency(
        [[0, 2.0, 0, 0], [0, 0, 0.5, 0], [0, 0, 0, 1.5], [1.0, 0, 0, 0]], directed=True),
    "no consensus": lambda: T.ring(4),
}


@pytest.mark.parametrize("graph", sorted(GRAPHS))
def test_error_of_integrated_agents_equals_the_matrix_exponential(graph):
    controller = ConsensusController(F.paper_circle(4), GRAPHS[graph](), alpha=0.25,
                                     consensus=graph != "no consensus")
    xi0 = np.random.default_rng(1).uniform(-1.5, 1.5, (4, 2))
    t_eval = np.linspace(0.0, 20.0, 9)
    traj = integrate(controller, xi0, 20.0, t_eval)
    e0 = (xi0 - controller.reference(0.0)[0]).ravel()
    m = controller.closed_loop_matrix()
    for t, xi in zip(t_eval, traj):
        predicted = expm(m * t) @ e0
        np.testing.assert_allclose((xi - controller.reference(t)[0]).ravel(), predicted,
                                   atol=1e-8)


def test_three_dimensional_agents_with_a_time_varying_scale():
    d = 3
    formation = F.Formation(np.random.default_rng(2).normal(size=(5, d)),
                            centre=S.sinusoid([1.0, 0.5, 0.2], 0.3),
                            scale=S.sinusoid(0.2, 0.7, offset=1.0))
    controller = ConsensusController(formation, T.path(5), alpha=0.5)
    xi0 = np.zeros((5, d))
    t_eval = np.array([0.0, 3.0, 7.0])
    traj = integrate(controller, xi0, 7.0, t_eval)
    e0 = (xi0 - formation.reference(0.0)[0]).ravel()
    for t, xi in zip(t_eval, traj):
        np.testing.assert_allclose((xi - formation.reference(t)[0]).ravel(),
                                   expm(controller.closed_loop_matrix() * t) @ e0, atol=1e-8)


@settings(max_examples=25, deadline=None)
@given(n=st.integers(2, 12), d=st.integers(1, 3), alpha=st.floats(0.01, 5.0),
       density=st.floats(0.0, 1.0), seed=st.integers(0, 2**32 - 1))
def test_closed_loop_eigenvalues_are_minus_alpha_minus_laplacian_eigenvalues(n, d, alpha,
                                                                            density, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.1, 2.0, (n, n)) * (rng.random((n, n)) < density)
    a = np.triu(a, 1) + np.triu(a, 1).T
    top = T.from_adjacency(a, n)
    controller = ConsensusController(F.Formation(rng.normal(size=(n, d))), top, alpha)
    # The controller is affine in ξ: its Jacobian, probed column by column, is the loop matrix.
    base = controller.control(1.0, np.zeros((n, d))).ravel()
    jac = np.column_stack([controller.control(1.0, col.reshape(n, d)).ravel() - base
                           for col in np.eye(n * d)])
    expected = np.repeat(-alpha - np.linalg.eigvalsh(top.laplacian(sparse=False)), d)
    np.testing.assert_allclose(np.sort(np.linalg.eigvalsh((jac + jac.T) / 2)), np.sort(expected),
                               atol=1e-9)
    np.testing.assert_allclose(jac, controller.closed_loop_matrix(), atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(n=st.integers(3, 300), seed=st.integers(0, 2**32 - 1), directed=st.booleans())
def test_sparse_and_dense_laplacians_give_the_same_command(n, seed, directed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0, 1, (n, n)) * (rng.random((n, n)) < 4.0 / n)
    np.fill_diagonal(a, 0)
    top = T.from_adjacency(a if directed else a + a.T, n, directed=directed)
    formation = F.circle_formation(n, 0.3 * n)
    xi = rng.normal(size=(n, 2))
    dense = ConsensusController(formation, top, 0.25, sparse=False)
    sparse = ConsensusController(formation, top, 0.25, sparse=True)
    assert isinstance(dense.laplacian, np.ndarray) and sp.issparse(sparse.laplacian)
    np.testing.assert_allclose(sparse.control(2.0, xi), dense.control(2.0, xi), atol=1e-12)


def test_consensus_term_is_the_sum_over_neighbours_of_error_differences():
    # Eq. 4 written as a loop, for one configuration, against the vectorised L @ e.
    rng = np.random.default_rng(5)
    a = T.ring(5).adjacency.toarray() * rng.uniform(0.5, 2, (5, 5))
    a = (a + a.T) / 2
    top = T.from_adjacency(a, 5)
    xi, xi_d, xi_d_dot = rng.normal(size=(3, 5, 2))
    e = xi - xi_d
    by_loop = np.array([xi_d_dot[i] - 0.4 * e[i] - sum(a[i, j] * (e[i] - e[j]) for j in range(5))
                        for i in range(5)])
    np.testing.assert_allclose(consensus_control(xi, xi_d, xi_d_dot, 0.4, top.laplacian()), by_loop)
    np.testing.assert_allclose(consensus_control(xi, xi_d, xi_d_dot, 0.4),
                               xi_d_dot - 0.4 * e)


@settings(max_examples=40, deadline=None)
@given(t=st.floats(0.0, 40.0), agent=st.integers(0, 3))
def test_perturbation_changes_only_agent_k_and_only_inside_the_interval(t, agent):
    formation = F.paper_circle(4)
    plain = ConsensusController(formation, T.ring(4), 0.25)
    hit = ConsensusController(formation, T.ring(4), 0.25,
                              perturbations=[Perturbation(agent, 18.0, 19.0, (0.0, 0.0))])
    ref, ref_dot = plain.reference(t)
    got, got_dot = hit.reference(t)
    others = np.arange(4) != agent
    np.testing.assert_array_equal(got[others], ref[others])
    np.testing.assert_array_equal(got_dot[others], ref_dot[others])
    if 18.0 < t < 19.0:
        np.testing.assert_array_equal(got[agent], [0.0, 0.0])
        np.testing.assert_array_equal(got_dot[agent], [0.0, 0.0])
    else:
        np.testing.assert_array_equal(got[agent], ref[agent])
        np.testing.assert_array_equal(got_dot[agent], ref_dot[agent])
    ref_before = formation.reference(t)[0].copy()
    apply_perturbations(18.5, *formation.reference(t), hit.perturbations)
    np.testing.assert_array_equal(formation.reference(t)[0], ref_before)


def test_with_consensus_a_perturbation_moves_the_other_agents_too():
    formation, xi = F.paper_circle(4), F.paper_circle(4).reference(18.5)[0]
    perturbed = [Perturbation(2, 18.0, 19.0)]
    with_c = ConsensusController(formation, T.ring(4), 0.25, perturbations=perturbed)
    without = ConsensusController(formation, T.ring(4), 0.25, consensus=False,
                                  perturbations=perturbed)
    ref_dot = formation.reference(18.5)[1]
    moved_with = np.linalg.norm(with_c.control(18.5, xi) - ref_dot, axis=1)
    moved_without = np.linalg.norm(without.control(18.5, xi) - ref_dot, axis=1)
    assert moved_without[[0, 1, 3]] == pytest.approx(0.0, abs=1e-15)
    assert np.all(moved_with[[1, 3]] > 0.01)      # the ring neighbours of agent 2 react
    assert moved_with[0] == pytest.approx(0.0, abs=1e-15)   # not a neighbour


@pytest.mark.parametrize("build, key", [
    (lambda f: ConsensusController(f, T.ring(5), 0.25), "topology"),
    (lambda f: ConsensusController(f, T.ring(4), -1.0), "controller.alpha"),
    (lambda f: ConsensusController(f, T.ring(4), 0.0, consensus=False), "controller.alpha"),
    (lambda f: ConsensusController(f, T.ring(4), 0.25, perturbations=[Perturbation(4, 1, 2)]),
     "controller.perturbations[0].agent"),
    (lambda f: ConsensusController(f, T.ring(4), 0.25, perturbations=[Perturbation(1, 2, 1)]),
     "controller.perturbations[0]"),
    (lambda f: ConsensusController(f, T.ring(4), 0.25,
                                   perturbations=[Perturbation(1, 1, 2, (0.0,))]),
     "controller.perturbations[0].value"),
])
def test_bad_controller_configs_are_refused_naming_the_key(build, key):
    with pytest.raises(ConfigError) as err:
        build(F.paper_circle(4))
    assert err.value.key == key
