"""Run a sweep into a folder, resumably:

  DIR/
    sweep.toml                      the sweep file, to repeat the job
    runs/<key>/                     one run's log files; <key> hashes its resolved config
    runs/<key>/row.json             its table row, written once the run has finished
    results.parquet, results.csv    one row per run (sweep.results)
    failures.jsonl                  the runs that failed in the latest attempt, with errors

A run is a pure function of its resolved config (seed included), so a finished run (one
with a row.json) is never run again: restarting a killed sweep on the same folder runs
only what is missing, and its table is the one an uninterrupted sweep writes. Runs that
failed are tried again on a restart. A failing run is recorded and the sweep goes on.
"""
from __future__ import annotations

import hashlib
import json
import os
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from mitotiani.runner.config import ExperimentConfig, config_to_dict
from mitotiani.runner.executor import Executor, InProcess
from mitotiani.runner.log import read_run
from mitotiani.runner.runs_bar import RunsBar
from mitotiani.runner.suite import SessionFactory, run_one
from mitotiani.sweep import results
from mitotiani.sweep.spec import Cell, SweepSpec

RUNS_DIR = "runs"
ROW_FILE = "row.json"
FAILURES_FILE = "failures.jsonl"
KEY_CHARS = 16


@dataclass(frozen=True)
class CellTask:
    """One run of a sweep as an executor ships it."""
    run: ExperimentConfig
    open_session: SessionFactory
    log_dir: Path


def perform_cell(task: CellTask) -> dict[str, Any]:
    """Run one cell (on a worker) and return the report's metrics of its log."""
    run_one(task.run, task.open_session, task.log_dir, show_progress=False)
    return results.metrics(read_run(task.log_dir, task.run.name))


def run_key(run: ExperimentConfig) -> str:
    """What a run is: a hash of its resolved config (seed included), not of where the
    config file lies."""
    record = config_to_dict(run)
    record.pop("source", None)
    text = json.dumps(record, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:KEY_CHARS]


@dataclass
class SweepResult:
    out: Path
    table: Any                                   # pandas.DataFrame, one row per cell
    ran: int = 0                                 # runs run by this call
    skipped: int = 0                             # finished before, not run again
    failures: list[dict] = field(default_factory=list)
    outputs: dict[str, Path] = field(default_factory=dict)


def run_sweep(spec: SweepSpec, open_session: SessionFactory, out: str | Path, *,
              executor: Executor | None = None, show_progress: bool = True) -> SweepResult:
    """Run every cell of `spec` not yet finished in `out`, then write the table."""
    out = Path(out)
    cells = spec.cells()
    configs = [spec.resolve(c) for c in cells]      # the whole sweep is refused or none
    keys = [run_key(cfg) for cfg in configs]
    (out / RUNS_DIR).mkdir(parents=True, exist_ok=True)
    (out / "sweep.toml").write_text(spec.text)
    finished = {k: row for k in set(keys) if (row := _read_row(out, k)) is not None}
    todo = list(dict.fromkeys(k for k in keys if k not in finished))   # once per key
    config_of = dict(zip(keys, configs))
    tasks = [CellTask(config_of[k], open_session, out / RUNS_DIR / k) for k in todo]
    executor = executor or InProcess()
    unique = len(set(keys))
    bar = RunsBar(unique, "sweep", enabled=show_progress, skipped=unique - len(todo))
    failed: dict[str, dict] = {}
    try:
        for outcome in executor.outcomes(perform_cell, tasks):
            key = todo[outcome.index]
            if outcome.error is None:
                finished[key] = outcome.value
                _write_row(out, key, outcome.value)
                bar.finished(f"{key} {_cell_text(cells[keys.index(key)])}: formation "
                             f"{outcome.value['formation_m'] * 1000:.1f} mm")
            else:
                failed[key] = _failure(key, cells[keys.index(key)], outcome.error)
                bar.finished(f"{key} {_cell_text(cells[keys.index(key)])}: FAILED "
                             f"{failed[key]['error']}", failed=True)
    finally:
        bar.close()
        # Also on Ctrl-C: the table of what has finished so far.
        table_rows = [_table_row(k, c, finished, failed) for k, c in zip(keys, cells)]
        outputs = results.write_table(out, table_rows)
        _write_failures(out, [failed[k] for k in dict.fromkeys(keys) if k in failed])
    return SweepResult(out, results.table_frame(table_rows), ran=len(todo),
                       skipped=unique - len(todo), failures=list(failed.values()),
                       outputs=outputs)


def _table_row(key: str, cell: Cell, finished: dict, failed: dict) -> dict[str, Any]:
    row: dict[str, Any] = {"key": key}
    if key in finished:
        row.update(status=results.STATUS_DONE, error="")
    elif key in failed:
        row.update(status=results.STATUS_FAILED, error=failed[key]["error"])
    else:
        row.update(status="not run", error="")
    row.update(results.cell_columns(cell.values, cell.seed))
    row.update(finished.get(key, {}))
    return row


def _failure(key: str, cell: Cell, error: BaseException) -> dict[str, Any]:
    return {"key": key, "axes": cell.values, "seed": cell.seed,
            "error": f"{type(error).__name__}: {str(error).splitlines()[0] if str(error) else ''}",
            "detail": "".join(traceback.format_exception(error))}


def _cell_text(cell: Cell) -> str:
    return " ".join([f"{k}={v}" for k, v in cell.values.items()] + [f"seed={cell.seed}"])


def _read_row(out: Path, key: str) -> dict | None:
    path = out / RUNS_DIR / key / ROW_FILE
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None                 # not finished, or cut short while being written


def _write_row(out: Path, key: str, row: dict) -> None:
    path = out / RUNS_DIR / key / ROW_FILE
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(row) + "\n")        # in column order: the table's order
    os.replace(tmp, path)           # a kill leaves no half-written row that looks finished


def _write_failures(out: Path, failures: list[dict]) -> None:
    path = out / FAILURES_FILE
    with path.open("w") as f:
        for failure in failures:
            f.write(json.dumps(failure, sort_keys=True, default=str) + "\n")
