"""Rebuild a results folder's report from its logs alone, e.g. after the host was killed
before it could write one (a kill leaves logs/<run>.bin, .meta.json and .events.jsonl)."""
from __future__ import annotations

import logging
from pathlib import Path

from mitotiani.report import ReportError, write_report
from mitotiani.runner.log import read_run

log = logging.getLogger(__name__)


def rebuild(results: Path) -> dict[str, Path]:
    """Write the table, figures and exports of every run logged in `results`/logs; a
    final frame cut by a kill is left out and said so (logging)."""
    logs = Path(results) / "logs"
    if not logs.is_dir():
        raise ReportError(f"{logs} is not a folder: give a results folder (with logs/ inside)")
    # in the order they ran: each run's meta is written as it starts
    metas = sorted(logs.glob("*.meta.json"), key=lambda p: p.stat().st_mtime_ns)
    runs = []
    for meta in metas:
        try:
            runs.append(read_run(logs, meta.name.removesuffix(".meta.json")))
        except (OSError, ValueError) as exc:
            raise ReportError(f"cannot read the log of {meta.name.removesuffix('.meta.json')} "
                              f"in {logs}: {exc}") from exc
    if not runs:
        raise ReportError(f"no run logs (*.meta.json) in {logs}")
    # A job's runs in its own order (its plan's, in the meta); older logs as they started.
    runs = sorted(runs, key=lambda r: r.meta.get("order", len(runs)))
    for run in runs:
        if run.torn_bytes:
            log.warning("%s: an incomplete final frame (%d bytes) left out", run.name,
                        run.torn_bytes)
    return write_report(results, runs)
