"""Figures of a set of runs (matplotlib, Agg: no display needed)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from mitotiani.report.stats import CONFIDENCE, t_bands  # noqa: E402
from mitotiani.report.table import formation_error  # noqa: E402
from mitotiani.runner.log import RunData  # noqa: E402

_DPI = 110


def _shade_convergence(ax, run: RunData) -> None:
    t_conv = float(run.meta.get("config", {}).get("converge_s", 0.0))
    if t_conv > 0:
        ax.axvspan(0, t_conv, color="0.9", zorder=0, label="convergence stage")


def trajectories(runs: list[RunData], path: Path) -> Path:
    """Desired (dashed) against measured (solid) control-point paths, one panel per run."""
    cols = min(3, len(runs))
    rows = int(np.ceil(len(runs) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.4 * rows), squeeze=False)
    for ax, run in zip(axes.flat, runs):
        ws = run.meta.get("config", {}).get("workspace_m", [4.13, 2.32])
        des, meas = run.desired, run.measured
        for i, name in enumerate(run.robots):
            line, = ax.plot(meas[:, i, 0], meas[:, i, 1], lw=1.2, label=f"{name} measured")
            ax.plot(des[:, i, 0], des[:, i, 1], "--", lw=0.8, color=line.get_color(), alpha=0.8)
            ax.plot(meas[0, i, 0], meas[0, i, 1], "o", ms=4, color=line.get_color())
        ax.set_xlim(-ws[0] / 2, ws[0] / 2)
        ax.set_ylim(-ws[1] / 2, ws[1] / 2)
        ax.set_aspect("equal")
        ax.set_title(run.name)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
    for ax in list(axes.flat)[len(runs):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper right")
    fig.suptitle("Desired (dashed) vs measured (solid); dot = start", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def error_over_time(runs: list[RunData], path: Path) -> Path:
    """Formation error norm against time, one curve per run."""
    return error_bands([(run.name, [run]) for run in runs], path)


# The band's floor on the log axis [m]: a t-interval may reach below zero.
_LOG_FLOOR_M = 1e-4


def _on_grid(runs: list[RunData], metric=formation_error) -> tuple[np.ndarray, np.ndarray]:
    """Each run's metric (the formation error unless given) on the first run's frame times
    (cut to the shortest run), interpolated over the frames where it is not measured:
    (T,), (runs, T)."""
    end = min(r.t[-1] for r in runs)
    grid = runs[0].t[runs[0].t <= end]
    values = []
    for run in runs:
        x = metric(run)
        seen = np.isfinite(x)
        values.append(np.interp(grid, run.t[seen], x[seen]) if seen.any()
                      else np.full(len(grid), np.nan))
    return grid, np.array(values)


def error_bands(groups: list[tuple[str, list[RunData]]], path: Path) -> Path:
    """Formation error against time per variant: the mean over its seeds and the
    CONFIDENCE t-band (groups: (variant, its runs on the seeds); one run: its curve)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    seeds = 0
    for name, runs in groups:
        grid, values = _on_grid(runs)
        mean, low, high = t_bands(values, axis=0)
        line, = ax.plot(grid, mean * 1000, lw=1.0,
                        label=name if len(runs) == 1 else f"{name} ({len(runs)} seeds)")
        if len(runs) > 1:
            ax.fill_between(grid, np.maximum(low, _LOG_FLOOR_M) * 1000, high * 1000,
                            alpha=0.2, color=line.get_color(), lw=0)
        seeds = max(seeds, len(runs))
    if groups:
        _shade_convergence(ax, groups[0][1][0])
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("formation error norm [mm]")
    ax.set_title("Mean over agents of ‖ξ_i − ξ_iD‖" + (
        f": mean over seeds, {CONFIDENCE:.0%} t-band (up to {seeds} seeds)" if seeds > 1
        else ""), fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path


def perturbation(groups: list[tuple[str, list[RunData]]], path: Path) -> Path:
    """Per-agent error norm around the perturbation, with and without consensus: one panel
    per variant (groups: (variant, its runs on the seeds)), each agent's mean over the
    seeds with its CONFIDENCE t-band (one run: its curves)."""
    fig, axes = plt.subplots(len(groups), 1, figsize=(8, 2.8 * len(groups)), sharex=True,
                             squeeze=False)
    for ax, (name, runs) in zip(axes[:, 0], groups):
        run = runs[0]
        for i, agent in enumerate(run.robots):
            grid, values = _on_grid(runs, lambda r, i=i: r.err[:, i])
            mean, low, high = t_bands(values, axis=0)
            line, = ax.plot(grid, mean * 1000, lw=1.0, label=agent)
            if len(runs) > 1:
                ax.fill_between(grid, np.maximum(low, _LOG_FLOOR_M) * 1000, high * 1000,
                                alpha=0.2, color=line.get_color(), lw=0)
        for p in run.meta.get("perturbations", []):
            ax.axvspan(p["t0"], p["t1"], color="tab:red", alpha=0.15,
                       label=f"ξ_D of {run.robots[p['agent']]} forced to {p['reference']}")
        _shade_convergence(ax, run)
        consensus = run.meta.get("config", {}).get("controller", {}).get("consensus", True)
        seeds = f", mean over {len(runs)} seeds, {CONFIDENCE:.0%} t-band" if len(runs) > 1 else ""
        ax.set_title(f"{name} ({'with' if consensus else 'without'} consensus{seeds})",
                     fontsize=10)
        ax.set_yscale("log")        # the convergence from metres and the kick of millimetres
        ax.set_ylabel("error norm [mm]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(path, dpi=_DPI)
    plt.close(fig)
    return path
