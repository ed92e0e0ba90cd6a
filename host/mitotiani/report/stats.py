"""Statistics over seeds: Student's t-interval of a mean and paired tests of two variants
run on the same seeds (scipy.stats). Shared by the report and the sweep's plots."""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import stats

CONFIDENCE = 0.95


@dataclass(frozen=True)
class Interval:
    mean: float
    low: float
    high: float
    n: int                       # finite values the interval is made of

    @property
    def half(self) -> float:
        return 0.5 * (self.high - self.low)

    def holds(self, value: float) -> bool:
        return bool(self.low <= value <= self.high)


def t_bands(values: np.ndarray, axis: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(mean, low, high) of the CONFIDENCE t-interval of the mean along `axis`, NaN values
    left out; where fewer than two values remain the band is the mean itself."""
    values = np.asarray(values, dtype=float)
    finite = np.isfinite(values)
    n = finite.sum(axis=axis)
    with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)       # all-NaN columns
        mean = np.nanmean(values, axis=axis)
        sem = np.nanstd(values, axis=axis, ddof=1) / np.sqrt(n)
        half = stats.t.ppf((1 + CONFIDENCE) / 2, np.maximum(n - 1, 1)) * sem
    half = np.where(n >= 2, half, 0.0)
    return mean, mean - half, mean + half


def t_interval(values) -> Interval:
    """The CONFIDENCE t-interval of the mean of the finite values (n − 1 degrees of
    freedom); one value: no band; none: NaN."""
    values = np.asarray(values, dtype=float).ravel()
    mean, low, high = t_bands(values)
    return Interval(float(mean), float(low), float(high), int(np.isfinite(values).sum()))


@dataclass(frozen=True)
class PairedTest:
    difference: Interval         # t-interval of the mean of a − b over the paired seeds
    t_p: float                   # two-sided paired t-test (scipy.stats.ttest_rel)
    wilcoxon_p: float            # two-sided Wilcoxon signed-rank test; NaN if undefined


def paired_test(a, b) -> PairedTest:
    """a[k] against b[k] (the same seed k); pairs where either is not finite are left out.
    p-values are NaN with fewer than two pairs; Wilcoxon's is 1 when every pair is equal."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape:
        raise ValueError(f"paired values must match, got {a.shape} and {b.shape}")
    keep = np.isfinite(a) & np.isfinite(b)
    a, b = a[keep], b[keep]
    diff = t_interval(a - b)
    if len(a) < 2:
        return PairedTest(diff, float("nan"), float("nan"))
    if not np.any(a - b):
        return PairedTest(diff, float("nan"), 1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)       # equal differences: t is inf
        t_p = float(stats.ttest_rel(a, b).pvalue)
        w_p = float(stats.wilcoxon(a, b).pvalue)
    return PairedTest(diff, t_p, w_p)
