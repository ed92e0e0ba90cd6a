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
import logging
import pkgutil
import sys

import mitotiani.cli as _cli_pkg
from mitotiani import __version__
from mitotiani.runner.signals import Stopped, stop_on_signals
from mitotiani.simulator import SimulatorUnavailable


log = logging.getLogger("mitotiani")


class CommandError(Exception):
    """A user-facing error: printed without a traceback, exit code 2."""


class _StderrHandler(logging.Handler):
    """Diagnostics to whatever sys.stderr is when they are emitted (a test or a redirection
    may have replaced it since the handler was made)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            sys.stderr.write(self.format(record) + "\n")
            sys.stderr.flush()
        except Exception:  # noqa: BLE001 - logging's own contract: never raise from emit
            self.handleError(record)


def log_to_stderr(verbose: bool = False) -> None:
    """The command line's diagnostics: the package's loggers, message only, on stderr
    (-v adds debug messages). Events of a run stay in its events file as well."""
    if not any(isinstance(h, _StderrHandler) for h in log.handlers):
        log.addHandler(_StderrHandler())
    log.setLevel(logging.DEBUG if verbose else logging.INFO)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="mitotiani", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"mitotiani {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="also print debug messages")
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
    log_to_stderr(args.verbose)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        with stop_on_signals():
            return int(args.func(args) or 0)
    except (CommandError, SimulatorUnavailable) as exc:
        log.error("mitotiani %s: error: %s", args.command, exc)
        return 2
    except Stopped as exc:
        log.warning("mitotiani %s: stopped by %s", args.command, exc)
        return exc.exit_code
    except KeyboardInterrupt:
        log.warning("mitotiani %s: interrupted", args.command)
        return 130


if __name__ == "__main__":
    sys.exit(main())
