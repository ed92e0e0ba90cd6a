"""The reference build of the firmware: the toolchain called directly with the sources and
flags of firmware/build.toml. It makes the AVR image (avr-gcc, checked against the flash
and RAM budgets), the cycle benchmark's tick_bench program and the SIL shared library
(host compiler); unit_tests.py builds the C++ unit tests and the fuzzer the same way.

Outputs are cached under names keyed by a hash of every firmware source and flag, so
repeated calls are free and concurrent callers never see a half-written file (cache.py).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

from . import cache, description
from .description import FirmwareBuildError, firmware_dir

__all__ = ["AVR_FLASH_BUDGET", "AVR_RAM_BUDGET", "AvrImage", "FirmwareBuildError", "build_avr",
           "build_sil", "build_tick_bench", "cache_dir", "elf_sizes", "enforce_budget", "firmware_dir"]

AVR_FLASH_BUDGET = 8 * 1024   # bytes of program memory (.text + .data initialisers)
AVR_RAM_BUDGET = 512          # bytes of static RAM (.data + .bss + .noinit)


def cache_dir() -> Path:
    """build/firmware/ next to the sources in a checkout, else ~/.cache/mitotiani."""
    return cache.cache_dir("firmware", firmware_dir().parent, env_is_dir=True)


def source_key(*flags: str) -> str:
    """The cache key of a build: every firmware input file, then its tool and flags."""
    return cache.source_hash(description.inputs(), firmware_dir(), *flags)


def require(tool: str, package: str) -> str:
    path = shutil.which(tool)
    if not path:
        raise FirmwareBuildError(f"{tool} not found on PATH; install the Debian package {package} "
                                 "(listed in scripts/apt-packages.txt)")
    return path


def run(cmd: list[str], what: str) -> subprocess.CompletedProcess:
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise FirmwareBuildError(f"{what} failed ({' '.join(cmd[:3])} ...):\n{proc.stdout}{proc.stderr}")
    return proc


def run_all(cmds: list[list[str]], what: str) -> None:
    """Independent compiles, side by side (one per core)."""
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:
        for _ in pool.map(lambda cmd: run(cmd, what), cmds):
            pass


def build_sil(compiler: str | None = None) -> Path:
    """The SIL shared library (build.toml [sil]), built once per source version."""
    cxx = compiler or os.environ.get("CXX") or "g++"
    require(cxx, "g++")
    flags = [*description.section("host")["cxxflags"], *description.section("sil")["flags"]]
    out = cache_dir() / f"libmitotiani_sil-{source_key(cxx, *flags)}.so"
    sources = [str(p) for p in description.sources("sil")]
    return cache.build_once(out, lambda tmp: run([cxx, *flags, "-o", str(tmp), *sources],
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

    def summary(self, flash_budget: int = AVR_FLASH_BUDGET, ram_budget: int = AVR_RAM_BUDGET) -> str:
        return f"flash {self.flash_bytes} / {flash_budget} B, static RAM {self.ram_bytes} / {ram_budget} B"


def elf_sizes(elf: Path) -> tuple[int, int]:
    """(flash, static RAM) bytes of an AVR ELF, from avr-size's section table."""
    size = require("avr-size", "binutils-avr")
    text = run([size, "-A", str(elf)], "avr-size").stdout
    sections = {m.group(1): int(m.group(2))
                for m in re.finditer(r"^(\.\w+)\s+(\d+)\s+\d+", text, re.MULTILINE)}
    flash = sections.get(".text", 0) + sections.get(".data", 0)
    ram = sections.get(".data", 0) + sections.get(".bss", 0) + sections.get(".noinit", 0)
    return flash, ram


def build_avr_program(section: str, elf: Path, defines: list[str]) -> None:
    """Compile the section's sources one by one with the [avr] flags, then link them."""
    cxx = require("avr-g++", "gcc-avr")
    avr = description.section("avr")
    mcu = [f"-mmcu={avr['mcu']}"]
    cpp = [*mcu, f"-DF_CPU={avr['f_cpu']}", *avr["optimize"], *avr["cxxflags"], *defines]
    asm = [*mcu, f"-DF_CPU={avr['f_cpu']}", *defines, "-x", "assembler-with-cpp"]
    compiles, objects = [], []
    for i, src in enumerate(description.sources(section)):
        obj = elf.parent / f"{i:02d}-{src.stem}{src.suffix.replace('.', '_')}.o"
        compiles.append([cxx, *(asm if src.suffix == ".S" else cpp), "-c", str(src), "-o", str(obj)])
        objects.append(str(obj))
    run_all(compiles, f"compiling {section}")
    run([cxx, *mcu, *avr["optimize"], *avr["ldflags"], *objects, "-o", str(elf)], f"linking {section}")
    for obj in objects:
        os.unlink(obj)


def enforce_budget(image: AvrImage, flash_budget: int = AVR_FLASH_BUDGET,
                   ram_budget: int = AVR_RAM_BUDGET) -> AvrImage:
    """The image, or FirmwareBuildError when it is over either budget."""
    if image.flash_bytes > flash_budget or image.ram_bytes > ram_budget:
        raise FirmwareBuildError(f"AVR image over budget: {image.summary(flash_budget, ram_budget)}; "
                                 "see firmware/README.md")
    return image


def build_avr(baud: int | None = None, robot_id: int = 0, extra_defines: tuple[str, ...] = (),
              check_budget: bool = True) -> AvrImage:
    """The ATmega328P image (ELF + Intel HEX), built with the Debian avr-gcc toolchain.

    Raises FirmwareBuildError when the image exceeds the flash or RAM budget (unless
    check_budget is False, for benchmark builds that add instrumentation).
    """
    defines = [f"-DMT_ROBOT_ID={int(robot_id)}", *extra_defines]
    if baud is not None:
        defines.append(f"-DMT_BAUD={int(baud)}UL")
    out = cache_dir() / f"avr-{source_key(*defines)}"
    elf, hexfile = out / "mitotiani.elf", out / "mitotiani.hex"

    def produce(tmp: Path) -> None:
        build_avr_program("avr", tmp / elf.name, defines)
        run([require("avr-objcopy", "binutils-avr"), "-O", "ihex", "-R", ".eeprom",
             str(tmp / elf.name), str(tmp / hexfile.name)], "avr-objcopy")

    cache.build_once(out, produce, directory=True)
    image = AvrImage(elf, hexfile, *elf_sizes(elf))
    return enforce_budget(image) if check_budget else image


def build_tick_bench() -> Path:
    """The cycle-count benchmark ELF (build.toml [tick_bench]), not a robot image."""
    out = cache_dir() / f"avr-bench-{source_key('tick_bench')}"
    cache.build_once(out, lambda tmp: build_avr_program("tick_bench", tmp / "tick_bench.elf", []),
                     directory=True)
    return out / "tick_bench.elf"
