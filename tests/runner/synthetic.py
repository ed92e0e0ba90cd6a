"""Small hand-made run logs for testing the log reader and the reports without a world."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from mitotiani.runner.log import STAGE_CONVERGE, STAGE_TRACK, RunLog


def write_synthetic_run(out: Path, name: str, offsets_m: np.ndarray, *, duration_s=4.0,
                        fps=10.0, converge_s=1.0, consensus=True, perturbation=None,
                        hidden: tuple[int, float, float] | None = None, topology="ring",
                        alpha=0.25, tags: dict | None = None) -> None:
    """Agent i sits `offsets_m[i]` metres (along x) from its reference during tracking,
    10x that during convergence; `hidden` = (agent, t0, t1) marks its marker unseen;
    `tags`: a planned run's meta keys (variant, seed, sample)."""
    n = len(offsets_m)
    meta = {**(tags or {}), "robots": [f"r{i + 1}" for i in range(n)],
            "config": {"converge_s": converge_s, "workspace_m": [4.13, 2.32],
                       "camera": {"fps": fps},
                       "controller": {"topology": topology, "consensus": consensus,
                                      "alpha": alpha, "adjacency": None, "edges": None,
                                      "directed": False}},
            "perturbations": [perturbation] if perturbation else []}
    if tags and "seed" in tags:
        meta["seed"] = tags["seed"]
    with RunLog(out, name) as log:
        log.write_meta(meta)
        for k in range(int(duration_s * fps)):
            t = k / fps
            tracking = t >= converge_s
            phi = 2 * np.pi * np.arange(n) / n
            xd, yd = 0.3 * np.cos(phi + 0.6 * t), 0.3 * np.sin(phi + 0.6 * t)
            off = np.asarray(offsets_m) * (1.0 if tracking else 10.0)
            x = xd + off
            seen = np.ones(n)
            if hidden and hidden[1] <= t < hidden[2]:
                seen[hidden[0]] = 0
            x_logged = np.where(seen > 0, x, np.nan)
            y_logged = np.where(seen > 0, yd, np.nan)
            log.frame({"t": t, "stage": STAGE_TRACK if tracking else STAGE_CONVERGE,
                       "xd": xd, "yd": yd, "x": x_logged, "y": y_logged, "seen": seen,
                       "ex": x_logged - xd, "ey": y_logged - yd, "err": np.abs(x_logged - xd)})


def write_error_run(out: Path, name: str, t: np.ndarray, ex: np.ndarray, *,
                    converge_s: float, perturbation: dict | None = None) -> None:
    """A log whose error vectors are (ex (T, n), 0): the reference fixed at the origin, so
    every metric of it can be worked out by hand."""
    n = ex.shape[1]
    meta = {"robots": [f"r{i + 1}" for i in range(n)],
            "config": {"converge_s": converge_s, "workspace_m": [4.13, 2.32],
                       "controller": {"topology": "full", "consensus": True}},
            "perturbations": [perturbation] if perturbation else []}
    zero = np.zeros(n)
    with RunLog(out, name) as log:
        log.write_meta(meta)
        for k, tk in enumerate(t):
            e = ex[k]
            log.frame({"t": tk, "stage": STAGE_TRACK if tk >= converge_s else STAGE_CONVERGE,
                       "xd": zero, "yd": zero, "x": e, "y": zero,
                       "seen": np.isfinite(e).astype(float), "ex": e, "ey": zero,
                       "err": np.abs(e)})
