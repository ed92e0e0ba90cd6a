"""A sweep's results as data: one row per run (its axis values, seed and every metric of the
report), written as Parquet and CSV for pandas.

The metrics are the report's own (report.table.error_row and perturbation_row), so a
sweep's numbers are those of the table a `mitotiani sim` of the same run prints.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path
from typing import Any

import pandas as pd

from mitotiani.report.table import error_row, perturbation_row
from mitotiani.runner.log import RunData

TABLE_PARQUET = "results.parquet"
TABLE_CSV = "results.csv"
# Columns before the axes and the metrics.
ID_COLUMNS = ("key", "status", "error")
STATUS_DONE, STATUS_FAILED = "done", "failed"


def metrics(run: RunData) -> dict[str, Any]:
    """Every metric the report gives for one run, by column name (metres)."""
    row = error_row(run)
    out: dict[str, Any] = {"run": row.run, "robots": len(row.per_agent),
                           "topology": row.topology, "consensus": row.consensus,
                           "frames": row.frames}
    out.update({f"agent_{i + 1}_m": v for i, v in enumerate(row.per_agent)})
    out["formation_m"] = row.formation
    pert = perturbation_row(run)
    if pert is not None:
        fields = asdict(pert)
        out.update({"perturbed_agent": fields["agent"], "perturbation_t0_s": fields["t0"],
                    "perturbation_t1_s": fields["t1"]})
        out.update({f"perturbation_{name}_m": fields[name] for name in
                    ("mean_tracking", "mean_after", "peak_after", "others_mean_after")})
    return out


def cell_columns(values: dict[str, Any], seed: int) -> dict[str, Any]:
    """The axis values of a cell as columns; a value that is not a scalar (a list, a table)
    is written as its JSON text so that every column stays flat."""
    out = {k: v if isinstance(v, (str, int, float, bool)) else json.dumps(v, sort_keys=True)
           for k, v in values.items()}
    out["seed"] = seed
    return out


def write_table(out: Path, rows: list[dict[str, Any]]) -> dict[str, Path]:
    """results.parquet and results.csv, one row per run in sweep order."""
    frame = table_frame(rows)
    paths = {"parquet": out / TABLE_PARQUET, "csv": out / TABLE_CSV}
    frame.to_parquet(paths["parquet"], engine="pyarrow", index=False)
    frame.to_csv(paths["csv"], index=False)
    return paths


def table_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    frame = pd.DataFrame(rows)
    first = [c for c in ID_COLUMNS if c in frame.columns]
    return frame[first + [c for c in frame.columns if c not in first]]


def read_table(out: str | Path) -> pd.DataFrame:
    return pd.read_parquet(Path(out) / TABLE_PARQUET)


def finite(value: Any) -> bool:
    return isinstance(value, (int, float)) and math.isfinite(value)
