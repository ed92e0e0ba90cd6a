"""Theory beside measurement: each run's steady error as eq. 9 predicts it (control.theory),
with the per-robot disturbances read from the run without consensus on the same seed.

A seed's fleet draw, starts and noise are the same in every variant, so the run without
consensus shows each robot's own disturbance: with L = 0 the steady errors have mean b / α
and per-axis covariance Q / 2α, so their mean and cross-covariance between robots over the
steady window give b and Q (theory.disturbances_from_errors). The same b, Q then go
through each variant's graph (theory.steady_error).
"""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np

from mitotiani.control.theory import disturbances_from_errors, steady_error
from mitotiani.report.metrics import steady_mask
from mitotiani.runner.build import controller_topology
from mitotiani.runner.log import STAGE_TRACK, RunData


def _controller(run: RunData) -> dict:
    return run.meta.get("config", {}).get("controller", {})


def _steady_errors(run: RunData) -> np.ndarray:
    """(T, n, 2) error vectors over the run's steady window."""
    e = np.stack([run.col("ex"), run.col("ey")], axis=-1)
    return e[steady_mask(run.t, run.stage == STAGE_TRACK)]


def _laplacian(run: RunData) -> np.ndarray:
    n = len(run.robots)
    ctrl = _controller(run)
    if not ctrl.get("consensus", True):
        return np.zeros((n, n))
    keys = ("topology", "adjacency", "edges", "directed")
    graph = controller_topology(SimpleNamespace(**{k: ctrl.get(k) for k in keys}), n)
    return np.asarray(graph.laplacian(sparse=False))


def reference_runs(runs: list[RunData]) -> dict[int, RunData]:
    """By seed: the first run without consensus nor perturbation, the disturbances' source."""
    out: dict[int, RunData] = {}
    for run in runs:
        if not _controller(run).get("consensus", True) and not run.meta.get("perturbations"):
            out.setdefault(int(run.meta.get("seed", -1)), run)
    return out


def predicted_steady(run: RunData, reference: RunData | None) -> float:
    """The formation's steady error [m] eq. 9 predicts for `run` from the disturbances
    seen in `reference` (same seed, no consensus); NaN without one, for a perturbed run
    (its steady window follows no stationary law), or when the fleets differ."""
    if reference is None or run.meta.get("perturbations") or \
            len(reference.robots) != len(run.robots):
        return float("nan")
    errors = _steady_errors(reference)
    try:
        d = disturbances_from_errors(errors, float(_controller(reference)["alpha"]))
        return steady_error(_laplacian(run), float(_controller(run)["alpha"]), noise=d.noise,
                            bias=d.bias).formation
    except (KeyError, TypeError, ValueError):
        return float("nan")          # a log without a usable controller record
