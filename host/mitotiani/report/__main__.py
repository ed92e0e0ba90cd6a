"""Rebuild a results folder's report from its logs, e.g. after the host was killed before
it could write one (a kill leaves logs/<run>.bin, .meta.json and .events.jsonl only):

    python -m mitotiani.report results/

Writes table.md, table.csv, the figures and each run's CSV and Parquet, as `mitotiani sim`
does at the end of a job; a final frame cut by the kill is left out and said so.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mitotiani.report import write_report
from mitotiani.runner.log import read_run


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mitotiani.report",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="results folder (with logs/ inside)")
    args = parser.parse_args(argv)
    logs = args.results / "logs"
    # in the order they ran: each run's meta is written as it starts
    metas = sorted(logs.glob("*.meta.json"), key=lambda p: p.stat().st_mtime_ns)
    runs = [read_run(logs, p.name.removesuffix(".meta.json")) for p in metas]
    for run in runs:
        if run.torn_bytes:
            print(f"{run.name}: an incomplete final frame ({run.torn_bytes} bytes) left out",
                  file=sys.stderr)
    runs = [r for r in runs if len(r.t)]
    if not runs:
        print(f"no frames logged in {logs}", file=sys.stderr)
        return 1
    for name, path in sorted(write_report(args.results, runs).items()):
        print(f"  {name:14s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
