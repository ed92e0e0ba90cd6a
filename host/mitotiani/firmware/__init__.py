"""The robot firmware from Python: build the SIL library and the AVR image, flash a robot.

- `build_sil()` -> path of the firmware core built as a host shared library (for the simulator)
- `build_avr()` -> `AvrImage` (ELF, HEX, flash and RAM bytes, checked against the budgets)
- `flash(port, hex)` -> runs avrdude against the board's bootloader
- `check_flash_prerequisites(port)` -> the port exists and avrdude is installed (before a build)

Every build reads firmware/build.toml (description.py); `python -m mitotiani.firmware`
builds the image from the command line.
"""
from mitotiani.firmware.build import (AVR_FLASH_BUDGET, AVR_RAM_BUDGET, AvrImage,
                                      FirmwareBuildError, build_avr, build_sil,
                                      firmware_dir)
from mitotiani.firmware.flash import FlashError, avrdude_command, check_flash_prerequisites, flash

__all__ = ["AVR_FLASH_BUDGET", "AVR_RAM_BUDGET", "AvrImage", "FirmwareBuildError", "FlashError",
           "avrdude_command", "build_avr", "check_flash_prerequisites", "build_sil", "firmware_dir", "flash"]
