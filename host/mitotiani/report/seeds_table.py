"""The report over seeds as text: table.md's sections over seeds and their CSV files
(report.seeds gives the numbers; metres and seconds in the CSV, mm and s in Markdown)."""
from __future__ import annotations

import csv
import io

import numpy as np

from mitotiani.report import stats
from mitotiani.report.seeds import (PAIRED_METRICS, PERTURBATION_METRICS, Variant,
                                    base_metrics, interval, metrics_of, n_agents, paired,
                                    pairs, perturbed, twins)

SEEDS_CSV, PAIRED_CSV, TWINS_CSV = "table_seeds.csv", "table_paired.csv", "table_twins.csv"


def _value(v: float, seconds: bool) -> str:
    if not np.isfinite(v):
        return "n/a"
    return f"{v:.2f}" if seconds else f"{v * 1000:.1f}"


def _ci(i: stats.Interval, seconds: bool) -> str:
    if i.n == 0:
        return "n/a"
    if i.n == 1:
        return _value(i.mean, seconds)
    return f"{_value(i.mean, seconds)} ± {_value(i.half, seconds)}"


def _p(p: float) -> str:
    return "n/a" if not np.isfinite(p) else f"{p:.3g}"


def markdown(variants: list[Variant]) -> str:
    agents = n_agents(variants)
    seeds = sorted({k for v in variants for k in v.seeds})
    out = io.StringIO()
    out.write(f"## Over {len(seeds)} seeds: mean ± 95 % CI [mm, s]\n\n"
              f"Seeds {_seed_text(seeds)}, the same for every variant (the same starts, fleet "
              "draw and noise); Student's t-interval over the seeds (n − 1 degrees of "
              "freedom). formation = the tracking-stage mean (the paper's column); steady = "
              "its last half; theory = eq. 9's steady error with each robot's disturbance read "
              "from the run without consensus on the same seed (docs/experiments.md, Theory); "
              "stage 1 ends converged = the seeds whose formation error over the last 0.5 s "
              "of stage 1 was within 2× the steady error.\n\n")
    cols = base_metrics(agents)
    out.write("| variant | topology | consensus | seeds | " +
              " | ".join(c[0] + (" [s]" if c[3] else "") for c in cols) +
              " | stage 1 ends converged |\n")
    out.write("|---|---|---|---:|" + "---:|" * len(cols) + "---:|\n")
    for v in variants:
        if not v.samples:
            continue
        row = v.first.row
        ended = sum(bool(s.row.metrics and s.row.metrics.ends_converged) for s in v.samples)
        out.write(f"| {v.name} | {row.topology} | {'yes' if row.consensus else 'no'} | "
                  f"{len(v.samples)} | " +
                  " | ".join(_ci(interval(v, c), c[3]) for c in cols) +
                  f" | {ended}/{len(v.samples)} |\n")
    forced = [v for v in variants if perturbed(v)]
    if forced:
        out.write("\n## Perturbation runs over seeds [mm, s]\n\n| variant | consensus | seeds | "
                  + " | ".join(c[0] + (" [s]" if c[3] else "") for c in PERTURBATION_METRICS)
                  + " |\n|---|---|---:|" + "---:|" * len(PERTURBATION_METRICS) + "\n")
        for v in forced:
            out.write(f"| {v.name} | {'yes' if v.first.row.consensus else 'no'} | "
                      f"{len(v.samples)} | " + " | ".join(
                          _ci(interval(v, c), c[3]) for c in PERTURBATION_METRICS) + " |\n")
    ab = pairs(variants)
    if ab:
        out.write("\n## Paired differences between variants [mm]\n\nA − B on the seeds both "
                  "ran (each seed is a pair: the same starts, fleet and noise); mean ± 95 % CI "
                  "of the differences, two-sided p-values of the paired t-test "
                  "(scipy.stats.ttest_rel) and the Wilcoxon signed-rank test "
                  "(scipy.stats.wilcoxon).\n\n| A | B | metric | seeds | A − B | paired t p | "
                  "Wilcoxon p |\n|---|---|---|---:|---:|---:|---:|\n")
        for a, b in ab:
            for m in PAIRED_METRICS:
                t = paired(a, b, m)
                out.write(f"| {a.name} | {b.name} | {m[0]} | {t.difference.n} | "
                          f"{_ci(t.difference, m[3])} | {_p(t.t_p)} | {_p(t.wilcoxon_p)} |\n")
    tw = twins(variants)
    if tw:
        out.write("\n## Rendered runs against their fast twins [mm]\n\nFormation error over "
                  "the tracking stage; the twin is the same variant and seed in fast pose mode. "
                  "agrees = |rendered − twin| within the half-width of the fast CI.\n\n"
                  "| variant | seed | rendered | fast twin | rendered − twin | fast mean ± CI | "
                  "rendered in the fast CI | agrees |\n|---|---:|---:|---:|---:|---:|---|---|\n")
        for t in tw:
            out.write(f"| {t.variant} | {t.seed} | {_value(t.rendered, False)} | "
                      f"{_value(t.fast, False)} | {_value(t.rendered - t.fast, False)} | "
                      f"{_ci(t.interval, False)} | {'yes' if t.in_ci else 'no'} | "
                      f"{'yes' if t.agrees else 'no'} |\n")
    return out.getvalue()


def _seed_text(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[-1] + 1)) and len(seeds) > 2:
        return f"{seeds[0]}–{seeds[-1]}"
    return ", ".join(map(str, seeds))


def _csv(header: list[str], rows: list[list]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    w.writerows([[repr(float(c)) if isinstance(c, (float, np.floating)) else c for c in r]
                 for r in rows])
    return out.getvalue()


def seeds_csv(variants: list[Variant]) -> str:
    """One row per variant and metric: mean, CI bounds and number of seeds (m, s)."""
    agents = n_agents(variants)
    rows = []
    for v in variants:
        if not v.samples:
            continue
        for m in metrics_of(v, agents):
            i = interval(v, m)
            rows.append([v.name, v.first.row.topology, int(v.first.row.consensus), m[1],
                         i.n, i.mean, i.low, i.high])
    return _csv(["variant", "topology", "consensus", "metric", "seeds", "mean", "low", "high"],
                rows)


def paired_csv(variants: list[Variant]) -> str:
    rows = []
    for a, b in pairs(variants):
        for m in PAIRED_METRICS:
            t = paired(a, b, m)
            d = t.difference
            rows.append([a.name, b.name, m[1], d.n, d.mean, d.low, d.high, t.t_p, t.wilcoxon_p])
    return _csv(["a", "b", "metric", "seeds", "mean_difference", "low", "high", "t_test_p",
                 "wilcoxon_p"], rows)


def twins_csv(variants: list[Variant]) -> str:
    rows = [[t.variant, t.seed, t.rendered, t.fast, t.interval.mean, t.interval.low,
             t.interval.high, int(t.in_ci), int(t.agrees)] for t in twins(variants)]
    return _csv(["variant", "seed", "rendered_formation_m", "fast_twin_formation_m",
                 "fast_mean_m", "fast_low_m", "fast_high_m", "in_fast_ci", "agrees"], rows)
