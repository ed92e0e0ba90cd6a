"""`python -m mitotiani.firmware [--baud N] [--robot-id N]`: build the robot image with
the reference build and print where it is and its size against the budgets; exits 1
when it is over budget (the budgets can be lowered to test that)."""
from __future__ import annotations

import argparse
import sys

from .build import AVR_FLASH_BUDGET, AVR_RAM_BUDGET, FirmwareBuildError, build_avr, enforce_budget


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m mitotiani.firmware", description=__doc__.split(":")[0])
    p.add_argument("--baud", type=int, help="HC-05 data-mode baud built in (default: the firmware's)")
    p.add_argument("--robot-id", type=int, default=0, help="robot id for an erased EEPROM")
    p.add_argument("--flash-budget", type=int, default=AVR_FLASH_BUDGET, help="bytes of .text + .data")
    p.add_argument("--ram-budget", type=int, default=AVR_RAM_BUDGET, help="bytes of .data + .bss + .noinit")
    args = p.parse_args(argv)
    try:
        image = build_avr(baud=args.baud, robot_id=args.robot_id, check_budget=False)
        print(f"{image.elf}\n{image.hex}\n{image.summary(args.flash_budget, args.ram_budget)}")
        enforce_budget(image, args.flash_budget, args.ram_budget)
    except FirmwareBuildError as exc:
        print(exc, file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
