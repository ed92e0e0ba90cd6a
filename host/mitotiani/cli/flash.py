"""`mitotiani flash`: build the AVR image (if needed) and write it to a robot's board."""
from __future__ import annotations

import argparse
from pathlib import Path

from mitotiani.cli.main import CommandError


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "flash", help="build the robot firmware and flash it with avrdude",
        description="Build the ATmega328P firmware (unless --hex is given) and write it through "
                    "the board's bootloader with avrdude (-c arduino -p m328p, 115200 baud). "
                    "Use the board's USB port, not the HC-05 link.")
    p.add_argument("--port", required=True, help="serial port of the board, e.g. /dev/ttyUSB0 or COM5")
    p.add_argument("--hex", type=Path, help="flash this Intel HEX file instead of building one")
    p.add_argument("--baud", type=int, help="HC-05 data-mode baud built into the image (default: "
                   "the robot description's link.baud)")
    p.add_argument("--robot-id", type=int, default=0,
                   help="robot id built in, used while EEPROM byte 0 is erased (default 0)")
    p.add_argument("--dry-run", action="store_true", help="print the avrdude command, do not run it")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from mitotiani.firmware import FirmwareBuildError, FlashError, build_avr, check_flash_prerequisites, flash
    from mitotiani.links.hc05_checks import HC05_BAUDS

    # An image built for a rate the HC-05 cannot run could never talk to its radio.
    if args.baud is not None and args.baud not in HC05_BAUDS:
        raise CommandError(f"--baud {args.baud} is not a rate the HC-05 runs; choose one of "
                           f"{', '.join(map(str, HC05_BAUDS))} (38400 is the robots' default)")
    if not 0 <= args.robot_id <= 254:
        raise CommandError(f"--robot-id must be 0..254 (255 means an erased EEPROM), got {args.robot_id}")
    hex_file = args.hex
    try:
        # A missing board or avrdude is found before a build that can take a minute.
        check_flash_prerequisites(args.port)
        if hex_file is None:
            image = build_avr(baud=args.baud, robot_id=args.robot_id, check_budget=False)
            print(f"built {image.hex} (flash {image.flash_bytes} B, static RAM {image.ram_bytes} B)")
            hex_file = image.hex
        cmd = flash(args.port, hex_file, dry_run=args.dry_run)
    except (FlashError, FirmwareBuildError) as exc:
        raise CommandError(str(exc)) from exc
    print(("would run: " if args.dry_run else "flashed: ") + " ".join(cmd))
    return 0
