"""Build the PIL harness (harness.c on Debian's libsimavr) into a shared library, once per
version of its source, the firmware's pin map and the compiler flags; cached under
build/pil/ of the checkout by the firmware build's cache (mitotiani.firmware.cache)."""
from __future__ import annotations

import os
import shlex
import shutil
import subprocess
from pathlib import Path

from mitotiani.firmware import cache

from .pins import compile_defines, read_pin_map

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
    defines = compile_defines(read_pin_map())
    libs = simavr_flags()
    key = cache.source_hash([HARNESS_SOURCE], HARNESS_SOURCE.parent, cc, *CFLAGS, *defines, *libs)

    def compile_into(tmp: Path) -> None:
        cmd = [cc, *CFLAGS, *defines, "-o", str(tmp), str(HARNESS_SOURCE), *libs]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            raise HarnessBuildError(f"building the PIL harness failed:\n{' '.join(cmd)}\n{proc.stderr}"
                                    "\n(needs the Debian packages libsimavr-dev and libelf-dev)")

    return cache.build_once(cache_dir() / f"libmitotiani_pil-{key}.so", compile_into)
