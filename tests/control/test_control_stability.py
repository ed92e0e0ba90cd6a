"""The closed-loop check: refuses α ≤ 0 and non-Hurwitz loops, accepts every valid graph."""
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st

from mitotiani.control import stability as S, topology as T
from mitotiani.control.errors import ConfigError


@settings(max_examples=30, deadline=None)
@given(alpha=st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan")),
                       st.just(float("inf")), st.integers(max_value=0)))
def test_non_positive_or_non_finite_alpha_is_refused(alpha):
    with pytest.raises(ConfigError) as err:
        S.check_stability(T.ring(4), alpha)
    assert err.value.key == "controller.alpha"


@pytest.mark.parametrize("alpha", [True, "0.25", None, [0.25]])
def test_alpha_that_is_not_a_number_is_refused(alpha):
    with pytest.raises(ConfigError, match="controller.alpha: must be a number"):
        S.check_stability(T.ring(4), alpha)


def random_graph(n, density, directed, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.05, 5.0, (n, n)) * (rng.random((n, n)) < density)
    np.fill_diagonal(a, 0.0)
    if not directed:
        a = np.triu(a, 1) + np.triu(a, 1).T
    return T.from_adjacency(a, n, directed=directed)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 30), density=st.floats(0, 1), seed=st.integers(0, 2**32 - 1),
       alpha=st.floats(1e-3, 10.0), directed=st.booleans())
def test_every_non_negative_graph_is_accepted_for_positive_alpha(n, density, seed, alpha,
                                                                  directed):
    # Undirected (connected or not) and directed alike: Gershgorin rows of −L touch 0
    # from the left, and λ = 0 is always an eigenvalue of L, so the abscissa is exactly −α.
    top = random_graph(n, density, directed, seed)
    result = S.check_stability(top, alpha)
    assert result.exact and result.method == "eigenvalues"
    assert result.abscissa == pytest.approx(-alpha, abs=1e-8 * (1 + alpha + n))
    assert result.decay_rate == pytest.approx(alpha, abs=1e-8 * (1 + alpha + n))


def test_large_graph_is_proved_stable_by_gershgorin():
    result = S.check_stability(T.ring(S.EXACT_LIMIT + 1000), 0.25)
    assert result.method == "gershgorin" and not result.exact
    assert result.abscissa <= -0.25 + 1e-12


def test_unstable_small_matrix_is_refused_with_the_eigenvalue():
    # Signed "Laplacian" (an antagonistic edge): eigenvalues of L are 0 and -1.
    lap = np.array([[-1.0, 1.0], [0.0, 0.0]])
    with pytest.raises(ConfigError) as err:
        S.check_stability(lap, 0.25)
    assert err.value.key == "topology" and "unstable" in err.value.reason
    assert "raise α above 1" in err.value.reason
    assert S.check_stability(lap, 1.5).abscissa == pytest.approx(-0.5)


def test_unstable_directed_cycle_with_a_negative_weight_is_refused():
    # Directed 3-cycle 0→1→2→0 whose last link has weight −1 (built as a raw Laplacian,
    # since configs refuse negative weights): det(L − λI) = −λ(λ² − λ − 1), so L has the
    # eigenvalue (1 − √5)/2 ≈ −0.618 and −αI − L is unstable for α ≤ 0.618.
    lap = np.array([[1.0, -1.0, 0.0], [0.0, 1.0, -1.0], [1.0, 0.0, -1.0]])
    golden = (np.sqrt(5) - 1) / 2
    with pytest.raises(ConfigError, match="unstable"):
        S.check_stability(lap, 0.25)
    with pytest.raises(ConfigError, match=f"raise α above {golden:.4g}"):
        S.check_stability(lap, golden - 1e-6)
    assert S.check_stability(lap, 1.0).abscissa == pytest.approx(golden - 1.0)


def test_unstable_large_sparse_matrix_is_found_by_arnoldi():
    n = S.EXACT_LIMIT + 300
    lap = sp.lil_array(T.ring(n).laplacian(sparse=True))
    lap[0, 0] = -3.0        # a node with negative self-weight drags one eigenvalue right
    with pytest.raises(ConfigError, match="unstable"):
        S.check_stability(sp.csr_array(lap), 0.25)


def test_dimension_is_validated():
    with pytest.raises(ConfigError, match="formation.d"):
        S.check_stability(T.ring(4), 0.25, d=0)
