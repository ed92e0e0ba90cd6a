"""A job's runs over seeds: per variant the mean and 95 % t-interval of each metric, the
paired differences between variants run on the same seeds (paired t-test and Wilcoxon
signed-rank), the theory's prediction beside the measured steady error, and each rendered
run against its fast twin (the same variant and seed in fast pose mode).

Runs are told apart by their meta (runner.suite.plan_runs): `variant`, `seed`, and
`sample` (false for a rendered twin, which is shown but not counted). Logs of a job
without these keys are one sample per run, each its own variant.
"""
from __future__ import annotations

import itertools
from collections.abc import Callable
from dataclasses import dataclass, field

from mitotiani.report import stats
from mitotiani.report.table import ErrorRow, PerturbationRow, error_row, perturbation_row
from mitotiani.report.theory import predicted_steady, reference_runs
from mitotiani.runner.log import RunData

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


FORMATION: Metric = ("formation", "formation_m", lambda s: s.row.formation, False)
STEADY: Metric = ("steady", "formation_steady_m",
                  lambda s: s.row.metrics.formation.steady_mean if s.row.metrics else _NAN, False)


def base_metrics(n_agents: int) -> list[Metric]:
    out: list[Metric] = [
        FORMATION, STEADY,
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
PAIRED_METRICS: list[Metric] = [FORMATION, STEADY]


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


def perturbed(v: Variant) -> bool:
    """Does every sample of v have the perturbation metrics?"""
    return bool(v.samples and v.perturbations and all(s.pert is not None for s in v.samples))


def metrics_of(v: Variant, n_agents: int) -> list[Metric]:
    return base_metrics(n_agents) + (PERTURBATION_METRICS if perturbed(v) else [])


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
            value = FORMATION[2]
            out.append(Twin(v.name, s.seed, value(s), value(twin) if twin else _NAN,
                            interval(v, FORMATION)))
    return out


def n_agents(variants: list[Variant]) -> int:
    return max((len(s.row.per_agent) for v in variants for s in v.samples), default=0)
