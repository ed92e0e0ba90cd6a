"""`mitotiani report DIR`: rebuild a results folder's table, figures and exports from its
logs, e.g. after a job was killed before it wrote them."""
from __future__ import annotations

import argparse
from pathlib import Path

from mitotiani.cli.main import CommandError


def register(subparsers) -> None:
    p = subparsers.add_parser("report", help="rebuild a results folder's report from its logs",
                              description=__doc__.splitlines()[0])
    p.add_argument("results", type=Path, help="results folder (with logs/ inside)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mitotiani.report import ReportError
    from mitotiani.report.rebuild import rebuild
    from mitotiani.runner.outdir import describe
    try:
        outputs = rebuild(args.results)
    except ReportError as exc:
        raise CommandError(str(exc)) from exc
    except OSError as exc:                       # a read-only or full results folder
        raise CommandError(describe(exc, args.results)) from exc
    for name, path in sorted(outputs.items()):
        print(f"  {name:14s} {path}")
    return 0
