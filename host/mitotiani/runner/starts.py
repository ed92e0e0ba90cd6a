"""Random start poses for the convergence stage: uniform in the workspace (minus a margin),
no two footprints overlapping, uniform heading; reproducible from the run's seed.

With the safety filter on, the starts are also where its every barrier already holds (its
premise, docs/safety.md): axle centres its pair distance plus 2ℓ apart and inset from the
walls by its disc and margin, whatever the headings. Off, they are what they always were."""
from __future__ import annotations

import numpy as np

from mitotiani.runner.checks import body_radius, start_area
from mitotiani.runner.config import ConfigError, ExperimentConfig

MAX_DRAWS = 200_000


def _spacing(cfg: ExperimentConfig) -> tuple[float, tuple[float, float], str]:
    """(spacing between axle centres, half-extents of the draw box, what sets them)."""
    spacing = 2.0 * body_radius(cfg) * 1.2      # a little air between footprints
    hx, hy = start_area(cfg)
    if not cfg.safety.enabled:
        return spacing, (hx, hy), "the footprints"
    from mitotiani.control.safety import SafetyFilter   # only with the filter: needs OSQP
    pair, inset = SafetyFilter.from_config(cfg).start_clearance()
    w, h = cfg.workspace_m
    if inset:
        hx, hy = min(hx, w / 2 - inset), min(hy, h / 2 - inset)
    if hx <= 0 or hy <= 0:
        raise ConfigError("safety.margin_m", f"the safety filter's wall barriers ({inset:.3f} m "
                          f"in from each edge) leave no room for starts in the {w:g} x {h:g} m "
                          "workspace; use a smaller margin or a larger workspace", cfg.source)
    return max(spacing, pair), (hx, hy), "the safety filter's barriers"


def random_starts(cfg: ExperimentConfig, seed: int | None = None) -> np.ndarray:
    """(n, 3) poses (x, y, θ) of the axle centres, drawn with `seed` (default: cfg.seed)."""
    rng = np.random.default_rng(cfg.seed if seed is None else seed)
    spacing, (hx, hy), why = _spacing(cfg)
    placed: list[np.ndarray] = []
    draws = 0
    while len(placed) < cfg.n:
        batch = rng.uniform((-hx, -hy), (hx, hy), size=(64, 2))
        draws += len(batch)
        for p in batch:
            if not placed or np.min(np.hypot(*(np.asarray(placed) - p).T)) >= spacing:
                placed.append(p)
                if len(placed) == cfg.n:
                    break
        if draws > MAX_DRAWS:
            raise ConfigError("robots", f"could not place {cfg.n} random starts "
                              f"{spacing:.3f} m apart (set by {why}) in the workspace; use "
                              "fewer robots", cfg.source)
    heading = rng.uniform(-np.pi, np.pi, size=cfg.n)
    return np.column_stack([np.asarray(placed), heading])
