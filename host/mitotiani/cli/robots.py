"""`mitotiani robots`: connect to each configured robot and list identity, RTT, status and errors."""
from __future__ import annotations

import argparse
import time

from mitotiani.cli.main import CommandError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "robots", help="list each robot: identity, fingerprint check, RTT, battery, status, error counters",
        description="Connect to every robot of a config (its [[robots]] tables: name, port, marker_id, "
                    "description) or to the given ports, listen for a moment, and print one row per robot.")
    p.add_argument("--config", metavar="TOML", help="experiment or lab config with [[robots]] tables")
    p.add_argument("--port", metavar="URL", action="append", default=[],
                   help="a robot's port URL (/dev/rfcomm0, COM5, socket://host:port, sim://name); repeatable")
    p.add_argument("--listen", type=float, default=2.0, metavar="S",
                   help="seconds to collect telemetry and pings after the handshake (default 2)")
    p.add_argument("--configure", action="store_true",
                   help="also send each robot the config from its description file (turns telemetry on)")
    p.set_defaults(func=run)


def _entries(args):
    from mitotiani.links.fleet_config import FleetConfigError, load_robots, robots_from_urls
    if not args.config and not args.port:
        raise CommandError("give --config lab.toml (with [[robots]] name/port/marker_id) or --port URL")
    try:
        entries = load_robots(args.config) if args.config else []
        taken = {e.port for e in entries}
        extra = robots_from_urls([u for u in args.port if u not in taken])
    except FleetConfigError as exc:
        raise CommandError(str(exc)) from exc
    names = {e.name for e in entries}
    for e in extra:
        if e.name in names:
            raise CommandError(f"--port {e.port} would be named {e.name!r}, which the config already uses")
    return entries + extra


def _configure(fleet) -> None:
    from mitotiani.links.config_message import config_from_robot
    from mitotiani.links.errors import LinkError
    from mitotiani.links.state import LinkState
    for entry, link in zip(fleet.robots, fleet.links):
        if link.state == LinkState.READY:
            try:
                link.configure(config_from_robot(entry.description))
            except LinkError as exc:
                link.last_error = exc  # shown in the table's error column


def run(args: argparse.Namespace) -> int:
    from mitotiani.links.fleet import FleetError, LinkManager
    from mitotiani.links.state import LinkState

    if args.listen < 0:
        raise CommandError(f"--listen must be >= 0 seconds, got {args.listen}")
    fleet = LinkManager(_entries(args))
    try:
        try:
            fleet.connect_all(threaded=True)
        except FleetError:
            pass  # each failure is listed in its robot's row; the others are still shown
        if args.configure:
            _configure(fleet)
        time.sleep(args.listen)  # the reader threads gather telemetry and ping RTT meanwhile
        statuses = fleet.status()
        print(fleet.stats_table())
    finally:
        fleet.close()
    ok = all(s.state == LinkState.READY and s.last_error is None for s in statuses)
    return 0 if ok else 1
