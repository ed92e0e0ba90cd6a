"""Error-norm tables of a set of runs, as the paper reports them.

The error of agent i at a frame is ‖ξ_i − ξ_iD‖ (control point against the reference the
controller used); the formation error is the mean of it over agents. The window averaged is
the tracking stage: every frame after the convergence stage (t ≥ stages.converge_s).
Frames where an agent's marker was not seen are left out of that agent's mean.
"""
from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from mitotiani.runner.log import STAGE_TRACK, RunData


@dataclass(frozen=True)
class ErrorRow:
    run: str
    topology: str
    consensus: bool
    per_agent: tuple[float, ...]   # mean error norm per agent over the tracking stage [m]
    formation: float               # mean over agents of the per-agent error [m]
    frames: int                    # tracking-stage frames averaged


def tracking_mask(run: RunData) -> np.ndarray:
    return run.stage == STAGE_TRACK


def formation_error(run: RunData) -> np.ndarray:
    """(T,) mean over the agents seen at each frame of their error norm."""
    err = run.err
    seen = np.isfinite(err)
    count = seen.sum(axis=1)
    total = np.where(seen, err, 0.0).sum(axis=1)
    return np.divide(total, count, out=np.full(len(err), np.nan), where=count > 0)


def error_row(run: RunData) -> ErrorRow:
    mask = tracking_mask(run)
    err = run.err[mask]
    with np.errstate(invalid="ignore"):
        per_agent = tuple(float(v) for v in np.nanmean(err, axis=0)) if len(err) else \
            tuple(float("nan") for _ in run.robots)
    ctrl = run.meta.get("config", {}).get("controller", {})
    topology = ctrl.get("topology") or ("adjacency" if ctrl.get("adjacency") else "?")
    return ErrorRow(run=run.name, topology=str(topology), consensus=bool(ctrl.get("consensus", True)),
                    per_agent=per_agent, formation=float(np.mean(per_agent)), frames=int(mask.sum()))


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
    with np.errstate(invalid="ignore"):
        return PerturbationRow(
            run=run.name, consensus=bool(run.meta["config"]["controller"]["consensus"]),
            agent=run.robots[agent], t0=float(p["t0"]), t1=float(p["t1"]),
            mean_tracking=float(np.nanmean(form[tracking_mask(run)])),
            mean_after=float(np.nanmean(form[window])),
            peak_after=float(np.nanmax(form[after])),
            others_mean_after=float(np.nanmean(others[window])))


def _mm(v: float) -> str:
    return "n/a" if not np.isfinite(v) else f"{v * 1000:.1f}"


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
    if perts:
        out.write(f"\n## Perturbation runs [mm]\n\nFormation error; 'after' = from t0 to "
                  f"t1 + {RECOVERY_WINDOW_S:g} s.\n\n")
        out.write("| run | consensus | perturbed agent | interval [s] | mean (tracking) | "
                  "mean after | peak after | others, mean after |\n")
        out.write("|---|---|---|---|---:|---:|---:|---:|\n")
        for p in perts:
            out.write(f"| {p.run} | {'yes' if p.consensus else 'no'} | {p.agent} | "
                      f"{p.t0:g}–{p.t1:g} | {_mm(p.mean_tracking)} | {_mm(p.mean_after)} | "
                      f"{_mm(p.peak_after)} | {_mm(p.others_mean_after)} |\n")
    return out.getvalue()


def csv_text(rows: list[ErrorRow]) -> str:
    """Machine-readable table, in metres."""
    names = _agent_names(rows)
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(["run", "topology", "consensus", *[f"{n}_m" for n in names], "formation_m",
                "frames"])
    for r in rows:
        w.writerow([r.run, r.topology, int(r.consensus), *[repr(v) for v in r.per_agent],
                    repr(r.formation), r.frames])
    return out.getvalue()


def _agent_names(rows: list[ErrorRow]) -> list[str]:
    n = max((len(r.per_agent) for r in rows), default=0)
    return [f"agent {i + 1}" for i in range(n)]
