"""The `mitotiani` command line.

Each sub-command lives in its own module of this package and exposes
``register(subparsers)``, which adds its parser and sets ``func`` (called with the parsed
arguments; its return value is the exit code). Modules are found by name, so adding a
command is adding a file. Commands that need the simulator load it when they run
(`mitotiani.simulator`), never while the parser is built.
"""
from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

import mitotiani.cli as _cli_pkg
from mitotiani import __version__
from mitotiani.runner.signals import Stopped, stop_on_signals
from mitotiani.simulator import SimulatorUnavailable


class CommandError(Exception):
    """A user-facing error: printed without a traceback, exit code 2."""


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mitotiani", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"mitotiani {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for info in sorted(pkgutil.iter_modules(_cli_pkg.__path__), key=lambda m: m.name):
        if info.name.startswith("_") or info.name == "main":
            continue
        module = importlib.import_module(f"mitotiani.cli.{info.name}")
        if hasattr(module, "register"):
            module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with stop_on_signals():
            return int(args.func(args) or 0)
    except (CommandError, SimulatorUnavailable) as exc:
        print(f"mitotiani {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except Stopped as exc:
        print(f"mitotiani {args.command}: stopped by {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"mitotiani {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
