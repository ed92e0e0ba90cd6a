"""Build the firmware from its sources: the SIL shared library (host compiler) and the
AVR image (avr-gcc, through firmware/targets/avr/Makefile, which also enforces the
flash and RAM budgets).

Outputs are cached under names keyed by a hash of every source file and flag, so
repeated calls are free and concurrent callers never see a half-written file (cache.py).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from . import cache

AVR_FLASH_BUDGET = 8 * 1024   # bytes of program memory (.text + .data initialisers)
AVR_RAM_BUDGET = 512          # bytes of static RAM (.data + .bss + .noinit)

SIL_FLAGS = ("-std=c++14", "-O2", "-fPIC", "-shared", "-Wall", "-Wextra", "-Werror",
             "-fvisibility=hidden", "-fno-exceptions", "-fno-rtti")


class FirmwareBuildError(RuntimeError):
    """The firmware could not be built (missing compiler, sources, or a budget exceeded)."""


def firmware_dir() -> Path:
    """The firmware source tree: $MITOTIANI_FIRMWARE_DIR, else the checkout's firmware/."""
    env = os.environ.get("MITOTIANI_FIRMWARE_DIR")
    path = Path(env) if env else Path(__file__).resolve().parents[3] / "firmware"
    if not (path / "core").is_dir():
        raise FirmwareBuildError(
            f"firmware sources not found at {path}; run from a Mitotiani checkout or set "
            "MITOTIANI_FIRMWARE_DIR to its firmware/ folder")
    return path


def cache_dir() -> Path:
    """build/firmware/ next to the sources in a checkout, else ~/.cache/mitotiani."""
    return cache.cache_dir("firmware", firmware_dir().parent, env_is_dir=True)


def _sources(*subdirs: str) -> list[Path]:
    root = firmware_dir()
    files: list[Path] = []
    for sub in subdirs:
        files += [p for p in (root / sub).rglob("*") if p.is_file() and p.suffix in
                  (".h", ".cpp", ".c", ".S") or p.name == "Makefile"]
    return sorted(files)


def _digest(files: list[Path], *extra: str) -> str:
    return cache.source_hash(files, firmware_dir(), *extra)


def _require(tool: str, package: str) -> str:
    path = shutil.which(tool)
    if not path:
        raise FirmwareBuildError(f"{tool} not found on PATH; install the Debian package {package} "
                                 "(listed in scripts/apt-packages.txt)")
    return path


def _run(cmd: list[str], what: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FirmwareBuildError(f"{what} failed ({' '.join(cmd[:3])} ...):\n{proc.stdout}{proc.stderr}")
    return proc


def build_sil(compiler: str | None = None) -> Path:
    """The SIL shared library (firmware/targets/sil), built once per source version."""
    cxx = compiler or os.environ.get("CXX") or "g++"
    _require(cxx, "g++")
    files = _sources("core", "hal", "generated", "targets/sil")
    out = cache_dir() / f"libmitotiani_sil-{_digest(files, cxx, *SIL_FLAGS)}.so"
    sources = [str(p) for p in files if p.suffix == ".cpp"]
    return cache.build_once(out, lambda tmp: _run([cxx, *SIL_FLAGS, "-o", str(tmp), *sources],
                                                  "building the SIL library"))


@dataclass(frozen=True)
class AvrImage:
    elf: Path
    hex: Path
    flash_bytes: int
    ram_bytes: int

    @property
    def flash_fraction(self) -> float:
        return self.flash_bytes / AVR_FLASH_BUDGET

    @property
    def ram_fraction(self) -> float:
        return self.ram_bytes / AVR_RAM_BUDGET


def elf_sizes(elf: Path) -> tuple[int, int]:
    """(flash, static RAM) bytes of an AVR ELF, from avr-size's section table."""
    size = _require("avr-size", "binutils-avr")
    text = _run([size, "-A", str(elf)], "avr-size").stdout
    sections = {m.group(1): int(m.group(2))
                for m in re.finditer(r"^(\.\w+)\s+(\d+)\s+\d+", text, re.MULTILINE)}
    flash = sections.get(".text", 0) + sections.get(".data", 0)
    ram = sections.get(".data", 0) + sections.get(".bss", 0) + sections.get(".noinit", 0)
    return flash, ram


def build_avr(baud: int | None = None, robot_id: int = 0, extra_defines: tuple[str, ...] = (),
              check_budget: bool = True) -> AvrImage:
    """The ATmega328P image (ELF + Intel HEX), built with the Debian avr-gcc toolchain.

    Raises FirmwareBuildError when the image exceeds the flash or RAM budget (unless
    check_budget is False, for benchmark builds that add instrumentation).
    """
    _require("avr-g++", "gcc-avr")
    _require("make", "make")
    files = _sources("core", "hal", "generated", "targets/avr")
    defines = [f"-DMT_ROBOT_ID={int(robot_id)}", *extra_defines]
    if baud is not None:
        defines.append(f"-DMT_BAUD={int(baud)}UL")
    key = _digest(files, *defines)
    out = cache_dir() / f"avr-{key}"
    elf, hexfile = out / "mitotiani.elf", out / "mitotiani.hex"
    cache.build_once(out, lambda tmp: _run(
        ["make", "-s", "-C", str(firmware_dir() / "targets" / "avr"), f"BUILD={tmp}",
         f"EXTRA_DEFINES={' '.join(defines)}", "CHECK_BUDGET=0", "all"], "building the AVR image"),
        directory=True)
    flash, ram = elf_sizes(elf)
    image = AvrImage(elf=elf, hex=hexfile, flash_bytes=flash, ram_bytes=ram)
    if check_budget and (flash > AVR_FLASH_BUDGET or ram > AVR_RAM_BUDGET):
        raise FirmwareBuildError(
            f"AVR image over budget: flash {flash} B (budget {AVR_FLASH_BUDGET}), "
            f"static RAM {ram} B (budget {AVR_RAM_BUDGET}); see firmware/README.md")
    return image


def build_tick_bench() -> Path:
    """The cycle-count benchmark ELF (firmware/targets/avr/bench), not a robot image."""
    _require("avr-g++", "gcc-avr")
    files = _sources("core", "hal", "generated", "targets/avr")
    out = cache_dir() / f"avr-bench-{_digest(files)}"
    cache.build_once(out, lambda tmp: _run(
        ["make", "-s", "-C", str(firmware_dir() / "targets" / "avr"), f"BUILD={tmp}", "bench"],
        "building the tick benchmark"), directory=True)
    return out / "tick_bench.elf"
