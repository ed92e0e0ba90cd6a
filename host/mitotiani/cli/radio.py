"""`mitotiani radio setup`: name an HC-05, set its PIN, data-mode baud and role in AT mode."""
from __future__ import annotations

import argparse
import sys

from mitotiani.cli.main import CommandError


def register(subparsers) -> None:
    p = subparsers.add_parser(
        "radio", help="configure a robot's HC-05 Bluetooth module (AT mode)",
        description="Bring up a robot's HC-05 module: see docs/links.md.")
    sub = p.add_subparsers(dest="radio_command", metavar="ACTION")
    s = sub.add_parser(
        "setup", help="write name, PIN, data-mode baud and slave role, then read them back",
        description="Configure an HC-05 in AT mode (hold its button while powering it: 38400 "
                    "baud, 8N1, CRLF) from a USB-serial adapter: AT+NAME, AT+PSWD, AT+UART "
                    "<baud>,0,0, AT+ROLE=0 (slave), then read every setting back and refuse a "
                    "difference.")
    s.add_argument("--port", required=True, metavar="URL",
                   help="the adapter the module is wired to: /dev/ttyUSB0, COM4 (any pyserial URL)")
    s.add_argument("--name", required=True, help="the Bluetooth name, e.g. r1 (at most 32 characters)")
    s.add_argument("--pin", required=True, help="pairing PIN, 4 to 16 digits")
    s.add_argument("--baud", type=int, metavar="BAUD",
                   help="data-mode baud (default: the robot description's link.baud)")
    s.add_argument("--robot", default="mitotiani_v1", metavar="DESCRIPTION",
                   help="robot description whose firmware the module will talk to: a bundled "
                        "name or a .toml path (default mitotiani_v1)")
    s.add_argument("--allow-weak-pin", action="store_true",
                   help="accept 1234, 0000, repeated or sequential digits, fewer than 4 digits")
    s.add_argument("--timeout", type=float, default=1.0, metavar="S",
                   help="seconds to wait for each answer (default 1)")
    s.add_argument("--dry-run", action="store_true", help="print the AT lines, open nothing")
    s.set_defaults(func=run_setup)
    p.set_defaults(func=lambda args: _usage(p))


def _usage(parser: argparse.ArgumentParser) -> int:
    parser.print_help()
    return 2


def _checked_setup(args):
    from mitotiani.links.hc05 import RadioSetup
    from mitotiani.links.hc05_checks import RadioSettingError, check_baud, check_name, check_pin
    from mitotiani.robot import RobotDescriptionError, load_robot
    try:
        robot = load_robot(args.robot)
        baud = args.baud if args.baud is not None else robot.link.baud
        warnings = check_baud(baud, robot)
        setup = RadioSetup(check_name(args.name), check_pin(args.pin, args.allow_weak_pin), baud)
    except (RadioSettingError, RobotDescriptionError) as exc:
        raise CommandError(str(exc)) from exc
    if not args.timeout > 0:
        raise CommandError(f"--timeout must be > 0 seconds, got {args.timeout}")
    return setup, warnings


def run_setup(args: argparse.Namespace) -> int:
    from mitotiani.links.errors import LinkError
    from mitotiani.links.hc05 import AT_BAUD, AtSession, configure, setup_lines
    from mitotiani.links.ports import close_port, open_port

    setup, warnings = _checked_setup(args)
    for warning in warnings:
        print(f"mitotiani radio: warning: {warning}", file=sys.stderr)
    if args.dry_run:
        print(f"would send to {args.port} at {AT_BAUD} baud 8N1, each line ending in CR LF:")
        notes = {f"AT+PSWD={setup.pin}": f'   (3.0 firmware and later: AT+PSWD="{setup.pin}")',
                 "AT+PSWD?": "   (AT+PIN? where AT+PSWD? is unknown)"}
        for line in setup_lines(setup):
            print(line + notes.get(line, ""))
        return 0
    try:
        port = open_port(args.port, AT_BAUD, timeout_s=min(0.05, args.timeout))
    except LinkError as exc:
        # The module sits on a USB-serial adapter here, not behind a paired radio link.
        raise CommandError(f"cannot open {args.port}: is the USB-serial adapter the module is "
                           f"wired to plugged in, and is this its port? ({exc.__cause__ or exc})") from exc
    try:
        got = configure(AtSession(port, args.port, timeout_s=args.timeout), setup)
    except LinkError as exc:
        print(f"mitotiani radio: error: {exc}", file=sys.stderr)
        return 1
    finally:
        close_port(port)
    role = "slave" if got.role == 0 else f"role {got.role}"
    print(f"{args.port}: HC-05 firmware {got.version}: name {got.name}, PIN set, data mode "
          f"{got.uart[0]} baud 8N1, {role}; read back and verified. Power it up without the "
          f"button to use it (data mode), then pair with PIN {got.pin}.")
    return 0
