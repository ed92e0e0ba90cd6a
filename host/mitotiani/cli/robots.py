"""`mitotiani robots`: connect to each configured robot and list identity, RTT, status and errors."""
from __future__ import annotations

import argparse
import time

from mitotiani.cli.main import CommandError


MAX_LISTEN_S = 3600.0      # an hour of telemetry; beyond it the command looks hung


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
    p.add_argument("--simulate", action="store_true",
                   help="serve the sim:// ports from a simulated world running the SIL firmware, in "
                        "lockstep (no hardware needed; every robot must have a sim:// port)")
    p.add_argument("--scan", action="store_true",
                   help="list the serial ports (and any --port URLs) with the robot id that answers "
                        "on each, instead of connecting to a fleet")
    p.add_argument("--scan-timeout", type=float, default=1.5, metavar="S",
                   help="--scan: seconds to wait for each port's identity (default 1.5)")
    p.set_defaults(func=run)


def _entries(args):
    from mitotiani.links.fleet_config import FleetConfigError, load_robots, robots_from_urls
    if not args.config and not args.port:
        raise CommandError("give --config lab.toml (with [[robots]] name/port/marker_id) or --port URL, "
                           "or --scan to find which robot answers on which port")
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


def _configure(fleet, step) -> None:
    from mitotiani.links.config_message import config_from_robot
    from mitotiani.links.errors import LinkError
    from mitotiani.links.state import LinkState
    for entry, link in zip(fleet.robots, fleet.links):
        if link.state == LinkState.READY:
            try:
                link.configure(config_from_robot(entry.description), step=step)
            except LinkError as exc:
                link.last_error = exc  # shown in the table's error column


def _simulated_world(entries):
    """A world whose robots answer on the entries' sim:// ports."""
    bad = [e.name for e in entries if not e.port.startswith("sim://")]
    if bad:
        raise CommandError(f"--simulate needs sim:// ports; robot(s) {bad} have real ones")
    from mitotiani.firmware.build import FirmwareBuildError
    from mitotiani.simulator import load_simulator
    simulator = load_simulator()
    names = [e.port[len("sim://"):].strip("/") for e in entries]
    ids = [(e.marker_id if e.marker_id is not None else i) % 256 for i, e in enumerate(entries)]
    poses = [[0.3 * i, 0.0, 0.0] for i in range(len(entries))]  # apart: nothing collides
    try:
        # Each simulated robot holds the key its [[robots]] entry names, as if flashed with it.
        keys = [None if e.key is None else e.key.load() for e in entries]
        return simulator.serve_ports(robot=entries[0].description, names=names, robot_ids=ids,
                                     poses=poses, robot_keys=keys)
    except (FirmwareBuildError, ValueError) as exc:
        raise CommandError(f"cannot start the simulated world: {exc}") from exc


MAX_SCAN_TIMEOUT_S = 60.0


def _scan(args) -> int:
    from mitotiani.links.port_scan import PortToScan, format_scan, scan, serial_ports
    from mitotiani.links.settings import LinkSettings
    if args.config or args.simulate or args.configure:
        raise CommandError("--scan lists the serial ports; it takes --port and --scan-timeout only")
    # A port that never answers holds the scan for the whole wait: keep it bounded.
    if not 0 < args.scan_timeout <= MAX_SCAN_TIMEOUT_S:
        raise CommandError(f"--scan-timeout must be > 0 and <= {MAX_SCAN_TIMEOUT_S:g} seconds, "
                           f"got {args.scan_timeout}")
    ports = serial_ports()
    listed = {p.device for p in ports}
    ports += [PortToScan(url) for url in args.port if url not in listed]
    answers = scan(ports, args.scan_timeout, LinkSettings.for_robot())
    print(format_scan(answers))
    return 0 if any(a.robot_id is not None for a in answers) else 1


def run(args: argparse.Namespace) -> int:
    from mitotiani.links.fleet import FleetError, LinkManager
    from mitotiani.links.state import LinkState

    if args.scan:
        return _scan(args)
    if not 0 <= args.listen <= MAX_LISTEN_S:      # also refuses nan
        raise CommandError(f"--listen must be 0..{MAX_LISTEN_S:g} seconds, got {args.listen}")
    entries = _entries(args)
    world = _simulated_world(entries) if args.simulate else None
    if world is not None:  # lockstep: simulated time moves only when we advance it
        fleet = LinkManager(entries, clock=world.now)
        step = lambda: world.advance(0.005)  # noqa: E731
    else:
        fleet, step = LinkManager(entries), None
    try:
        try:
            fleet.connect_all(threaded=world is None, step=step)
        except FleetError:
            pass  # each failure is listed in its robot's row; the others are still shown
        if args.configure:
            _configure(fleet, step)
        if world is None:
            time.sleep(args.listen)  # the reader threads gather telemetry and ping RTT meanwhile
        else:
            end = world.now() + args.listen
            while world.now() < end:
                step()
                fleet.poll()
        statuses = fleet.status()
        print(fleet.stats_table())
    finally:
        fleet.close()
        if world is not None:
            world.close()
    ok = all(s.state == LinkState.READY and s.last_error is None for s in statuses)
    return 0 if ok else 1
