"""Per-frame cost of writing the run log, for 4 and 100 robots (30 columns per robot).

New: `RunLog.frame_table` — the frame's float64 records appended and flushed in one write.
Baseline (named "%r CSV"): the log as it was written before, every value formatted with
'%r' into a CSV row and the frame's rows written and flushed (a copy of that formatting is
kept here); it cost enough that a helper process did it off the run loop. Both measured in
this run on the same frames, each into its own temporary folder.

Also printed: what the report pays later to export the same log as CSV and Parquet
(report.export), per frame logged.

    .venv/bin/python benchmarks/run_log_write.py
"""
from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from mitotiani.report.export import export_run
from mitotiani.runner.log import COLUMNS, RunLog, read_run

FPS = 30.0
BATCHES = 7


def old_csv_writer(path: Path, n: int):
    """The baseline: '%r' of every value, one CSV row per robot, flushed every frame."""
    f = open(path, "w", newline="")
    f.write(",".join(COLUMNS) + "\n")
    fmt = (",".join(["%r"] * len(COLUMNS)) + "\n") * n

    def write(table: np.ndarray) -> None:
        f.write(fmt % tuple(table.ravel().tolist()))
        f.flush()
    return write, f.close


def new_log_writer(path: Path, n: int):
    log = RunLog(path.parent, path.stem)
    log.write_meta({"robots": [f"r{i}" for i in range(n)]})
    return log.frame_table, log.close


def per_frame_seconds(open_writer, table: np.ndarray, frames: int) -> float:
    """Median over BATCHES of the mean time per frame; a fresh file per batch."""
    times = []
    for _ in range(BATCHES + 1):                    # the first batch warms up
        with tempfile.TemporaryDirectory() as tmp:
            write, close = open_writer(Path(tmp) / "bench.log", len(table))
            start = time.perf_counter()
            for _ in range(frames):
                write(table)
            times.append((time.perf_counter() - start) / frames)
            close()
    return statistics.median(times[1:])


def export_seconds_per_frame(table: np.ndarray, frames: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        with RunLog(tmp, "bench") as log:
            log.write_meta({"robots": [f"r{i}" for i in range(len(table))]})
            for _ in range(frames):
                log.frame_table(table)
        run = read_run(tmp, "bench")
        start = time.perf_counter()
        export_run(run)
        return (time.perf_counter() - start) / frames


def main() -> None:
    rng = np.random.default_rng(0)
    print("per-frame cost of the run log (mean of a batch, median of "
          f"{BATCHES} batches); share = of one core at {FPS:g} frames/s")
    print(f"{'robots':>6} {'%r CSV':>11} {'records':>11} {'ratio':>8} {'share':>7}  "
          f"{'export CSV+Parquet later':>24}")
    for n, frames in ((4, 4000), (100, 300)):
        # values like a run's: metres, radians, counters; NaN where a marker was not seen
        table = rng.normal(0, 1, (n, len(COLUMNS))) * 10.0 ** rng.integers(-3, 3, len(COLUMNS))
        table[::7, COLUMNS.index("x")] = np.nan
        old = per_frame_seconds(old_csv_writer, table, frames)
        new = per_frame_seconds(new_log_writer, table, frames)
        export = export_seconds_per_frame(table, frames * 3)
        print(f"{n:>6} {old * 1e6:>8.1f} µs {new * 1e6:>8.1f} µs {old / new:>7.1f}x "
              f"{new * FPS:>7.2%}  {export * 1e6:>21.1f} µs")
    print("ratio = %r CSV time / records time (same frames, same run)")


if __name__ == "__main__":
    main()
