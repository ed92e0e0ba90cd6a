"""Error-norm tables of a set of runs, as the paper reports them.

The error of agent i at a frame is ‖ξ_i − ξ_iD‖ (control point against the reference the
controller used); the formation error is the mean of it over agents. The window averaged is
the tracking stage: every frame after the convergence stage (t ≥ stages.converge_s).
Frames where an agent's marker was not seen are left out of that agent's mean. The other
metrics of each run (steady state, convergence and recovery times, integral, shape error)
come from mitotiani.report.metrics and follow in further columns and tables.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass
from collections.abc import Callable

import numpy as np

from mitotiani.report.metrics import (BEFORE_S, SETTLE_FACTOR, STAGE_END_S, STEADY_FRACTION,
                                     RunMetrics, SignalMetrics, mean_over_agents, run_metrics)
from mitotiani.runner.log import STAGE_TRACK, RunData


@dataclass(frozen=True)
class ErrorRow:
    run: str
    topology: str
    consensus: bool
    per_agent: tuple[float, ...]   # mean error norm per agent over the tracking stage [m]
    formation: float               # mean over agents of the per-agent error [m]
    frames: int                    # tracking-stage frames averaged
    metrics: RunMetrics | None = None
    converge_s: float = float("nan")   # end of the convergence stage [s]
    variant: str = ""                  # the job's variant (runner.suite.plan_runs)
    seed: int = -1
    sample: bool = True                # counted in the statistics over seeds


def tracking_mask(run: RunData) -> np.ndarray:
    return run.stage == STAGE_TRACK


def formation_error(run: RunData) -> np.ndarray:
    """(T,) mean over the agents seen at each frame of their error norm."""
    return mean_over_agents(run.err)


def error_row(run: RunData) -> ErrorRow:
    mask = tracking_mask(run)
    err = run.err[mask]
    with np.errstate(invalid="ignore"):
        per_agent = tuple(float(v) for v in np.nanmean(err, axis=0)) if len(err) else \
            tuple(float("nan") for _ in run.robots)
    ctrl = run.meta.get("config", {}).get("controller", {})
    topology = ctrl.get("topology") or ("adjacency" if ctrl.get("adjacency") else "?")
    return ErrorRow(run=run.name, topology=str(topology), consensus=bool(ctrl.get("consensus", True)),
                    per_agent=per_agent, formation=float(np.mean(per_agent)),
                    frames=int(mask.sum()), metrics=run_metrics(run),
                    converge_s=float(run.meta.get("config", {}).get("converge_s", np.nan)),
                    variant=str(run.meta.get("variant", run.name)),
                    seed=int(run.meta.get("seed", -1)), sample=bool(run.meta.get("sample", True)))


@dataclass(frozen=True)
class PerturbationRow:
    run: str
    consensus: bool
    agent: str
    t0: float
    t1: float
    mean_tracking: float      # formation error, mean over the tracking stage [m]
    mean_after: float         # formation error, mean from t0 to t1 + recovery window [m]
    peak_after: float         # formation error, peak from t0 on [m]
    others_mean_after: float  # mean error of the other agents over the same window [m]
    agent_peak: float = float("nan")           # perturbed agent's error, peak from t0 on [m]
    agent_recovery_s: float = float("nan")     # metrics.SignalMetrics.recovery_s
    formation_recovery_s: float = float("nan")


RECOVERY_WINDOW_S = 10.0


def perturbation_row(run: RunData) -> PerturbationRow | None:
    perts = run.meta.get("perturbations") or []
    if not perts:
        return None
    p = perts[0]
    agent = int(p["agent"])
    window = (run.t >= p["t0"]) & (run.t <= p["t1"] + RECOVERY_WINDOW_S)
    form = formation_error(run)
    others = np.delete(run.err, agent, axis=1)
    after = run.t >= p["t0"]
    if not after.any():         # the run ended (or was interrupted) before the perturbation
        return None
    m = run_metrics(run)
    with np.errstate(invalid="ignore"):
        return PerturbationRow(
            run=run.name, consensus=bool(run.meta["config"]["controller"]["consensus"]),
            agent=run.robots[agent], t0=float(p["t0"]), t1=float(p["t1"]),
            mean_tracking=float(np.nanmean(form[tracking_mask(run)])),
            mean_after=float(np.nanmean(form[window])),
            peak_after=float(np.nanmax(form[after])),
            others_mean_after=float(np.nanmean(others[window])),
            agent_peak=m.agents[agent].peak, agent_recovery_s=m.agents[agent].recovery_s,
            formation_recovery_s=m.formation.recovery_s)


def _mm(v: float) -> str:
    return "n/a" if not np.isfinite(v) else f"{v * 1000:.1f}"


def _s(v: float) -> str:
    return "never" if v == float("inf") else "n/a" if not np.isfinite(v) else f"{v:.2f}"


def _converged(r: ErrorRow) -> str:
    """Did the formation error settle within the convergence stage?"""
    if r.metrics is None or not np.isfinite(r.converge_s):
        return "n/a"
    return "yes" if r.metrics.formation.convergence_s <= r.converge_s else "no"


def markdown(rows: list[ErrorRow], perts: list[PerturbationRow], converge_s: float) -> str:
    names = _agent_names(rows)
    out = io.StringIO()
    out.write("## Mean error norm per agent and of the formation [mm]\n\n")
    out.write(f"Averaged over the tracking stage (t ≥ {converge_s:g} s, after convergence); "
              "error = ‖ξ_i − ξ_iD‖ of the control point.\n\n")
    out.write("| run | topology | consensus | " + " | ".join(names) + " | formation |\n")
    out.write("|---|---|---|" + "---:|" * (len(names) + 1) + "\n")
    for r in rows:
        cells = [_mm(v) for v in r.per_agent]
        out.write(f"| {r.run} | {r.topology} | {'yes' if r.consensus else 'no'} | "
                  + " | ".join(cells) + f" | **{_mm(r.formation)}** |\n")
    with_metrics = [r for r in rows if r.metrics is not None]
    if with_metrics:
        _metrics_tables(out, with_metrics)
    if perts:
        out.write(f"\n## Perturbation runs [mm]\n\nFormation error; 'after' = from t0 to "
                  f"t1 + {RECOVERY_WINDOW_S:g} s; recovery [s] = from t1 until the error stays "
                  f"within {SETTLE_FACTOR:g}x its mean over the {BEFORE_S:g} s before t0.\n\n")
        out.write("| run | consensus | perturbed agent | interval [s] | mean (tracking) | "
                  "mean after | peak after | others, mean after | agent peak | "
                  "agent recovery [s] | formation recovery [s] |\n")
        out.write("|---|---|---|---|---:|---:|---:|---:|---:|---:|---:|\n")
        for p in perts:
            out.write(f"| {p.run} | {'yes' if p.consensus else 'no'} | {p.agent} | "
                      f"{p.t0:g}–{p.t1:g} | {_mm(p.mean_tracking)} | {_mm(p.mean_after)} | "
                      f"{_mm(p.peak_after)} | {_mm(p.others_mean_after)} | "
                      f"{_mm(p.agent_peak)} | {_s(p.agent_recovery_s)} | "
                      f"{_s(p.formation_recovery_s)} |\n")
    return out.getvalue()


def _metrics_tables(out: io.StringIO, rows: list[ErrorRow]) -> None:
    out.write(f"\n## Formation metrics [mm, s]\n\nsteady = mean over the last "
              f"{STEADY_FRACTION:.0%} of the tracking stage; converged at = run time from which "
              f"the error stays within {SETTLE_FACTOR:g}x steady (until a perturbation); "
              "integral over the whole run [mm·s]; shape = ‖e_i − ē‖ (ē the agents' mean "
              "error), its tracking mean and steady mean; stage 1 end = the formation error over the "
              f"last {STAGE_END_S:g} s of stage 1, ends converged = within {SETTLE_FACTOR:g}x "
              "steady.\n\n")
    out.write("| run | steady | converged at [s] | in stage 1 | stage 1 end | ends converged | "
              "integral [mm·s] | shape | shape steady |\n"
              "|---|---:|---:|---|---:|---|---:|---:|---:|\n")
    for r in rows:
        f, sh = r.metrics.formation, r.metrics.shape
        ended = "n/a" if not np.isfinite(r.metrics.stage_end) else \
            "yes" if r.metrics.ends_converged else "no"
        out.write(f"| {r.run} | {_mm(f.steady_mean)} | {_s(f.convergence_s)} | "
                  f"{_converged(r)} | {_mm(r.metrics.stage_end)} | {ended} | "
                  f"{_mm(f.integral_m_s)} | {_mm(sh.tracking_mean)} | {_mm(sh.steady_mean)} |\n")
    out.write("\n## Per-agent metrics [mm, s]\n\n| run | agent | tracking | steady | "
              "converged at [s] | integral [mm·s] | shape | shape steady |\n"
              "|---|---|---:|---:|---:|---:|---:|---:|\n")
    for r in rows:
        for i, (a, sh) in enumerate(zip(r.metrics.agents, r.metrics.shape_agents)):
            out.write(f"| {r.run} | {i + 1} | {_mm(a.tracking_mean)} | {_mm(a.steady_mean)} | "
                      f"{_s(a.convergence_s)} | {_mm(a.integral_m_s)} | "
                      f"{_mm(sh.tracking_mean)} | {_mm(sh.steady_mean)} |\n")


# Further columns of table.csv, after the first ones: (header, value of a row's metrics).
def _formation_columns() -> list[tuple[str, Callable[[RunMetrics], float]]]:
    return [("formation_steady_m", lambda m: m.formation.steady_mean),
            ("formation_convergence_s", lambda m: m.formation.convergence_s),
            ("formation_integral_m_s", lambda m: m.formation.integral_m_s),
            ("shape_m", lambda m: m.shape.tracking_mean),
            ("shape_steady_m", lambda m: m.shape.steady_mean),
            ("shape_integral_m_s", lambda m: m.shape.integral_m_s),
            ("formation_peak_m", lambda m: m.formation.peak),
            ("formation_recovery_s", lambda m: m.formation.recovery_s),
            ("perturbed_peak_m", lambda m: _perturbed(m).peak),
            ("perturbed_recovery_s", lambda m: _perturbed(m).recovery_s),
            ("stage_end_m", lambda m: m.stage_end)]


_AGENT_COLUMNS: list[tuple[str, Callable[[SignalMetrics], float]]] = [
    ("steady {a}_m", lambda s: s.steady_mean), ("convergence {a}_s", lambda s: s.convergence_s),
    ("integral {a}_m_s", lambda s: s.integral_m_s)]


def _perturbed(m: RunMetrics) -> SignalMetrics:
    nan = float("nan")
    return m.agents[m.perturbed] if m.perturbed is not None else \
        SignalMetrics(nan, nan, nan, nan, nan, nan, nan)


def csv_text(rows: list[ErrorRow]) -> str:
    """Machine-readable table, in metres and seconds (inf: never settled)."""
    names = _agent_names(rows)
    n = len(names)
    formation_cols = _formation_columns()
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["run", "topology", "consensus", *[f"{n}_m" for n in names], "formation_m",
                "frames", *[c for c, _ in formation_cols],
                *[c.format(a=a) for a in names for c, _ in _AGENT_COLUMNS],
                *[f"shape {a}_m" for a in names], "variant", "seed", "sample"])
    nan = float("nan")
    for r in rows:
        pad = [nan] * (n - len(r.per_agent))        # a run with fewer robots than another
        extra: list[float] = []
        m = r.metrics
        if m is not None:
            extra = [get(m) for _, get in formation_cols]
            extra += [get(a) for a in m.agents for _, get in _AGENT_COLUMNS]
            extra += pad * len(_AGENT_COLUMNS)
            extra += [s.tracking_mean for s in m.shape_agents] + pad
        else:
            extra = [nan] * (len(formation_cols) + n * (len(_AGENT_COLUMNS) + 1))
        w.writerow([r.run, r.topology, int(r.consensus),
                    *[repr(v) for v in r.per_agent + tuple(pad)], repr(r.formation), r.frames,
                    *[repr(float(v)) for v in extra], r.variant, r.seed, int(r.sample)])
    return out.getvalue()


def _agent_names(rows: list[ErrorRow]) -> list[str]:
    n = max((len(r.per_agent) for r in rows), default=0)
    return [f"agent {i + 1}" for i in range(n)]
