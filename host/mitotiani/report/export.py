"""A run's log as CSV and Parquet next to its records file, for spreadsheets, pandas, polars.

Both hold exactly the whole frames `read_run` reads, one row per robot per frame, every
column float64. Arrow writes the CSV in C++ with the shortest text that reads back to the
same float64 (1.0 as `1`, NaN as `nan`); the header line is written here, unquoted, as the
run log's CSV always had it.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from mitotiani.runner.log import COLUMNS, RunData


def arrow_table(run: RunData) -> pa.Table:
    columns = np.ascontiguousarray(run.rows.T)      # one contiguous array per column
    return pa.Table.from_arrays([pa.array(c) for c in columns], names=list(COLUMNS))


def export_run(run: RunData) -> dict[str, Path]:
    """Write `<run>.csv` and `<run>.parquet` beside the run's `.bin`; returns both paths."""
    if run.path is None:
        raise ValueError(f"run {run.name!r} was not read from a file: nowhere to export it")
    table = arrow_table(run)
    paths = {"csv": run.path.with_suffix(".csv"), "parquet": run.path.with_suffix(".parquet")}
    with open(paths["csv"], "wb") as f:
        f.write((",".join(COLUMNS) + "\n").encode())
        pa_csv.write_csv(table, f, pa_csv.WriteOptions(include_header=False))
    pq.write_table(table, paths["parquet"])
    return paths
