"""A metric of a sweep against one axis: one line per topology (and consensus setting,
when it varies), the mean over seeds with its 95 % confidence band (Student's t-interval
over the seeds of each point)."""
from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from mitotiani.report import stats as report_stats  # noqa: E402
from mitotiani.report.stats import CONFIDENCE  # noqa: E402
from mitotiani.runner.config import ConfigError  # noqa: E402
from mitotiani.sweep.results import STATUS_DONE  # noqa: E402

DEFAULT_METRIC = "formation_m"


def t_interval(values: np.ndarray) -> tuple[float, float, float]:
    """(mean, low, high) of the CONFIDENCE t-interval of the mean; one value: no band."""
    interval = report_stats.t_interval(values)
    return interval.mean, interval.low, interval.high


def summarise(table: pd.DataFrame, axis: str, metric: str) -> tuple[pd.DataFrame, list[str]]:
    """One row per (line, axis value): mean, low, high and the number of seeds; and the
    columns that tell the lines apart."""
    for column, what in ((axis, "axis"), (metric, "metric")):
        if column not in table.columns:
            raise ConfigError(f"--plot {axis}" if what == "axis" else f"--metric {metric}",
                              f"no {what} {column!r} in the sweep's table (columns: "
                              f"{', '.join(map(str, table.columns))})")
    done = table[table["status"] == STATUS_DONE]
    lines = ["topology"] + (["consensus"] if done["consensus"].nunique() > 1 else [])
    lines = [c for c in lines if c != axis]
    rows = []
    for keys, group in done.groupby(lines + [axis], sort=True, dropna=False):
        keys = keys if isinstance(keys, tuple) else (keys,)
        mean, low, high = t_interval(group[metric].to_numpy(float))
        rows.append({**dict(zip(lines + [axis], keys)), "mean": mean, "low": low,
                     "high": high, "seeds": len(group)})
    return pd.DataFrame(rows), lines


def plot_metric(table: pd.DataFrame, axis: str, path: Path,
                metric: str = DEFAULT_METRIC) -> Path:
    summary, lines = summarise(table, axis, metric)
    scale, unit = (1000.0, " [mm]") if metric.endswith("_m") else (1.0, "")
    fig, ax = plt.subplots(figsize=(7, 4))
    groups = summary.groupby(lines, sort=True) if lines else [((), summary)]
    for keys, group in groups:
        keys = keys if isinstance(keys, tuple) else (keys,)
        label = ", ".join(_label(c, k) for c, k in zip(lines, keys)) or metric
        numeric = pd.api.types.is_numeric_dtype(group[axis])
        x = group[axis].to_numpy() if numeric else np.arange(len(group))
        line, = ax.plot(x, group["mean"] * scale, "o-", lw=1.2, label=label)
        ax.fill_between(x, group["low"] * scale, group["high"] * scale, alpha=0.2,
                        color=line.get_color(), lw=0)
        if not numeric:
            ax.set_xticks(x, group[axis].astype(str))
    seeds = int(summary["seeds"].max()) if len(summary) else 0
    ax.set_xlabel(axis)
    ax.set_ylabel(metric.removesuffix("_m") + unit)
    ax.set_title(f"{metric} against {axis}: mean and {CONFIDENCE:.0%} t-interval over "
                 f"up to {seeds} seeds", fontsize=9)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_path(out: Path, axis: str, metric: str) -> Path:
    return out / f"plot_{metric}_vs_{axis.replace('.', '_')}.png"


def _label(column: str, value) -> str:
    if column == "consensus":
        return "consensus" if value else "no consensus"
    return str(value)
