"""Random start poses for the convergence stage: uniform in the workspace (minus a margin),
no two footprints overlapping, uniform heading; reproducible from the run's seed."""
from __future__ import annotations

import numpy as np

from mitotiani.runner.checks import body_radius, start_area
from mitotiani.runner.config import ConfigError, ExperimentConfig

MAX_DRAWS = 200_000


def random_starts(cfg: ExperimentConfig, seed: int | None = None) -> np.ndarray:
    """(n, 3) poses (x, y, θ) of the axle centres, drawn with `seed` (default: cfg.seed)."""
    rng = np.random.default_rng(cfg.seed if seed is None else seed)
    hx, hy = start_area(cfg)
    spacing = 2.0 * body_radius(cfg) * 1.2      # a little air between footprints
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
                              f"{spacing:.3f} m apart in the workspace; use fewer robots",
                              cfg.source)
    heading = rng.uniform(-np.pi, np.pi, size=cfg.n)
    return np.column_stack([np.asarray(placed), heading])
