"""A job's runs over seeds: per variant the mean and 95 % t-interval of each metric, the
paired differences between variants run on the same seeds (paired t-test and Wilcoxon
signed-rank), the theory's prediction beside the measured steady error, and each rendered
run against its fast twin (the same variant and seed in fast pose mode).

Runs are told apart by their meta (runner.suite.plan_runs): `variant`, `seed`, and
`sample` (false for a rendered twin, which is shown but not counted). Logs of a job
without these keys are one sample per run, each its own variant.
"""
from __future__ import annotations

import csv
import io
import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from mitotiani.report import stats
from mitotiani.report.table import ErrorRow, PerturbationRow, error_row, perturbation_row
from mitotiani.report.theory import predicted_steady, reference_runs
from mitotiani.runner.log import RunData

SEEDS_CSV, PAIRED_CSV, TWINS_CSV = "table_seeds.csv", "table_paired.csv", "table_twins.csv"


@dataclass
class Sample:
    run: RunData
    row: ErrorRow
    pert: PerturbationRow | None
    predicted: float = float("nan")      # theory's steady formation error [m]

    @property
    def seed(self) -> int:
        return int(self.run.meta.get("seed", -1))


@dataclass
class Variant:
    name: str
    samples: list[Sample] = field(default_factory=list)   # the statistics' runs, by seed
    shown: list[Sample] = field(default_factory=list)     # rendered twins

    @property
    def first(self) -> Sample:
        return (self.shown or self.samples)[0]

    @property
    def perturbations(self) -> list:
        return self.first.run.meta.get("perturbations") or []

    @property
    def seeds(self) -> list[int]:
        return [s.seed for s in self.samples]


# A metric over seeds: (label, csv name, value of a sample [m or s], seconds?).
Metric = tuple[str, str, Callable[[Sample], float], bool]
_NAN = float("nan")


def _formation(s: Sample) -> float:
    return s.row.formation


def _steady(s: Sample) -> float:
    return s.row.metrics.formation.steady_mean if s.row.metrics else _NAN


def base_metrics(n_agents: int) -> list[Metric]:
    out: list[Metric] = [
        ("formation", "formation_m", _formation, False),
        ("steady", "formation_steady_m", _steady, False),
        ("theory (steady)", "theory_steady_m", lambda s: s.predicted, False),
        ("converged at", "formation_convergence_s",
         lambda s: s.row.metrics.formation.convergence_s if s.row.metrics else _NAN, True),
        ("stage 1 end", "stage_end_m",
         lambda s: s.row.metrics.stage_end if s.row.metrics else _NAN, False),
        ("shape", "shape_m", lambda s: s.row.metrics.shape.tracking_mean if s.row.metrics
         else _NAN, False)]
    out += [(f"agent {i + 1}", f"agent {i + 1}_m",
             lambda s, i=i: s.row.per_agent[i] if i < len(s.row.per_agent) else _NAN, False)
            for i in range(n_agents)]
    return out


PERTURBATION_METRICS: list[Metric] = [
    ("mean after", "perturbation_mean_after_m", lambda s: s.pert.mean_after, False),
    ("peak after", "perturbation_peak_after_m", lambda s: s.pert.peak_after, False),
    ("others, mean after", "perturbation_others_mean_after_m",
     lambda s: s.pert.others_mean_after, False),
    ("agent peak", "perturbed_peak_m", lambda s: s.pert.agent_peak, False),
    ("agent recovery", "perturbed_recovery_s", lambda s: s.pert.agent_recovery_s, True),
    ("formation recovery", "formation_recovery_s", lambda s: s.pert.formation_recovery_s, True)]
# The paired comparisons: the paper's column and the steady error.
PAIRED_METRICS: list[Metric] = [("formation", "formation_m", _formation, False),
                                ("steady", "formation_steady_m", _steady, False)]


def group(runs: list[RunData], rows: list[ErrorRow] | None = None) -> list[Variant]:
    """The runs by variant, in the order the variants first appear; samples by seed.
    `rows`: their error rows when already computed (same order)."""
    rows = rows if rows is not None else [error_row(r) for r in runs]
    refs = reference_runs([r for r in runs if r.meta.get("sample", True)])
    variants: dict[str, Variant] = {}
    for run, row in zip(runs, rows):
        name = str(run.meta.get("variant", run.name))
        v = variants.setdefault(name, Variant(name))
        sample = Sample(run, row, perturbation_row(run))
        if run.meta.get("sample", True):
            sample.predicted = predicted_steady(run, refs.get(sample.seed))
            v.samples.append(sample)
        else:
            v.shown.append(sample)
    for v in variants.values():
        v.samples.sort(key=lambda s: s.seed)
    return [v for v in variants.values() if v.samples or v.shown]


def has_seeds(variants: list[Variant]) -> bool:
    """Is there any statistics over seeds to give (a variant with two samples or more)?"""
    return any(len(v.samples) > 1 for v in variants)


def showcase(variants: list[Variant]) -> list[RunData]:
    """One run per variant for the trajectories and the video: its first rendered twin,
    else its first seed."""
    return [v.first.run for v in variants]


def interval(v: Variant, metric: Metric) -> stats.Interval:
    return stats.t_interval([metric[2](s) for s in v.samples])


def metrics_of(v: Variant, n_agents: int) -> list[Metric]:
    extra = PERTURBATION_METRICS if all(s.pert is not None for s in v.samples) and \
        v.perturbations else []
    return base_metrics(n_agents) + extra


def pairs(variants: list[Variant]) -> list[tuple[Variant, Variant]]:
    """Every two variants with the same perturbations and seeds in common: consensus
    against none first (each topology vs no consensus), then the graphs among themselves."""
    out = []
    for a, b in itertools.combinations(variants, 2):
        if a.perturbations != b.perturbations or len(set(a.seeds) & set(b.seeds)) < 2:
            continue
        if not a.first.row.consensus and b.first.row.consensus:
            a, b = b, a
        out.append((a, b))
    out.sort(key=lambda ab: (bool(ab[0].perturbations), ab[0].first.row.consensus ==
                             ab[1].first.row.consensus))
    return out


def paired(a: Variant, b: Variant, metric: Metric) -> stats.PairedTest:
    common = sorted(set(a.seeds) & set(b.seeds))
    va = {s.seed: metric[2](s) for s in a.samples}
    vb = {s.seed: metric[2](s) for s in b.samples}
    return stats.paired_test([va[k] for k in common], [vb[k] for k in common])


@dataclass(frozen=True)
class Twin:
    variant: str
    seed: int
    rendered: float
    fast: float                  # the fast twin's value (NaN: no twin)
    interval: stats.Interval     # the fast samples' mean and CI

    @property
    def in_ci(self) -> bool:
        return self.interval.holds(self.rendered)

    @property
    def agrees(self) -> bool:
        """Rendered and fast differ by less than the CI's half-width: the pose mode moves
        the value less than the seeds' uncertainty of the mean."""
        return bool(abs(self.rendered - self.fast) <= self.interval.half)


def twins(variants: list[Variant]) -> list[Twin]:
    out = []
    for v in variants:
        fast = {s.seed: s for s in v.samples}
        for s in v.shown:
            twin = fast.get(s.seed)
            out.append(Twin(v.name, s.seed, _formation(s),
                            _formation(twin) if twin else _NAN,
                            interval(v, PAIRED_METRICS[0])))
    return out


# ------------------------------------------------------------------ text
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


def _n_agents(variants: list[Variant]) -> int:
    return max((len(s.row.per_agent) for v in variants for s in v.samples), default=0)


def markdown(variants: list[Variant]) -> str:
    n_agents = _n_agents(variants)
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
    cols = base_metrics(n_agents)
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
    perturbed = [v for v in variants if v.samples and len(metrics_of(v, 0)) > len(base_metrics(0))]
    if perturbed:
        out.write("\n## Perturbation runs over seeds [mm, s]\n\n| variant | consensus | seeds | "
                  + " | ".join(c[0] + (" [s]" if c[3] else "") for c in PERTURBATION_METRICS)
                  + " |\n|---|---|---:|" + "---:|" * len(PERTURBATION_METRICS) + "\n")
        for v in perturbed:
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
    n_agents = _n_agents(variants)
    rows = []
    for v in variants:
        if not v.samples:
            continue
        for m in metrics_of(v, n_agents):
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
