"""Rebuild a results folder's report from its logs, e.g. after the host was killed before
it could write one (a kill leaves logs/<run>.bin, .meta.json and .events.jsonl only):

    python -m mitotiani.report results/      (the same as `mitotiani report results/`)

Writes table.md, table.csv, the figures and each run's CSV and Parquet, as `mitotiani sim`
does at the end of a job; a final frame cut by the kill is left out and said so.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mitotiani.report import ReportError
from mitotiani.report.rebuild import rebuild


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m mitotiani.report",
                                     description=__doc__.splitlines()[0])
    parser.add_argument("results", type=Path, help="results folder (with logs/ inside)")
    args = parser.parse_args(argv)
    try:
        outputs = rebuild(args.results)
    except ReportError as exc:
        print(exc, file=sys.stderr)
        return 1
    for name, path in sorted(outputs.items()):
        print(f"  {name:14s} {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
