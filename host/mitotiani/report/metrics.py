"""The metrics of one run, per agent and of the formation (defined in docs/experiments.md).

Two errors per agent and frame: the absolute error ‖e_i‖ = ‖ξ_i − ξ_iD‖, and the shape
error ‖e_i − ē‖, where ē is the mean error vector of the agents seen: what is left once the
formation's common offset is taken out (consensus trades one for the other). The formation
value of either is the mean over the agents seen at that frame. Each of these signals gets
the same metrics (``SignalMetrics``). Frames where an agent is not seen (NaN) are left out.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mitotiani.runner.log import STAGE_TRACK, RunData

# Steady state: the last half of the tracking stage (the first half holds what is left of
# the convergence and the perturbation; the paper's runs have no event in the second half).
STEADY_FRACTION = 0.5
# "Converged" and "recovered": within this factor of the reference error (steady state, or
# the error before the perturbation): well above the frame-to-frame noise of a few mm.
SETTLE_FACTOR = 2.0
# The error before a perturbation: its mean over this long before t0, inside tracking.
BEFORE_S = 5.0
# "At the end of stage 1": the formation error's mean over its last this long (a few
# frames, so that one frame's detection noise does not decide it).
STAGE_END_S = 0.5


@dataclass(frozen=True)
class SignalMetrics:
    """Metrics of one error signal [m, s]; NaN where undefined (no perturbation, no frames)."""
    tracking_mean: float   # mean over the tracking stage (the paper's table)
    steady_mean: float     # mean over the last STEADY_FRACTION of the tracking stage
    convergence_s: float   # run time from which it stays within SETTLE_FACTOR x steady
                           # (until the first perturbation starts); inf: never
    integral_m_s: float    # ∫ error dt over the whole run (trapezoid over the frames)
    peak: float            # perturbation runs: max from t0 on
    before: float          # perturbation runs: mean over the BEFORE_S before t0
    recovery_s: float      # perturbation runs: time after t1 until it stays within
                           # SETTLE_FACTOR x before; 0: never left it; inf: not in the run


@dataclass(frozen=True)
class RunMetrics:
    agents: tuple[SignalMetrics, ...]        # absolute error, per agent
    formation: SignalMetrics                 # absolute error, mean over agents
    shape_agents: tuple[SignalMetrics, ...]  # shape error, per agent
    shape: SignalMetrics                     # shape error, mean over agents
    perturbed: int | None                    # index of the (first) perturbed agent
    stage_end: float = float("nan")          # formation error over the last STAGE_END_S
                                             # of stage 1 [m]; NaN without a stage 1

    @property
    def ends_converged(self) -> bool:
        """Stage 1 ended with the formation within SETTLE_FACTOR x its steady error."""
        return bool(self.stage_end <= SETTLE_FACTOR * self.formation.steady_mean)


def mean_over_agents(values: np.ndarray) -> np.ndarray:
    """(T,) mean over the agents seen (finite) at each frame; NaN when none is."""
    seen = np.isfinite(values)
    count = seen.sum(axis=1)
    total = np.where(seen, values, 0.0).sum(axis=1)
    return np.divide(total, count, out=np.full(len(values), np.nan), where=count > 0)


def shape_error(run: RunData) -> np.ndarray:
    """(T, n) ‖e_i − ē‖, ē the mean error vector of the agents seen at that frame."""
    e = np.stack([run.col("ex"), run.col("ey")], axis=-1)          # (T, n, 2)
    seen = np.isfinite(e).all(axis=-1)
    count = seen.sum(axis=1)[:, None]
    total = np.where(seen[..., None], e, 0.0).sum(axis=1)
    mean = np.divide(total, count, out=np.full_like(total, np.nan), where=count > 0)
    return np.where(seen, np.linalg.norm(e - mean[:, None, :], axis=-1), np.nan)


def _mean(x: np.ndarray) -> float:
    x = x[np.isfinite(x)]
    return float(x.mean()) if len(x) else float("nan")


def settle_time(t: np.ndarray, x: np.ndarray, limit: float) -> float:
    """First time of ``t`` from which x stays ≤ limit to the end (NaN samples do not break
    it); t[0] if it always does, inf if its last sample is above, NaN without a limit."""
    if not np.isfinite(limit) or not len(t):
        return float("nan")
    above = np.flatnonzero(x > limit)
    if not len(above):
        return float(t[0])
    return float(t[above[-1] + 1]) if above[-1] + 1 < len(t) else float("inf")


def integral(t: np.ndarray, x: np.ndarray) -> float:
    keep = np.isfinite(x)
    return float(np.trapezoid(x[keep], t[keep])) if keep.sum() > 1 else 0.0


def steady_mask(t: np.ndarray, tracking: np.ndarray) -> np.ndarray:
    """(T,) the steady window: the last STEADY_FRACTION of the tracking stage."""
    track_t = t[tracking]
    if not len(track_t):
        return np.zeros(len(t), dtype=bool)
    steady_from = track_t[0] + (1.0 - STEADY_FRACTION) * (track_t[-1] - track_t[0])
    return tracking & (t >= steady_from)


def signal_metrics(t: np.ndarray, x: np.ndarray, tracking: np.ndarray,
                   perturbation: dict | None = None) -> SignalMetrics:
    """The metrics of one signal x (T,) at run times t, ``tracking`` (T,) the stage mask,
    ``perturbation`` the run's first one ({"t0", "t1", ...}) or None."""
    nan = float("nan")
    steady = _mean(x[steady_mask(t, tracking)])
    # Convergence is judged until the perturbation starts: after it there is recovery.
    until = np.inf if perturbation is None else float(perturbation["t0"])
    before_pert = t < until
    convergence = settle_time(t[before_pert], x[before_pert], SETTLE_FACTOR * steady)
    peak = before = recovery = nan
    if perturbation is not None and (t >= until).any():
        t0, t1 = float(perturbation["t0"]), float(perturbation["t1"])
        peak = float(np.nanmax(x[t >= t0])) if np.isfinite(x[t >= t0]).any() else nan
        before = _mean(x[tracking & (t >= t0 - BEFORE_S) & (t < t0)])
        after = t >= t1
        settled = settle_time(t[after], x[after], SETTLE_FACTOR * before)
        recovery = settled - t1 if np.isfinite(settled) else settled
        if after.any() and settled == t[after][0]:
            recovery = 0.0      # never left the band once the forcing ended
    return SignalMetrics(tracking_mean=_mean(x[tracking]), steady_mean=steady,
                         convergence_s=convergence, integral_m_s=integral(t, x),
                         peak=peak, before=before, recovery_s=recovery)


def run_metrics(run: RunData) -> RunMetrics:
    perts = run.meta.get("perturbations") or []
    pert = perts[0] if perts else None
    tracking = run.stage == STAGE_TRACK
    err, shape = run.err, shape_error(run)

    def of(x: np.ndarray) -> SignalMetrics:
        return signal_metrics(run.t, x, tracking, pert)

    formation = mean_over_agents(err)
    stage1 = ~tracking
    end = stage1 & (run.t >= run.t[stage1].max() - STAGE_END_S) if stage1.any() else stage1
    return RunMetrics(agents=tuple(of(err[:, i]) for i in range(err.shape[1])),
                      formation=of(formation), stage_end=_mean(formation[end]),
                      shape_agents=tuple(of(shape[:, i]) for i in range(shape.shape[1])),
                      shape=of(mean_over_agents(shape)),
                      perturbed=None if pert is None else int(pert["agent"]))
