"""Named topologies, adjacency from configs, Laplacians and algebraic connectivity."""
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings, strategies as st
from hypothesis.extra.numpy import arrays

from mitotiani.control import topology as T
from mitotiani.control.errors import ConfigError


def analytic_spectrum(kind: str, n: int) -> np.ndarray:
    """Textbook Laplacian spectra of the named graphs."""
    k = np.arange(n)
    if kind == "ring":
        vals = 2 - 2 * np.cos(2 * np.pi * k / n)
    elif kind == "path":
        vals = 2 - 2 * np.cos(np.pi * k / n)
    elif kind == "complete":
        vals = np.r_[0.0, np.full(n - 1, float(n))]
    else:  # star
        vals = np.r_[0.0, np.ones(n - 2), float(n)]
    return np.sort(vals)


@pytest.mark.parametrize("kind", ["complete", "ring", "path", "star"])
@pytest.mark.parametrize("n", [3, 4, 7, 12])
def test_named_graphs_have_their_textbook_spectrum(kind, n):
    top = T.from_config(kind, n)
    assert top.n == n and not top.directed and top.is_connected()
    np.testing.assert_allclose(top.laplacian_eigenvalues(), analytic_spectrum(kind, n), atol=1e-9)
    np.testing.assert_allclose(top.algebraic_connectivity(), analytic_spectrum(kind, n)[1],
                               atol=1e-9)


def test_large_ring_connectivity_from_the_sparse_solver():
    n = T.DENSE_EIG_LIMIT + 500
    assert np.isclose(T.ring(n).algebraic_connectivity(), 2 - 2 * np.cos(2 * np.pi / n),
                      rtol=1e-6)


def test_paper_four_robot_graphs_edge_counts():
    assert T.complete(4).adjacency.nnz == 12   # 6 undirected edges, stored both ways
    assert T.ring(4).adjacency.nnz == 8
    assert T.path(4).adjacency.nnz == 6 and T.star(4).adjacency.nnz == 6


def random_adjacency(n, density, directed, seed):
    rng = np.random.default_rng(seed)
    a = rng.uniform(0.1, 3.0, (n, n)) * (rng.random((n, n)) < density)
    np.fill_diagonal(a, 0.0)
    return a if directed else np.triu(a, 1) + np.triu(a, 1).T


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 40), density=st.floats(0, 1), directed=st.booleans(),
       seed=st.integers(0, 2**32 - 1))
def test_laplacian_dense_and_sparse_agree_and_rows_sum_to_zero(n, density, directed, seed):
    a = random_adjacency(n, density, directed, seed)
    top = T.from_adjacency(a.tolist(), n, directed=directed)
    dense, sparse = top.laplacian(sparse=False), top.laplacian(sparse=True)
    assert sp.issparse(sparse) and isinstance(dense, np.ndarray)
    np.testing.assert_allclose(sparse.toarray(), dense)
    np.testing.assert_allclose(dense.sum(axis=1), 0.0, atol=1e-12)
    np.testing.assert_allclose(dense - np.diag(np.diag(dense)), -a)


def test_edges_and_adjacency_give_the_same_graph():
    edges = [[0, 1], [1, 2, 0.5], [3, 0, 2.0]]
    a = np.zeros((4, 4))
    for i, j, *w in edges:
        a[i, j] = a[j, i] = w[0] if w else 1.0
    via_edges = T.from_config({"edges": edges}, 4)
    np.testing.assert_array_equal(via_edges.adjacency.toarray(), a)


def test_disconnected_graph_has_zero_connectivity():
    top = T.from_adjacency([[0, 1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 1], [0, 0, 1, 0]], 4)
    assert not top.is_connected()
    assert abs(top.algebraic_connectivity()) < 1e-12


@pytest.mark.parametrize("value, key, words", [
    ("rign", "topology.kind", "unknown topology"),
    ({"kind": "spanning_tree"}, "topology.kind", "path and star"),
    ({"kind": "ring", "centre": 1}, "topology.centre", "only a star"),
    ({"kind": "star", "centre": 9}, "topology.centre", "0..3"),
    ({"kind": "ring", "weight": -1}, "topology.weight", "> 0"),
    ({"kind": "ring", "colour": 1}, "topology.colour", "unknown key"),
    ({"kind": "ring", "adjacency": [[0]]}, "topology", "exactly one"),
    ({"adjacency": [[0, 1], [1, 0]]}, "topology.adjacency", "4 robots"),
    ({"adjacency": [[0, 1, 1, 1], [1, 0, 1], [1, 1, 0, 1], [1, 1, 1, 0]]},
     "topology.adjacency", "equally long rows"),
    ({"adjacency": [[0, 1, 1, 1]] * 3}, "topology.adjacency", "square"),
    ({"adjacency": [[0, -1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]},
     "topology.adjacency", "negative"),
    ({"adjacency": [[1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]},
     "topology.adjacency", "self-loop"),
    ({"adjacency": [[0, float("nan"), 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]},
     "topology.adjacency", "finite"),
    ({"adjacency": [[0, 1, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]]},
     "topology.adjacency", "directed = true"),
    ({"adjacency": [["a"] * 4] * 4}, "topology.adjacency", "numbers"),
    ({"adjacency": [["0", "1"], ["1", "0"]]}, "topology.adjacency", "numbers"),
    ({"adjacency": [[False, True], [True, False]]}, "topology.adjacency", "numbers"),
    ({"adjacency": [[0] * 4] * 4, "directed": "yes"}, "topology.directed", "true or false"),
    ({"edges": [[0, 7]]}, "topology.edges[0]", "not in 0..3"),
    ({"edges": [[2, 2]]}, "topology.edges[0]", "self-loop"),
    ({"edges": [[0]]}, "topology.edges[0]", "[i, j]"),
    ({"edges": [[0, 1], [1, 0]]}, "topology.edges[1]", "repeats topology.edges[0]"),
    (42, "topology", "kind name"),
])
def test_bad_configs_are_refused_naming_the_key(value, key, words):
    with pytest.raises(ConfigError) as err:
        T.from_config(value, 4)
    assert err.value.key == key
    assert words in err.value.reason
    assert str(err.value).startswith(f"{key}: ")


def test_ring_needs_three_robots():
    with pytest.raises(ConfigError, match="topology: ring"):
        T.from_config("ring", 2)


def test_directed_adjacency_is_kept_as_given():
    a = [[0, 1, 0], [0, 0, 1], [1, 0, 0]]
    top = T.from_config({"adjacency": a, "directed": True}, 3)
    assert top.directed
    np.testing.assert_array_equal(top.adjacency.toarray(), a)
    with pytest.raises(ValueError, match="directed"):
        top.algebraic_connectivity()


config_values = st.recursive(
    st.none() | st.booleans() | st.integers(-3, 5) | st.floats(allow_nan=True)
    | st.sampled_from(["ring", "star", "complete", "path", "tree", ""]),
    lambda inner: st.lists(inner, max_size=5)
    | st.dictionaries(st.sampled_from(["kind", "adjacency", "edges", "directed", "weight",
                                       "centre", "x"]), inner, max_size=4),
    max_leaves=20)


@settings(max_examples=300, deadline=None)
@given(value=config_values, n=st.integers(1, 5))
def test_any_config_value_gives_a_topology_or_a_config_error(value, n):
    try:
        top = T.from_config(value, n)
    except ConfigError as err:
        assert err.key.startswith("topology") and err.reason
        return
    a = top.adjacency.toarray()
    assert a.shape == (n, n) and np.all(a >= 0) and np.all(np.diag(a) == 0)
    assert top.directed or np.array_equal(a, a.T)


@settings(max_examples=150, deadline=None)
@given(matrix=arrays(float, st.tuples(st.integers(0, 5), st.integers(0, 5)),
                     elements=st.sampled_from([0.0, 1.0, 2.5, -1.0, float("nan"), float("inf")])),
       directed=st.booleans())
def test_any_matrix_gives_a_valid_topology_or_names_the_adjacency(matrix, directed):
    try:
        top = T.from_adjacency(matrix.tolist(), directed=directed)
    except ConfigError as err:
        assert err.key == "topology.adjacency"
        return
    assert matrix.shape[0] == matrix.shape[1] > 0
    assert np.all(np.isfinite(matrix)) and np.all(matrix >= 0) and not np.any(np.diag(matrix))
    np.testing.assert_array_equal(top.adjacency.toarray(), matrix)
