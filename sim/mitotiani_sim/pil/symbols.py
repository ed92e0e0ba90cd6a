"""Where the control tick lives in the AVR image, from its symbol table (avr-nm).

With -Os and LTO the tick itself (Firmware::control_tick) is usually inlined into main(),
but it starts by calling Firmware::read_encoders() and ends by calling
Firmware::set_outputs(), which stay functions because begin() calls them too. So the
tick is measured from the entry of control_tick if it exists, else from the entry of
read_encoders, to the return of set_outputs (and the first start after reset, which is
begin(), is skipped)."""
from __future__ import annotations

import re
import shutil
import subprocess
from dataclasses import dataclass
from functools import cache
from pathlib import Path


@dataclass(frozen=True)
class TickProbe:
    start: int        # byte address where a tick begins
    end: int          # byte address of the function whose return ends the tick
    skip_first: bool  # the first start after a reset is begin(), not a tick
    description: str


def _functions(elf: Path) -> dict[str, int]:
    nm = shutil.which("avr-nm")
    if not nm:
        raise FileNotFoundError("avr-nm not found; install the Debian package binutils-avr")
    out = subprocess.run([nm, "-C", "--defined-only", str(elf)], capture_output=True, text=True, check=True).stdout
    funcs: dict[str, int] = {}
    for line in out.splitlines():
        m = re.match(r"^([0-9a-fA-F]+)\s+[tTwW]\s+(.+)$", line)
        if m:
            funcs[m.group(2)] = int(m.group(1), 16)
    return funcs


def _find(funcs: dict[str, int], method: str) -> tuple[str, int] | None:
    pattern = re.compile(r"^mitotiani::Firmware<[^>]*>::" + method + r"\(")
    hits = sorted((name, addr) for name, addr in funcs.items() if pattern.match(name))
    return hits[0] if hits else None


@cache
def tick_probe(elf: str) -> TickProbe | None:
    """The tick probe for this image, or None when its symbols are not there."""
    funcs = _functions(Path(elf))
    tick = _find(funcs, "control_tick")
    if tick:
        return TickProbe(tick[1], tick[1], False, f"{tick[0]} entry to return")
    start, end = _find(funcs, "read_encoders"), _find(funcs, "set_outputs")
    if start and end:
        return TickProbe(start[1], end[1], True, f"{start[0]} entry to {end[0]} return")
    return None
