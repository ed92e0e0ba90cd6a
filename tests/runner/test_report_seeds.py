"""The report over seeds: t-intervals, paired tests, the grouping of a job's runs by
variant and seed, the theory's prediction from the run without consensus, and the files."""
from __future__ import annotations

import csv

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from scipy import stats as sps

from mitotiani.control import topology
from mitotiani.control.theory import steady_error
from mitotiani.report import seeds, seeds_table, stats, write_report
from mitotiani.runner.log import read_run

from synthetic import write_synthetic_run

values = st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=2, max_size=12)


@settings(max_examples=60, deadline=None)
@given(values)
def test_t_interval_is_scipys(xs):
    i = stats.t_interval(xs)
    assert i.n == len(xs) and i.low <= i.mean <= i.high
    if np.std(xs) > 1e-9:
        low, high = sps.t.interval(stats.CONFIDENCE, len(xs) - 1, np.mean(xs), sps.sem(xs))
        assert i.low == pytest.approx(low, abs=1e-12) and i.high == pytest.approx(high, abs=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(1, 8), st.integers(1, 5), st.integers(0, 2**31 - 1))
def test_bands_over_time_are_the_interval_of_each_column(rows, cols, seed):
    x = np.random.default_rng(seed).normal(size=(rows, cols))
    x[0, 0] = np.nan                                      # an unseen frame is left out
    mean, low, high = stats.t_bands(x, axis=0)
    for j in range(cols):
        i = stats.t_interval(x[:, j])
        np.testing.assert_allclose([mean[j], low[j], high[j]], [i.mean, i.low, i.high],
                                   equal_nan=True)


@settings(max_examples=60, deadline=None)
@given(values, st.integers(0, 2**31 - 1))
def test_paired_test_is_antisymmetric_and_scipys(a, seed):
    a = np.array(a)
    b = a + np.random.default_rng(seed).normal(0.0, 0.1, len(a))
    ab, ba = stats.paired_test(a, b), stats.paired_test(b, a)
    assert ab.difference.mean == pytest.approx(-ba.difference.mean)
    assert ab.t_p == pytest.approx(ba.t_p) and ab.wilcoxon_p == pytest.approx(ba.wilcoxon_p)
    assert ab.t_p == pytest.approx(sps.ttest_rel(a, b).pvalue)
    assert 0.0 <= ab.wilcoxon_p <= 1.0


def test_paired_test_without_pairs_or_differences():
    one = stats.paired_test([1.0, np.nan], [2.0, 3.0])
    assert one.difference.n == 1 and np.isnan(one.t_p) and np.isnan(one.wilcoxon_p)
    same = stats.paired_test([1.0, 2.0, 3.0], [1.0, 2.0, 3.0])
    assert same.difference.mean == 0.0 and same.wilcoxon_p == 1.0
    with pytest.raises(ValueError, match="must match"):
        stats.paired_test([1.0], [1.0, 2.0])


# The paper's job in miniature: (variant, topology, consensus, perturbed), 3 seeds each;
# agent i of seed s in variant v sits (i + 1) * level(v, s) mm off its reference.
VARIANTS = [("full", "full", True, False), ("ring", "ring", True, False),
            ("tree", "tree", True, False), ("alone", "full", False, False),
            ("kick", "full", True, True), ("kick_alone", "full", False, True)]
SEEDS = (3, 4, 5)
PERT = {"agent": 2, "t0": 2.0, "t1": 2.5, "reference": [0.0, 0.0]}


def level(k: int, seed: int) -> float:
    return 0.001 * (1 + k + 0.3 * seed + 0.1 * (seed % 2) * k)


@pytest.fixture
def job(tmp_path):
    for k, (name, graph, consensus, perturbed) in enumerate(VARIANTS):
        for seed in SEEDS:
            write_synthetic_run(tmp_path, f"{name}_seed{seed}", level(k, seed) * np.arange(1, 5),
                                topology=graph, consensus=consensus,
                                perturbation=PERT if perturbed else None,
                                tags={"variant": name, "seed": seed, "sample": True})
        # seed 3 also "rendered": 0.2 mm more on every agent
        write_synthetic_run(tmp_path, f"{name}_seed3_rendered",
                            (level(k, 3) + 0.0002) * np.arange(1, 5), topology=graph,
                            consensus=consensus, perturbation=PERT if perturbed else None,
                            tags={"variant": name, "seed": 3, "sample": False})
    names = [f"{v[0]}_seed{s}" for v in VARIANTS for s in SEEDS] + \
        [f"{v[0]}_seed3_rendered" for v in VARIANTS]
    return tmp_path, [read_run(tmp_path, n) for n in names]


def test_runs_are_grouped_by_variant_with_the_twins_apart(job):
    _, runs = job
    variants = seeds.group(runs)
    assert [v.name for v in variants] == [v[0] for v in VARIANTS]
    for v in variants:
        assert v.seeds == list(SEEDS) and [s.seed for s in v.shown] == [3]
    assert [r.name for r in seeds.showcase(variants)] == [f"{v[0]}_seed3_rendered" for v in VARIANTS]


def test_pairs_are_each_graph_against_none_then_graphs_then_the_perturbation(job):
    _, runs = job
    got = [(a.name, b.name) for a, b in seeds.pairs(seeds.group(runs))]
    assert got == [("full", "alone"), ("ring", "alone"), ("tree", "alone"),
                   ("full", "ring"), ("full", "tree"), ("ring", "tree"), ("kick", "kick_alone")]


def test_the_tables_over_seeds_hold_the_known_means(job):
    out, runs = job
    paths = write_report(out, runs)
    rows = list(csv.DictReader(paths["table_seeds"].open()))
    by = {(r["variant"], r["metric"]): r for r in rows}
    for k, (name, *_rest) in enumerate(VARIANTS):
        want = stats.t_interval([2.5 * level(k, s) for s in SEEDS])   # mean of 1..4 x level
        r = by[(name, "formation_m")]
        assert int(r["seeds"]) == 3
        np.testing.assert_allclose([float(r["mean"]), float(r["low"]), float(r["high"])],
                                   [want.mean, want.low, want.high], rtol=1e-9)
    paired = {(r["a"], r["b"], r["metric"]): r for r in csv.DictReader(paths["table_paired"].open())}
    d = [2.5 * (level(0, s) - level(3, s)) for s in SEEDS]
    r = paired[("full", "alone", "formation_m")]
    assert float(r["mean_difference"]) == pytest.approx(np.mean(d))
    assert float(r["t_test_p"]) == pytest.approx(sps.ttest_rel(
        [2.5 * level(0, s) for s in SEEDS], [2.5 * level(3, s) for s in SEEDS]).pvalue)
    twins = list(csv.DictReader(paths["table_twins"].open()))
    assert len(twins) == len(VARIANTS)
    for t in twins:
        assert float(t["rendered_formation_m"]) - float(t["fast_twin_formation_m"]) == \
            pytest.approx(2.5 * 0.0002)
    md = paths["table_md"].read_text()
    assert "## Over 3 seeds: mean ± 95 % CI" in md and "| kick | kick_alone | formation | 3 |" in md


def test_theory_reads_the_disturbances_from_the_run_without_consensus(job):
    _, runs = job
    variants = {v.name: v for v in seeds.group(runs)}
    for seed_index, seed in enumerate(SEEDS):
        # constant errors e_i along x without consensus: b_i = α e_i, no noise
        e = level(3, seed) * np.arange(1, 5)
        alone = variants["alone"].samples[seed_index]
        assert alone.predicted == pytest.approx(np.mean(e))             # itself, exactly
        lap = np.asarray(topology.ring(4).laplacian(sparse=False))
        bias = np.column_stack([0.25 * e, np.zeros(4)])
        want = steady_error(lap, 0.25, bias=bias).formation
        assert variants["ring"].samples[seed_index].predicted == pytest.approx(want)
        assert np.isnan(variants["kick"].samples[seed_index].predicted)  # perturbed


def test_one_run_per_variant_keeps_the_plain_report(tmp_path):
    write_synthetic_run(tmp_path, "a", np.array([0.01, 0.02]))
    write_synthetic_run(tmp_path, "b", np.array([0.01, 0.03]), consensus=False)
    paths = write_report(tmp_path, [read_run(tmp_path, "a"), read_run(tmp_path, "b")])
    assert "table_seeds" not in paths and not (tmp_path / seeds_table.SEEDS_CSV).exists()
    assert "Over" not in paths["table_md"].read_text()
