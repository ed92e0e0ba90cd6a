"""Tiny sweeps for the sweep tests: 2 s fast-mode runs (1 s of convergence, 1 s tracked)
of the paper's four robots."""
from __future__ import annotations

TINY_SET = """
[set]
simulation.pose_mode = "fast"
experiment.duration_s = 2.0
stages.converge_s = 1.0
"""


def sweep_file(tmp_path, axes: str, *, extra: str = "", name: str = "sweep.toml"):
    path = tmp_path / name
    path.write_text(extra + TINY_SET + "\n[axes]\n" + axes)
    return path

