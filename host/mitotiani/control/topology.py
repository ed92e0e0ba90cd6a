"""Communication topologies between agents: the named graphs of the paper, any weighted
(possibly directed) adjacency from a config, and the graph Laplacian L = D − A.

Convention: ``a_ij`` is the weight with which agent i uses agent j's error (row i lists
whom agent i listens to), so u_ic,i = −Σ_j a_ij (e_i − e_j) = −(L e)_i with
L = diag(A 1) − A. For an undirected graph A is symmetric.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any
from collections.abc import Mapping, Sequence

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla

from mitotiani.control.errors import ConfigError

KINDS = ("complete", "ring", "path", "star")
_ALIASES = {"fully_connected": "complete", "full": "complete", "cycle": "ring", "line": "path"}
# Above this many agents `laplacian()` defaults to scipy.sparse and spectra use sparse solvers.
SPARSE_ABOVE = 256
DENSE_EIG_LIMIT = 1500


@dataclass(frozen=True, eq=False)
class Topology:
    """A weighted graph over ``n`` agents; ``adjacency`` is an n×n CSR array, ``a_ij ≥ 0``."""

    name: str
    adjacency: sp.csr_array
    directed: bool = False

    @property
    def n(self) -> int:
        return self.adjacency.shape[0]

    def laplacian(self, sparse: bool | None = None) -> np.ndarray | sp.csr_array:
        """L = diag(A 1) − A; dense ndarray or CSR array (default: sparse when n > 256)."""
        if sparse is None:
            sparse = self.n > SPARSE_ABOVE
        degree = np.asarray(self.adjacency.sum(axis=1)).ravel()
        lap = sp.diags_array(degree, format="csr") - self.adjacency
        return sp.csr_array(lap) if sparse else lap.toarray()

    def laplacian_eigenvalues(self) -> np.ndarray:
        """All eigenvalues of L (real and sorted if undirected, complex if directed)."""
        lap = self.laplacian(sparse=False)
        if not self.directed:
            return np.linalg.eigvalsh(lap)
        return np.linalg.eigvals(lap)

    def algebraic_connectivity(self) -> float:
        """λ₂ of L (Fiedler value): > 0 exactly when the undirected graph is connected."""
        if self.directed:
            raise ValueError(f"topology {self.name!r} is directed: algebraic connectivity is "
                             "defined here for undirected graphs; use laplacian_eigenvalues()")
        if self.n < 2:
            raise ValueError("algebraic connectivity needs at least 2 agents")
        if self.n <= DENSE_EIG_LIMIT:
            return float(np.linalg.eigvalsh(self.laplacian(sparse=False))[1])
        # Shift-invert just left of 0: L − σI is positive definite, the two nearest are λ₁, λ₂.
        vals = spla.eigsh(self.laplacian(sparse=True).tocsc(), k=2, sigma=-1e-3,
                          which="LM", return_eigenvectors=False)
        return float(np.sort(vals)[1])

    def is_connected(self) -> bool:
        """Connected (weakly, for a directed graph)."""
        count, _ = csgraph.connected_components(self.adjacency, directed=self.directed,
                                                connection="weak")
        return count == 1


def _check_n(n: Any, key: str, minimum: int = 1) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < minimum:
        raise ConfigError(key, f"needs an integer number of robots ≥ {minimum}, got {n!r}")
    return int(n)


def _check_weight(weight: Any, key: str) -> float:
    ok = not isinstance(weight, bool) and isinstance(weight, (int, float, np.number))
    try:
        value = float(weight) if ok else math.nan
    except OverflowError:   # a Python int beyond float range
        value = math.inf
    if not (math.isfinite(value) and value > 0):
        raise ConfigError(key, f"must be a finite number > 0, got {weight!r}")
    return value


def _from_edges(name: str, n: int, rows: np.ndarray, cols: np.ndarray, weight: float,
                directed: bool = False) -> Topology:
    if not directed:
        rows, cols = np.concatenate([rows, cols]), np.concatenate([cols, rows])
    adj = sp.csr_array((np.full(rows.size, weight), (rows, cols)), shape=(n, n))
    return Topology(name, adj, directed)


def complete(n: int, weight: float = 1.0) -> Topology:
    """Every agent talks to every other one."""
    n = _check_n(n, "topology.n")
    rows, cols = np.triu_indices(n, k=1)
    return _from_edges("complete", n, rows, cols, _check_weight(weight, "topology.weight"))


def ring(n: int, weight: float = 1.0) -> Topology:
    """Agent i talks to i−1 and i+1 (mod n)."""
    n = _check_n(n, "topology.n", minimum=3)
    i = np.arange(n)
    return _from_edges("ring", n, i, (i + 1) % n, _check_weight(weight, "topology.weight"))


def path(n: int, weight: float = 1.0) -> Topology:
    """Spanning tree 0 — 1 — … — n−1."""
    n = _check_n(n, "topology.n")
    i = np.arange(n - 1)
    return _from_edges("path", n, i, i + 1, _check_weight(weight, "topology.weight"))


def star(n: int, centre: int = 0, weight: float = 1.0) -> Topology:
    """Spanning tree: agent ``centre`` talks to every other one."""
    n = _check_n(n, "topology.n")
    if isinstance(centre, bool) or not isinstance(centre, (int, np.integer)) \
            or not 0 <= centre < n:
        raise ConfigError("topology.centre", f"must be an agent index in 0..{n - 1}, got {centre!r}")
    leaves = np.delete(np.arange(n), centre)
    return _from_edges("star", n, np.full(leaves.size, centre), leaves,
                       _check_weight(weight, "topology.weight"))


def from_adjacency(matrix: Any, n: int | None = None, directed: bool = False,
                   key: str = "topology.adjacency", name: str = "adjacency") -> Topology:
    """A topology from an n×n weight matrix (list of lists, ndarray or scipy.sparse).

    Refuses non-square or wrongly sized matrices, non-numbers, NaN/inf, negative weights,
    self-loops, and an asymmetric matrix unless ``directed`` is set.
    """
    if sp.issparse(matrix):
        adj = sp.csr_array(matrix, dtype=float)
        adj.sum_duplicates()
        coo = adj.tocoo()
        values, where = coo.data, (coo.row, coo.col)
    else:
        try:
            raw = np.asarray(matrix)
        except ValueError:     # ragged rows
            raw = np.empty(0, dtype=object)
        if raw.dtype.kind not in "iuf":   # strings, booleans, ragged rows, None
            raise ConfigError(key, "must be a list of equally long rows of numbers "
                                   "(an n×n matrix)")
        dense = raw.astype(float)
        if dense.ndim != 2 or dense.shape[0] != dense.shape[1]:
            raise ConfigError(key, f"must be a square n×n matrix, got shape {dense.shape}")
        adj = None
        values, where = dense, None
    shape = adj.shape if adj is not None else dense.shape
    if adj is not None and shape[0] != shape[1]:
        raise ConfigError(key, f"must be a square n×n matrix, got shape {shape}")
    if n is not None and shape[0] != n:
        raise ConfigError(key, f"is {shape[0]}×{shape[1]} but there are {n} robots; "
                               f"give one row and one column per robot")
    if shape[0] == 0:
        raise ConfigError(key, "is empty; give one row and one column per robot")

    def at(flat_index: int) -> str:
        if where is None:
            i, j = np.unravel_index(flat_index, shape)
        else:
            i, j = where[0][flat_index], where[1][flat_index]
        return f"[{i}][{j}]"

    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ConfigError(key, f"entry {at(bad[0])} is {values.flat[bad[0]]}; every weight "
                               "must be a finite number")
    bad = np.flatnonzero(values < 0)
    if bad.size:
        raise ConfigError(key, f"entry {at(bad[0])} = {values.flat[bad[0]]:g} is negative; "
                               "weights must be ≥ 0 (0 = not connected)")
    if adj is None:
        adj = sp.csr_array(dense)
    diag = adj.diagonal()
    if np.any(diag != 0):
        i = int(np.flatnonzero(diag)[0])
        raise ConfigError(key, f"entry [{i}][{i}] = {diag[i]:g} is a self-loop; the diagonal "
                               "must be 0")
    adj.eliminate_zeros()
    asym = abs(adj - adj.T)
    if not directed and asym.nnz and asym.max() > 0:
        r, c = asym.nonzero()
        i, j = int(r[0]), int(c[0])
        raise ConfigError(key, f"is not symmetric (a[{i}][{j}] = {adj[i, j]:g} but "
                               f"a[{j}][{i}] = {adj[j, i]:g}); make it symmetric, or set "
                               "directed = true for a directed graph")
    return Topology(name, adj, bool(directed))


def from_edges(edges: Sequence[Sequence[float]], n: int, directed: bool = False,
               key: str = "topology.edges") -> Topology:
    """A topology from ``[[i, j], [i, j, weight], …]`` (i listens to j; both ways if undirected)."""
    n = _check_n(n, key)
    rows, cols, weights = [], [], []
    seen: dict[tuple[int, int], int] = {}
    for k, edge in enumerate(edges):
        if not isinstance(edge, (list, tuple)) or len(edge) not in (2, 3):
            raise ConfigError(f"{key}[{k}]", f"must be [i, j] or [i, j, weight], got {edge!r}")
        i, j = edge[0], edge[1]
        for idx in (i, j):
            if isinstance(idx, bool) or not isinstance(idx, (int, np.integer)) \
                    or not 0 <= idx < n:
                raise ConfigError(f"{key}[{k}]", f"agent index {idx!r} is not in 0..{n - 1}")
        weight = _check_weight(edge[2] if len(edge) == 3 else 1.0, f"{key}[{k}]")
        if i == j:
            raise ConfigError(f"{key}[{k}]", f"edge [{i}, {j}] is a self-loop")
        pair = (i, j) if directed else (min(i, j), max(i, j))
        if pair in seen:
            raise ConfigError(f"{key}[{k}]", f"edge [{i}, {j}] repeats {key}[{seen[pair]}]; "
                                             "list each edge once (undirected edges go both ways)")
        seen[pair] = k
        rows.append(i), cols.append(j), weights.append(weight)
        if not directed:
            rows.append(j), cols.append(i), weights.append(weight)
    adj = sp.csr_array((np.asarray(weights, float), (np.asarray(rows, int),
                                                     np.asarray(cols, int))), shape=(n, n))
    return from_adjacency(adj, n, directed, key, name="edges")


def from_config(value: str | Mapping[str, Any], n: int, key: str = "topology") -> Topology:
    """A topology from a config value.

    Either a kind name (``"ring"``) or a table: ``{kind = "star", centre = 0, weight = 1}``,
    ``{adjacency = [[0, 1], [1, 0]], directed = false}`` or
    ``{edges = [[0, 1], [1, 2, 0.5]], directed = false}``.
    """
    if isinstance(value, str):
        value = {"kind": value}
    if not isinstance(value, Mapping):
        raise ConfigError(key, f"must be a kind name ({', '.join(KINDS)}) or a table, "
                               f"got {value!r}")
    given = [k for k in ("kind", "adjacency", "edges") if k in value]
    if len(given) != 1:
        raise ConfigError(key, "give exactly one of kind, adjacency or edges"
                          + (f" (got {', '.join(given)})" if given else ""))
    allowed = {"kind": {"kind", "weight", "centre"}, "adjacency": {"adjacency", "directed"},
               "edges": {"edges", "directed"}}[given[0]]
    unknown = sorted(set(value) - allowed)
    if unknown:
        raise ConfigError(f"{key}.{unknown[0]}", f"unknown key here; allowed: {sorted(allowed)}")
    directed = value.get("directed", False)
    if not isinstance(directed, bool):
        raise ConfigError(f"{key}.directed", f"must be true or false, got {directed!r}")
    if "adjacency" in value:
        return from_adjacency(value["adjacency"], n, directed, f"{key}.adjacency")
    if "edges" in value:
        if not isinstance(value["edges"], (list, tuple)):
            raise ConfigError(f"{key}.edges", "must be a list of [i, j] or [i, j, weight]")
        return from_edges(value["edges"], n, directed, f"{key}.edges")
    kind = value["kind"]
    kind = _ALIASES.get(kind, kind) if isinstance(kind, str) else kind
    if kind not in KINDS:
        hint = (" (path and star are both spanning trees: pick one)"
                if isinstance(kind, str) and "tree" in kind else "")
        raise ConfigError(f"{key}.kind", f"unknown topology {value['kind']!r}{hint}; choose "
                                         f"one of {', '.join(KINDS)}, or give {key}.adjacency")
    weight = value.get("weight", 1.0)
    _check_weight(weight, f"{key}.weight")
    if kind == "star":
        centre = value.get("centre", 0)
        try:
            return star(n, centre, weight)
        except ConfigError as exc:
            raise ConfigError(f"{key}.centre", exc.reason) from None
    if "centre" in value:
        raise ConfigError(f"{key}.centre", f"only a star has a centre, not a {kind}")
    try:
        return {"complete": complete, "ring": ring, "path": path}[kind](n, weight)
    except ConfigError as exc:
        raise ConfigError(key, f"{kind}: {exc.reason}") from None
