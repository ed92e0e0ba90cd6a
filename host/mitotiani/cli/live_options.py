"""The --live options of `mitotiani run` and `mitotiani sim`, and the page they serve while
the command runs (mitotiani.live, docs/live.md)."""
from __future__ import annotations

import argparse
import sys
from contextlib import contextmanager
from collections.abc import Iterator

from mitotiani.cli.main import CommandError


def add_live_arguments(p: argparse.ArgumentParser, *, simulated: bool) -> None:
    from mitotiani.live import DEFAULT_HOST, DEFAULT_PORT
    p.add_argument("--live", action="store_true",
                   help="serve the live operator page (fleet view, STOP ALL) while the runs go on; "
                        "runs one at a time, in this process")
    p.add_argument("--live-host", default=DEFAULT_HOST,
                   help=f"address the page listens on (default: {DEFAULT_HOST}, this machine only)")
    p.add_argument("--live-port", type=int, default=DEFAULT_PORT,
                   help=f"port of the page (default: {DEFAULT_PORT}; 0: any free port)")
    if simulated:
        p.add_argument("--live-speed", type=float, default=1.0, metavar="X",
                       help="with --live, run the simulation at X times real time (default: 1)")


@contextmanager
def live_page(args: argparse.Namespace, *, runs: int) -> Iterator[object | None]:
    """The observer to give the runs (None without --live); the page is served meanwhile."""
    if not args.live:
        yield None
        return
    from mitotiani.live.observer import LiveObserver
    from mitotiani.live.server import LiveServer
    speed = getattr(args, "live_speed", None)
    if speed is not None and not speed > 0:
        raise CommandError(f"--live-speed must be > 0, got {speed:g}")
    observer = LiveObserver(pace=speed, runs=runs)
    try:
        server = LiveServer(observer.state, observer.hold, host=args.live_host,
                            port=args.live_port).start()
    except (OSError, RuntimeError) as exc:
        raise CommandError(str(exc)) from exc
    print(f"live page: {server.url}  (space or STOP ALL on the page stops every robot)",
          file=sys.stderr, flush=True)
    try:
        yield observer
    finally:
        server.stop()
