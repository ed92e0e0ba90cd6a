"""Helpers shared by the vision tests (imported by name: test folders are not packages)."""
from __future__ import annotations

import numpy as np

from mitotiani.vision import Localizer, LocalizerSettings


def make_localizer(mapping, robot, ids, **settings) -> Localizer:
    return Localizer(mapping, ids, marker_height_m=robot.geometry.height_m,
                     marker_size_m=robot.geometry.marker_size_m,
                     settings=LocalizerSettings(**settings))


def spread_poses(rng: np.random.Generator, n: int, min_gap_m: float = 0.2,
                 half_x: float = 1.95, half_y: float = 1.05) -> np.ndarray:
    """n random poses inside the workspace with bodies not overlapping."""
    out: list[np.ndarray] = []
    while len(out) < n:
        p = np.array([rng.uniform(-half_x, half_x), rng.uniform(-half_y, half_y),
                      rng.uniform(-np.pi, np.pi)])
        if all(np.hypot(*(p[:2] - q[:2])) >= min_gap_m for q in out):
            out.append(p)
    return np.array(out)


def angle_error(a, b):
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b)))))
