"""Directed graphs from a config: `controller.directed` with an adjacency or an edge list,
passed through to the controller's Laplacian; asymmetric graphs need it said explicitly."""
from __future__ import annotations

import copy

import numpy as np
import pytest

from mitotiani.runner.build import build_controller
from mitotiani.runner.checks import check_config
from mitotiani.runner.config import ConfigError, parse_config, read_toml

from simcases import run_recorded

PAPER, _, _ = read_toml(None)
# Agent i listens to agent i+1 only: a directed ring (an asymmetric adjacency).
DIRECTED_RING = [[0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1], [1, 0, 0, 0]]


def with_controller(duration_s: float = 60.0, **controller) -> dict:
    d = copy.deepcopy(PAPER)
    d.pop("variants")
    d["experiment"].update(duration_s=duration_s, name="test", seed=5)
    del d["controller"]["topology"]
    d["controller"].update(controller)
    return d


def checked(d: dict):
    cfg = parse_config(d, "test.toml")
    check_config(cfg, simulated=True)
    return cfg


def refused(d: dict) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        checked(d)
    return info.value


def test_asymmetric_adjacency_without_directed_is_refused_naming_the_key():
    err = refused(with_controller(adjacency=DIRECTED_RING))
    assert err.key == "controller.adjacency"
    assert "directed = true" in err.reason and "symmetric" in err.reason


@pytest.mark.parametrize("graph", [
    {"adjacency": DIRECTED_RING},
    {"edges": [[0, 1], [1, 2], [2, 3], [3, 0]]},
])
def test_directed_graph_reaches_the_controller_laplacian(graph):
    cfg = checked(with_controller(directed=True, **graph))
    ctrl = build_controller(cfg)
    lap = ctrl.topology.laplacian(sparse=False)
    assert ctrl.topology.directed
    # row i: agent i listens to i+1 only (L = D - A)
    expect = np.eye(4) - np.roll(np.eye(4), 1, axis=1)
    np.testing.assert_array_equal(lap, expect)


def test_undirected_edges_go_both_ways():
    cfg = checked(with_controller(edges=[[0, 1], [1, 2], [2, 3]]))
    lap = build_controller(cfg).topology.laplacian(sparse=False)
    np.testing.assert_array_equal(lap, lap.T)
    assert lap[1, 1] == 2 and lap[0, 0] == 1


def test_bad_edge_is_refused_naming_the_edge():
    err = refused(with_controller(edges=[[0, 1], [1, 7]], directed=True))
    assert err.key == "controller.edges[1]" and "0..3" in err.reason


@pytest.mark.parametrize("controller,key", [
    ({"topology": "ring", "directed": True}, "controller.directed"),
    ({"adjacency": DIRECTED_RING, "directed": "yes"}, "controller.directed"),
    ({"adjacency": DIRECTED_RING, "edges": [[0, 1]]}, "controller.edges"),
])
def test_misused_graph_keys_are_refused(controller, key):
    assert refused(with_controller(**controller)).key == key


def test_a_variant_can_be_directed():
    d = with_controller(topology="full")
    d["variants"] = [{"name": "full"},
                     {"name": "directed_ring", "adjacency": DIRECTED_RING, "directed": True}]
    runs = checked(d).runs()
    assert not build_controller(runs[0]).topology.directed
    assert build_controller(runs[1]).topology.directed


def test_a_directed_ring_runs_and_converges(tmp_path):
    cfg = checked(with_controller(duration_s=12.0, adjacency=DIRECTED_RING, directed=True))
    rec = run_recorded(cfg, tmp_path)
    assert rec.result is not None and not rec.interrupted
    err = rec.data.col("err")
    assert np.all(np.isfinite(err))
    first, last = err[: cfg.n].mean(), err[-cfg.n:].mean()
    # from random starts to the formation: the directed loop is Hurwitz too
    assert last < 0.2 * first, (first, last)
