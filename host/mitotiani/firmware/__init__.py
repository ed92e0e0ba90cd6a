"""The robot firmware from Python: build the SIL library and the AVR image, flash a robot.

- `build_sil()` -> path of the firmware core built as a host shared library (for the simulator)
- `build_avr()` -> `AvrImage` (ELF, HEX, flash and RAM bytes, checked against the budgets)
- `flash(port, hex)` -> runs avrdude against the board's bootloader
"""
from mitotiani.firmware.build import (AVR_FLASH_BUDGET, AVR_RAM_BUDGET, AvrImage,
                                      FirmwareBuildError, build_avr, build_sil,
                                      firmware_dir)
from mitotiani.firmware.flash import FlashError, avrdude_command, flash

__all__ = ["AVR_FLASH_BUDGET", "AVR_RAM_BUDGET", "AvrImage", "FirmwareBuildError", "FlashError",
           "avrdude_command", "build_avr", "build_sil", "firmware_dir", "flash"]
