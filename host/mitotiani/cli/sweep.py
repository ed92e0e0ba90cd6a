"""`mitotiani sweep --config sweep.toml --out DIR`: run a base config over axes of config
keys in the simulator (each cell one run), resumably, and write one table of every run's
metrics (results.parquet, results.csv) and, with --plot, a metric against an axis."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from mitotiani.cli._executor import add_executor_arguments, executor_from
from mitotiani.cli.main import CommandError
from mitotiani.runner.config import ConfigError


def register(subparsers) -> None:
    p = subparsers.add_parser("sweep", help="run a parameter sweep in the simulator",
                              description=__doc__.splitlines()[0])
    p.add_argument("--config", type=Path, required=True,
                   help="sweep file: base config, [set], [axes] (docs/experiments.md)")
    p.add_argument("--out", type=Path, required=True,
                   help="results folder; restarting on the same folder skips finished runs")
    p.add_argument("--plot", metavar="AXIS", action="append",
                   help="plot the metric against this axis, one line per topology (repeatable)")
    p.add_argument("--metric", default="formation_m",
                   help="table column to plot (default: formation_m)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    add_executor_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mitotiani.simulator import load_simulator
    from mitotiani.sweep.plot import plot_metric, plot_path
    from mitotiani.sweep.run import run_sweep
    from mitotiani.sweep.spec import read_sweep
    try:
        spec = read_sweep(args.config)
    except ConfigError as exc:
        raise CommandError(str(exc)) from exc
    simulator = load_simulator()
    cells = len(spec.cells())
    print(f"mitotiani sweep: {cells} run(s) ({', '.join(spec.axes) or 'no axes'}; "
          f"{len(spec.seeds)} seed(s), {spec.mode}) -> {args.out}", file=sys.stderr)
    with executor_from(args, cells, address=spec.executor.get("address"),
                       jobs=spec.executor.get("jobs")) as executor:
        try:
            result = run_sweep(spec, simulator.open_session, args.out, executor=executor,
                               show_progress=not args.quiet)
        except ConfigError as exc:        # a cell refused: run_sweep checks all first
            raise CommandError(str(exc)) from exc
    outputs = dict(result.outputs)
    for axis in args.plot or []:
        try:
            outputs[f"plot {axis}"] = plot_metric(result.table, axis,
                                                  plot_path(args.out, axis, args.metric),
                                                  args.metric)
        except ConfigError as exc:
            raise CommandError(str(exc)) from exc
    print(f"{result.ran} run(s) run, {result.skipped} already finished, "
          f"{len(result.failures)} failed", file=sys.stderr)
    for name, path in sorted(outputs.items()):
        print(f"  {name:14s} {path}", file=sys.stderr)
    return 1 if result.failures else 0
