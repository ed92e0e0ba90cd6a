"""The firmware's pin map, read from its board header (firmware/targets/avr/board.h), so
the harness drives and reads the very pins the firmware uses: one pin map, not two."""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

# Timer1's compare outputs on the ATmega328P: PB1 = OC1A, PB2 = OC1B.
_TIMER1_OUTPUTS = {("B", 1): "A", ("B", 2): "B"}
_NAMES = ("ENC_LEFT_A", "ENC_LEFT_B", "ENC_RIGHT_A", "ENC_RIGHT_B",
          "PWM_LEFT", "PWM_RIGHT", "DIR_LEFT", "DIR_RIGHT")


class PinMapError(ValueError):
    """board.h does not give a pin the harness can emulate."""


@dataclass(frozen=True)
class Pin:
    port: str   # "B", "C" or "D"
    bit: int


def board_header() -> Path:
    from mitotiani.firmware.build import firmware_dir
    return firmware_dir() / "targets" / "avr" / "board.h"


def read_pin_map(header: Path | None = None) -> dict[str, Pin]:
    """{"ENC_LEFT_A": Pin("D", 2), ...} from `#define MT_<NAME> P<port><bit>` lines."""
    path = Path(header) if header is not None else board_header()
    text = path.read_text()
    pins: dict[str, Pin] = {}
    for m in re.finditer(r"^\s*#define\s+MT_(\w+)\s+P([BCD])([0-7])\b", text, re.MULTILINE):
        pins[m.group(1)] = Pin(m.group(2), int(m.group(3)))
    missing = [n for n in _NAMES if n not in pins]
    if missing:
        raise PinMapError(f"{path} does not define {', '.join('MT_' + n for n in missing)} as "
                          "P<port><bit> (e.g. '#define MT_ENC_LEFT_A PD2'); the PIL harness needs them")
    return pins


def compile_defines(pins: dict[str, Pin]) -> list[str]:
    """-D flags for harness.c: ports and bits, and which Timer1 output drives each motor."""
    flags = []
    for name in _NAMES:
        pin = pins[name]
        if name.startswith("PWM_"):
            ocr = _TIMER1_OUTPUTS.get((pin.port, pin.bit))
            if ocr is None:
                raise PinMapError(f"MT_{name} is P{pin.port}{pin.bit}, not a Timer1 output (PB1 = OC1A, "
                                  "PB2 = OC1B); the PIL harness reads the motor duty from Timer1")
            flags.append(f"-DMT_{name}_OCR='{ocr}'")
        else:
            flags += [f"-DMT_{name}_PORT='{pin.port}'", f"-DMT_{name}_BIT={pin.bit}"]
    return flags
