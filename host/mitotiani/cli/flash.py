"""`mitotiani flash`: build the AVR image (if needed) and write it to a robot's board."""
from __future__ import annotations

import argparse
from pathlib import Path

from mitotiani.cli.main import CommandError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "flash", help="build the robot firmware and flash it with avrdude",
        description="Build the ATmega328P firmware (unless --hex is given) and write it through "
                    "the board's bootloader with avrdude (-c arduino -p m328p, 115200 baud); with "
                    "--key, also the robot's id and MAC key to its EEPROM (docs/keys.md). "
                    "Use the board's USB port, not the HC-05 link.")
    p.add_argument("--port", required=True, help="serial port of the board, e.g. /dev/ttyUSB0 or COM5")
    p.add_argument("--hex", type=Path, help="flash this Intel HEX file instead of building one")
    p.add_argument("--baud", type=int, help="HC-05 data-mode baud built into the image (default: "
                   "the robot description's link.baud)")
    p.add_argument("--robot-id", type=int,
                   help="robot id (its marker_id): built in, and with --key written to EEPROM "
                        "byte 0 (default 0, built in only)")
    p.add_argument("--key", help="write this robot key to the EEPROM with the id: a key name of the "
                   "keystore (mitotiani keys new NAME) or a .key file; needs --robot-id")
    p.add_argument("--keystore", type=Path, help="keystore folder of --key (default: see mitotiani keys -h)")
    p.add_argument("--dry-run", action="store_true",
                   help="print the avrdude command (never the key), do not run it")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mitotiani.firmware import FirmwareBuildError, FlashError, build_avr, check_flash_prerequisites, flash
    from mitotiani.links.hc05_checks import HC05_BAUDS

    # An image built for a rate the HC-05 cannot run could never talk to its radio.
    if args.baud is not None and args.baud not in HC05_BAUDS:
        raise CommandError(f"--baud {args.baud} is not a rate the HC-05 runs; choose one of "
                           f"{', '.join(map(str, HC05_BAUDS))} (38400 is the robots' default)")
    robot_id = 0 if args.robot_id is None else args.robot_id
    if not 0 <= robot_id <= 254:
        raise CommandError(f"--robot-id must be 0..254 (255 means an erased EEPROM), got {args.robot_id}")
    eeprom, key_text = _eeprom(args, robot_id)
    hex_file = args.hex
    try:
        # A missing board or avrdude is found before a build that can take a minute.
        check_flash_prerequisites(args.port)
        if hex_file is None:
            image = build_avr(baud=args.baud, robot_id=robot_id, check_budget=False)
            print(f"built {image.hex} (flash {image.flash_bytes} B, static RAM {image.ram_bytes} B)")
            hex_file = image.hex
        cmd = flash(args.port, hex_file, dry_run=args.dry_run, eeprom=eeprom)
    except (FlashError, FirmwareBuildError) as exc:
        raise CommandError(str(exc)) from exc
    print(("would run: " if args.dry_run else "flashed: ") + " ".join(map(str, cmd)))
    if key_text:
        print(("would write " if args.dry_run else "wrote ") + key_text)
    else:
        print("no --key: the robot keeps the key in its EEPROM (the public test key if none was "
              "ever written); see docs/keys.md")
    return 0


def _eeprom(args: argparse.Namespace, robot_id: int) -> tuple[tuple[int, bytes] | None, str]:
    """(robot id, key) for the EEPROM and what to say about it, read before anything moves."""
    if args.key is None:
        if args.keystore is not None:
            raise CommandError("--keystore is where --key is looked up: give --key NAME too")
        return None, ""
    if args.robot_id is None:
        raise CommandError("--key writes the robot id to EEPROM byte 0 as well: give --robot-id "
                           "(the robot's marker_id in the config)")
    from mitotiani.keys import KeystoreError, fingerprint, resolve_key
    try:
        where = resolve_key(args.key, Path.cwd(), args.keystore)
        key = where.load()
    except KeystoreError as exc:
        raise CommandError(f"--key {args.key}: {exc}") from exc
    return (robot_id, key), f"robot id {robot_id} and {where} (fingerprint {fingerprint(key)}) to the EEPROM"
