"""Build the PIL harness (harness.c on Debian's libsimavr) into a shared library, once per
version of its source, the firmware's pin map and battery divider, and the compiler flags;
cached under build/pil/ of the checkout by the firmware build's cache
(mitotiani.firmware.cache)."""
from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from mitotiani.firmware import cache

from .pins import PinMapError, board_header, compile_defines, read_pin_map

ADC_CODES = 1024        # the ATmega328P's 10-bit converter: ADC = Vin * 1024 / Vref
_DIVIDER_NAMES = ("MT_BATTERY_ADC", "MT_BATTERY_R_TOP_OHM", "MT_BATTERY_R_BOTTOM_OHM", "MT_BATTERY_VREF_MV")


@dataclass(frozen=True)
class BatteryDivider:
    """The battery measurement the firmware is built with (board.h, its single source):
    pack + -- r_top -- ADC pin -- r_bottom -- GND, converted against vref_mv (AVcc)."""

    adc_channel: int
    r_top_ohm: int
    r_bottom_ohm: int
    vref_mv: int

    def pin_mv(self, battery_mv: float) -> float:
        """The divided voltage on the ADC pin."""
        return battery_mv * self.r_bottom_ohm / (self.r_top_ohm + self.r_bottom_ohm)

    @property
    def mv_per_count(self) -> float:
        """One ADC step, in battery millivolts."""
        return self.vref_mv * (self.r_top_ohm + self.r_bottom_ohm) / self.r_bottom_ohm / ADC_CODES

    @property
    def top_code_mv(self) -> float:
        """The battery voltage of the ADC's top code (0x3FF): where readings saturate."""
        return (ADC_CODES - 1) * self.mv_per_count


def read_battery_divider(header: Path | None = None) -> BatteryDivider:
    """The divider from `#define MT_BATTERY_... <integer>[UL]` lines of the board header."""
    path = Path(header) if header is not None else board_header()
    text = path.read_text()
    values = {}
    for name in _DIVIDER_NAMES:
        m = re.search(rf"^\s*#define\s+{name}\s+(\d+)[uUlL]*\b", text, re.MULTILINE)
        if m is None:
            raise PinMapError(f"{path} does not define {name} as an integer (e.g. '#define {name} 7'); "
                              "the PIL harness needs the battery divider the firmware is built with")
        values[name] = int(m.group(1))
    divider = BatteryDivider(*(values[n] for n in _DIVIDER_NAMES))
    if not 0 <= divider.adc_channel <= 7:
        raise PinMapError(f"{path}: MT_BATTERY_ADC is {divider.adc_channel}; the ATmega328P has ADC0..ADC7")
    if divider.r_bottom_ohm == 0 or divider.vref_mv == 0:
        raise PinMapError(f"{path}: the battery divider needs MT_BATTERY_R_BOTTOM_OHM > 0 and "
                          f"MT_BATTERY_VREF_MV > 0, got {divider}")
    return divider


def battery_defines(divider: BatteryDivider) -> list[str]:
    """-D flags for harness.c: the same divider and reference the firmware divides by."""
    return [f"-D{name}={value}u" for name, value in zip(_DIVIDER_NAMES, (
        divider.adc_channel, divider.r_top_ohm, divider.r_bottom_ohm, divider.vref_mv))]

HARNESS_SOURCE = Path(__file__).with_name("harness.c")
CFLAGS = ("-std=gnu11", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
          "-fvisibility=hidden")


class HarnessBuildError(RuntimeError):
    """The harness could not be built (missing compiler or libsimavr, or a compile error)."""


def cache_dir() -> Path:
    return cache.cache_dir("pil", Path(__file__).resolve().parents[3])


def simavr_flags() -> list[str]:
    """Compile and link flags for libsimavr: pkg-config's, else Debian's default paths."""
    if shutil.which("pkg-config"):
        proc = subprocess.run(["pkg-config", "--cflags", "--libs", "simavr"], capture_output=True, text=True)
        if proc.returncode == 0:
            flags = shlex.split(proc.stdout)
            return flags + ([] if "-lelf" in flags else ["-lelf"])
    return ["-I/usr/include/simavr", "-lsimavr", "-lelf"]


def build_harness(compiler: str | None = None) -> Path:
    """The harness library for the current firmware pin map (built on first use)."""
    cc = compiler or os.environ.get("CC") or "gcc"
    if not shutil.which(cc):
        raise HarnessBuildError(f"C compiler {cc!r} not found; install gcc")
    if not Path("/usr/include/simavr/sim_avr.h").exists() and not shutil.which("pkg-config"):
        raise HarnessBuildError("libsimavr headers not found; install the Debian packages "
                                "libsimavr-dev and libelf-dev (scripts/apt-packages.txt)")
    defines = compile_defines(read_pin_map()) + battery_defines(read_battery_divider())
    libs = simavr_flags()
    key = cache.source_hash([HARNESS_SOURCE], HARNESS_SOURCE.parent, cc, *CFLAGS, *defines, *libs)

    def compile_into(tmp: Path) -> None:
        cmd = [cc, *CFLAGS, *defines, "-o", str(tmp), str(HARNESS_SOURCE), *libs]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise HarnessBuildError(f"building the PIL harness failed:\n{' '.join(cmd)}\n{proc.stderr}"
                                    "\n(needs the Debian packages libsimavr-dev and libelf-dev)")

    return cache.build_once(cache_dir() / f"libmitotiani_pil-{key}.so", compile_into)
