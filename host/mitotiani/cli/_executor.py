"""The `--jobs` and `--cluster` options of the commands that run simulated runs."""
from __future__ import annotations

import argparse

from mitotiani.cli.main import CommandError
from mitotiani.runner.executor import Executor, ExecutorError, make_executor


def add_executor_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--jobs", "-j", type=int, metavar="N",
                   help="runs at once on local processes (default: every core; 1: one after "
                        "the other in this process)")
    p.add_argument("--cluster", metavar="ADDRESS",
                   help="run on the Dask scheduler at ADDRESS (e.g. tcp://host:8786) instead "
                        "of local processes; needs pip install 'mitotiani[cluster]'")


def executor_from(args: argparse.Namespace, runs: int, *, address: str | None = None,
                  jobs: int | None = None) -> Executor:
    """The executor the options ask for, for a job of `runs` runs; `address`/`jobs` are
    defaults (from a sweep file) that the command line overrides."""
    try:
        return make_executor(jobs=args.jobs if args.jobs is not None else jobs,
                             cluster=args.cluster or address, runs=runs)
    except ExecutorError as exc:
        raise CommandError(str(exc)) from exc
