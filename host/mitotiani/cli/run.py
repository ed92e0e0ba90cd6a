"""`mitotiani run --config lab.toml`: the experiment runner on real robots and a real
camera; writes the same results folder as `mitotiani sim`."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mitotiani.cli.live_options import add_live_arguments, live_page
from mitotiani.cli.main import CommandError
from mitotiani.runner.config import ConfigError, load_config


def register(subparsers) -> None:
    p = subparsers.add_parser("run", help="run an experiment on real robots",
                              description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, required=True,
                   help="experiment TOML with real ports and camera (see configs/lab_example.toml)")
    p.add_argument("--out", type=Path, default=Path("lab-results"),
                   help="results folder (default: lab-results)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--force", action="store_true", help="replace the results already in --out")
    add_live_arguments(p, simulated=False)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        cfg = load_config(args.config, simulated=False)
    except ConfigError as exc:
        raise CommandError(str(exc)) from exc
    from mitotiani.runner.real import open_real_session
    print(f"mitotiani run: {len(cfg.runs())} run(s) of {cfg.duration_s:g} s with {cfg.n} robots "
          f"-> {args.out}; Ctrl-C stops every robot", file=sys.stderr)
    with live_page(args, runs=len(cfg.runs())) as live:
        return run_and_report(cfg, open_real_session, args.out, quiet=args.quiet,
                              force=args.force, live=live)


def run_and_report(cfg, open_session, out: Path, *, quiet: bool, force: bool = False,
                   **suite_options) -> int:
    """Run the suite into `out`, print its table and list its outputs (shared by `run` and
    `sim`); configuration, link, results-folder and file errors become CommandErrors."""
    from mitotiani.links.errors import LinkError
    from mitotiani.report import ReportError
    from mitotiani.runner.executor import RunFailed
    from mitotiani.runner.outdir import OutDirError, describe, prepare_out
    from mitotiani.runner.suite import run_suite
    try:
        prepare_out(out, cfg.source, force)
        suite = run_suite(cfg, open_session, out, show_progress=not quiet, **suite_options)
    except (ConfigError, LinkError, OutDirError, ReportError, RunFailed) as exc:
        raise CommandError(str(exc)) from exc
    except OSError as exc:              # a full disk, a folder removed under the job...
        raise CommandError(describe(exc, out)) from exc
    print((out / "table.md").read_text())
    for name, path in sorted(suite.outputs.items()):
        print(f"  {name:14s} {path}", file=sys.stderr)
    return 0
